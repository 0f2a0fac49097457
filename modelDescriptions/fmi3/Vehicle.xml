<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Vehicle" instantiationToken="{6402989f-261b-e891-5492-9bf8362b1f2f}" description="AUV heave (eq 10, quadratic drag) and pitch (eq 11) with Table I parameters; RK4 with τ held over each step" author="drape developers" version="0.1.0" license="MIT OR Apache-2.0" generationTool="drape-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Vehicle" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" hasEventMode="false"/>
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
    <Category name="logLimits" description="Expected limits of normal control (thrust saturation, planner envelope fallback, safety climb, setpoint clamp); the call returns fmi3OK"/>
    <Category name="logStatusWarning" description="Calls that return fmi3Warning"/>
    <Category name="logStatusDiscard" description="Calls that return fmi3Discard"/>
    <Category name="logStatusError" description="Calls that return fmi3Error"/>
    <Category name="logStatusFatal" description="Calls that return fmi3Fatal"/>
    <Category name="logCalls" description="Every FMI function call (verbose)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="100" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" description="Simulation time" causality="independent" variability="continuous"/>
    <Float64 name="tau" valueReference="1" description="Commanded heave acceleration τ (eq 10), positive down" causality="input" variability="continuous" unit="m/s2" displayUnit="mGal" start="0"/>
    <Float64 name="x" valueReference="10" description="Along-track position" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="z" valueReference="11" description="Depth, positive down" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="z_dot" valueReference="12" description="Heave velocity, positive down" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Float64 name="z_ddot" valueReference="13" description="Heave acceleration at the end of the last step under the τ held in it (before the next command)" causality="output" variability="continuous" initial="calculated" unit="m/s2" displayUnit="mGal"/>
    <Float64 name="theta" valueReference="14" description="Pitch, positive nose up" causality="output" variability="continuous" initial="calculated" unit="rad" displayUnit="deg"/>
    <Float64 name="theta_dot" valueReference="15" description="Pitch rate" causality="output" variability="continuous" initial="calculated" unit="rad/s" displayUnit="deg/s"/>
    <Float64 name="theta_ddot" valueReference="16" description="Pitch acceleration at the end of the last step (eq 11)" causality="output" variability="continuous" initial="calculated" unit="rad/s2" displayUnit="deg/s2"/>
    <Float64 name="z_ddot_start" valueReference="17" description="Heave acceleration at the start of the last step, just after its τ was applied" causality="output" variability="continuous" initial="calculated" unit="m/s2" displayUnit="mGal"/>
    <Float64 name="x0" valueReference="100" description="Initial along-track position" causality="parameter" variability="fixed" initial="exact" unit="m" start="0"/>
    <Float64 name="z0" valueReference="101" description="Initial depth" causality="parameter" variability="fixed" initial="exact" unit="m" start="1900"/>
    <Float64 name="z_dot0" valueReference="102" description="Initial heave velocity" causality="parameter" variability="fixed" initial="exact" unit="m/s" start="0"/>
    <Float64 name="theta0" valueReference="103" description="Initial pitch (default: θ_eq)" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" start="-0.10471975511965978"/>
    <Float64 name="theta_dot0" valueReference="104" description="Initial pitch rate" causality="parameter" variability="fixed" initial="exact" unit="rad/s" displayUnit="deg/s" start="0"/>
    <Float64 name="alpha" valueReference="110" description="Quadratic drag α in α|ż|ż (Table I; eq 10 printed α|ż|, see docs/vehicle.md)" causality="parameter" variability="fixed" initial="exact" unit="1/m" start="-0.6118"/>
    <Float64 name="beta" valueReference="111" description="Linear drag β (Table I)" causality="parameter" variability="fixed" initial="exact" unit="1/s" start="-0.1532"/>
    <Float64 name="gamma" valueReference="112" description="Net buoyancy γ (Table I); negative = positively buoyant" causality="parameter" variability="fixed" initial="exact" unit="m/s2" displayUnit="mGal" start="-0.002175"/>
    <Float64 name="theta_eq" valueReference="113" description="Equilibrium pitch θ_eq (Table I: 354° = −6°)" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" start="-0.10471975511965978"/>
    <Float64 name="k1" valueReference="114" description="Righting moment k1 (Table I)" causality="parameter" variability="fixed" initial="exact" unit="1/s2" start="-1"/>
    <Float64 name="k2" valueReference="115" description="Damping moment k2 (Table I)" causality="parameter" variability="fixed" initial="exact" unit="1/s" start="-2"/>
    <Float64 name="k3" valueReference="116" description="Acceleration moment k3 (Table I: −50°/m)" causality="parameter" variability="fixed" initial="exact" unit="rad/m" displayUnit="deg/m" start="-0.8726646259971648"/>
    <Float64 name="k4" valueReference="117" description="Velocity moment k4 (Table I: 3°/(m·s))" causality="parameter" variability="fixed" initial="exact" unit="rad/(m.s)" displayUnit="deg/(m.s)" start="0.05235987755982989"/>
    <Float64 name="u" valueReference="118" description="Constant horizontal speed" causality="parameter" variability="fixed" initial="exact" unit="m/s" start="1"/>
    <Float64 name="substep" valueReference="119" description="Maximum RK4 substep inside fmi2DoStep" causality="parameter" variability="fixed" initial="exact" unit="s" min="0.000001" max="10" start="0.025"/>
    <String name="fault_injection" valueReference="3009000" description="Testing hook: &apos;&lt;error|discard|fatal|panic&gt;@&lt;n&gt;&apos; fails the n-th (0-based) doStep, &apos;terminate@&lt;n&gt;&apos; ends the simulation there (fmi2Discard, fmi2Terminated = true); empty = off" causality="parameter" variability="fixed" initial="exact">
      <Start value=""/>
    </String>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="10" dependencies="" dependenciesKind=""/>
    <Output valueReference="11" dependencies="" dependenciesKind=""/>
    <Output valueReference="12" dependencies="" dependenciesKind=""/>
    <Output valueReference="13" dependencies="" dependenciesKind=""/>
    <Output valueReference="14" dependencies="" dependenciesKind=""/>
    <Output valueReference="15" dependencies="" dependenciesKind=""/>
    <Output valueReference="16" dependencies="" dependenciesKind=""/>
    <Output valueReference="17" dependencies="" dependenciesKind=""/>
    <InitialUnknown valueReference="10" dependencies="" dependenciesKind=""/>
    <InitialUnknown valueReference="11" dependencies="" dependenciesKind=""/>
    <InitialUnknown valueReference="12" dependencies="" dependenciesKind=""/>
    <InitialUnknown valueReference="13" dependencies="1" dependenciesKind="constant"/>
    <InitialUnknown valueReference="14" dependencies="" dependenciesKind=""/>
    <InitialUnknown valueReference="15" dependencies="" dependenciesKind=""/>
    <InitialUnknown valueReference="16" dependencies="1" dependenciesKind="dependent"/>
    <InitialUnknown valueReference="17" dependencies="1" dependenciesKind="constant"/>
  </ModelStructure>
</fmiModelDescription>
