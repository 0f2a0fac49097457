<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Counter3" instantiationToken="{c0a7e3-counter3-1}"
    generationTool="drape tests (hand-written)">
  <CoSimulation modelIdentifier="Counter3" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true"/>
  <TypeDefinitions>
    <EnumerationType name="Mode"><Item name="slow" value="1"/><Item name="fast" value="2"/></EnumerationType>
    <EnumerationType name="FailKind"><Item name="discard" value="1"/><Item name="error" value="2"/><Item name="fatal" value="3"/></EnumerationType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="k" valueReference="1" causality="parameter" variability="fixed" start="1"/>
    <Float64 name="stop_at" valueReference="2" causality="parameter" variability="fixed" start="1e300"/>
    <Float64 name="u" valueReference="3" causality="input" start="0"/>
    <Float64 name="y" valueReference="4" causality="output" initial="exact" start="0"><Alias name="y_alias"/></Float64>
    <Float32 name="y32" valueReference="5" causality="output"/>
    <Int32 name="count" valueReference="6" causality="output"/>
    <Int32 name="configured" valueReference="23" causality="output" description="times Configuration Mode was entered"/>
    <Int64 name="big" valueReference="7" causality="output"/>
    <UInt8 name="small" valueReference="8" causality="output"/>
    <Boolean name="odd" valueReference="9" causality="output"/>
    <String name="name" valueReference="10" causality="parameter" variability="fixed"><Start value="none"/></String>
    <String name="label" valueReference="11" causality="output"/>
    <Enumeration name="mode" valueReference="12" causality="input" declaredType="Mode" start="1"/>
    <Enumeration name="mode_out" valueReference="13" causality="output" declaredType="Mode"/>
    <UInt64 name="n" valueReference="14" causality="structuralParameter" variability="fixed" start="3"/>
    <Float64 name="w" valueReference="15" causality="parameter" variability="fixed" start="1 2 3"><Dimension valueReference="14"/></Float64>
    <Float64 name="yv" valueReference="16" causality="output"><Dimension valueReference="14"/></Float64>
    <Float64 name="fail_at" valueReference="17" causality="parameter" variability="fixed" start="1e300"/>
    <Enumeration name="fail_kind" valueReference="18" causality="parameter" variability="fixed" declaredType="FailKind" start="1"/>
    <Float64 name="fail_h" valueReference="19" causality="parameter" variability="fixed" start="0.05"/>
    <Int64 name="offset" valueReference="20" causality="input" start="0"/>
    <UInt8 name="tiny" valueReference="21" causality="input" start="0"/>
    <UInt64 name="wide" valueReference="22" causality="input" start="0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="5" dependencies=""/>
    <Output valueReference="6" dependencies=""/>
    <Output valueReference="23" dependencies=""/>
    <Output valueReference="7" dependencies=""/>
    <Output valueReference="8" dependencies=""/>
    <Output valueReference="9" dependencies=""/>
    <Output valueReference="11" dependencies=""/>
    <Output valueReference="13" dependencies="12"/>
    <Output valueReference="16" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
