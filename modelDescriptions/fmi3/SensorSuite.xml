<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="SensorSuite" instantiationToken="{64a07662-2e67-4b2d-2e40-d543d8576b70}" description="World (seafloor, gravity sources, normal gradient) and the 10 Hz sensors: gravimeter, depth, DVL, PHINS, with truth channels" author="drape developers" version="0.1.0" license="MIT OR Apache-2.0" generationTool="drape-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="SensorSuite" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" hasEventMode="false"/>
  <UnitDefinitions>
    <Unit name="(m/s2)/m">
      <BaseUnit s="-2"/>
      <DisplayUnit name="mGal/m" factor="100000"/>
    </Unit>
    <Unit name="Hz">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="kg/m3">
      <BaseUnit kg="1" m="-3"/>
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
  <TypeDefinitions>
    <EnumerationType name="GravimeterSampling" description="How the gravimeter turns the acceleration, which jumps at each communication point, into a sample">
      <Item name="before_command" value="1" description="Instantaneous, just before the new command (left limit); vs the centred 3-point stencil: −1/2 of the z̈ jump at each command (δ = −T/2 for held accelerations)"/>
      <Item name="after_command" value="2" description="Instantaneous, just after the new command (right limit); output one sample late, tag in gravimeter_time; +1/2 of the jump at its tag"/>
      <Item name="interval_mean" value="3" description="Mean over the preceding sample interval (integrating instrument, exact from Δż); δ = −T/2"/>
      <Item name="first_order_lag" value="4" description="First-order lag (time constant gravimeter_lag) on the instantaneous force; δ = −gravimeter_lag for smooth motion"/>
      <Item name="stencil_matched" value="5" description="Triangular weight over ±T, the 3-point stencil&apos;s own kernel; output one sample late; δ = 0 (reference instrument)"/>
    </EnumerationType>
  </TypeDefinitions>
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
    <Float64 name="x" valueReference="1" description="Along-track position of the centre of motion" causality="input" variability="continuous" unit="m" start="0"/>
    <Float64 name="z" valueReference="2" description="Depth of the centre of motion, positive down" causality="input" variability="continuous" unit="m" start="1980"/>
    <Float64 name="z_dot" valueReference="3" description="Heave velocity, positive down" causality="input" variability="continuous" unit="m/s" start="0"/>
    <Float64 name="z_ddot" valueReference="4" description="Heave acceleration at the end of the step, before the next command (left limit)" causality="input" variability="continuous" unit="m/s2" displayUnit="mGal" start="0"/>
    <Float64 name="z_ddot_start" valueReference="5" description="Heave acceleration at the start of the step, just after its command (right limit); connect to Vehicle.z_ddot_start" causality="input" variability="continuous" unit="m/s2" displayUnit="mGal" start="0"/>
    <Float64 name="theta" valueReference="6" description="Pitch, positive nose up" causality="input" variability="continuous" unit="rad" displayUnit="deg" start="-0.10471975511965978"/>
    <Float64 name="theta_dot" valueReference="7" description="Pitch rate" causality="input" variability="continuous" unit="rad/s" displayUnit="deg/s" start="0"/>
    <Float64 name="theta_ddot" valueReference="8" description="Pitch acceleration at the end of the step (left limit)" causality="input" variability="continuous" unit="rad/s2" displayUnit="deg/s2" start="0"/>
    <Float64 name="gravimeter" valueReference="20" description="Gravimeter: vertical specific force relative to normal gravity at reference_depth (normal gradient + anomaly − z̈_g), sampled per gravimeter_sampling, + noise" causality="output" variability="continuous" initial="calculated" unit="m/s2" displayUnit="mGal"/>
    <Float64 name="depth" valueReference="21" description="Paroscientific depth: z + noise (depth_ppb of depth_range)" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="dvl_velocity" valueReference="22" description="DVL vertical velocity: z_dot + noise (dvl_sigma + dvl_fraction of the speed)" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Float64 name="altitude" valueReference="23" description="DVL altitude above the seafloor + noise" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="pitch" valueReference="24" description="PHINS pitch + noise" causality="output" variability="continuous" initial="calculated" unit="rad" displayUnit="deg"/>
    <Float64 name="pitch_rate" valueReference="25" description="PHINS pitch rate + noise" causality="output" variability="continuous" initial="calculated" unit="rad/s" displayUnit="deg/s"/>
    <Float64 name="roll" valueReference="26" description="PHINS roll + noise (true roll is 0)" causality="output" variability="continuous" initial="calculated" unit="rad" displayUnit="deg"/>
    <Float64 name="roll_rate" valueReference="27" description="PHINS roll rate + noise (true roll rate is 0)" causality="output" variability="continuous" initial="calculated" unit="rad/s" displayUnit="deg/s"/>
    <Float64 name="gravimeter_time" valueReference="28" description="Nominal time tag of the sample now in `gravimeter` (one sample behind for after_command and stencil_matched)" causality="output" variability="continuous" initial="calculated" unit="s"/>
    <Float64 name="true_anomaly" valueReference="30" description="True anomaly (sources + relief, no normal gradient) at the gravimeter, now" causality="output" variability="continuous" initial="calculated" unit="m/s2" displayUnit="mGal"/>
    <Float64 name="true_seafloor_depth" valueReference="31" description="True seafloor depth under the vehicle, now" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="true_altitude" valueReference="32" description="True altitude of the centre of motion above the seafloor, now" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="true_viga" valueReference="33" description="True VIGA = −z̈ of the gravimeter (eq 3 incl. lever arm), now, before the next command" causality="output" variability="continuous" initial="calculated" unit="m/s2" displayUnit="mGal"/>
    <Float64 name="gravimeter_viga" valueReference="34" description="The VIGA contained in the current `gravimeter` sample (through its sampling kernel and delay)" causality="output" variability="continuous" initial="calculated" unit="m/s2" displayUnit="mGal"/>
    <Int32 name="seed" valueReference="1000100" description="Master seed: every noise stream and the synthetic seafloor derive from it by name" causality="parameter" variability="fixed" initial="exact" start="1"/>
    <Float64 name="sample_rate" valueReference="101" description="Sample rate of every sensor (§IV-A: 10 Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.001" start="10"/>
    <Float64 name="gravimeter_sigma" valueReference="102" description="Gravimeter white noise, 1σ (§IV-A: 0.1 mGal)" causality="parameter" variability="fixed" initial="exact" unit="m/s2" displayUnit="mGal" min="0" start="0.000001"/>
    <Float64 name="gravimeter_delay" valueReference="103" description="Gravimeter lag behind the depth sensor (eq 8)" causality="parameter" variability="fixed" initial="exact" unit="s" min="0" start="0"/>
    <Enumeration name="gravimeter_sampling" valueReference="1000104" description="Gravimeter sampling mode (default interval_mean)" causality="parameter" variability="fixed" initial="exact" declaredType="GravimeterSampling" start="3"/>
    <Float64 name="gravimeter_lag" valueReference="105" description="Time constant of the first_order_lag mode" causality="parameter" variability="fixed" initial="exact" unit="s" min="0.000000001" start="1"/>
    <Float64 name="lever_x" valueReference="106" description="Gravimeter offset from the centre of motion, body x (forward)" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.5"/>
    <Float64 name="lever_y" valueReference="107" description="Gravimeter offset, body y (starboard)" causality="parameter" variability="fixed" initial="exact" unit="m" start="0"/>
    <Float64 name="lever_z" valueReference="108" description="Gravimeter offset, body z (down)" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.2"/>
    <Float64 name="depth_ppb" valueReference="109" description="Depth-sensor noise, parts per billion of depth_range (§IV-A: 24)" causality="parameter" variability="fixed" initial="exact" min="0" start="24"/>
    <Float64 name="depth_range" valueReference="110" description="Depth-sensor full-scale range (§IV-A: 4000 m)" causality="parameter" variability="fixed" initial="exact" unit="m" min="0" start="4000"/>
    <Float64 name="dvl_sigma" valueReference="111" description="DVL velocity noise, fixed part (§IV-A: 0.2 cm/s)" causality="parameter" variability="fixed" initial="exact" unit="m/s" min="0" start="0.002"/>
    <Float64 name="dvl_fraction" valueReference="112" description="DVL velocity noise, proportional part (§IV-A: 0.4 %)" causality="parameter" variability="fixed" initial="exact" min="0" start="0.004"/>
    <Boolean name="dvl_fraction_of_speed" valueReference="2000113" description="Proportional DVL error scales with the speed over ground (true) or with |z_dot| (false)" causality="parameter" variability="fixed" initial="exact" start="true"/>
    <Float64 name="altitude_sigma" valueReference="114" description="DVL altitude noise (§IV-A: 2 cm)" causality="parameter" variability="fixed" initial="exact" unit="m" min="0" start="0.02"/>
    <Float64 name="attitude_sigma" valueReference="115" description="PHINS pitch/roll noise (§IV-A: 0.01°)" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" min="0" start="0.00017453292519943296"/>
    <Float64 name="rate_sigma" valueReference="116" description="PHINS pitch/roll-rate noise (§IV-A: 0.001°/s)" causality="parameter" variability="fixed" initial="exact" unit="rad/s" displayUnit="deg/s" min="0" start="0.000017453292519943296"/>
    <String name="scenario" valueReference="3000120" description="Scenario file (TOML/JSON) replacing the default world&apos;s seafloor and sphere; relative to resources/" causality="parameter" variability="fixed" initial="exact">
      <Start value=""/>
    </String>
    <String name="seafloor_csv" valueReference="3000121" description="CSV profile (x, depth) for the default world; empty = synthetic; relative to resources/" causality="parameter" variability="fixed" initial="exact">
      <Start value=""/>
    </String>
    <Float64 name="seafloor_mean_depth" valueReference="122" description="Synthetic seafloor: mean depth at the centre of its x-range" causality="parameter" variability="fixed" initial="exact" unit="m" start="2000"/>
    <Float64 name="seafloor_rms_height" valueReference="123" description="Synthetic seafloor: rms height H (Goff &amp; Jordan 1988)" causality="parameter" variability="fixed" initial="exact" unit="m" min="0" start="100"/>
    <Float64 name="seafloor_length" valueReference="124" description="Synthetic seafloor: characteristic length λ = 1/k0" causality="parameter" variability="fixed" initial="exact" unit="m" start="1000"/>
    <Float64 name="seafloor_hurst" valueReference="125" description="Synthetic seafloor: Hurst number ν in (0, 1]; 1-D spectral slope −(2ν+1)" causality="parameter" variability="fixed" initial="exact" start="0.8"/>
    <Float64 name="seafloor_slope" valueReference="126" description="Synthetic seafloor: regional slope (depth gain per metre of x)" causality="parameter" variability="fixed" initial="exact" start="0.01"/>
    <Float64 name="seafloor_x_min" valueReference="127" description="Synthetic seafloor: start of the profile" causality="parameter" variability="fixed" initial="exact" unit="m" start="-1000"/>
    <Float64 name="seafloor_x_max" valueReference="128" description="Synthetic seafloor: end of the profile" causality="parameter" variability="fixed" initial="exact" unit="m" start="5000"/>
    <Float64 name="seafloor_dx" valueReference="129" description="Synthetic seafloor: grid spacing (linear interpolation between nodes)" causality="parameter" variability="fixed" initial="exact" unit="m" start="1"/>
    <Int32 name="seafloor_seed" valueReference="1000130" description="Seed of the synthetic seafloor; −1 = derive from `seed`" causality="parameter" variability="fixed" initial="exact" start="-1"/>
    <Float64 name="track_y" valueReference="131" description="Cross-track position of the track line" causality="parameter" variability="fixed" initial="exact" unit="m" start="0"/>
    <Boolean name="sphere_enabled" valueReference="2000140" description="Default world: include the sphere (§VI magma chamber)" causality="parameter" variability="fixed" initial="exact" start="true"/>
    <Float64 name="sphere_x" valueReference="141" description="Sphere centre x" causality="parameter" variability="fixed" initial="exact" unit="m" start="1500"/>
    <Float64 name="sphere_y" valueReference="142" description="Sphere centre y" causality="parameter" variability="fixed" initial="exact" unit="m" start="0"/>
    <Float64 name="sphere_radius" valueReference="143" description="Sphere radius (§VI: 500 m)" causality="parameter" variability="fixed" initial="exact" unit="m" start="500"/>
    <Float64 name="sphere_density_contrast" valueReference="144" description="Sphere density contrast (§VI: 600 kg/m³, negative per Fig. 7)" causality="parameter" variability="fixed" initial="exact" unit="kg/m3" start="-600"/>
    <Float64 name="sphere_mbsf" valueReference="145" description="Sphere centre depth below the seafloor at sphere_x (776.226 m: 3.48 mGal peak, §VI; 700 m is the other reading)" causality="parameter" variability="fixed" initial="exact" unit="m" start="776.226"/>
    <Boolean name="normal_gradient_enabled" valueReference="2000150" description="Add the free-water gradient of normal gravity to the gravimeter" causality="parameter" variability="fixed" initial="exact" start="true"/>
    <Float64 name="normal_gradient" valueReference="151" description="Free-water gradient: 0.3086 mGal/m free-air − 4πG·1027 kg/m³ = 0.22246 mGal/m" causality="parameter" variability="fixed" initial="exact" unit="(m/s2)/m" displayUnit="mGal/m" start="0.00000222464"/>
    <Float64 name="reference_depth" valueReference="152" description="Depth of the gravimeter&apos;s reference value (normal gravity there reads 0)" causality="parameter" variability="fixed" initial="exact" unit="m" start="0"/>
    <Boolean name="relief_gravity" valueReference="2000153" description="Add the gravity of the seafloor relief (2-D body, off as in the paper)" causality="parameter" variability="fixed" initial="exact" start="false"/>
    <Float64 name="relief_density_contrast" valueReference="154" description="Rock − water density of the relief (2670 − 1027 kg/m³)" causality="parameter" variability="fixed" initial="exact" unit="kg/m3" start="1643"/>
    <UInt64 name="seafloor_n" valueReference="4000001" description="FMI 3.0: number of nodes of seafloor_x and seafloor_depth; 0 = none (seafloor_csv or synthetic); set in Configuration Mode" causality="structuralParameter" variability="fixed" start="0"/>
    <Float64 name="seafloor_x" valueReference="160" description="FMI 3.0: seafloor profile nodes&apos; x for the default world, strictly increasing, at least 2; the same profile as seafloor_csv&apos;s rows; not with seafloor_csv" causality="parameter" variability="fixed" initial="exact" unit="m" start="">
      <Dimension valueReference="4000001"/>
    </Float64>
    <Float64 name="seafloor_depth" valueReference="161" description="FMI 3.0: seafloor depth (positive down) at each seafloor_x" causality="parameter" variability="fixed" initial="exact" unit="m" start="">
      <Dimension valueReference="4000001"/>
    </Float64>
    <String name="fault_injection" valueReference="3009000" description="Testing hook: &apos;&lt;error|discard|fatal|panic&gt;@&lt;n&gt;&apos; fails the n-th (0-based) doStep, &apos;terminate@&lt;n&gt;&apos; ends the simulation there (fmi2Discard, fmi2Terminated = true); empty = off" causality="parameter" variability="fixed" initial="exact">
      <Start value=""/>
    </String>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="20" dependencies="" dependenciesKind=""/>
    <Output valueReference="21" dependencies="" dependenciesKind=""/>
    <Output valueReference="22" dependencies="" dependenciesKind=""/>
    <Output valueReference="23" dependencies="" dependenciesKind=""/>
    <Output valueReference="24" dependencies="" dependenciesKind=""/>
    <Output valueReference="25" dependencies="" dependenciesKind=""/>
    <Output valueReference="26" dependencies="" dependenciesKind=""/>
    <Output valueReference="27" dependencies="" dependenciesKind=""/>
    <Output valueReference="28" dependencies="" dependenciesKind=""/>
    <Output valueReference="30" dependencies="" dependenciesKind=""/>
    <Output valueReference="31" dependencies="" dependenciesKind=""/>
    <Output valueReference="32" dependencies="" dependenciesKind=""/>
    <Output valueReference="33" dependencies="" dependenciesKind=""/>
    <Output valueReference="34" dependencies="" dependenciesKind=""/>
    <InitialUnknown valueReference="20" dependencies="1 2 4 6 7 8" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="21" dependencies="2" dependenciesKind="constant"/>
    <InitialUnknown valueReference="22" dependencies="3" dependenciesKind="dependent"/>
    <InitialUnknown valueReference="23" dependencies="1 2" dependenciesKind="dependent dependent"/>
    <InitialUnknown valueReference="24" dependencies="6" dependenciesKind="constant"/>
    <InitialUnknown valueReference="25" dependencies="7" dependenciesKind="constant"/>
    <InitialUnknown valueReference="26" dependencies="" dependenciesKind=""/>
    <InitialUnknown valueReference="27" dependencies="" dependenciesKind=""/>
    <InitialUnknown valueReference="28" dependencies="" dependenciesKind=""/>
    <InitialUnknown valueReference="30" dependencies="1 2 6" dependenciesKind="dependent dependent dependent"/>
    <InitialUnknown valueReference="31" dependencies="1" dependenciesKind="dependent"/>
    <InitialUnknown valueReference="32" dependencies="1 2" dependenciesKind="dependent dependent"/>
    <InitialUnknown valueReference="33" dependencies="4 6 7 8" dependenciesKind="dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="34" dependencies="4 6 7 8" dependenciesKind="dependent dependent dependent dependent"/>
  </ModelStructure>
</fmiModelDescription>
