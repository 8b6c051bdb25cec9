within ;
package UserPkg "A user's own plant package: other names, a dependent parameter, no package.order"
end UserPkg;
