within ;
package BadPkg "bad input for the exporter tests: sample"
end BadPkg;
