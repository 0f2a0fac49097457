<?xml version="1.0" encoding="UTF-8"?>
<!-- Hand-written like another tool's export; the binary is tests/foreign/models/source.c.
     y = amplitude*sin(time), calculated also at the start time. -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Source"
  guid="{993e78b1-fc4a-440c-9365-4336d816988c}"
  description="y = amplitude*sin(time)"
  generationTool="drape foreign test FMU (hand-written C)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="Source"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"/>
  <LogCategories>
    <Category name="logStatusError" description="errors"/>
    <Category name="logStatusDiscard" description="discarded steps"/>
    <Category name="logEvents" description="calls and events"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.1"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="amplitude" valueReference="0" causality="parameter" variability="fixed"
      initial="exact">
      <Real start="2"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous"
      initial="calculated" description="amplitude*sin(time)">
      <Real/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2" dependencies="1"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
