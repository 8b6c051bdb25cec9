within BadPkg;
package Plants
  model Bad "a force of time inside the plant: not time-invariant"
    input Real F_c;
    Real x(start = 1, fixed = true);
  equation
    der(x) = F_c - x + sin(10*time);
  end Bad;
end Plants;
