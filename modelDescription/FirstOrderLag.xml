<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="FirstOrderLag" guid="{8ca70220-59af-aa0b-a88e-d4c5a2861c9b}" description="First-order lag T dy/dt = K u - y" version="0.1.0" generationTool="fmi2-cs 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="FirstOrderLag" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Life-cycle events: instantiation, initialization, reset, state handling"/>
    <Category name="logStatusWarning" description="Calls that return fmi2Warning"/>
    <Category name="logStatusDiscard" description="Calls that return fmi2Discard (steps not taken)"/>
    <Category name="logStatusError" description="Calls that return fmi2Error (refused calls, bad values)"/>
    <Category name="logStatusFatal" description="Calls that return fmi2Fatal (internal faults)"/>
    <Category name="logCalls" description="Every API call (verbose)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="5.0" stepSize="0.1"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="u" valueReference="0" description="Input" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="y" valueReference="1" description="Output, the state of the lag" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="K" valueReference="2" description="Gain" causality="parameter" variability="fixed">
      <Real start="1.0" min="-1000000.0" max="1000000.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="T" valueReference="3" description="Time constant" causality="parameter" variability="fixed">
      <Real unit="s" start="1.0" min="1e-6" max="1000000.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="y_0" valueReference="4" description="Initial output" causality="parameter" variability="fixed">
      <Real start="0.0" min="-1000000.0" max="1000000.0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="y_max" valueReference="5" description="A step that would take |y| above y_max is discarded" causality="parameter" variability="tunable">
      <Real start="100.0" min="0.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
