within ;
package BadPkg "bad input for the exporter tests: sample_clocked"
end BadPkg;
