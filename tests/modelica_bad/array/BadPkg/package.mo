within ;
package BadPkg "bad input for the exporter tests: array"
end BadPkg;
