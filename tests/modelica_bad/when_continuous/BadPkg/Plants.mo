within BadPkg;
package Plants
  model Bad "a when-clause assigning a state"
    Real x(start = 1, fixed = true);
  equation
    der(x) = -x;
    when x < 0.5 then
      x = 1;
    end when;
  end Bad;
end Plants;
