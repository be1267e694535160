<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Types3"
  instantiationToken="{hht-corpus3-types-1}"
  description="Every FMI 3.0 co-simulation type around a stateful integrator (hht-cosim test corpus)"
  generationTool="hht-cosim tests" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Types3" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true" canSerializeFMUState="false" hasEventMode="false"/>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="u" valueReference="1" causality="input" variability="continuous" start="1"/>
    <Float64 name="x" valueReference="2" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="gain" valueReference="3" causality="parameter" variability="fixed" start="2.5"/>
    <Float32 name="scale" valueReference="4" causality="input" variability="discrete" start="0.1"/>
    <Float32 name="x32" valueReference="5" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="w" valueReference="6" causality="input" variability="discrete" start="1 2 3"><Dimension start="3"/></Float64>
    <Float64 name="xw" valueReference="7" causality="output" variability="continuous" initial="calculated"><Dimension start="3"/></Float64>
    <Int32 name="counter" valueReference="8" causality="output" variability="discrete" initial="calculated"/>
    <Int8 name="in_int8" valueReference="10" causality="input" variability="discrete" start="-100"/>
    <UInt8 name="in_uint8" valueReference="11" causality="input" variability="discrete" start="250"/>
    <Int16 name="in_int16" valueReference="12" causality="input" variability="discrete" start="-32000"/>
    <UInt16 name="in_uint16" valueReference="13" causality="input" variability="discrete" start="65000"/>
    <Int32 name="in_int32" valueReference="14" causality="input" variability="discrete" start="-2000000000"/>
    <UInt32 name="in_uint32" valueReference="15" causality="input" variability="discrete" start="4000000000"/>
    <Int64 name="in_int64" valueReference="16" causality="input" variability="discrete" start="-9223372036854775801"/>
    <UInt64 name="in_uint64" valueReference="17" causality="input" variability="discrete" start="18446744073709550615"/>
    <Int8 name="out_int8" valueReference="20" causality="output" variability="discrete" initial="calculated"/>
    <UInt8 name="out_uint8" valueReference="21" causality="output" variability="discrete" initial="calculated"/>
    <Int16 name="out_int16" valueReference="22" causality="output" variability="discrete" initial="calculated"/>
    <UInt16 name="out_uint16" valueReference="23" causality="output" variability="discrete" initial="calculated"/>
    <Int32 name="out_int32" valueReference="24" causality="output" variability="discrete" initial="calculated"/>
    <UInt32 name="out_uint32" valueReference="25" causality="output" variability="discrete" initial="calculated"/>
    <Int64 name="out_int64" valueReference="26" causality="output" variability="discrete" initial="calculated"/>
    <UInt64 name="out_uint64" valueReference="27" causality="output" variability="discrete" initial="calculated"/>
    <Boolean name="enabled" valueReference="30" causality="input" variability="discrete" start="true"/>
    <Boolean name="above" valueReference="31" causality="output" variability="discrete" initial="calculated"/>
    <Float64 name="threshold" valueReference="32" causality="parameter" variability="fixed" start="1.5"/>
    <String name="prefix" valueReference="40" causality="input" variability="discrete"><Start value="n"/></String>
    <String name="label" valueReference="41" causality="output" variability="discrete" initial="calculated"/>
    <Binary name="key" valueReference="50" causality="input" variability="discrete"><Start value="0a0b0c"/></Binary>
    <Binary name="digest" valueReference="51" causality="output" variability="discrete" initial="calculated"/>
    <Int16 name="grid" valueReference="60" causality="output" variability="discrete" initial="calculated"><Dimension start="2"/><Dimension start="2"/></Int16>
    <Float64 name="x0" valueReference="61" causality="parameter" variability="fixed" start="0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="5" dependencies="4"/>
    <Output valueReference="7" dependencies="6"/>
    <Output valueReference="8" dependencies=""/>
    <Output valueReference="20" dependencies="10"/>
    <Output valueReference="21" dependencies="11"/>
    <Output valueReference="22" dependencies="12"/>
    <Output valueReference="23" dependencies="13"/>
    <Output valueReference="24" dependencies="14"/>
    <Output valueReference="25" dependencies="15"/>
    <Output valueReference="26" dependencies="16"/>
    <Output valueReference="27" dependencies="17"/>
    <Output valueReference="31" dependencies=""/>
    <Output valueReference="41" dependencies="40"/>
    <Output valueReference="51" dependencies="50"/>
    <Output valueReference="60" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
