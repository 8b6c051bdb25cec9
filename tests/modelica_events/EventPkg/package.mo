within ;
package EventPkg "Models with when-clauses (pre, reinit) and several switching relations"
end EventPkg;
