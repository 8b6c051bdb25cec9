within FmuSwitch;
package Plants "Plants with the causal FMU interface (export these as FMUs)"
  extends Icons.Package;
  import FmuSwitch.Interfaces;
  import FmuSwitch.Components;

  model RigidContact "Manipulator against a Kelvin-Voigt wall, eqs. (1), (2)"
    parameter Interfaces.Mass M(min=0) = 1 "Equivalent mass of the manipulator (M > 0)";
    parameter Interfaces.TranslationalDampingConstant b(min=0) = 0
      "Viscous friction in the joint (b >= 0)";
    parameter Interfaces.TranslationalSpringConstant k_e(min=0) = 1e6
      "Stiffness of the environment (k_e > 0)";
    parameter Interfaces.TranslationalDampingConstant b_e(min=0) = 10
      "Damping of the environment (b_e > 0)";
    parameter Interfaces.Position x0 = -0.01 "Initial position (wall at x = 0)";
    parameter Interfaces.Velocity v0 = 0 "Initial velocity";
    parameter Interfaces.Position x_limit(min=0) = 1e4
      "travel limit [m]: when |x| reaches it the FMU asks the master to stop (terminateSimulation)";

    Interfaces.ForceInput F_c "Control force";
    Interfaces.PositionOutput x "Manipulator position (contact for x > 0)";
    Interfaces.VelocityOutput v "Manipulator velocity";
    Interfaces.ForceOutput F_e "Contact force on the wall";

    Components.Manipulator arm(M=M, b=b, x0=x0, v0=v0) "Manipulator, eq. (1)";
    Components.KelvinVoigtWall wall(k_e=k_e, b_e=b_e) "Wall at x = 0, eq. (2)";
  equation
    arm.F_c = F_c;                     // (1) the control force drives the manipulator
    connect(arm.flange, wall.flange);  // (1), (2) the manipulator presses on the wall
    x = arm.x;                         // (1) output
    v = arm.v;                         // (1) output
    F_e = wall.F_e;                    // (2) output
    when abs(x) >= x_limit then        // (1) travel limit on x: stop the run
      terminate("|x| reached the travel limit x_limit");  // (1)
    end when;
    annotation (
      experiment(StartTime=0, StopTime=0.3, Interval=1e-5, Tolerance=1e-8),
      Documentation(info="<html>
<p>The 1-DOF contact model of the paper:</p>
<pre>
  M*der(v) + b*v = F_c - F_e                          (1)
  F_e = 0 for x &lt;= 0,  k_e*x + b_e*v for x &gt; 0     (2)
</pre>
<p>Causal interface for FMU export: input <code>F_c</code> [N], outputs
<code>x</code> [m], <code>v</code> [m/s], <code>F_e</code> [N]; parameters
<code>M, b, k_e, b_e</code> and the initial state <code>x0, v0</code>. Defaults
are the paper's example (M = 1 kg, b = 0, k_e = 1e6 N/m, b_e = 10 N.s/m).</p>
</html>"));
  end RigidContact;

  model CompliantContact "Manipulator with compliant wrist against a Kelvin-Voigt wall, eqs. (15), (2)"
    parameter Interfaces.Mass M(min=0) = 1 "Equivalent mass of the manipulator (M > 0)";
    parameter Interfaces.TranslationalDampingConstant b(min=0) = 0
      "Viscous friction in the joint (b >= 0)";
    parameter Interfaces.TranslationalSpringConstant k_e(min=0) = 1e6
      "Stiffness of the environment (k_e > 0)";
    parameter Interfaces.TranslationalDampingConstant b_e(min=0) = 10
      "Damping of the environment (b_e > 0)";
    parameter Interfaces.Mass M_t(min=0) = 0.05 "End-effector (tip) mass (M_t > 0)";
    parameter Interfaces.TranslationalSpringConstant k_t(min=0) = 5e4
      "Wrist stiffness (k_t >= 0)";
    parameter Interfaces.TranslationalDampingConstant b_t(min=0) = 171
      "Wrist damping (b_t >= 0)";
    parameter Interfaces.Position x0 = -0.01 "Initial manipulator position";
    parameter Interfaces.Velocity v0 = 0 "Initial manipulator velocity";
    parameter Interfaces.Position x_t0 = -0.01 "Initial tip position (wall at x_t = 0)";
    parameter Interfaces.Velocity v_t0 = 0 "Initial tip velocity";
    parameter Interfaces.Position x_limit(min=0) = 1e4
      "travel limit [m]: when |x| reaches it the FMU asks the master to stop (terminateSimulation)";

    Interfaces.ForceInput F_c "Control force";
    Interfaces.PositionOutput x "Manipulator position";
    Interfaces.VelocityOutput v "Manipulator velocity";
    Interfaces.ForceOutput F_e "Contact force on the wall";
    Interfaces.PositionOutput x_t "End-effector (tip) position (contact for x_t > 0)";
    Interfaces.VelocityOutput v_t "End-effector (tip) velocity";
    Interfaces.ForceOutput F_t "Internal wrist force";

    Components.Manipulator arm(M=M, b=b, x0=x0, v0=v0) "Manipulator, eq. (15a)";
    Components.CompliantWrist wrist(M_t=M_t, k_t=k_t, b_t=b_t, x_t0=x_t0, v_t0=v_t0)
      "Wrist and tip, eqs. (15b), (15c)";
    Components.KelvinVoigtWall wall(k_e=k_e, b_e=b_e) "Wall at x_t = 0, eq. (2)";
  equation
    arm.F_c = F_c;                         // (15a) the control force drives the manipulator
    connect(arm.flange, wrist.flange_a);   // (15a), (15c) the arm drives the wrist
    connect(wrist.flange_b, wall.flange);  // (15b), (2) the tip presses on the wall
    x = arm.x;                             // (15a) output
    v = arm.v;                             // (15a) output
    x_t = wrist.x_t;                       // (15b) output
    v_t = wrist.v_t;                       // (15b) output
    F_t = wrist.F_t;                       // (15c) output
    F_e = wall.F_e;                        // (2) output
    when abs(x) >= x_limit then            // (15a) travel limit on x: stop the run
      terminate("|x| reached the travel limit x_limit");  // (15a)
    end when;
    annotation (
      experiment(StartTime=0, StopTime=0.3, Interval=1e-5, Tolerance=1e-8),
      Documentation(info="<html>
<p>The manipulator with a compliant wrist of Section IV of the paper:</p>
<pre>
  M*der(v) + b*v = F_c - F_t                          (15a)
  M_t*der(v_t)   = F_t - F_e(x_t, v_t)                (15b)
  F_t = k_t*(x - x_t) + b_t*(v - v_t)                 (15c)
  F_e = 0 for x_t &lt;= 0,  k_e*x_t + b_e*v_t for x_t &gt; 0   (2)
</pre>
<p>Causal interface for FMU export: input <code>F_c</code> [N], outputs
<code>x, v, F_e, x_t, v_t, F_t</code>; parameters <code>M, b, k_e, b_e, M_t,
k_t, b_t</code> and the initial state <code>x0, v0, x_t0, v_t0</code>. Defaults
are the paper's Fig. 5 example (M_t = 0.05 kg, k_t = 5e4 N/m,
b_t = 171 N.s/m).</p>
</html>"));
  end CompliantContact;

  model HuntCrossleyContact "Manipulator (1) against a nonlinear Hunt-Crossley wall"
    parameter Interfaces.Mass M(min=0) = 1 "Equivalent mass of the manipulator (M > 0)";
    parameter Interfaces.TranslationalDampingConstant b(min=0) = 0
      "Viscous friction in the joint (b >= 0)";
    parameter Real k_h(min=0) = 2.0576e8 "Hunt-Crossley stiffness [N/m^n_h] (k_h > 0)";
    parameter Real n_h(min=1) = 1.5 "Hunt-Crossley exponent (n_h >= 1)";
    parameter Real lambda_h(unit="s/m", min=0) = 1.4286
      "Hunt-Crossley damping per unit elastic force [s/m] (lambda_h >= 0)";
    parameter Interfaces.Position x0 = -0.01 "Initial position (wall at x = 0)";
    parameter Interfaces.Velocity v0 = 0 "Initial velocity";
    parameter Interfaces.Position x_limit(min=0) = 1e4
      "travel limit [m]: when |x| reaches it the FMU asks the master to stop (terminateSimulation)";

    Interfaces.ForceInput F_c "Control force";
    Interfaces.PositionOutput x "Manipulator position (contact for x > 0)";
    Interfaces.VelocityOutput v "Manipulator velocity";
    Interfaces.ForceOutput F_e "Contact force on the wall";

    Components.Manipulator arm(M=M, b=b, x0=x0, v0=v0) "Manipulator, eq. (1)";
    Components.HuntCrossleyWall wall(k_h=k_h, n_h=n_h, lambda_h=lambda_h) "Hunt-Crossley wall at x = 0";
  equation
    arm.F_c = F_c;                     // (1) the control force drives the manipulator
    connect(arm.flange, wall.flange);  // (1), (2) the manipulator presses on the wall
    x = arm.x;                         // (1) output
    v = arm.v;                         // (1) output
    F_e = wall.F_e;                    // (2) output (the Hunt-Crossley force)
    when abs(x) >= x_limit then        // (1) travel limit on x: stop the run
      terminate("|x| reached the travel limit x_limit");  // (1)
    end when;
    annotation (
      experiment(StartTime=0, StopTime=0.3, Interval=1e-5, Tolerance=1e-8),
      Documentation(info="<html>
<p>The rigid plant of the paper with the linear wall (2) replaced by Hunt and
Crossley's: <code>F_e = k_h*x^n_h*(1 + lambda_h*der(x))</code> for x &gt; 0.
Same interface as RigidContact (input F_c; outputs x, v, F_e).</p></html>"));
  end HuntCrossleyContact;

  model FrictionContact "Manipulator with Coulomb and viscous friction against a Kelvin-Voigt wall"
    parameter Interfaces.Mass M(min=0) = 1 "Equivalent mass of the manipulator (M > 0)";
    parameter Interfaces.TranslationalDampingConstant b(min=0) = 0
      "Viscous friction in the joint (b >= 0)";
    parameter Interfaces.Force F_C(min=0) = 0.05 "Coulomb friction force (F_C >= 0)";
    parameter Interfaces.Velocity v_s(min=0) = 1e-4
      "Velocity scale of the regularised Coulomb law F_C*tanh(v/v_s) (v_s > 0)";
    parameter Interfaces.TranslationalSpringConstant k_e(min=0) = 1e6
      "Stiffness of the environment (k_e > 0)";
    parameter Interfaces.TranslationalDampingConstant b_e(min=0) = 10
      "Damping of the environment (b_e > 0)";
    parameter Interfaces.Position x0 = -0.01 "Initial position (wall at x = 0)";
    parameter Interfaces.Velocity v0 = 0 "Initial velocity";
    parameter Interfaces.Position x_limit(min=0) = 1e4
      "travel limit [m]: when |x| reaches it the FMU asks the master to stop (terminateSimulation)";

    Interfaces.ForceInput F_c "Control force";
    Interfaces.PositionOutput x "Manipulator position (contact for x > 0)";
    Interfaces.VelocityOutput v "Manipulator velocity";
    Interfaces.ForceOutput F_e "Contact force on the wall";

    Components.FrictionManipulator arm(M=M, b=b, F_C=F_C, v_s=v_s, x0=x0, v0=v0)
      "Manipulator with viscous and Coulomb friction";
    Components.KelvinVoigtWall wall(k_e=k_e, b_e=b_e) "Wall at x = 0, eq. (2)";
  equation
    arm.F_c = F_c;                     // (1) the control force drives the manipulator
    connect(arm.flange, wall.flange);  // (1), (2) the manipulator presses on the wall
    x = arm.x;                         // (1) output
    v = arm.v;                         // (1) output
    F_e = wall.F_e;                    // (2) output
    when abs(x) >= x_limit then        // (1) travel limit on x: stop the run
      terminate("|x| reached the travel limit x_limit");  // (1)
    end when;
    annotation (
      experiment(StartTime=0, StopTime=0.3, Interval=1e-5, Tolerance=1e-8),
      Documentation(info="<html>
<p>RigidContact with Coulomb friction F_C (regularised, F_C*tanh(v/v_s)) in the
joint besides the viscous b. Same interface as RigidContact.</p></html>"));
  end FrictionContact;

  model CompliantHuntCrossleyContact "Compliant wrist against a nonlinear Hunt-Crossley wall"
    parameter Interfaces.Mass M(min=0) = 1 "Equivalent mass of the manipulator (M > 0)";
    parameter Interfaces.TranslationalDampingConstant b(min=0) = 0
      "Viscous friction in the joint (b >= 0)";
    parameter Real k_h(min=0) = 2.0576e8 "Hunt-Crossley stiffness [N/m^n_h] (k_h > 0)";
    parameter Real n_h(min=1) = 1.5 "Hunt-Crossley exponent (n_h >= 1)";
    parameter Real lambda_h(unit="s/m", min=0) = 1.4286
      "Hunt-Crossley damping per unit elastic force [s/m] (lambda_h >= 0)";
    parameter Interfaces.Mass M_t(min=0) = 0.05 "End-effector (tip) mass (M_t > 0)";
    parameter Interfaces.TranslationalSpringConstant k_t(min=0) = 5e4
      "Wrist stiffness (k_t >= 0)";
    parameter Interfaces.TranslationalDampingConstant b_t(min=0) = 171
      "Wrist damping (b_t >= 0)";
    parameter Interfaces.Position x0 = -0.01 "Initial manipulator position";
    parameter Interfaces.Velocity v0 = 0 "Initial manipulator velocity";
    parameter Interfaces.Position x_t0 = -0.01 "Initial tip position (wall at x_t = 0)";
    parameter Interfaces.Velocity v_t0 = 0 "Initial tip velocity";
    parameter Interfaces.Position x_limit(min=0) = 1e4
      "travel limit [m]: when |x| reaches it the FMU asks the master to stop (terminateSimulation)";

    Interfaces.ForceInput F_c "Control force";
    Interfaces.PositionOutput x "Manipulator position";
    Interfaces.VelocityOutput v "Manipulator velocity";
    Interfaces.ForceOutput F_e "Contact force on the wall";
    Interfaces.PositionOutput x_t "End-effector (tip) position (contact for x_t > 0)";
    Interfaces.VelocityOutput v_t "End-effector (tip) velocity";
    Interfaces.ForceOutput F_t "Internal wrist force";

    Components.Manipulator arm(M=M, b=b, x0=x0, v0=v0) "Manipulator, eq. (15a)";
    Components.CompliantWrist wrist(M_t=M_t, k_t=k_t, b_t=b_t, x_t0=x_t0, v_t0=v_t0)
      "Wrist and tip, eqs. (15b), (15c)";
    Components.HuntCrossleyWall wall(k_h=k_h, n_h=n_h, lambda_h=lambda_h) "Hunt-Crossley wall at x_t = 0";
  equation
    arm.F_c = F_c;                         // (15a) the control force drives the manipulator
    connect(arm.flange, wrist.flange_a);   // (15a), (15c) the arm drives the wrist
    connect(wrist.flange_b, wall.flange);  // (15b), (2) the tip presses on the wall
    x = arm.x;                             // (15a) output
    v = arm.v;                             // (15a) output
    x_t = wrist.x_t;                       // (15b) output
    v_t = wrist.v_t;                       // (15b) output
    F_t = wrist.F_t;                       // (15c) output
    F_e = wall.F_e;                        // (2) output (the Hunt-Crossley force)
    when abs(x) >= x_limit then            // (15a) travel limit on x: stop the run
      terminate("|x| reached the travel limit x_limit");  // (15a)
    end when;
    annotation (
      experiment(StartTime=0, StopTime=0.3, Interval=1e-5, Tolerance=1e-8),
      Documentation(info="<html>
<p>CompliantContact (Fig. 4 of the paper) with compliant wrist against a nonlinear Hunt-Crossley wall. Same
interface as CompliantContact.</p></html>"));
  end CompliantHuntCrossleyContact;

  model CompliantFrictionContact "Compliant wrist, Coulomb and viscous friction in the joint, Kelvin-Voigt wall"
    parameter Interfaces.Mass M(min=0) = 1 "Equivalent mass of the manipulator (M > 0)";
    parameter Interfaces.TranslationalDampingConstant b(min=0) = 0
      "Viscous friction in the joint (b >= 0)";
    parameter Interfaces.Force F_C(min=0) = 0.05 "Coulomb friction force (F_C >= 0)";
    parameter Interfaces.Velocity v_s(min=0) = 1e-4
      "Velocity scale of the regularised Coulomb law F_C*tanh(v/v_s) (v_s > 0)";
    parameter Interfaces.TranslationalSpringConstant k_e(min=0) = 1e6
      "Stiffness of the environment (k_e > 0)";
    parameter Interfaces.TranslationalDampingConstant b_e(min=0) = 10
      "Damping of the environment (b_e > 0)";
    parameter Interfaces.Mass M_t(min=0) = 0.05 "End-effector (tip) mass (M_t > 0)";
    parameter Interfaces.TranslationalSpringConstant k_t(min=0) = 5e4
      "Wrist stiffness (k_t >= 0)";
    parameter Interfaces.TranslationalDampingConstant b_t(min=0) = 171
      "Wrist damping (b_t >= 0)";
    parameter Interfaces.Position x0 = -0.01 "Initial manipulator position";
    parameter Interfaces.Velocity v0 = 0 "Initial manipulator velocity";
    parameter Interfaces.Position x_t0 = -0.01 "Initial tip position (wall at x_t = 0)";
    parameter Interfaces.Velocity v_t0 = 0 "Initial tip velocity";
    parameter Interfaces.Position x_limit(min=0) = 1e4
      "travel limit [m]: when |x| reaches it the FMU asks the master to stop (terminateSimulation)";

    Interfaces.ForceInput F_c "Control force";
    Interfaces.PositionOutput x "Manipulator position";
    Interfaces.VelocityOutput v "Manipulator velocity";
    Interfaces.ForceOutput F_e "Contact force on the wall";
    Interfaces.PositionOutput x_t "End-effector (tip) position (contact for x_t > 0)";
    Interfaces.VelocityOutput v_t "End-effector (tip) velocity";
    Interfaces.ForceOutput F_t "Internal wrist force";

    Components.FrictionManipulator arm(M=M, b=b, F_C=F_C, v_s=v_s, x0=x0, v0=v0)
      "Manipulator with viscous and Coulomb friction, eq. (15a)";
    Components.CompliantWrist wrist(M_t=M_t, k_t=k_t, b_t=b_t, x_t0=x_t0, v_t0=v_t0)
      "Wrist and tip, eqs. (15b), (15c)";
    Components.KelvinVoigtWall wall(k_e=k_e, b_e=b_e) "Wall at x_t = 0, eq. (2)";
  equation
    arm.F_c = F_c;                         // (15a) the control force drives the manipulator
    connect(arm.flange, wrist.flange_a);   // (15a), (15c) the arm drives the wrist
    connect(wrist.flange_b, wall.flange);  // (15b), (2) the tip presses on the wall
    x = arm.x;                             // (15a) output
    v = arm.v;                             // (15a) output
    x_t = wrist.x_t;                       // (15b) output
    v_t = wrist.v_t;                       // (15b) output
    F_t = wrist.F_t;                       // (15c) output
    F_e = wall.F_e;                        // (2) output
    when abs(x) >= x_limit then            // (15a) travel limit on x: stop the run
      terminate("|x| reached the travel limit x_limit");  // (15a)
    end when;
    annotation (
      experiment(StartTime=0, StopTime=0.3, Interval=1e-5, Tolerance=1e-8),
      Documentation(info="<html>
<p>CompliantContact (Fig. 4 of the paper) with compliant wrist, Coulomb and viscous friction in the joint, Kelvin-Voigt wall. Same
interface as CompliantContact.</p></html>"));
  end CompliantFrictionContact;

  annotation (Documentation(info="<html>
<p>Plants with a causal interface, ready for FMU export with
<code>modelica/export_fmus.mos</code>. Variable names match the reference FMUs in
<code>fmus/</code>.</p></html>"));
end Plants;
