within ;
package BadPkg "bad input for the exporter tests: nonlinear"
end BadPkg;
