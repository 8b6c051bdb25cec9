within BadPkg;
package Plants
  model Bad "a time event"
    Real x(start = 1, fixed = true);
  equation
    der(x) = -x;
    when time > 0.5 then
      reinit(x, 1);
    end when;
  end Bad;
end Plants;
