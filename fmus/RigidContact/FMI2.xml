<?xml version="1.0" encoding="UTF-8"?>
<!-- FMI 2.0 model description; variables and value references mirror config.h/model.c -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="RigidContact"
  guid="{5120953b-7d44-4d14-bd7c-325b7507433c}"
  description="1-DOF manipulator (1) against a stiff Kelvin-Voigt wall (2) at x = 0 (Heck et al., switched position-force control). Contact for x &gt; 0."
  generationTool="fmu_switch reference FMUs (hand-written C)"
  version="1.0"
  variableNamingConvention="structured"
  numberOfEventIndicators="3">

  <ModelExchange
    modelIdentifier="RigidContact"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true">
    <SourceFiles>
      <File name="fmu_core.c"/>
      <File name="contact_events.c"/>
      <File name="flow.c"/>
      <File name="expm.c"/>
      <File name="fmi2Functions.c"/>
      <File name="model.c"/>
    </SourceFiles>
  </ModelExchange>

  <CoSimulation
    modelIdentifier="RigidContact"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true">
    <SourceFiles>
      <File name="fmu_core.c"/>
      <File name="contact_events.c"/>
      <File name="flow.c"/>
      <File name="expm.c"/>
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
    <ScalarVariable name="x" valueReference="1" causality="output" variability="continuous" initial="calculated" description="Manipulator position; wall at x = 0, contact for x &gt; 0">
      <Real declaredType="Position" nominal="0.01"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="v" valueReference="2" causality="output" variability="continuous" initial="calculated" description="Manipulator velocity der(x)">
      <Real declaredType="Velocity" nominal="0.1"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="F_e" valueReference="3" causality="output" variability="continuous" initial="calculated" description="Contact force (2): 0 for x &lt;= 0, k_e*x + b_e*v for x &gt; 0">
      <Real declaredType="Force"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="F_c" valueReference="4" causality="input" variability="continuous" description="Control force on the manipulator (1)">
      <Real declaredType="Force" start="0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="M" valueReference="5" causality="parameter" variability="fixed" description="Manipulator mass (1), must be &gt; 0">
      <Real declaredType="Mass" start="1" min="0"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="b" valueReference="6" causality="parameter" variability="fixed" description="Viscous friction in the joint (1), must be &gt;= 0">
      <Real declaredType="TranslationalDampingConstant" start="0" min="0"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="k_e" valueReference="7" causality="parameter" variability="fixed" description="Environment stiffness (2), must be &gt; 0">
      <Real declaredType="TranslationalSpringConstant" start="1e6" min="0"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="b_e" valueReference="8" causality="parameter" variability="fixed" description="Environment damping (2), must be &gt; 0">
      <Real declaredType="TranslationalDampingConstant" start="10" min="0"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="x0" valueReference="9" causality="parameter" variability="fixed" description="Initial position x(0), finite">
      <Real declaredType="Position" start="-0.01"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="v0" valueReference="10" causality="parameter" variability="fixed" description="Initial velocity v(0), finite">
      <Real declaredType="Velocity" start="0"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="der(x)" valueReference="11" causality="local" variability="continuous" description="der(x) = v">
      <Real declaredType="Velocity" derivative="2"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="der(v)" valueReference="12" causality="local" variability="continuous" description="der(v) = (F_c - b*v - F_e)/M, (1)">
      <Real declaredType="Acceleration" derivative="3"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="x_limit" valueReference="13" causality="parameter" variability="fixed" description="travel limit [m]: when |x| reaches it the FMU asks the master to stop (terminateSimulation)">
      <Real declaredType="Position" start="10000" min="0"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="x_margin_up" valueReference="14" causality="local" variability="continuous" description="x_limit - x, distance to the travel limit above (event indicator 2 of 3)">
      <Real declaredType="Position"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="x_margin_down" valueReference="15" causality="local" variability="continuous" description="x_limit + x, distance to the travel limit below (event indicator 3 of 3)">
      <Real declaredType="Position"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="2"/>
      <Unknown index="3"/>
      <Unknown index="4"/>
    </Outputs>
    <Derivatives>
      <Unknown index="12"/>
      <Unknown index="13"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2"/>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
