<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="TypesCounter"
  guid="{hht-corpus-typescounter-1}" description="Every FMI 2.0 type; event-driven discrete outputs (hht-cosim test corpus)"
  generationTool="hht-cosim tests" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="TypesCounter" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="false" canNotUseMemoryManagementFunctions="true"/>
  <TypeDefinitions>
    <SimpleType name="Mode"><Enumeration>
      <Item name="integrate" value="1"/><Item name="hold" value="2"/><Item name="reverse" value="3"/>
    </Enumeration></SimpleType>
    <SimpleType name="Phase"><Enumeration>
      <Item name="rising" value="1"/><Item name="falling" value="2"/><Item name="idle" value="3"/>
    </Enumeration></SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="1" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="gain" valueReference="2" causality="parameter" variability="fixed"><Real start="2.1"/></ScalarVariable>
    <ScalarVariable name="level" valueReference="3" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="threshold" valueReference="4" causality="parameter" variability="fixed"><Real start="1.5"/></ScalarVariable>
    <ScalarVariable name="x0" valueReference="5" causality="parameter" variability="fixed"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="increment" valueReference="6" causality="input" variability="discrete"><Integer start="1"/></ScalarVariable>
    <ScalarVariable name="counter" valueReference="7" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
    <ScalarVariable name="enabled" valueReference="8" causality="input" variability="discrete"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="above" valueReference="9" causality="output" variability="discrete" initial="calculated"><Boolean/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="10" causality="input" variability="discrete"><Enumeration declaredType="Mode" start="1"/></ScalarVariable>
    <ScalarVariable name="phase" valueReference="11" causality="output" variability="discrete" initial="calculated"><Enumeration declaredType="Phase"/></ScalarVariable>
    <ScalarVariable name="prefix" valueReference="12" causality="input" variability="discrete"><String start="n"/></ScalarVariable>
    <ScalarVariable name="label" valueReference="13" causality="output" variability="discrete" initial="calculated"><String/></ScalarVariable>
    <ScalarVariable name="tag" valueReference="14" causality="parameter" variability="fixed"><String start="corpus"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="12" dependencies="1 9 11"/>
      <Unknown index="14" dependencies="13"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2" dependencies="6"/>
      <Unknown index="4" dependencies="6"/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="10" dependencies="5 6"/>
      <Unknown index="12" dependencies="1 3 9 11"/>
      <Unknown index="14" dependencies="13 15"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
