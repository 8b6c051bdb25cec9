<?xml version="1.0" encoding="UTF-8"?>
<!-- FMI 3.0 model description; variables and value references mirror config.h/model.c -->
<fmiModelDescription
  fmiVersion="3.0"
  modelName="RigidContact"
  instantiationToken="{5120953b-7d44-4d14-bd7c-325b7507433c}"
  description="1-DOF manipulator (1) against a stiff Kelvin-Voigt wall (2) at x = 0 (Heck et al., switched position-force control). Contact for x &gt; 0."
  generationTool="fmu_switch reference FMUs (hand-written C)"
  version="1.0"
  variableNamingConvention="structured">

  <ModelExchange
    modelIdentifier="RigidContact"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"/>

  <CoSimulation
    modelIdentifier="RigidContact"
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
    <Float64 name="x" valueReference="1" causality="output" variability="continuous" initial="calculated" declaredType="Position" nominal="0.01" description="Manipulator position; wall at x = 0, contact for x &gt; 0"/>
    <Float64 name="v" valueReference="2" causality="output" variability="continuous" initial="calculated" declaredType="Velocity" nominal="0.1" description="Manipulator velocity der(x)"/>
    <Float64 name="F_e" valueReference="3" causality="output" variability="continuous" initial="calculated" declaredType="Force" description="Contact force (2): 0 for x &lt;= 0, k_e*x + b_e*v for x &gt; 0"/>
    <Float64 name="F_c" valueReference="4" causality="input" variability="continuous" declaredType="Force" start="0" description="Control force on the manipulator (1)"/>
    <Float64 name="M" valueReference="5" causality="parameter" variability="fixed" declaredType="Mass" start="1" min="0" description="Manipulator mass (1), must be &gt; 0"/>
    <Float64 name="b" valueReference="6" causality="parameter" variability="fixed" declaredType="TranslationalDampingConstant" start="0" min="0" description="Viscous friction in the joint (1), must be &gt;= 0"/>
    <Float64 name="k_e" valueReference="7" causality="parameter" variability="fixed" declaredType="TranslationalSpringConstant" start="1e6" min="0" description="Environment stiffness (2), must be &gt; 0"/>
    <Float64 name="b_e" valueReference="8" causality="parameter" variability="fixed" declaredType="TranslationalDampingConstant" start="10" min="0" description="Environment damping (2), must be &gt; 0"/>
    <Float64 name="x0" valueReference="9" causality="parameter" variability="fixed" declaredType="Position" start="-0.01" description="Initial position x(0), finite"/>
    <Float64 name="v0" valueReference="10" causality="parameter" variability="fixed" declaredType="Velocity" start="0" description="Initial velocity v(0), finite"/>
    <Float64 name="der(x)" valueReference="11" causality="local" variability="continuous" declaredType="Velocity" derivative="1" description="der(x) = v"/>
    <Float64 name="der(v)" valueReference="12" causality="local" variability="continuous" declaredType="Acceleration" derivative="2" description="der(v) = (F_c - b*v - F_e)/M, (1)"/>
    <Float64 name="x_limit" valueReference="13" causality="parameter" variability="fixed" declaredType="Position" start="10000" min="0" description="travel limit [m]: when |x| reaches it the FMU asks the master to stop (terminateSimulation)"/>
    <Float64 name="x_margin_up" valueReference="14" causality="local" variability="continuous" declaredType="Position" description="x_limit - x, distance to the travel limit above (event indicator 2 of 3)"/>
    <Float64 name="x_margin_down" valueReference="15" causality="local" variability="continuous" declaredType="Position" description="x_limit + x, distance to the travel limit below (event indicator 3 of 3)"/>
  </ModelVariables>

  <ModelStructure>
    <Output valueReference="1"/>
    <Output valueReference="2"/>
    <Output valueReference="3"/>
    <ContinuousStateDerivative valueReference="11"/>
    <ContinuousStateDerivative valueReference="12"/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="2"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <EventIndicator valueReference="1"/>
    <EventIndicator valueReference="14"/>
    <EventIndicator valueReference="15"/>
  </ModelStructure>

</fmiModelDescription>
