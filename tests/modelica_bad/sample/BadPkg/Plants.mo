within BadPkg;
package Plants
  model Bad "sample() at an interval that is not a parameter"
    Real x(start = 1, fixed = true);
    discrete Real y(start = 0, fixed = true);
  equation
    der(x) = -x;
    when sample(0, x) then
      y = x;
    end when;
  end Bad;
end Plants;
