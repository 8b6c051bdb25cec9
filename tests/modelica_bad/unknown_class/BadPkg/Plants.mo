within BadPkg;
package Plants
  model Bad "NoSuchType is declared nowhere"
    NoSuchType z;
    Real x(start = 1, fixed = true);
  equation
    der(x) = -x;
  end Bad;
end Plants;
