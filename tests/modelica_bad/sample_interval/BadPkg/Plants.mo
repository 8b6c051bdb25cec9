within BadPkg;
package Plants
  model Bad "sample() at an interval that is not > 0"
    Real x(start = 1, fixed = true);
  equation
    der(x) = -x;
    when sample(0, -0.5) then
      reinit(x, 1);
    end when;
  end Bad;
end Plants;
