within BadPkg;
package Plants
  model Bad "quadratic damping: not piecewise affine"
    input Real F_c;
    Real x(start = 1, fixed = true);
  equation
    der(x) = F_c - x*abs(x);
  end Bad;
end Plants;
