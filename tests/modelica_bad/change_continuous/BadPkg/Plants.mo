within BadPkg;
package Plants
  model Bad "change() of a continuous state"
    Real x(start = 1, fixed = true);
    discrete Real n(start = 0, fixed = true);
  equation
    der(x) = -x;
    when change(x) then
      n = pre(n) + 1;
    end when;
  end Bad;
end Plants;
