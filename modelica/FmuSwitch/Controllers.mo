within FmuSwitch;
package Controllers "Switched motion-force controller (3a)/(3b), sampled at a fixed period, and its reference (4)"
  extends Icons.Package;
  import FmuSwitch.Interfaces;

  function reference "One of x_d, dx_d, ddx_d, F_d at time t (Assumption 1, eq. (4))"
    input Integer signal "1: x_d [m], 2: dx_d [m/s], 3: ddx_d [m/s2], 4: F_d [N]";
    input Real t "Time [s]";
    input Real tk[:] "Start time of each interval [s] (increasing); the last interval ends at tStop";
    input Integer kind[size(tk, 1)] "0: free motion (x_d a polynomial), 1: contact (F_d a polynomial)";
    input Real a[size(tk, 1), 6] "Polynomial coefficients in s = t - tk[i], a[i, j+1] of s^j";
    input Real c[size(tk, 1)] "Contact: amplitude of the homogeneous part of (4) at tk[i] [m]";
    input Real tStop "End of the last interval [s]; the trajectory is held after it";
    input Real ke_hat "Wall stiffness estimate of (4) [N/m]";
    input Real be_hat "Wall damping estimate of (4) [N.s/m]";
    output Real y "The selected signal";
  protected
    Real x_d "Desired position [m]";
    Real dx_d "Desired velocity [m/s]";
    Real ddx_d "Desired acceleration [m/s2]";
    Real F_d "Desired force [N]";
    Integer i;
    Real tc;
    Real s;
    Real tau;
    Real e;
    Real p[6] "The polynomial and its derivatives 1..5 at s";
    Real xp[3] "Particular solution of (4) and its derivatives";
  algorithm
    tc := min(max(t, tk[1]), tStop);
    i := 1;
    for j in 2:size(tk, 1) loop
      if tk[j] <= tc then
        i := j;
      end if;
    end for;
    s := tc - tk[i];
    // (4) the polynomial and its derivatives, Horner in s
    p[1] := a[i, 1] + s*(a[i, 2] + s*(a[i, 3] + s*(a[i, 4] + s*(a[i, 5] + s*a[i, 6]))));
    p[2] := a[i, 2] + s*(2*a[i, 3] + s*(3*a[i, 4] + s*(4*a[i, 5] + s*5*a[i, 6])));
    p[3] := 2*a[i, 3] + s*(6*a[i, 4] + s*(12*a[i, 5] + s*20*a[i, 6]));
    p[4] := 6*a[i, 4] + s*(24*a[i, 5] + s*60*a[i, 6]);
    p[5] := 24*a[i, 5] + s*120*a[i, 6];
    p[6] := 120*a[i, 6];
    if kind[i] == 0 then
      x_d := p[1];                           // (4) free motion: x_d is the polynomial
      dx_d := p[2];
      ddx_d := p[3];
      F_d := ke_hat*x_d + be_hat*dx_d;       // (4) F_d on the virtual trajectory
    else
      tau := be_hat/ke_hat;
      // (4) particular solution x_p = sum_n (-tau)^n F_d^(n) / ke_hat (F_d a cubic)
      xp[1] := (p[1] - tau*p[2] + tau^2*p[3] - tau^3*p[4])/ke_hat;
      xp[2] := (p[2] - tau*p[3] + tau^2*p[4] - tau^3*p[5])/ke_hat;
      xp[3] := (p[3] - tau*p[4] + tau^2*p[5] - tau^3*p[6])/ke_hat;
      e := c[i]*exp(-s/tau);                 // (4) homogeneous part: x_d continuous at tk[i]
      x_d := xp[1] + e;
      dx_d := xp[2] - e/tau;
      ddx_d := xp[3] + e/tau^2;
      F_d := p[1];                           // (4) F_d given in contact
    end if;
    y := if signal == 1 then x_d elseif signal == 2 then dx_d elseif signal == 3 then ddx_d else F_d;
    annotation (Documentation(info="<html>
<p>The reference of the paper's Assumption 1 as piecewise functions, exactly as
<code>fmu_switch.trajectory</code> builds it: in free motion <code>x_d</code> is a
quintic per interval and <code>F_d = ke_hat*x_d + be_hat*dx_d</code> (eq. (4) on the
virtual trajectory); in contact <code>F_d</code> is a cubic per interval and
<code>x_d</code> solves (4), <code>ke_hat*x_d + be_hat*der(x_d) = F_d</code>: a
particular solution <code>sum (-tau)^n F_d^(n)/ke_hat</code>, <code>tau =
be_hat/ke_hat</code>, plus <code>c[i]*exp(-(t - tk[i])/tau)</code>. The tables of a
scenario are written by <code>fmu-switch export-modelica SCENARIO</code>.</p></html>"));
  end reference;

  block SwitchedController "Switched controller (3a)/(3b): inputs sampled every h, F_c held (zero-order hold)"
    parameter Interfaces.Mass M_a(min=0) = 0.8 "Estimated manipulator mass (3a)";
    parameter Real k_p(unit="N/m", min=0) = 4000 "Proportional motion gain (3a)";
    parameter Real k_d(unit="N.s/m", min=0) = 80 "Derivative motion gain (3a)";
    parameter Real k_f(unit="1", min=0) = 1 "Proportional force gain (3b)";
    parameter Real b_f(unit="N.s/m", min=0) = 5 "Damping in contact (3b)";
    parameter Real ke_hat(unit="N/m", min=0) = 1e6 "Wall stiffness estimate of (4)";
    parameter Real be_hat(unit="N.s/m", min=0) = 10 "Wall damping estimate of (4)";
    parameter Real h(unit="s", min=0) = 1e-5 "Sample period (1/rate)";
    parameter Real t0(unit="s") = 0 "Time of the first sample";
    parameter Integer n = 1 "Number of reference intervals";
    parameter Real tk[n] = {0} "Reference: interval start times [s]";
    parameter Integer kind[n] = {0} "Reference: 0 free motion, 1 contact";
    parameter Real a[n, 6] = [-0.01, 0, 0, 0, 0, 0] "Reference: polynomial coefficients";
    parameter Real c[n] = {0} "Reference: homogeneous amplitudes (contact)";
    parameter Real tStop(unit="s") = 0 "Reference: end of the last interval [s]";

    input Interfaces.Position x "Measured position";
    input Interfaces.Velocity v "Measured velocity";
    Interfaces.ForceInput F_e "Measured contact force";
    Interfaces.ForceOutput F_c "Control force, held over each sample period";
    discrete Interfaces.Position x_d(start=0, fixed=true) "Desired position at the last sample";
    discrete Interfaces.Velocity dx_d(start=0, fixed=true) "Desired velocity at the last sample";
    discrete Real ddx_d(unit="m/s2", start=0, fixed=true) "Desired acceleration at the last sample";
    discrete Interfaces.Force F_d(start=0, fixed=true) "Desired force at the last sample";
    discrete Interfaces.Force F_h(start=0, fixed=true) "Held control force";
  equation
    when sample(t0, h) then
      x_d = reference(1, time, tk, kind, a, c, tStop, ke_hat, be_hat);    // (4) reference at the sample
      dx_d = reference(2, time, tk, kind, a, c, tStop, ke_hat, be_hat);   // (4)
      ddx_d = reference(3, time, tk, kind, a, c, tStop, ke_hat, be_hat);  // (4)
      F_d = reference(4, time, tk, kind, a, c, tStop, ke_hat, be_hat);    // (4)
      F_h = if x > 0 then F_d + k_f*(F_d - F_e) - b_f*v                                   // (3b) force control in contact
            else M_a*ddx_d + k_d*(dx_d - v) + k_p*(x_d - x);                               // (3a) motion control in free motion
    end when;
    F_c = F_h;  // (3) zero-order hold between samples
    annotation (Documentation(info="<html>
<p>The paper's switched controller, sampled as a digital controller: at every
<code>t_k = t0 + k*h</code> it reads <code>x, v, F_e</code>, evaluates the reference
(4) at <code>t_k</code> and holds</p>
<pre>
  F_c = M_a*ddx_d + k_d*(dx_d - v) + k_p*(x_d - x)   for x &lt;= 0   (3a)
  F_c = F_d + k_f*(F_d - F_e) - b_f*v                  for x &gt; 0    (3b)
</pre>
<p>until <code>t_(k+1)</code>: the same sampling as <code>fmu_switch.simulate</code>
(and the exported controller FMU). The reference tables (<code>n, tk, kind, a, c,
tStop</code>) come from <code>fmu-switch export-modelica SCENARIO</code>; the
examples in <a href=\"modelica://FmuSwitch.Examples\">Examples</a> carry the paper's.</p></html>"));
  end SwitchedController;

  annotation (Documentation(info="<html>
<p>The controller of the paper as a Modelica block with sampled inputs, and the
reference trajectory as a function of time.</p></html>"));
end Controllers;
