<?xml version="1.0" encoding="UTF-8"?>
<!-- FMI 2.0 model description; variables and value references mirror config.h/model.c -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="PlanarArm"
  guid="{9d3c1f0e-5a47-4c8e-9e2b-6f1d2a7c8b41}"
  description="2-link planar arm against a stiff Kelvin-Voigt wall (2) along one Cartesian direction (Heck et al., switched position-force control along the normal). Contact for x_n &gt; 0."
  generationTool="fmu_switch reference FMUs (hand-written C)"
  version="1.0"
  variableNamingConvention="structured"
  numberOfEventIndicators="3">

  <ModelExchange
    modelIdentifier="PlanarArm"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true">
    <SourceFiles>
      <File name="fmu_core.c"/>
      <File name="contact_events.c"/>
      <File name="integrator.c"/>
      <File name="fmi2Functions.c"/>
      <File name="model.c"/>
    </SourceFiles>
  </ModelExchange>

  <CoSimulation
    modelIdentifier="PlanarArm"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true">
    <SourceFiles>
      <File name="fmu_core.c"/>
      <File name="contact_events.c"/>
      <File name="integrator.c"/>
      <File name="fmi2Functions.c"/>
      <File name="model.c"/>
    </SourceFiles>
  </CoSimulation>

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
    <SimpleType name="Time"><Real quantity="Time" unit="s"/></SimpleType>
    <SimpleType name="Position"><Real quantity="Length" unit="m"/></SimpleType>
    <SimpleType name="Velocity"><Real quantity="Velocity" unit="m/s"/></SimpleType>
    <SimpleType name="Acceleration"><Real quantity="Acceleration" unit="m/s2"/></SimpleType>
    <SimpleType name="Mass"><Real quantity="Mass" unit="kg"/></SimpleType>
    <SimpleType name="Force"><Real quantity="Force" unit="N"/></SimpleType>
    <SimpleType name="TranslationalSpringConstant"><Real quantity="TranslationalSpringConstant" unit="N/m"/></SimpleType>
    <SimpleType name="TranslationalDampingConstant"><Real quantity="TranslationalDampingConstant" unit="N.s/m"/></SimpleType>
    <SimpleType name="Angle"><Real quantity="Angle" unit="rad"/></SimpleType>
    <SimpleType name="AngularVelocity"><Real quantity="AngularVelocity" unit="rad/s"/></SimpleType>
    <SimpleType name="Torque"><Real quantity="Torque" unit="N.m"/></SimpleType>
    <SimpleType name="Inertia"><Real quantity="MomentOfInertia" unit="kg.m2"/></SimpleType>
    <SimpleType name="RotationalDampingConstant"><Real quantity="RotationalDampingConstant" unit="N.m.s/rad"/></SimpleType>
  </TypeDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Contact make and break, with time and gap; the travel limit reached"/>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusDiscard" description="Discarded steps: the travel limit x_limit reached, with time and position"/>
    <Category name="logStatusError" description="Errors: refused calls and arguments, with the offending value"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="0.1" stepSize="1e-5"/>

  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time">
      <Real declaredType="Time"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="x_n" valueReference="1" causality="output" variability="continuous" initial="calculated" description="End effector along the wall normal n . p - d_w; wall at x_n = 0, contact for x_n &gt; 0 (continuous state)">
      <Real declaredType="Position" nominal="0.01"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="v_n" valueReference="2" causality="output" variability="continuous" initial="calculated" description="End-effector velocity along the normal, der(x_n) (continuous state)">
      <Real declaredType="Velocity" nominal="0.1"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="x_tan" valueReference="3" causality="output" variability="continuous" initial="calculated" description="End effector along the wall tangent t . p, t = n turned by +90 deg (continuous state)">
      <Real declaredType="Position" nominal="0.1"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="v_tan" valueReference="4" causality="output" variability="continuous" initial="calculated" description="End-effector velocity along the tangent, der(x_tan) (continuous state)">
      <Real declaredType="Velocity" nominal="0.1"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="F_e" valueReference="5" causality="output" variability="continuous" initial="calculated" description="Contact force (2): 0 for x_n &lt;= 0, k_e*x_n + b_e*v_n for x_n &gt; 0; acts on the arm as -J_n^T F_e">
      <Real declaredType="Force"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="q1" valueReference="6" causality="output" variability="continuous" initial="calculated" description="Joint 1 angle from the base x axis">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="q2" valueReference="7" causality="output" variability="continuous" initial="calculated" description="Joint 2 angle relative to link 1 (elbow branch: sign of sin q2_0)">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="dq1" valueReference="8" causality="output" variability="continuous" initial="calculated" description="Joint 1 rate">
      <Real declaredType="AngularVelocity"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="dq2" valueReference="9" causality="output" variability="continuous" initial="calculated" description="Joint 2 rate">
      <Real declaredType="AngularVelocity"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="tau1" valueReference="10" causality="input" variability="continuous" description="Joint 1 torque">
      <Real declaredType="Torque" start="0"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="tau2" valueReference="11" causality="input" variability="continuous" description="Joint 2 torque">
      <Real declaredType="Torque" start="0"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="m1" valueReference="12" causality="parameter" variability="fixed" description="Link 1 mass, must be &gt;= 0">
      <Real declaredType="Mass" start="2" min="0"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="m2" valueReference="13" causality="parameter" variability="fixed" description="Link 2 mass, must be &gt; 0">
      <Real declaredType="Mass" start="1" min="0"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="l1" valueReference="14" causality="parameter" variability="fixed" description="Link 1 length, must be &gt; 0">
      <Real declaredType="Position" start="0.5" min="0"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="l2" valueReference="15" causality="parameter" variability="fixed" description="Link 2 length, must be &gt; 0">
      <Real declaredType="Position" start="0.5" min="0"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="lc1" valueReference="16" causality="parameter" variability="fixed" description="Link 1 centre of mass from joint 1, must be &gt;= 0">
      <Real declaredType="Position" start="0.25" min="0"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="lc2" valueReference="17" causality="parameter" variability="fixed" description="Link 2 centre of mass from joint 2, must be &gt;= 0">
      <Real declaredType="Position" start="0.25" min="0"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="I1" valueReference="18" causality="parameter" variability="fixed" description="Link 1 inertia about its centre of mass, must be &gt;= 0">
      <Real declaredType="Inertia" start="0.041666666666666664" min="0"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="I2" valueReference="19" causality="parameter" variability="fixed" description="Link 2 inertia about its centre of mass, must be &gt;= 0 (m2 lc2^2 + I2 &gt; 0)">
      <Real declaredType="Inertia" start="0.020833333333333332" min="0"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="b1" valueReference="20" causality="parameter" variability="fixed" description="Viscous friction in joint 1, must be &gt;= 0">
      <Real declaredType="RotationalDampingConstant" start="0" min="0"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="b2" valueReference="21" causality="parameter" variability="fixed" description="Viscous friction in joint 2, must be &gt;= 0">
      <Real declaredType="RotationalDampingConstant" start="0" min="0"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="g" valueReference="22" causality="parameter" variability="fixed" description="Gravity along the base's -y axis (0: horizontal plane)">
      <Real declaredType="Acceleration" start="0"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="k_e" valueReference="23" causality="parameter" variability="fixed" description="Environment stiffness (2), must be &gt; 0">
      <Real declaredType="TranslationalSpringConstant" start="1e6" min="0"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="b_e" valueReference="24" causality="parameter" variability="fixed" description="Environment damping (2), must be &gt; 0">
      <Real declaredType="TranslationalDampingConstant" start="10" min="0"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="theta_n" valueReference="25" causality="parameter" variability="fixed" description="Direction of the wall normal n = (cos, sin) from the base x axis">
      <Real declaredType="Angle" start="0"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="d_w" valueReference="26" causality="parameter" variability="fixed" description="Wall plane n . p = d_w">
      <Real declaredType="Position" start="0.6"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="q1_0" valueReference="27" causality="parameter" variability="fixed" description="Initial q1">
      <Real declaredType="Angle" start="-0.9"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="q2_0" valueReference="28" causality="parameter" variability="fixed" description="Initial q2, |sin q2_0| &gt; 1e-6 (its sign is the elbow branch)">
      <Real declaredType="Angle" start="1.8"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="dq1_0" valueReference="29" causality="parameter" variability="fixed" description="Initial dq1">
      <Real declaredType="AngularVelocity" start="0"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="dq2_0" valueReference="30" causality="parameter" variability="fixed" description="Initial dq2">
      <Real declaredType="AngularVelocity" start="0"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="x_limit" valueReference="31" causality="parameter" variability="fixed" description="travel limit [m]: when |x_n| reaches it the FMU asks the master to stop (terminateSimulation)">
      <Real declaredType="Position" start="10000" min="0"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="tol" valueReference="32" causality="parameter" variability="fixed" description="Relative tolerance of the Co-Simulation integrator (Dormand-Prince 5(4)), 1e-14 .. 1e-3">
      <Real start="1e-10" min="1e-14" max="0.001"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="der(x_n)" valueReference="33" causality="local" variability="continuous" description="der(x_n) = v_n">
      <Real declaredType="Velocity" derivative="2"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="der(x_tan)" valueReference="34" causality="local" variability="continuous" description="der(x_tan) = v_tan">
      <Real declaredType="Velocity" derivative="4"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="der(v_n)" valueReference="35" causality="local" variability="continuous" description="n . (J ddq + dJ/dt dq)">
      <Real declaredType="Acceleration" derivative="3"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="der(v_tan)" valueReference="36" causality="local" variability="continuous" description="t . (J ddq + dJ/dt dq)">
      <Real declaredType="Acceleration" derivative="5"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="x_margin_up" valueReference="37" causality="local" variability="continuous" description="x_limit - x_n (event indicator 2 of 3)">
      <Real declaredType="Position"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="x_margin_down" valueReference="38" causality="local" variability="continuous" description="x_limit + x_n (event indicator 3 of 3)">
      <Real declaredType="Position"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="Lambda_n" valueReference="39" causality="output" variability="continuous" initial="calculated" description="Operational-space inertia along the normal 1/(J_n M^-1 J_n^T)">
      <Real declaredType="Mass"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="2"/>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="40"/>
    </Outputs>
    <Derivatives>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2"/>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="40"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
