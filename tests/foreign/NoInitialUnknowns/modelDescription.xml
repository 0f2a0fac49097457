<?xml version="1.0" encoding="UTF-8"?>
<!-- Hand-written like an export by a tool that writes an incomplete ModelStructure: Outputs
     without dependencies attributes and no <InitialUnknowns> element at all, although FMI 2.0
     section 2.2.8 requires y (output, initial calculated) there. The binary is
     tests/foreign/models/initial_unknowns.c (shared with the EmptyInitialUnknowns FMU). -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="NoInitialUnknowns"
  guid="{5822afa4-18a5-40a1-b331-faafb67ceb26}"
  description="y = 3*u + b and s' = u, with an incomplete ModelStructure"
  generationTool="drape foreign test FMU (hand-written C)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="NoInitialUnknowns"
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
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="b" valueReference="1" causality="parameter" variability="fixed"
      initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="y" valueReference="2" causality="output" variability="continuous"
      initial="calculated" description="y = 3*u + b">
      <Real/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="s" valueReference="3" causality="output" variability="continuous"
      initial="exact" description="integral of u">
      <Real start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3"/>
      <Unknown index="4"/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
