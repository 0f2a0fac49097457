<?xml version="1.0" encoding="UTF-8"?>
<!-- Hand-written like another tool's export; the binary is tests/foreign/models/rollback.c
     (x' = u - x: exact update when the master passes noSetFMUStatePriorToCurrentPoint =
     fmi2True, explicit Euler and one more kept state when it passes fmi2False). -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Rollback"
  guid="{fce57f10-f288-4078-b4c6-5c3f3627d3a6}"
  description="First-order lag whose update depends on noSetFMUStatePriorToCurrentPoint"
  generationTool="drape foreign test FMU (hand-written C)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="Rollback"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>
  <LogCategories>
    <Category name="logStatusError" description="errors"/>
    <Category name="logStatusDiscard" description="discarded steps"/>
    <Category name="logEvents" description="calls and events"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="5" stepSize="0.1"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"
      description="input of the lag">
      <Real start="1"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="x" valueReference="1" causality="output" variability="continuous"
      initial="exact" description="state of the lag, x' = u - x">
      <Real start="0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="kept" valueReference="0" causality="output" variability="discrete"
      initial="exact" description="number of states currently kept for a rollback">
      <Integer start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
