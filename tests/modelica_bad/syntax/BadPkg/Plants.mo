within BadPkg;
package Plants
  model Bad "a comma is missing in the modifier"
    Real x(start = 1 fixed = true);
  equation
    der(x) = -x;
  end Bad;
end Plants;
