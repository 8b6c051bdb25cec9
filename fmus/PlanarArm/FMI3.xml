<?xml version="1.0" encoding="UTF-8"?>
<!-- FMI 3.0 model description; variables and value references mirror config.h/model.c -->
<fmiModelDescription
  fmiVersion="3.0"
  modelName="PlanarArm"
  instantiationToken="{9d3c1f0e-5a47-4c8e-9e2b-6f1d2a7c8b41}"
  description="2-link planar arm against a stiff Kelvin-Voigt wall (2) along one Cartesian direction (Heck et al., switched position-force control along the normal). Contact for x_n &gt; 0."
  generationTool="fmu_switch reference FMUs (hand-written C)"
  version="1.0"
  variableNamingConvention="structured">

  <ModelExchange
    modelIdentifier="PlanarArm"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"/>

  <CoSimulation
    modelIdentifier="PlanarArm"
    canHandleVariableCommunicationStepSize="true"
    canReturnEarlyAfterIntermediateUpdate="true"
    hasEventMode="true"
    providesIntermediateUpdate="true"
    maxOutputDerivativeOrder="0"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"/>

  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="N.m.s/rad"><BaseUnit kg="1" m="2" s="-1" rad="-1"/></Unit>
  </UnitDefinitions>

  <TypeDefinitions>
    <Float64Type name="Time" quantity="Time" unit="s"/>
    <Float64Type name="Position" quantity="Length" unit="m"/>
    <Float64Type name="Velocity" quantity="Velocity" unit="m/s"/>
    <Float64Type name="Acceleration" quantity="Acceleration" unit="m/s2"/>
    <Float64Type name="Mass" quantity="Mass" unit="kg"/>
    <Float64Type name="Force" quantity="Force" unit="N"/>
    <Float64Type name="TranslationalSpringConstant" quantity="TranslationalSpringConstant" unit="N/m"/>
    <Float64Type name="TranslationalDampingConstant" quantity="TranslationalDampingConstant" unit="N.s/m"/>
    <Float64Type name="Angle" quantity="Angle" unit="rad"/>
    <Float64Type name="AngularVelocity" quantity="AngularVelocity" unit="rad/s"/>
    <Float64Type name="Torque" quantity="Torque" unit="N.m"/>
    <Float64Type name="Inertia" quantity="MomentOfInertia" unit="kg.m2"/>
    <Float64Type name="RotationalDampingConstant" quantity="RotationalDampingConstant" unit="N.m.s/rad"/>
  </TypeDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Contact make and break, with time and gap; the travel limit reached"/>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusDiscard" description="Discarded steps: the travel limit x_limit reached, with time and position"/>
    <Category name="logStatusError" description="Errors: refused calls and arguments, with the offending value"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="0.1" stepSize="1e-5"/>

  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" declaredType="Time" description="Simulation time"/>
    <Float64 name="x_n" valueReference="1" causality="output" variability="continuous" initial="calculated" declaredType="Position" nominal="0.01" description="End effector along the wall normal n . p - d_w; wall at x_n = 0, contact for x_n &gt; 0 (continuous state)"/>
    <Float64 name="v_n" valueReference="2" causality="output" variability="continuous" initial="calculated" declaredType="Velocity" nominal="0.1" description="End-effector velocity along the normal, der(x_n) (continuous state)"/>
    <Float64 name="x_tan" valueReference="3" causality="output" variability="continuous" initial="calculated" declaredType="Position" nominal="0.1" description="End effector along the wall tangent t . p, t = n turned by +90 deg (continuous state)"/>
    <Float64 name="v_tan" valueReference="4" causality="output" variability="continuous" initial="calculated" declaredType="Velocity" nominal="0.1" description="End-effector velocity along the tangent, der(x_tan) (continuous state)"/>
    <Float64 name="F_e" valueReference="5" causality="output" variability="continuous" initial="calculated" declaredType="Force" description="Contact force (2): 0 for x_n &lt;= 0, k_e*x_n + b_e*v_n for x_n &gt; 0; acts on the arm as -J_n^T F_e"/>
    <Float64 name="q1" valueReference="6" causality="output" variability="continuous" initial="calculated" declaredType="Angle" description="Joint 1 angle from the base x axis"/>
    <Float64 name="q2" valueReference="7" causality="output" variability="continuous" initial="calculated" declaredType="Angle" description="Joint 2 angle relative to link 1 (elbow branch: sign of sin q2_0)"/>
    <Float64 name="dq1" valueReference="8" causality="output" variability="continuous" initial="calculated" declaredType="AngularVelocity" description="Joint 1 rate"/>
    <Float64 name="dq2" valueReference="9" causality="output" variability="continuous" initial="calculated" declaredType="AngularVelocity" description="Joint 2 rate"/>
    <Float64 name="tau1" valueReference="10" causality="input" variability="continuous" declaredType="Torque" start="0" description="Joint 1 torque"/>
    <Float64 name="tau2" valueReference="11" causality="input" variability="continuous" declaredType="Torque" start="0" description="Joint 2 torque"/>
    <Float64 name="m1" valueReference="12" causality="parameter" variability="fixed" declaredType="Mass" start="2" min="0" description="Link 1 mass, must be &gt;= 0"/>
    <Float64 name="m2" valueReference="13" causality="parameter" variability="fixed" declaredType="Mass" start="1" min="0" description="Link 2 mass, must be &gt; 0"/>
    <Float64 name="l1" valueReference="14" causality="parameter" variability="fixed" declaredType="Position" start="0.5" min="0" description="Link 1 length, must be &gt; 0"/>
    <Float64 name="l2" valueReference="15" causality="parameter" variability="fixed" declaredType="Position" start="0.5" min="0" description="Link 2 length, must be &gt; 0"/>
    <Float64 name="lc1" valueReference="16" causality="parameter" variability="fixed" declaredType="Position" start="0.25" min="0" description="Link 1 centre of mass from joint 1, must be &gt;= 0"/>
    <Float64 name="lc2" valueReference="17" causality="parameter" variability="fixed" declaredType="Position" start="0.25" min="0" description="Link 2 centre of mass from joint 2, must be &gt;= 0"/>
    <Float64 name="I1" valueReference="18" causality="parameter" variability="fixed" declaredType="Inertia" start="0.041666666666666664" min="0" description="Link 1 inertia about its centre of mass, must be &gt;= 0"/>
    <Float64 name="I2" valueReference="19" causality="parameter" variability="fixed" declaredType="Inertia" start="0.020833333333333332" min="0" description="Link 2 inertia about its centre of mass, must be &gt;= 0 (m2 lc2^2 + I2 &gt; 0)"/>
    <Float64 name="b1" valueReference="20" causality="parameter" variability="fixed" declaredType="RotationalDampingConstant" start="0" min="0" description="Viscous friction in joint 1, must be &gt;= 0"/>
    <Float64 name="b2" valueReference="21" causality="parameter" variability="fixed" declaredType="RotationalDampingConstant" start="0" min="0" description="Viscous friction in joint 2, must be &gt;= 0"/>
    <Float64 name="g" valueReference="22" causality="parameter" variability="fixed" declaredType="Acceleration" start="0" description="Gravity along the base's -y axis (0: horizontal plane)"/>
    <Float64 name="k_e" valueReference="23" causality="parameter" variability="fixed" declaredType="TranslationalSpringConstant" start="1e6" min="0" description="Environment stiffness (2), must be &gt; 0"/>
    <Float64 name="b_e" valueReference="24" causality="parameter" variability="fixed" declaredType="TranslationalDampingConstant" start="10" min="0" description="Environment damping (2), must be &gt; 0"/>
    <Float64 name="theta_n" valueReference="25" causality="parameter" variability="fixed" declaredType="Angle" start="0" description="Direction of the wall normal n = (cos, sin) from the base x axis"/>
    <Float64 name="d_w" valueReference="26" causality="parameter" variability="fixed" declaredType="Position" start="0.6" description="Wall plane n . p = d_w"/>
    <Float64 name="q1_0" valueReference="27" causality="parameter" variability="fixed" declaredType="Angle" start="-0.9" description="Initial q1"/>
    <Float64 name="q2_0" valueReference="28" causality="parameter" variability="fixed" declaredType="Angle" start="1.8" description="Initial q2, |sin q2_0| &gt; 1e-6 (its sign is the elbow branch)"/>
    <Float64 name="dq1_0" valueReference="29" causality="parameter" variability="fixed" declaredType="AngularVelocity" start="0" description="Initial dq1"/>
    <Float64 name="dq2_0" valueReference="30" causality="parameter" variability="fixed" declaredType="AngularVelocity" start="0" description="Initial dq2"/>
    <Float64 name="x_limit" valueReference="31" causality="parameter" variability="fixed" declaredType="Position" start="10000" min="0" description="travel limit [m]: when |x_n| reaches it the FMU asks the master to stop (terminateSimulation)"/>
    <Float64 name="tol" valueReference="32" causality="parameter" variability="fixed" start="1e-10" min="1e-14" max="0.001" description="Relative tolerance of the Co-Simulation integrator (Dormand-Prince 5(4)), 1e-14 .. 1e-3"/>
    <Float64 name="der(x_n)" valueReference="33" causality="local" variability="continuous" declaredType="Velocity" derivative="1" description="der(x_n) = v_n"/>
    <Float64 name="der(x_tan)" valueReference="34" causality="local" variability="continuous" declaredType="Velocity" derivative="3" description="der(x_tan) = v_tan"/>
    <Float64 name="der(v_n)" valueReference="35" causality="local" variability="continuous" declaredType="Acceleration" derivative="2" description="n . (J ddq + dJ/dt dq)"/>
    <Float64 name="der(v_tan)" valueReference="36" causality="local" variability="continuous" declaredType="Acceleration" derivative="4" description="t . (J ddq + dJ/dt dq)"/>
    <Float64 name="x_margin_up" valueReference="37" causality="local" variability="continuous" declaredType="Position" description="x_limit - x_n (event indicator 2 of 3)"/>
    <Float64 name="x_margin_down" valueReference="38" causality="local" variability="continuous" declaredType="Position" description="x_limit + x_n (event indicator 3 of 3)"/>
    <Float64 name="Lambda_n" valueReference="39" causality="output" variability="continuous" initial="calculated" declaredType="Mass" description="Operational-space inertia along the normal 1/(J_n M^-1 J_n^T)"/>
  </ModelVariables>

  <ModelStructure>
    <Output valueReference="1"/>
    <Output valueReference="2"/>
    <Output valueReference="3"/>
    <Output valueReference="4"/>
    <Output valueReference="5"/>
    <Output valueReference="6"/>
    <Output valueReference="7"/>
    <Output valueReference="8"/>
    <Output valueReference="9"/>
    <Output valueReference="39"/>
    <ContinuousStateDerivative valueReference="33"/>
    <ContinuousStateDerivative valueReference="34"/>
    <ContinuousStateDerivative valueReference="35"/>
    <ContinuousStateDerivative valueReference="36"/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="2"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="6"/>
    <InitialUnknown valueReference="7"/>
    <InitialUnknown valueReference="8"/>
    <InitialUnknown valueReference="9"/>
    <InitialUnknown valueReference="33"/>
    <InitialUnknown valueReference="34"/>
    <InitialUnknown valueReference="35"/>
    <InitialUnknown valueReference="36"/>
    <InitialUnknown valueReference="39"/>
    <EventIndicator valueReference="1"/>
    <EventIndicator valueReference="37"/>
    <EventIndicator valueReference="38"/>
  </ModelStructure>

</fmiModelDescription>
