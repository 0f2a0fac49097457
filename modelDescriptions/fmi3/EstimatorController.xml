<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="EstimatorController" instantiationToken="{e3c12439-5c5d-5bc7-0e7b-4f03af2f3035}" description="State estimator (eqs 12-15, model parameters 10 % off Table I) and PD depth controller (eq 9) at the sensor rate" author="drape developers" version="0.1.0" license="MIT OR Apache-2.0" generationTool="drape-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="EstimatorController" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" hasEventMode="false"/>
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
    <Float64 name="depth" valueReference="1" description="Measured depth (depth sensor), positive down" causality="input" variability="continuous" unit="m" start="1900"/>
    <Float64 name="dvl_velocity" valueReference="2" description="Measured vertical velocity (DVL), positive down" causality="input" variability="continuous" unit="m/s" start="0"/>
    <Float64 name="z_goal" valueReference="3" description="Depth setpoint from the planner, positive down" causality="input" variability="continuous" unit="m" start="1900"/>
    <Float64 name="tau" valueReference="10" description="Commanded heave acceleration for the next step (eq 9, clipped to ±tau_max), positive down" causality="output" variability="continuous" initial="calculated" unit="m/s2" displayUnit="mGal"/>
    <Float64 name="z_est" valueReference="11" description="Estimated depth (eq 14); the raw depth when estimator_enabled is false" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="v_est" valueReference="12" description="Estimated vertical velocity (eq 15); the raw DVL velocity when estimator_enabled is false" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Int32 name="saturated_commands" valueReference="1000001" description="Number of commands clipped to tau_max so far (the first one is logged under logLimits; saturation returns fmi2OK)" causality="output" variability="discrete" initial="calculated"/>
    <Float64 name="alpha_p" valueReference="100" description="Estimator model quadratic drag α′ (eq 15); default 0.9·α of Table I" causality="parameter" variability="fixed" initial="exact" unit="1/m" start="-0.55062"/>
    <Float64 name="beta_p" valueReference="101" description="Estimator model linear drag β′ (eq 15); default 0.9·β of Table I" causality="parameter" variability="fixed" initial="exact" unit="1/s" start="-0.13788"/>
    <Float64 name="gamma_p" valueReference="102" description="Estimator model net buoyancy γ′ (eq 15); default 0.9·γ of Table I" causality="parameter" variability="fixed" initial="exact" unit="m/s2" displayUnit="mGal" start="-0.0019575"/>
    <Float64 name="c1" valueReference="103" description="PD proportional gain C1 (eq 9) = ω_n², ω_n = 0.2 rad/s" causality="parameter" variability="fixed" initial="exact" unit="1/s2" start="0.04000000000000001"/>
    <Float64 name="c2" valueReference="104" description="PD derivative gain C2 (eq 9) = −(2ζω_n + β), ζ = 0.7; negative with z down" causality="parameter" variability="fixed" initial="exact" unit="1/s" start="-0.12679999999999997"/>
    <Float64 name="l1" valueReference="105" description="Observer depth gain L1 (eq 14), steady-state Kalman design" causality="parameter" variability="fixed" initial="exact" unit="1/s" min="0" start="28.12"/>
    <Float64 name="l2" valueReference="106" description="Observer velocity gain L2 (eq 15), steady-state Kalman design" causality="parameter" variability="fixed" initial="exact" unit="1/s" min="0" start="1.406"/>
    <Float64 name="tau_max" valueReference="107" description="Thrust limit |τ| ≤ tau_max (terminal heave speed ≈ 0.52 m/s at the default)" causality="parameter" variability="fixed" initial="exact" unit="m/s2" displayUnit="mGal" start="0.25"/>
    <Float64 name="substep" valueReference="108" description="Maximum observer substep: RK4 for the velocity (reduced further so that its rate·substep ≤ 0.5), the depth solved exactly" causality="parameter" variability="fixed" initial="exact" unit="s" min="0.000001" max="10" start="0.05"/>
    <Float64 name="design_omega_n" valueReference="109" description="Closed-loop natural frequency ω_n (rad/s) of C1, C2 when gains_from_design" causality="parameter" variability="fixed" initial="exact" unit="1/s" min="0" start="0.2"/>
    <Float64 name="design_zeta" valueReference="110" description="Closed-loop damping ratio ζ of C1, C2 when gains_from_design" causality="parameter" variability="fixed" initial="exact" min="0" start="0.7"/>
    <Boolean name="gains_from_design" valueReference="2000002" description="true: C1 = ω_n², C2 = −(2ζω_n + β) from design_omega_n, design_zeta and Table I&apos;s β, replacing c1, c2" causality="parameter" variability="fixed" initial="exact" start="false"/>
    <Boolean name="estimator_enabled" valueReference="2000001" description="false: the controller uses the raw depth and DVL, and z_est/v_est echo them" causality="parameter" variability="fixed" initial="exact" start="true"/>
    <String name="fault_injection" valueReference="3009000" description="Testing hook: &apos;&lt;error|discard|fatal|panic&gt;@&lt;n&gt;&apos; fails the n-th (0-based) doStep, &apos;terminate@&lt;n&gt;&apos; ends the simulation there (fmi2Discard, fmi2Terminated = true); empty = off" causality="parameter" variability="fixed" initial="exact">
      <Start value=""/>
    </String>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="10" dependencies="" dependenciesKind=""/>
    <Output valueReference="11" dependencies="" dependenciesKind=""/>
    <Output valueReference="12" dependencies="" dependenciesKind=""/>
    <Output valueReference="1000001" dependencies="" dependenciesKind=""/>
    <InitialUnknown valueReference="10" dependencies="1 2 3" dependenciesKind="dependent dependent dependent"/>
    <InitialUnknown valueReference="11" dependencies="1" dependenciesKind="constant"/>
    <InitialUnknown valueReference="12" dependencies="2" dependenciesKind="constant"/>
    <InitialUnknown valueReference="1000001" dependencies="1 2 3" dependenciesKind="dependent dependent dependent"/>
  </ModelStructure>
</fmiModelDescription>
