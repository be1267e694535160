<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Stopper3"
  instantiationToken="{hht-corpus3-stopper-1}"
  description="Ends the simulation through fmi3DoStep's terminateSimulation (hht-cosim test corpus)"
  generationTool="hht-cosim tests" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Stopper3" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true" canSerializeFMUState="false" hasEventMode="false"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.03"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="x" valueReference="1" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="stop_at" valueReference="2" causality="parameter" variability="fixed" start="0.5"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
