within BadPkg;
package Plants
  model Comp "an array parameter"
    parameter Real a[2] = {1, 2};
    Real x(start = 1, fixed = true);
  equation
    der(x) = -a[1]*x;
  end Comp;
  model Bad "the array parameter modified from outside"
    parameter Real k[2] = {3, 4};
    Comp c(a = k);
  end Bad;
end Plants;
