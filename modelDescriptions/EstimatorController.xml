<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="EstimatorController" guid="{d89fd797-cab0-be6d-3cbd-663c8f2ef009}" description="State estimator (eqs 12-15, model parameters 10 % off Table I) and PD depth controller (eq 9) at the sensor rate" author="drape developers" version="0.1.0" license="MIT OR Apache-2.0" generationTool="drape-export 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="EstimatorController" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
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
    <Category name="logLimits" description="Expected limits of normal control (thrust saturation, planner envelope fallback, safety climb, setpoint clamp); the call returns fmi2OK"/>
    <Category name="logStatusWarning" description="Calls that return fmi2Warning"/>
    <Category name="logStatusDiscard" description="Calls that return fmi2Discard"/>
    <Category name="logStatusError" description="Calls that return fmi2Error"/>
    <Category name="logStatusFatal" description="Calls that return fmi2Fatal"/>
    <Category name="logCalls" description="Every FMI function call (verbose)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="100" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="depth" valueReference="1" description="Measured depth (depth sensor), positive down" causality="input" variability="continuous">
      <Real unit="m" start="1900"/>
    </ScalarVariable>
    <ScalarVariable name="dvl_velocity" valueReference="2" description="Measured vertical velocity (DVL), positive down" causality="input" variability="continuous">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="z_goal" valueReference="3" description="Depth setpoint from the planner, positive down" causality="input" variability="continuous">
      <Real unit="m" start="1900"/>
    </ScalarVariable>
    <ScalarVariable name="tau" valueReference="10" description="Commanded heave acceleration for the next step (eq 9, clipped to ±tau_max), positive down" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2" displayUnit="mGal"/>
    </ScalarVariable>
    <ScalarVariable name="z_est" valueReference="11" description="Estimated depth (eq 14); the raw depth when estimator_enabled is false" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="v_est" valueReference="12" description="Estimated vertical velocity (eq 15); the raw DVL velocity when estimator_enabled is false" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="saturated_commands" valueReference="1" description="Number of commands clipped to tau_max so far (the first one is logged under logLimits; saturation returns fmi2OK)" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="alpha_p" valueReference="100" description="Estimator model quadratic drag α′ (eq 15); default 0.9·α of Table I" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/m" start="-0.55062"/>
    </ScalarVariable>
    <ScalarVariable name="beta_p" valueReference="101" description="Estimator model linear drag β′ (eq 15); default 0.9·β of Table I" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="-0.13788"/>
    </ScalarVariable>
    <ScalarVariable name="gamma_p" valueReference="102" description="Estimator model net buoyancy γ′ (eq 15); default 0.9·γ of Table I" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" displayUnit="mGal" start="-0.0019575"/>
    </ScalarVariable>
    <ScalarVariable name="c1" valueReference="103" description="PD proportional gain C1 (eq 9) = ω_n², ω_n = 0.2 rad/s" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s2" start="0.04000000000000001"/>
    </ScalarVariable>
    <ScalarVariable name="c2" valueReference="104" description="PD derivative gain C2 (eq 9) = −(2ζω_n + β), ζ = 0.7; negative with z down" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="-0.12679999999999997"/>
    </ScalarVariable>
    <ScalarVariable name="l1" valueReference="105" description="Observer depth gain L1 (eq 14), steady-state Kalman design" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" min="0" start="28.12"/>
    </ScalarVariable>
    <ScalarVariable name="l2" valueReference="106" description="Observer velocity gain L2 (eq 15), steady-state Kalman design" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" min="0" start="1.406"/>
    </ScalarVariable>
    <ScalarVariable name="tau_max" valueReference="107" description="Thrust limit |τ| ≤ tau_max (terminal heave speed ≈ 0.52 m/s at the default)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" displayUnit="mGal" start="0.25"/>
    </ScalarVariable>
    <ScalarVariable name="substep" valueReference="108" description="Maximum observer substep: RK4 for the velocity (reduced further so that its rate·substep ≤ 0.5), the depth solved exactly" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.000001" max="10" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="design_omega_n" valueReference="109" description="Closed-loop natural frequency ω_n (rad/s) of C1, C2 when gains_from_design" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" min="0" start="0.2"/>
    </ScalarVariable>
    <ScalarVariable name="design_zeta" valueReference="110" description="Closed-loop damping ratio ζ of C1, C2 when gains_from_design" causality="parameter" variability="fixed" initial="exact">
      <Real min="0" start="0.7"/>
    </ScalarVariable>
    <ScalarVariable name="gains_from_design" valueReference="2" description="true: C1 = ω_n², C2 = −(2ζω_n + β) from design_omega_n, design_zeta and Table I&apos;s β, replacing c1, c2" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="estimator_enabled" valueReference="1" description="false: the controller uses the raw depth and DVL, and z_est/v_est echo them" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="fault_injection" valueReference="9000" description="Testing hook: &apos;&lt;error|discard|fatal|panic&gt;@&lt;n&gt;&apos; fails the n-th (0-based) doStep, &apos;terminate@&lt;n&gt;&apos; ends the simulation there (fmi2Discard, fmi2Terminated = true); empty = off" causality="parameter" variability="fixed" initial="exact">
      <String start=""/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies="" dependenciesKind=""/>
      <Unknown index="5" dependencies="" dependenciesKind=""/>
      <Unknown index="6" dependencies="" dependenciesKind=""/>
      <Unknown index="7" dependencies="" dependenciesKind=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4" dependencies="1 2 3" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="5" dependencies="1" dependenciesKind="constant"/>
      <Unknown index="6" dependencies="2" dependenciesKind="constant"/>
      <Unknown index="7" dependencies="1 2 3" dependenciesKind="dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
