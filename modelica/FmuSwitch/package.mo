within ;
package FmuSwitch "Plant models of Heck et al.: a 1-DOF manipulator against a stiff Kelvin-Voigt wall"
  extends Icons.Package;


  annotation (
    version="0.1.0",
    Documentation(info="<html>
<p>Self-contained Modelica package (no Modelica Standard Library needed) with the
plant models of</p>
<blockquote>B. Heck, A. Saccon, N. van de Wouw, H. Nijmeijer: <i>Switched
position-force tracking control of a manipulator interacting with a stiff
environment</i>.</blockquote>
<ul>
<li>eq. (1): manipulator <code>M*der(v) + b*v = F_c - F_e</code></li>
<li>eq. (2): Kelvin-Voigt wall at x = 0, <code>F_e = 0</code> for
<code>x &lt;= 0</code>, <code>F_e = k_e*x + b_e*v</code> for <code>x &gt; 0</code></li>
<li>eq. (15): manipulator with a compliant wrist (tip mass M_t, wrist spring
k_t and damper b_t); the tip touches the wall.</li>
</ul>
<p>The plants in <a href=\"modelica://FmuSwitch.Plants\">Plants</a> have a causal
interface (input <code>F_c</code>, outputs <code>x, v, F_e</code>, ...) and are
exported as FMI 2.0 FMUs by <code>modelica/export_fmus.mos</code>.</p>
</html>"));
end FmuSwitch;
