within ;
package BadPkg "bad input for the exporter tests: time_event"
end BadPkg;
