within ;
package BadPkg "bad input for the exporter tests: when_continuous"
end BadPkg;
