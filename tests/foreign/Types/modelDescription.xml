<?xml version="1.0" encoding="UTF-8"?>
<!-- Hand-written like another tool's export; the binary is tests/foreign/models/types.c.
     One input of each type (Real in m, Boolean, Integer, Enumeration Mode) passed through to
     an output with direct feedthrough, and one source output of each type driven by time and
     by n, the number of steps taken: r_src = time (km), b_src = n odd, i_src = n mod 4,
     e_src = 1 + n mod 3 (slow, fast, stop, slow, ...). One instance can drive another through
     SSP connection transformations. -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Types"
  guid="{b0c3e318-c9ba-4094-a0ef-0155c921ab8d}"
  description="pass-through and source of each FMI 2.0 type"
  generationTool="drape foreign test FMU (hand-written C)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="Types"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"/>
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="km">
      <BaseUnit m="1" factor="1000"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Mode">
      <Enumeration>
        <Item name="slow" value="1"/>
        <Item name="fast" value="2"/>
        <Item name="stop" value="3"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="errors"/>
    <Category name="logStatusDiscard" description="discarded steps"/>
    <Category name="logEvents" description="calls and events"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="r_in" valueReference="0" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="b_in" valueReference="0" causality="input" variability="discrete">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="i_in" valueReference="0" causality="input" variability="discrete">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="e_in" valueReference="3" causality="input" variability="discrete">
      <Enumeration declaredType="Mode" start="1"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="r_out" valueReference="1" causality="output" variability="continuous"
      initial="calculated" description="r_in">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="b_out" valueReference="1" causality="output" variability="discrete"
      initial="calculated" description="b_in">
      <Boolean/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="i_out" valueReference="1" causality="output" variability="discrete"
      initial="calculated" description="i_in">
      <Integer/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="e_out" valueReference="4" causality="output" variability="discrete"
      initial="calculated" description="e_in">
      <Enumeration declaredType="Mode"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="r_src" valueReference="2" causality="output" variability="continuous"
      initial="calculated" description="time">
      <Real unit="km"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="b_src" valueReference="2" causality="output" variability="discrete"
      initial="calculated" description="the number of steps taken is odd">
      <Boolean/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="i_src" valueReference="2" causality="output" variability="discrete"
      initial="calculated" description="the number of steps taken mod 4">
      <Integer/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="e_src" valueReference="5" causality="output" variability="discrete"
      initial="calculated" description="1 + the number of steps taken mod 3">
      <Enumeration declaredType="Mode"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies="1"/>
      <Unknown index="6" dependencies="2"/>
      <Unknown index="7" dependencies="3"/>
      <Unknown index="8" dependencies="4"/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5" dependencies="1"/>
      <Unknown index="6" dependencies="2"/>
      <Unknown index="7" dependencies="3"/>
      <Unknown index="8" dependencies="4"/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
