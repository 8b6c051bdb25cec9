within FmuSwitch;
package Components "Manipulator (1), Kelvin-Voigt wall (2), compliant wrist (15)"
  extends Icons.Package;
  import FmuSwitch.Interfaces;

  model Manipulator "Equivalent mass M with joint friction b, driven by F_c (eq. (1))"
    parameter Interfaces.Mass M(min=0) = 1 "Equivalent mass of the manipulator (M > 0)";
    parameter Interfaces.TranslationalDampingConstant b(min=0) = 0
      "Viscous friction in the joint (b >= 0)";
    parameter Interfaces.Position x0 = -0.01 "Initial position (wall at x = 0)";
    parameter Interfaces.Velocity v0 = 0 "Initial velocity";
    Interfaces.ForceInput F_c "Control force";
    Interfaces.Position x(start=x0, fixed=true) "Manipulator position";
    Interfaces.Velocity v(start=v0, fixed=true) "Manipulator velocity";
    Interfaces.Flange_b flange "Tool flange (to the wall or to the wrist)";
  equation
    assert(M > 0, "Manipulator: M must be > 0");
    assert(b >= 0, "Manipulator: b must be >= 0");
    flange.s = x;                     // (1) the flange moves with the manipulator
    der(x) = v;                       // (1) v = der(x)
    M*der(v) + b*v = F_c + flange.f;  // (1) M*der(v) + b*v = F_c - F_e, flange.f = -F_e (-F_t in (15a))
    annotation (Documentation(info="<html>
<p>Eq. (1) of the paper, <code>M*der(v) + b*v = F_c - F_e</code>: the force
<code>F_e</code> the manipulator exerts on what is connected to
<code>flange</code> (wall, or wrist: then <code>F_t</code>, eq. (15a)) enters as
the cut force <code>flange.f = -F_e</code>.</p></html>"));
  end Manipulator;

  model KelvinVoigtWall "Static Kelvin-Voigt wall at s = 0, contact for s > 0 (eq. (2))"
    parameter Interfaces.TranslationalSpringConstant k_e(min=0) = 1e6
      "Stiffness of the environment (k_e > 0)";
    parameter Interfaces.TranslationalDampingConstant b_e(min=0) = 10
      "Damping of the environment (b_e > 0)";
    Interfaces.Flange_a flange "Contact point (the wall surface is at flange.s = 0)";
    Interfaces.Force F_e "Force exerted on the wall";
    Boolean contact "true while in contact (flange.s > 0)";
  equation
    assert(k_e >= 0, "KelvinVoigtWall: k_e must be >= 0");
    assert(b_e >= 0, "KelvinVoigtWall: b_e must be >= 0");
    contact = flange.s > 0;  // (2) contact for x > 0 (state event at make and break)
    F_e = if contact then k_e*flange.s + b_e*der(flange.s) else 0;  // (2) Kelvin-Voigt wall
    flange.f = F_e;          // (2) F_e is the force exerted on the wall
    annotation (Documentation(info="<html>
<p>Eq. (2) of the paper, exactly: <code>F_e = 0</code> for <code>x &lt;= 0</code>
and <code>F_e = k_e*x + b_e*der(x)</code> for <code>x &gt; 0</code>, with
<code>x = flange.s</code>. The force is not clipped at zero: while the body
moves out of the wall fast enough, <code>F_e</code> may become negative
(the wall pulls) until <code>x</code> reaches 0, as in the paper's model. The
switching condition <code>flange.s &gt; 0</code> generates a state event at
make and break of contact.</p></html>"));
  end KelvinVoigtWall;

  model CompliantWrist "Wrist spring k_t and damper b_t with tip mass M_t (eq. (15b), (15c))"
    parameter Interfaces.Mass M_t(min=0) = 0.05 "End-effector (tip) mass (M_t > 0)";
    parameter Interfaces.TranslationalSpringConstant k_t(min=0) = 5e4
      "Wrist stiffness (k_t >= 0)";
    parameter Interfaces.TranslationalDampingConstant b_t(min=0) = 171
      "Wrist damping (b_t >= 0)";
    parameter Interfaces.Position x_t0 = -0.01 "Initial tip position (wall at x_t = 0)";
    parameter Interfaces.Velocity v_t0 = 0 "Initial tip velocity";
    Interfaces.Flange_a flange_a "Arm side (manipulator position x)";
    Interfaces.Flange_b flange_b "Tip side (end-effector position x_t)";
    Interfaces.Position x_t(start=x_t0, fixed=true) "End-effector position";
    Interfaces.Velocity v_t(start=v_t0, fixed=true) "End-effector velocity";
    Interfaces.Force F_t "Internal wrist force (on the tip, from the arm)";
  equation
    assert(M_t > 0, "CompliantWrist: M_t must be > 0");
    assert(k_t >= 0, "CompliantWrist: k_t must be >= 0");
    assert(b_t >= 0, "CompliantWrist: b_t must be >= 0");
    flange_b.s = x_t;                 // (15b) the tip flange moves with the tip
    der(x_t) = v_t;                   // (15b) v_t = der(x_t)
    F_t = k_t*(flange_a.s - x_t) + b_t*(der(flange_a.s) - v_t);  // (15c) wrist force
    flange_a.f = F_t;                 // (15a) the arm feels -F_t: M*der(v) + b*v = F_c - F_t
    M_t*der(v_t) = F_t + flange_b.f;  // (15b) M_t*der(v_t) = F_t - F_e, flange_b.f = -F_e
    annotation (Documentation(info="<html>
<p>Passive compliance between arm and end-effector (Fig. 4 of the paper):
eq. (15c) <code>F_t = k_t*(x - x_t) + b_t*(der(x) - v_t)</code> and
eq. (15b) <code>M_t*der(v_t) = F_t - F_e</code>. Connected to a
<a href=\"modelica://FmuSwitch.Components.Manipulator\">Manipulator</a>, the arm
receives <code>-F_t</code>, which is eq. (15a).</p></html>"));
  end CompliantWrist;

  model HuntCrossleyWall "Nonlinear Hunt-Crossley wall at s = 0: F_e = k_h*s^n_h + lambda_h*s^n_h*der(s) for s > 0"
    parameter Real k_h(min=0) = 2.0576e8
      "Hunt-Crossley stiffness [N/m^n_h] (k_h > 0)";
    parameter Real n_h(min=1) = 1.5 "Hunt-Crossley exponent (n_h >= 1; 1.5 for Hertzian contact)";
    parameter Real lambda_h(unit="s/m", min=0) = 1.4286
      "Hunt-Crossley damping per unit elastic force [s/m] (lambda_h >= 0)";
    Interfaces.Flange_a flange "Contact point (the wall surface is at flange.s = 0)";
    Interfaces.Force F_e "Force exerted on the wall";
    Boolean contact "true while in contact (flange.s > 0)";
    Real delta(unit="m") "Penetration, never negative";
  equation
    assert(k_h > 0, "HuntCrossleyWall: k_h must be > 0");
    assert(n_h >= 1, "HuntCrossleyWall: n_h must be >= 1");
    assert(lambda_h >= 0, "HuntCrossleyWall: lambda_h must be >= 0");
    contact = flange.s > 0;               // (2) contact for x > 0: state event at make and break
    delta = noEvent(max(flange.s, 0));    // (2) x^n only of a penetration (no event: contact decides)
    F_e = if contact then k_h*delta^n_h*(1 + lambda_h*der(flange.s)) else 0;  // (2) nonlinear: Hunt-Crossley in place of Kelvin-Voigt
    flange.f = F_e;                       // (2) F_e is the force exerted on the wall
    annotation (Documentation(info="<html>
<p>Hunt and Crossley's wall: <code>F_e = k_h*x^n_h + lambda_h*k_h*x^n_h*der(x)</code>
for <code>x &gt; 0</code> (written <code>lambda</code> in the issue as the coefficient
<code>lambda_h*k_h</code> of <code>x^n*der(x)</code>), 0 otherwise. The damping
vanishes with the penetration, so the force is continuous at impact, unlike (2).
Defaults: n_h = 1.5; k_h and lambda_h chosen so that at the paper's contact force
F = 7 N the tangent stiffness n_h*F/x is 1e6 N/m and the tangent damping
lambda_h*F is 10 N.s/m: the linear wall (2) of Sec. IV, linearised there.</p></html>"));
  end HuntCrossleyWall;

  model FrictionManipulator "Equivalent mass M with viscous b and Coulomb friction F_C, driven by F_c"
    parameter Interfaces.Mass M(min=0) = 1 "Equivalent mass of the manipulator (M > 0)";
    parameter Interfaces.TranslationalDampingConstant b(min=0) = 0
      "Viscous friction in the joint (b >= 0)";
    parameter Interfaces.Force F_C(min=0) = 0.05 "Coulomb friction force (F_C >= 0)";
    parameter Interfaces.Velocity v_s(min=0) = 1e-4
      "Velocity scale of the regularised Coulomb law F_C*tanh(v/v_s) (v_s > 0)";
    parameter Interfaces.Position x0 = -0.01 "Initial position (wall at x = 0)";
    parameter Interfaces.Velocity v0 = 0 "Initial velocity";
    Interfaces.ForceInput F_c "Control force";
    Interfaces.Position x(start=x0, fixed=true) "Manipulator position";
    Interfaces.Velocity v(start=v0, fixed=true) "Manipulator velocity";
    Interfaces.Force F_f "Friction force (viscous + Coulomb)";
    Interfaces.Flange_b flange "Tool flange (to the wall)";
  equation
    assert(M > 0, "FrictionManipulator: M must be > 0");
    assert(b >= 0, "FrictionManipulator: b must be >= 0");
    assert(F_C >= 0, "FrictionManipulator: F_C must be >= 0");
    assert(v_s > 0, "FrictionManipulator: v_s must be > 0");
    flange.s = x;                         // (1) the flange moves with the manipulator
    der(x) = v;                           // (1) v = der(x)
    F_f = b*v + F_C*noEvent(tanh(v/v_s)); // (1) viscous b*v plus regularised Coulomb friction
    M*der(v) + F_f = F_c + flange.f;      // (1) with Coulomb friction: M*der(v) + b*v + F_C*sign(v) = F_c - F_e
    annotation (Documentation(info="<html>
<p>Eq. (1) of the paper with Coulomb friction added:
<code>M*der(v) + b*v + F_C*sign(v) = F_c - F_e</code>, the sign regularised as
<code>tanh(v/v_s)</code> (no events: the regularised law is smooth, and a
stick-slip state machine would need when-clauses the exporter's FMU layer does not
handle).</p></html>"));
  end FrictionManipulator;

  annotation (Documentation(info="<html>
<p>Acausal building blocks; the plants in
<a href=\"modelica://FmuSwitch.Plants\">Plants</a> connect them.</p></html>"));
end Components;
