within ;
package BadPkg "bad input for the exporter tests: unknown_class"
end BadPkg;
