<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Planner" instantiationToken="{d98cc27c-6cd8-706f-6dd4-440d6f6c95ce}" description="Depth setpoint: constant depth, constant altitude, or the smoothed predictive planner of §V (eqs 16-21)" author="drape developers" version="0.1.0" license="MIT OR Apache-2.0" generationTool="drape-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Planner" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" hasEventMode="false"/>
  <UnitDefinitions>
    <Unit name="1/s2">
      <BaseUnit s="-2"/>
    </Unit>
    <Unit name="Hz">
      <BaseUnit s="-1"/>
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
    <Unit name="m/s3">
      <BaseUnit m="1" s="-3"/>
    </Unit>
    <Unit name="m2/s4">
      <BaseUnit m="2" s="-4"/>
      <DisplayUnit name="mGal2" factor="10000000000"/>
    </Unit>
    <Unit name="m3/s2">
      <BaseUnit m="3" s="-2"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="s5/m">
      <BaseUnit m="-1" s="5"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="PlannerMode" description="Trajectory planner">
      <Item name="constant_depth" value="1" description="Hold depth_target, or (use_depth_target = false) prior_shallowest_seafloor_depth − altitude_target"/>
      <Item name="constant_altitude" value="2" description="Follow the measured altitude to altitude_target at the sensor rate"/>
      <Item name="smoothed" value="3" description="Smoothed predictive planner of §V (eqs 16-21)"/>
      <Item name="optimal" value="4" description="Receding-horizon QP on the prior map: in-band jerk energy against mean altitude (needs prior_map_csv or prior_map_file)"/>
    </EnumerationType>
    <EnumerationType name="EnvelopeSource" description="Seafloor extrapolation in eq 20">
      <Item name="seafloor_depth" value="1" description="Extrapolate the measured seafloor depth (depth + altitude)"/>
      <Item name="altitude_literal" value="2" description="Eq 20 as printed: slope from the altitude history alone"/>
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
  <DefaultExperiment startTime="0" stopTime="600" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" description="Simulation time" causality="independent" variability="continuous"/>
    <Float64 name="depth" valueReference="1" description="Measured depth, positive down" causality="input" variability="continuous" unit="m" start="1900"/>
    <Float64 name="altitude" valueReference="2" description="Measured altitude above the seafloor (DVL), positive up" causality="input" variability="continuous" unit="m" start="100"/>
    <Float64 name="z_goal" valueReference="10" description="Depth setpoint at the end of the step (smoothed: eq 18), positive down" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="v_goal" valueReference="11" description="Setpoint velocity (smoothed: derivative of eq 18; constant altitude: rate over the step; constant depth: 0)" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Enumeration name="mode" valueReference="1000001" description="Planner: constant_depth, constant_altitude, smoothed or optimal" causality="parameter" variability="fixed" initial="exact" declaredType="PlannerMode" start="1"/>
    <Int32 name="n_candidates" valueReference="1000002" description="Grid candidates for v_f on [−v_max, v_max] (plus v_i and the three envelope-targeting velocities)" causality="parameter" variability="fixed" initial="exact" start="61"/>
    <Enumeration name="envelope_source" valueReference="1000003" description="Seafloor extrapolation of eq 20" causality="parameter" variability="fixed" initial="exact" declaredType="EnvelopeSource" start="1"/>
    <Boolean name="use_depth_target" valueReference="2000001" description="constant_depth: true holds depth_target; false holds prior_shallowest_seafloor_depth − altitude_target" causality="parameter" variability="fixed" initial="exact" start="false"/>
    <Float64 name="depth_target" valueReference="100" description="constant_depth: depth held when use_depth_target is true" causality="parameter" variability="fixed" initial="exact" unit="m" start="1900"/>
    <Float64 name="prior_shallowest_seafloor_depth" valueReference="101" description="constant_depth: shallowest seafloor depth of the prior map (used when use_depth_target is false)" causality="parameter" variability="fixed" initial="exact" unit="m" start="1950"/>
    <Float64 name="altitude_target" valueReference="102" description="constant_altitude: altitude held; constant_depth: clearance over the prior shallowest point" causality="parameter" variability="fixed" initial="exact" unit="m" start="20"/>
    <Float64 name="altitude_min" valueReference="103" description="smoothed: lower edge a₋ of the altitude envelope (eq 20)" causality="parameter" variability="fixed" initial="exact" unit="m" start="15"/>
    <Float64 name="altitude_max" valueReference="104" description="smoothed: upper edge a₊ of the altitude envelope (eq 20)" causality="parameter" variability="fixed" initial="exact" unit="m" start="40"/>
    <Float64 name="altitude_min_safe" valueReference="105" description="Hard safety floor: no planned path goes below this altitude (all modes)" causality="parameter" variability="fixed" initial="exact" unit="m" start="5"/>
    <Float64 name="update_period" valueReference="106" description="smoothed: time between trajectory updates (§V: 0.1 Hz); must be &gt;= t_f" causality="parameter" variability="fixed" initial="exact" unit="s" start="10"/>
    <Float64 name="t_f" valueReference="107" description="smoothed: transition length t_f (eqs 17-18)" causality="parameter" variability="fixed" initial="exact" unit="s" start="10"/>
    <Float64 name="t_predict" valueReference="108" description="smoothed: prediction horizon t_predict (eqs 19-20)" causality="parameter" variability="fixed" initial="exact" unit="s" start="60"/>
    <Float64 name="t_past" valueReference="109" description="smoothed: look-back of the seafloor/altitude history in eq 20 (t − t_past of the paper)" causality="parameter" variability="fixed" initial="exact" unit="s" start="30"/>
    <Float64 name="n_indep" valueReference="110" description="smoothed: path-independent noise n_indep of eq 21 (same unit as the signal (GM/d²)²)" causality="parameter" variability="fixed" initial="exact" unit="m2/s4" displayUnit="mGal2" start="0.0000065"/>
    <Float64 name="n_path_coeff" valueReference="111" description="smoothed: n_path = n_path_coeff·(v_f − v_i)² (eq 21)" causality="parameter" variability="fixed" initial="exact" unit="1/s2" start="0.00000000167"/>
    <Float64 name="mbsf" valueReference="112" description="smoothed: expected anomaly depth below the seafloor (eq 5)" causality="parameter" variability="fixed" initial="exact" unit="m" start="700"/>
    <Float64 name="anomaly_gm" valueReference="113" description="smoothed: GM of the point anomaly (eq 4); scales the SNR only, never the choice" causality="parameter" variability="fixed" initial="exact" unit="m3/s2" start="20.97"/>
    <Float64 name="v_max" valueReference="114" description="smoothed: largest |v_f| considered" causality="parameter" variability="fixed" initial="exact" unit="m/s" start="0.3"/>
    <Float64 name="safety_margin" valueReference="115" description="smoothed safety layer: takes over when the measured or predicted altitude falls below altitude_min − safety_margin; hands back above altitude_min − safety_margin/2" causality="parameter" variability="fixed" initial="exact" unit="m" start="3"/>
    <Float64 name="safety_lookahead" valueReference="116" description="smoothed safety layer: look-ahead of the check on the current plan, and lead of the climb target" causality="parameter" variability="fixed" initial="exact" unit="s" start="30"/>
    <Float64 name="safety_trend_past" valueReference="117" description="smoothed safety layer: baseline of the measured seafloor trend it extrapolates" causality="parameter" variability="fixed" initial="exact" unit="s" start="10"/>
    <Float64 name="v_recover" valueReference="118" description="smoothed safety layer: largest climb speed of its setpoint (not limited by v_max)" causality="parameter" variability="fixed" initial="exact" unit="m/s" start="1"/>
    <Float64 name="safety_t_f" valueReference="119" description="smoothed safety layer: length and replanning period of its climb transitions (eqs 17-18); &lt;= safety_lookahead" causality="parameter" variability="fixed" initial="exact" unit="s" start="5"/>
    <String name="prior_map_csv" valueReference="3000001" description="optimal: prior bathymetric map, CSV of x (m), depth (m, positive down); relative paths resolve against the FMU resources; empty = none (required by optimal)" causality="parameter" variability="fixed" initial="exact">
      <Start value=""/>
    </String>
    <String name="prior_map_file" valueReference="3000002" description="optimal: prior map as a grid or soundings (.tif/.tiff GeoTIFF, .asc ESRI ASCII, .xyz/.csv/.txt x y z), sampled along prior_map_line; relative paths resolve against the FMU resources; empty = none; not with prior_map_csv" causality="parameter" variability="fixed" initial="exact">
      <Start value=""/>
    </String>
    <String name="prior_map_line" valueReference="3000003" description="optimal: the survey line on prior_map_file, &quot;X0,Y0:X1,Y1&quot; in the map&apos;s projected metres; the plan&apos;s x is the distance along it from X0,Y0" causality="parameter" variability="fixed" initial="exact">
      <Start value=""/>
    </String>
    <String name="prior_map_values" valueReference="3000004" description="optimal: prior_map_file holds depth (positive down), elevation (positive up, negated) or auto (from the values&apos; sign; mixed signs refused)" causality="parameter" variability="fixed" initial="exact">
      <Start value="auto"/>
    </String>
    <Float64 name="prior_map_step" valueReference="133" description="optimal: spacing of the samples of prior_map_file along prior_map_line (the line is split evenly, at most this); 0 = the map&apos;s cell size" causality="parameter" variability="fixed" initial="exact" unit="m" start="0"/>
    <Float64 name="jerk_weight" valueReference="120" description="optimal: λ, weight of the in-band jerk energy (eq 8&apos;s path noise) against the mean altitude above the floor" causality="parameter" variability="fixed" initial="exact" unit="s5/m" start="10000000"/>
    <Float64 name="jerk_regularization" valueReference="121" description="optimal: ε, weight of the full-band jerk energy (keeps the plan smooth out of band)" causality="parameter" variability="fixed" initial="exact" unit="s5/m" start="100000"/>
    <Float64 name="passband_hz" valueReference="122" description="optimal: cut-off of the reduction&apos;s low-pass; the jerk penalty&apos;s FIR pass band" causality="parameter" variability="fixed" initial="exact" unit="Hz" start="0.1"/>
    <Float64 name="plan_dt" valueReference="123" description="optimal: QP grid step (piecewise-constant jerk); &lt;= replan_period" causality="parameter" variability="fixed" initial="exact" unit="s" start="4"/>
    <Float64 name="horizon_distance" valueReference="124" description="optimal: receding horizon ahead of the vehicle" causality="parameter" variability="fixed" initial="exact" unit="m" start="360"/>
    <Float64 name="speed" valueReference="125" description="optimal: along-track speed (the Vehicle&apos;s u) for the position on the map" causality="parameter" variability="fixed" initial="exact" unit="m/s" start="1"/>
    <Float64 name="x_start" valueReference="126" description="optimal: along-track position at the first doStep (the Vehicle&apos;s x0)" causality="parameter" variability="fixed" initial="exact" unit="m" start="0"/>
    <Float64 name="a_max" valueReference="127" description="optimal: largest planned vertical acceleration (below the controller&apos;s tau_max)" causality="parameter" variability="fixed" initial="exact" unit="m/s2" displayUnit="mGal" start="0.05"/>
    <Float64 name="j_max" valueReference="128" description="optimal: largest planned jerk" causality="parameter" variability="fixed" initial="exact" unit="m/s3" start="0.01"/>
    <Float64 name="map_error" valueReference="129" description="optimal: error bound of the prior map; the planned floor is map − map_error − map_clearance (after the online offset)" causality="parameter" variability="fixed" initial="exact" unit="m" start="5"/>
    <Float64 name="map_bias_window" valueReference="130" description="optimal: time constant of the online offset measured seafloor − map (clamped to ±map_error); 0 = no offset, the map as given" causality="parameter" variability="fixed" initial="exact" unit="s" start="600"/>
    <Float64 name="replan_period" valueReference="131" description="optimal: period of the QP updates; &gt;= plan_dt, horizon_distance &gt;= 2 speed replan_period" causality="parameter" variability="fixed" initial="exact" unit="s" start="60"/>
    <Float64 name="map_clearance" valueReference="132" description="optimal: lowest planned altitude above map − map_error; its safety layer engages at map_clearance − safety_margin" causality="parameter" variability="fixed" initial="exact" unit="m" start="10"/>
    <UInt64 name="prior_map_n" valueReference="4000001" description="optimal (FMI 3.0): number of nodes of prior_map_x and prior_map_depth; 0 = none (the prior map comes from prior_map_csv or prior_map_file); set in Configuration Mode" causality="structuralParameter" variability="fixed" start="0"/>
    <Float64 name="prior_map_x" valueReference="134" description="optimal (FMI 3.0): prior map nodes&apos; x, strictly increasing, at least 2; the same profile as prior_map_csv&apos;s rows; not with prior_map_csv or prior_map_file" causality="parameter" variability="fixed" initial="exact" unit="m" start="">
      <Dimension valueReference="4000001"/>
    </Float64>
    <Float64 name="prior_map_depth" valueReference="135" description="optimal (FMI 3.0): prior map depth (positive down) at each prior_map_x" causality="parameter" variability="fixed" initial="exact" unit="m" start="">
      <Dimension valueReference="4000001"/>
    </Float64>
    <String name="fault_injection" valueReference="3009000" description="Testing hook: &apos;&lt;error|discard|fatal|panic&gt;@&lt;n&gt;&apos; fails the n-th (0-based) doStep, &apos;terminate@&lt;n&gt;&apos; ends the simulation there (fmi2Discard, fmi2Terminated = true); empty = off" causality="parameter" variability="fixed" initial="exact">
      <Start value=""/>
    </String>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="10" dependencies="" dependenciesKind=""/>
    <Output valueReference="11" dependencies="" dependenciesKind=""/>
    <InitialUnknown valueReference="10" dependencies="1 2" dependenciesKind="dependent dependent"/>
    <InitialUnknown valueReference="11" dependencies="" dependenciesKind=""/>
  </ModelStructure>
</fmiModelDescription>
