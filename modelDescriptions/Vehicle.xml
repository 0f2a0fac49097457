<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Vehicle" guid="{62fbe990-45f6-dda0-0410-686263d1100d}" description="AUV heave (eq 10, quadratic drag) and pitch (eq 11) with Table I parameters; RK4 with τ held over each step" author="drape developers" version="0.1.0" license="MIT OR Apache-2.0" generationTool="drape-export 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Vehicle" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1/m">
      <BaseUnit m="-1"/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="1/s2">
      <BaseUnit s="-2"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
      <DisplayUnit name="mGal" factor="100000"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/(m.s)">
      <BaseUnit m="-1" s="-1" rad="1"/>
      <DisplayUnit name="deg/(m.s)" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/m">
      <BaseUnit m="-1" rad="1"/>
      <DisplayUnit name="deg/m" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
      <DisplayUnit name="deg/s2" factor="57.29577951308232"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Initialization, termination and model events"/>
    <Category name="logLimits" description="Expected limits of normal control (thrust saturation, planner envelope fallback, safety climb, setpoint clamp); the call returns fmi2OK"/>
    <Category name="logStatusWarning" description="Calls that return fmi2Warning"/>
    <Category name="logStatusDiscard" description="Calls that return fmi2Discard"/>
    <Category name="logStatusError" description="Calls that return fmi2Error"/>
    <Category name="logStatusFatal" description="Calls that return fmi2Fatal"/>
    <Category name="logCalls" description="Every FMI function call (verbose)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="100" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="tau" valueReference="1" description="Commanded heave acceleration τ (eq 10), positive down" causality="input" variability="continuous">
      <Real unit="m/s2" displayUnit="mGal" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="x" valueReference="10" description="Along-track position" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="z" valueReference="11" description="Depth, positive down" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="z_dot" valueReference="12" description="Heave velocity, positive down" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="z_ddot" valueReference="13" description="Heave acceleration at the end of the last step under the τ held in it (before the next command)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2" displayUnit="mGal"/>
    </ScalarVariable>
    <ScalarVariable name="theta" valueReference="14" description="Pitch, positive nose up" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="theta_dot" valueReference="15" description="Pitch rate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="theta_ddot" valueReference="16" description="Pitch acceleration at the end of the last step (eq 11)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2" displayUnit="deg/s2"/>
    </ScalarVariable>
    <ScalarVariable name="z_ddot_start" valueReference="17" description="Heave acceleration at the start of the last step, just after its τ was applied" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2" displayUnit="mGal"/>
    </ScalarVariable>
    <ScalarVariable name="x0" valueReference="100" description="Initial along-track position" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="z0" valueReference="101" description="Initial depth" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1900"/>
    </ScalarVariable>
    <ScalarVariable name="z_dot0" valueReference="102" description="Initial heave velocity" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="theta0" valueReference="103" description="Initial pitch (default: θ_eq)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="-0.10471975511965978"/>
    </ScalarVariable>
    <ScalarVariable name="theta_dot0" valueReference="104" description="Initial pitch rate" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" displayUnit="deg/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="alpha" valueReference="110" description="Quadratic drag α in α|ż|ż (Table I; eq 10 printed α|ż|, see docs/vehicle.md)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/m" start="-0.6118"/>
    </ScalarVariable>
    <ScalarVariable name="beta" valueReference="111" description="Linear drag β (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="-0.1532"/>
    </ScalarVariable>
    <ScalarVariable name="gamma" valueReference="112" description="Net buoyancy γ (Table I); negative = positively buoyant" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" displayUnit="mGal" start="-0.002175"/>
    </ScalarVariable>
    <ScalarVariable name="theta_eq" valueReference="113" description="Equilibrium pitch θ_eq (Table I: 354° = −6°)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="-0.10471975511965978"/>
    </ScalarVariable>
    <ScalarVariable name="k1" valueReference="114" description="Righting moment k1 (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s2" start="-1"/>
    </ScalarVariable>
    <ScalarVariable name="k2" valueReference="115" description="Damping moment k2 (Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="-2"/>
    </ScalarVariable>
    <ScalarVariable name="k3" valueReference="116" description="Acceleration moment k3 (Table I: −50°/m)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/m" displayUnit="deg/m" start="-0.8726646259971648"/>
    </ScalarVariable>
    <ScalarVariable name="k4" valueReference="117" description="Velocity moment k4 (Table I: 3°/(m·s))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/(m.s)" displayUnit="deg/(m.s)" start="0.05235987755982989"/>
    </ScalarVariable>
    <ScalarVariable name="u" valueReference="118" description="Constant horizontal speed" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="substep" valueReference="119" description="Maximum RK4 substep inside fmi2DoStep" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.000001" max="10" start="0.025"/>
    </ScalarVariable>
    <ScalarVariable name="fault_injection" valueReference="9000" description="Testing hook: &apos;&lt;error|discard|fatal|panic&gt;@&lt;n&gt;&apos; fails the n-th (0-based) doStep, &apos;terminate@&lt;n&gt;&apos; ends the simulation there (fmi2Discard, fmi2Terminated = true); empty = off" causality="parameter" variability="fixed" initial="exact">
      <String start=""/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="" dependenciesKind=""/>
      <Unknown index="3" dependencies="" dependenciesKind=""/>
      <Unknown index="4" dependencies="" dependenciesKind=""/>
      <Unknown index="5" dependencies="" dependenciesKind=""/>
      <Unknown index="6" dependencies="" dependenciesKind=""/>
      <Unknown index="7" dependencies="" dependenciesKind=""/>
      <Unknown index="8" dependencies="" dependenciesKind=""/>
      <Unknown index="9" dependencies="" dependenciesKind=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2" dependencies="" dependenciesKind=""/>
      <Unknown index="3" dependencies="" dependenciesKind=""/>
      <Unknown index="4" dependencies="" dependenciesKind=""/>
      <Unknown index="5" dependencies="1" dependenciesKind="constant"/>
      <Unknown index="6" dependencies="" dependenciesKind=""/>
      <Unknown index="7" dependencies="" dependenciesKind=""/>
      <Unknown index="8" dependencies="1" dependenciesKind="dependent"/>
      <Unknown index="9" dependencies="1" dependenciesKind="constant"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
