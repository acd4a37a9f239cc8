<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="DrillStringPlant" guid="{f464c5b7-acc9-2159-6c05-2c3680a9aa60}" description="Distributed (lumped-chain) drill string with top drive, torque and braking-power limits, and stick-slip bit friction" version="0.1.0" generationTool="drillstring 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="DrillStringPlant" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="rpm" factor="9.549296585513721"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
      <DisplayUnit name="kN.m" factor="0.001"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="N.m/(rad.s)">
      <BaseUnit kg="1" m="2" s="-3" rad="-1"/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="W">
      <BaseUnit kg="1" m="2" s="-3"/>
    </Unit>
    <Unit name="Pa">
      <BaseUnit kg="1" m="-1" s="-2"/>
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="kg/m3">
      <BaseUnit kg="1" m="-3"/>
    </Unit>
    <Unit name="t">
      <BaseUnit kg="1" factor="1000.0"/>
    </Unit>
    <Unit name="N.m/t">
      <BaseUnit m="2" s="-2" factor="0.001"/>
    </Unit>
    <Unit name="1">
      <BaseUnit/>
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
  <DefaultExperiment startTime="0.0" stopTime="60.0" stepSize="0.005"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="m_1R" valueReference="0" description="Motor torque command" causality="input" variability="continuous">
      <Real unit="N.m" displayUnit="kN.m" start="0.0" min="-10000000.0" max="10000000.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="WoB" valueReference="1" description="Weight on bit" causality="input" variability="continuous">
      <Real unit="t" start="0.0" min="0.0" max="500.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="omega_1" valueReference="2" description="Motor (top-drive) speed" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="omega_2" valueReference="3" description="Bit (tool) speed" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="m" valueReference="4" description="String torque at the top" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m" displayUnit="kN.m"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="m_1" valueReference="5" description="Motor torque the drive reports, after torque and braking-power limits (shaft torque k_T m_1)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m" displayUnit="kN.m"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="m_f2" valueReference="6" description="Bit friction torque" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m" displayUnit="kN.m"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="delta_alpha" valueReference="7" description="Total twist theta_1 - theta_2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="theta_1" valueReference="8" description="Motor angle" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="theta_2" valueReference="9" description="Bit angle" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="P_1" valueReference="10" description="Motor shaft power k_T m_1 omega_1 (negative when braking)" causality="output" variability="continuous" initial="calculated">
      <Real unit="W"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="bit_stuck" valueReference="11" description="Bit held by static friction" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="Omega_01" valueReference="12" description="Motor-side natural frequency (bit fixed)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="Omega_02" valueReference="13" description="Tool-side natural frequency (top fixed)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="Omega_0" valueReference="14" description="Free-free natural frequency" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="l_dp" valueReference="15" description="Drill-pipe length" causality="parameter" variability="fixed">
      <Real unit="m" start="3000.0" min="0.0" max="20000.0"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="d_o_dp" valueReference="16" description="Drill-pipe outer diameter" causality="parameter" variability="fixed">
      <Real unit="m" start="0.127" min="0.001" max="2.0"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="d_i_dp" valueReference="17" description="Drill-pipe inner diameter" causality="parameter" variability="fixed">
      <Real unit="m" start="0.1086" min="0.0" max="2.0"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="l_hw" valueReference="18" description="HWDP length" causality="parameter" variability="fixed">
      <Real unit="m" start="150.0" min="0.0" max="20000.0"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="d_o_hw" valueReference="19" description="HWDP outer diameter" causality="parameter" variability="fixed">
      <Real unit="m" start="0.127" min="0.001" max="2.0"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="d_i_hw" valueReference="20" description="HWDP inner diameter" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0762" min="0.0" max="2.0"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="l_c" valueReference="21" description="Drill-collar length" causality="parameter" variability="fixed">
      <Real unit="m" start="150.0" min="0.0" max="20000.0"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="d_o_c" valueReference="22" description="Drill-collar outer diameter" causality="parameter" variability="fixed">
      <Real unit="m" start="0.2032" min="0.001" max="2.0"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="d_i_c" valueReference="23" description="Drill-collar inner diameter" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0714" min="0.0" max="2.0"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="J_tool" valueReference="24" description="Tool (bit + BHA lumped) inertia" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="50.0" min="1e-6"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="G" valueReference="25" description="Shear modulus of the string" causality="parameter" variability="fixed">
      <Real unit="Pa" start="79300000000.0" min="1000000.0"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="rho" valueReference="26" description="Density of the string" causality="parameter" variability="fixed">
      <Real unit="kg/m3" start="7850.0" min="1.0"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="J_1" valueReference="27" description="Top-drive inertia (drill-string side)" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="3000.0" min="1e-6"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="T_sigma" valueReference="28" description="Torque-loop lag time constant" causality="parameter" variability="fixed">
      <Real unit="s" start="0.01" min="0.0" max="10.0"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="M_max_drive" valueReference="29" description="Drive torque limit" causality="parameter" variability="fixed">
      <Real unit="N.m" start="50000.0" min="0.001"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="P_brake" valueReference="30" description="Converter braking-power limit" causality="parameter" variability="fixed">
      <Real unit="W" start="150000.0" min="0.001"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="k_T" valueReference="31" description="Torque-constant ratio: shaft torque over the commanded and reported torque m_1" causality="parameter" variability="fixed">
      <Real unit="1" start="1.0" min="0.1" max="10.0"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="n_dp" valueReference="32" description="Number of drill-pipe elements" causality="parameter" variability="fixed">
      <Integer start="40" min="1" max="2000"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="n_hw" valueReference="33" description="Number of HWDP elements" causality="parameter" variability="fixed">
      <Integer start="4" min="1" max="2000"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="n_c" valueReference="34" description="Number of drill-collar elements" causality="parameter" variability="fixed">
      <Integer start="4" min="1" max="2000"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="zeta_s" valueReference="35" description="Stiffness-proportional damping ratio of the first fixed-top mode (damping_model 0 and 3)" causality="parameter" variability="fixed">
      <Real unit="1" start="0.01" min="0.0" max="0.99"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="h_max" valueReference="36" description="Upper bound of the fixed internal integration step" causality="parameter" variability="fixed">
      <Real unit="s" start="0.001" min="1e-6" max="0.1"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="mu_s" valueReference="37" description="Static friction coefficient" causality="parameter" variability="fixed">
      <Real unit="1" start="0.8" min="0.0" max="10.0"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="mu_c" valueReference="38" description="Coulomb friction coefficient" causality="parameter" variability="fixed">
      <Real unit="1" start="0.5" min="0.0" max="10.0"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="r_bit" valueReference="39" description="Effective bit radius" causality="parameter" variability="fixed">
      <Real unit="m" start="0.108" min="0.0001" max="10.0"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="omega_str" valueReference="40" description="Stribeck velocity" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="1.1" min="1e-6"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="omega_init" valueReference="41" description="Initial speed of the whole string" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0" min="-100.0" max="100.0"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="damping_model" valueReference="42" description="Damping model: 0 stiffness-proportional (zeta_s), 1 constant modal (zeta_modal), 2 mass-proportional drag (zeta_mass), 3 Rayleigh (zeta_s + zeta_mass)" causality="parameter" variability="fixed">
      <Integer start="0" min="0" max="3"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="zeta_modal" valueReference="43" description="Damping ratio of every flexible free-free mode (damping_model 1)" causality="parameter" variability="fixed">
      <Real unit="1" start="0.01" min="0.0" max="0.99"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="zeta_mass" valueReference="44" description="Mass-proportional damping ratio of the first fixed-top mode (damping_model 2 and 3)" causality="parameter" variability="fixed">
      <Real unit="1" start="0.01" min="0.0" max="0.99"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="mu_wall" valueReference="45" description="Sliding friction coefficient of the string on the borehole wall" causality="parameter" variability="fixed">
      <Real unit="1" start="0.25" min="0.0" max="10.0"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="mu_wall_s" valueReference="46" description="Static friction coefficient of the string on the borehole wall (&gt;= mu_wall)" causality="parameter" variability="fixed">
      <Real unit="1" start="0.3" min="0.0" max="10.0"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="w_side" valueReference="47" description="Side force of the string on the wall per length (0: vertical, no wall contact)" causality="parameter" variability="fixed">
      <Real unit="N/m" start="0.0" min="0.0" max="1000000.0"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="c_off" valueReference="48" description="Viscous off-bottom torque of the whole string per unit speed" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="0.0" min="0.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
