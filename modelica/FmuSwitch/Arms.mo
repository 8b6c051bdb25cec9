within FmuSwitch;
package Arms "Robot arms pressing on the Kelvin-Voigt wall (2) along one Cartesian direction"
  extends Icons.Package;
  import FmuSwitch.Interfaces;

  model PlanarArm "2-link planar arm against a Kelvin-Voigt wall along one Cartesian direction"
    parameter Interfaces.Mass m1(min=0) = 2 "Link 1 mass (m1 >= 0)";
    parameter Interfaces.Mass m2(min=0) = 1 "Link 2 mass (m2 > 0)";
    parameter Interfaces.Position l1(min=0) = 0.5 "Link 1 length (l1 > 0)";
    parameter Interfaces.Position l2(min=0) = 0.5 "Link 2 length (l2 > 0)";
    parameter Interfaces.Position lc1(min=0) = 0.25 "Centre of mass of link 1 from joint 1";
    parameter Interfaces.Position lc2(min=0) = 0.25 "Centre of mass of link 2 from joint 2";
    parameter Real I1(unit="kg.m2", min=0) = 2*0.5^2/12 "Link 1 inertia about its centre of mass";
    parameter Real I2(unit="kg.m2", min=0) = 1*0.5^2/12 "Link 2 inertia about its centre of mass";
    parameter Real b1(unit="N.m.s/rad", min=0) = 0 "Viscous friction in joint 1";
    parameter Real b2(unit="N.m.s/rad", min=0) = 0 "Viscous friction in joint 2";
    parameter Real g(unit="m/s2") = 0 "Gravity along the base's -y axis (0: horizontal plane)";
    parameter Interfaces.TranslationalSpringConstant k_e(min=0) = 1e6
      "Stiffness of the environment (k_e > 0)";
    parameter Interfaces.TranslationalDampingConstant b_e(min=0) = 10
      "Damping of the environment (b_e > 0)";
    parameter Real theta_n(unit="rad") = 0 "Direction of the wall normal n from the base x axis";
    parameter Interfaces.Position d_w = 0.6 "Wall plane n . p = d_w";
    parameter Real q1_0(unit="rad") = -0.9 "Initial q1";
    parameter Real q2_0(unit="rad") = 1.8 "Initial q2 (sin q2_0 != 0)";
    parameter Real dq1_0(unit="rad/s") = 0 "Initial dq1";
    parameter Real dq2_0(unit="rad/s") = 0 "Initial dq2";

    input Real tau1(unit="N.m") "Joint 1 torque";
    input Real tau2(unit="N.m") "Joint 2 torque";
    output Real q1(unit="rad", start=q1_0, fixed=true) "Joint 1 angle from the base x axis";
    output Real q2(unit="rad", start=q2_0, fixed=true) "Joint 2 angle relative to link 1";
    output Real dq1(unit="rad/s", start=dq1_0, fixed=true) "Joint 1 rate";
    output Real dq2(unit="rad/s", start=dq2_0, fixed=true) "Joint 2 rate";
    Interfaces.PositionOutput x_n "End effector along the wall normal (contact for x_n > 0)";
    Interfaces.VelocityOutput v_n "End-effector velocity along the normal";
    Interfaces.PositionOutput x_tan "End effector along the wall tangent";
    Interfaces.VelocityOutput v_tan "End-effector velocity along the tangent";
    Interfaces.ForceOutput F_e "Contact force (2) along the normal";
  protected
    Real M11, M12, M22 "Joint-space inertia M(q)";
    Real h "-m2 l1 lc2 sin(q2), the Coriolis coefficient";
    Real Jx1, Jx2, Jy1, Jy2 "Jacobian of the end effector";
    Real px, py "End-effector position in the base frame";
    Real r1, r2 "tau - C dq - B dq - G - J_n^T F_e";
  equation
    der(q1) = dq1;
    der(q2) = dq2;
    M22 = m2*lc2^2 + I2;
    M12 = M22 + m2*l1*lc2*cos(q2);
    M11 = m1*lc1^2 + I1 + M22 + m2*l1^2 + 2*m2*l1*lc2*cos(q2);
    h = -m2*l1*lc2*sin(q2);
    px = l1*cos(q1) + l2*cos(q1 + q2);
    py = l1*sin(q1) + l2*sin(q1 + q2);
    Jx1 = -l1*sin(q1) - l2*sin(q1 + q2);
    Jx2 = -l2*sin(q1 + q2);
    Jy1 = l1*cos(q1) + l2*cos(q1 + q2);
    Jy2 = l2*cos(q1 + q2);
    x_n = cos(theta_n)*px + sin(theta_n)*py - d_w;
    x_tan = -sin(theta_n)*px + cos(theta_n)*py;
    v_n = cos(theta_n)*(Jx1*dq1 + Jx2*dq2) + sin(theta_n)*(Jy1*dq1 + Jy2*dq2);
    v_tan = -sin(theta_n)*(Jx1*dq1 + Jx2*dq2) + cos(theta_n)*(Jy1*dq1 + Jy2*dq2);
    F_e = if x_n > 0 then k_e*x_n + b_e*v_n else 0;  // (2) along the normal
    // M(q) ddq + C(q, dq) dq + B dq + G(q) = tau - J_n^T F_e, solved for ddq by the 2 x 2
    // inverse so that no linear system (algebraic loop) is left to the tool
    r1 = tau1 - h*(2*dq1*dq2 + dq2^2) - b1*dq1
      - ((m1*lc1 + m2*l1)*cos(q1) + m2*lc2*cos(q1 + q2))*g
      - (cos(theta_n)*Jx1 + sin(theta_n)*Jy1)*F_e;
    r2 = tau2 + h*dq1^2 - b2*dq2 - m2*lc2*cos(q1 + q2)*g
      - (cos(theta_n)*Jx2 + sin(theta_n)*Jy2)*F_e;
    der(dq1) = (M22*r1 - M12*r2)/(M11*M22 - M12^2);
    der(dq2) = (M11*r2 - M12*r1)/(M11*M22 - M12^2);
    annotation (
      experiment(StartTime=0, StopTime=0.1, Interval=1e-5, Tolerance=1e-8),
      Documentation(info="<html>
<p>The arm of <code>fmus/PlanarArm</code> and <code>fmu_switch.arm.model</code>, in joint
coordinates:</p>
<pre>
  M(q)*der(dq) + C(q, dq)*dq + B*dq + G(q) = tau - J_n(q)^T*F_e
  x_n = n . p(q) - d_w,  n = (cos theta_n, sin theta_n)
  F_e = 0 for x_n &lt;= 0,  k_e*x_n + b_e*v_n for x_n &gt; 0          (2)
</pre>
<p>Inputs <code>tau1, tau2</code> [N.m]; outputs the joints, the end effector along the
wall normal and tangent, and <code>F_e</code>. Not affine in the state, so not exportable
by <code>fmu-switch export-fmu</code> (which integrates each contact mode by its exact
linear flow); the reference FMU <code>fmus/PlanarArm.fmu</code> carries its own
Runge-Kutta integrator.</p>
</html>"));
  end PlanarArm;

  model PlanarArmPush "PlanarArm pushed into the wall by constant joint torques"
    parameter Real tau1_0(unit="N.m") = 0 "Joint 1 torque";
    parameter Real tau2_0(unit="N.m") = -0.904 "Joint 2 torque (3 N along the normal at the start)";
    PlanarArm arm(d_w=0.8, q1_0=-0.64682707, q2_0=1.29365415) "Arm under test, 2 mm from the wall";
  equation
    arm.tau1 = tau1_0;
    arm.tau2 = tau2_0;
    annotation (experiment(StartTime=0, StopTime=0.05, Interval=1e-4, Tolerance=1e-8),
      Documentation(info="<html><p>Closed test model: constant torques push the end effector
of <a href=\"modelica://FmuSwitch.Arms.PlanarArm\">PlanarArm</a> into the wall; it hits
and bounces.</p></html>"));
  end PlanarArmPush;
  annotation (Documentation(info="<html>
<p>Arms whose end effector presses on the wall (2) along one Cartesian direction: the
paper's law then acts along the wall normal in operational space
(<code>fmu_switch.arm</code>).</p>
</html>"));
end Arms;
