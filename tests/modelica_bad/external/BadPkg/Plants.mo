within BadPkg;
package Plants
  function f "an external C function"
    input Real u;
    output Real y;
  external "C" y = my_c_function(u);
  end f;
  model Bad "calls the external function"
    Real x(start = 1, fixed = true);
  equation
    der(x) = -f(x);
  end Bad;
end Plants;
