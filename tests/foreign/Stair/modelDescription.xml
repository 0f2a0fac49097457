<?xml version="1.0" encoding="UTF-8"?>
<!-- Hand-written after the Modelica Reference-FMU Stair; the binary is
     tests/foreign/models/stair.c. The counter counts the whole seconds; when it reaches 10
     (t = 9) the FMU ends the simulation: fmi2DoStep returns fmi2Discard,
     fmi2GetBooleanStatus(fmi2Terminated) is true and fmi2LastSuccessfulTime is 9. -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Stair"
  guid="{2f836734-92c0-4691-9c5a-092cda86cf0b}"
  description="A counter that ends the simulation at 9 s"
  generationTool="drape foreign test FMU (hand-written C)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="Stair"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="false"/>
  <LogCategories>
    <Category name="logStatusError" description="errors"/>
    <Category name="logStatusDiscard" description="discarded steps"/>
    <Category name="logEvents" description="calls and events"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.2"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="counter" valueReference="0" causality="output" variability="discrete"
      initial="exact" description="1 + the number of whole seconds passed">
      <Integer start="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
