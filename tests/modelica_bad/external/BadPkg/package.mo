within ;
package BadPkg "bad input for the exporter tests: external"
end BadPkg;
