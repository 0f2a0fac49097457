<?xml version="1.0" encoding="UTF-8"?>
<!-- Hand-written like another tool's export; the binary is tests/foreign/models/gain.c.
     y = k*u + b with direct feedthrough (for algebraic loops), in m; y_km = u_km in km, so
     that unit conversions between connectors (1 km = 1000 m) can be tested. -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Gain"
  guid="{7e634431-e4a0-4c83-b937-aaff161aff79}"
  description="y = k*u + b"
  generationTool="drape foreign test FMU (hand-written C)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="Gain"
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
  <LogCategories>
    <Category name="logStatusError" description="errors"/>
    <Category name="logStatusDiscard" description="discarded steps"/>
    <Category name="logEvents" description="calls and events"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="k" valueReference="1" causality="parameter" variability="fixed"
      initial="exact" description="gain">
      <Real start="0.5"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="b" valueReference="2" causality="parameter" variability="fixed"
      initial="exact" description="offset">
      <Real unit="m" start="1"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="y" valueReference="3" causality="output" variability="continuous"
      initial="calculated" description="y = k*u + b">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="u_km" valueReference="4" causality="input" variability="continuous">
      <Real unit="km" start="0"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="y_km" valueReference="5" causality="output" variability="continuous"
      initial="calculated" description="y_km = u_km">
      <Real unit="km"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies="1"/>
      <Unknown index="6" dependencies="5"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4" dependencies="1 2 3"/>
      <Unknown index="6" dependencies="5"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
