within ;
package BadPkg "bad input for the exporter tests: change_continuous"
end BadPkg;
