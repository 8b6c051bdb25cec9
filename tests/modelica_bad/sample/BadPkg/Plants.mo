within BadPkg;
package Plants
  model Bad "a sampled when-clause"
    Real x(start = 1, fixed = true);
    discrete Real y(start = 0, fixed = true);
  equation
    der(x) = -x;
    when sample(0, 0.1) then
      y = x;
    end when;
  end Bad;
end Plants;
