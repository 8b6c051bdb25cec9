within BadPkg;
package Plants
  model Bad "y has no equation"
    Real x(start = 1, fixed = true);
    Real y;
  equation
    der(x) = -x;
  end Bad;
end Plants;
