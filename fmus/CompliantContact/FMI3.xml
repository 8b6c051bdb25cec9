<?xml version="1.0" encoding="UTF-8"?>
<!-- FMI 3.0 model description; variables and value references mirror config.h/model.c -->
<fmiModelDescription
  fmiVersion="3.0"
  modelName="CompliantContact"
  instantiationToken="{304af42a-6b60-4ac8-b317-a3906e8fbab5}"
  description="1-DOF manipulator with a compliant wrist (15); the tip x_t meets a stiff Kelvin-Voigt wall (2) at x_t = 0 (Heck et al., switched position-force control). Contact for x_t &gt; 0."
  generationTool="fmu_switch reference FMUs (hand-written C)"
  version="1.0"
  variableNamingConvention="structured">

  <ModelExchange
    modelIdentifier="CompliantContact"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"/>

  <CoSimulation
    modelIdentifier="CompliantContact"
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
    <Float64 name="x" valueReference="1" causality="output" variability="continuous" initial="calculated" declaredType="Position" nominal="0.01" description="Manipulator (arm) position"/>
    <Float64 name="v" valueReference="2" causality="output" variability="continuous" initial="calculated" declaredType="Velocity" nominal="0.1" description="Manipulator velocity der(x)"/>
    <Float64 name="F_e" valueReference="3" causality="output" variability="continuous" initial="calculated" declaredType="Force" description="Contact force on the tip (2): 0 for x_t &lt;= 0, k_e*x_t + b_e*v_t for x_t &gt; 0"/>
    <Float64 name="F_c" valueReference="4" causality="input" variability="continuous" declaredType="Force" start="0" description="Control force on the manipulator (15a)"/>
    <Float64 name="M" valueReference="5" causality="parameter" variability="fixed" declaredType="Mass" start="1" min="0" description="Manipulator mass (15a), must be &gt; 0"/>
    <Float64 name="b" valueReference="6" causality="parameter" variability="fixed" declaredType="TranslationalDampingConstant" start="0" min="0" description="Viscous friction in the joint (15a), must be &gt;= 0"/>
    <Float64 name="k_e" valueReference="7" causality="parameter" variability="fixed" declaredType="TranslationalSpringConstant" start="1e6" min="0" description="Environment stiffness (2), must be &gt; 0"/>
    <Float64 name="b_e" valueReference="8" causality="parameter" variability="fixed" declaredType="TranslationalDampingConstant" start="10" min="0" description="Environment damping (2), must be &gt; 0"/>
    <Float64 name="x0" valueReference="9" causality="parameter" variability="fixed" declaredType="Position" start="-0.01" description="Initial manipulator position x(0), finite"/>
    <Float64 name="v0" valueReference="10" causality="parameter" variability="fixed" declaredType="Velocity" start="0" description="Initial manipulator velocity v(0), finite"/>
    <Float64 name="x_t" valueReference="11" causality="output" variability="continuous" initial="calculated" declaredType="Position" nominal="0.01" description="Tip (end-effector) position; wall at x_t = 0, contact for x_t &gt; 0"/>
    <Float64 name="v_t" valueReference="12" causality="output" variability="continuous" initial="calculated" declaredType="Velocity" nominal="0.1" description="Tip velocity der(x_t)"/>
    <Float64 name="F_t" valueReference="13" causality="output" variability="continuous" initial="calculated" declaredType="Force" description="Wrist force (15c): k_t*(x - x_t) + b_t*(v - v_t)"/>
    <Float64 name="M_t" valueReference="14" causality="parameter" variability="fixed" declaredType="Mass" start="0.05" min="0" description="Tip mass (15b), must be &gt; 0"/>
    <Float64 name="k_t" valueReference="15" causality="parameter" variability="fixed" declaredType="TranslationalSpringConstant" start="5e4" min="0" description="Wrist stiffness (15c), must be &gt; 0"/>
    <Float64 name="b_t" valueReference="16" causality="parameter" variability="fixed" declaredType="TranslationalDampingConstant" start="171" min="0" description="Wrist damping (15c), must be &gt;= 0"/>
    <Float64 name="x_t0" valueReference="17" causality="parameter" variability="fixed" declaredType="Position" start="-0.01" description="Initial tip position x_t(0), finite"/>
    <Float64 name="v_t0" valueReference="18" causality="parameter" variability="fixed" declaredType="Velocity" start="0" description="Initial tip velocity v_t(0), finite"/>
    <Float64 name="der(x)" valueReference="19" causality="local" variability="continuous" declaredType="Velocity" derivative="1" description="der(x) = v"/>
    <Float64 name="der(v)" valueReference="20" causality="local" variability="continuous" declaredType="Acceleration" derivative="2" description="der(v) = (F_c - b*v - F_t)/M, (15a)"/>
    <Float64 name="der(x_t)" valueReference="21" causality="local" variability="continuous" declaredType="Velocity" derivative="11" description="der(x_t) = v_t"/>
    <Float64 name="der(v_t)" valueReference="22" causality="local" variability="continuous" declaredType="Acceleration" derivative="12" description="der(v_t) = (F_t - F_e)/M_t, (15b)"/>
    <Float64 name="x_limit" valueReference="23" causality="parameter" variability="fixed" declaredType="Position" start="10000" min="0" description="travel limit [m]: when |x| reaches it the FMU asks the master to stop (terminateSimulation)"/>
    <Float64 name="x_margin_up" valueReference="24" causality="local" variability="continuous" declaredType="Position" description="x_limit - x, distance to the travel limit above (event indicator 2 of 3)"/>
    <Float64 name="x_margin_down" valueReference="25" causality="local" variability="continuous" declaredType="Position" description="x_limit + x, distance to the travel limit below (event indicator 3 of 3)"/>
  </ModelVariables>

  <ModelStructure>
    <Output valueReference="1"/>
    <Output valueReference="2"/>
    <Output valueReference="3"/>
    <Output valueReference="11"/>
    <Output valueReference="12"/>
    <Output valueReference="13"/>
    <ContinuousStateDerivative valueReference="19"/>
    <ContinuousStateDerivative valueReference="20"/>
    <ContinuousStateDerivative valueReference="21"/>
    <ContinuousStateDerivative valueReference="22"/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="2"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="19"/>
    <InitialUnknown valueReference="20"/>
    <InitialUnknown valueReference="21"/>
    <InitialUnknown valueReference="22"/>
    <EventIndicator valueReference="11"/>
    <EventIndicator valueReference="24"/>
    <EventIndicator valueReference="25"/>
  </ModelStructure>

</fmiModelDescription>
