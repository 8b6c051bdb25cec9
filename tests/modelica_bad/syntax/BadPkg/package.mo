within ;
package BadPkg "bad input for the exporter tests: syntax"
end BadPkg;
