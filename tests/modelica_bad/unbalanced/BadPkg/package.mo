within ;
package BadPkg "bad input for the exporter tests: unbalanced"
end BadPkg;
