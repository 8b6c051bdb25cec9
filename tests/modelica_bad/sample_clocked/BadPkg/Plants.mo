within BadPkg;
package Plants
  model Bad "a clocked sample: one argument"
    parameter Real T = 0.1;
    Real x(start = 1, fixed = true);
    discrete Real y(start = 0, fixed = true);
  equation
    der(x) = -x;
    when sample(T) then
      y = x;
    end when;
  end Bad;
end Plants;
