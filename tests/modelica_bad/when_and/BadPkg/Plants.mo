within BadPkg;
package Plants
  model Bad "a when-condition that is a Real, not a Boolean"
    Real h(start = 1, fixed = true);
    Real v(start = 0, fixed = true);
  equation
    der(h) = v;
    der(v) = -9.81;
    when h and v < 0 then
      reinit(v, -0.8*pre(v));
    end when;
  end Bad;
end Plants;
