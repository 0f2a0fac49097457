<?xml version="1.0" encoding="UTF-8"?>
<!-- Hand-written like a Dymola or OpenModelica export of a model with a component `gain`:
     the component's variables are alias variables (same value reference, same type) of the
     top-level ones. The binary is tests/foreign/models/aliases.c. Integer vr 0 (n) is not an
     alias of Real vr 0 (k): value references are per base type. -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Aliases"
  guid="{a466993a-d643-46b9-b638-6915e931f4cb}"
  description="Gain y = k*u with alias variables"
  generationTool="drape foreign test FMU (hand-written C)"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="Aliases"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"/>
  <LogCategories>
    <Category name="logStatusError" description="errors"/>
    <Category name="logStatusDiscard" description="discarded steps"/>
    <Category name="logEvents" description="calls and events"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="k" valueReference="0" causality="parameter" variability="fixed"
      initial="exact" description="gain">
      <Real start="2"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="gain.k" valueReference="0" causality="local" variability="fixed"
      initial="calculated" description="gain">
      <Real/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="u" valueReference="1" causality="input" variability="continuous"
      description="input">
      <Real start="0"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="gain.u" valueReference="1" causality="local" variability="continuous"
      description="input of gain">
      <Real/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="y" valueReference="2" causality="output" variability="continuous"
      initial="calculated" description="output, y = k*u">
      <Real/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="gain.y" valueReference="2" causality="local" variability="continuous"
      initial="calculated" description="output of gain">
      <Real/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="c" valueReference="3" causality="local" variability="constant"
      description="a constant">
      <Real start="5"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="c_alias" valueReference="3" causality="local" variability="constant"
      description="the same constant">
      <Real start="5"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="k2" valueReference="4" causality="calculatedParameter"
      variability="fixed" initial="calculated" description="k2 = 2*k">
      <Real/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="gain.k2" valueReference="4" causality="local" variability="fixed"
      initial="calculated" description="k2 = 2*k">
      <Real/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="n" valueReference="0" causality="output" variability="discrete"
      initial="exact" description="number of steps taken">
      <Integer start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies="3"/>
      <Unknown index="11" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5" dependencies="1 3"/>
      <Unknown index="9" dependencies="1"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
