<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="DrillStringPlant" instantiationToken="{f464c5b7-acc9-2159-6c05-2c3680a9aa60}" description="Distributed (lumped-chain) drill string with top drive, torque and braking-power limits, and stick-slip bit friction" version="0.1.0" generationTool="drillstring 0.1.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="DrillStringPlant" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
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
    <Float64 name="time" valueReference="49" description="Simulation time" causality="independent" variability="continuous"/>
    <Float64 name="m_1R" valueReference="0" description="Motor torque command" causality="input" variability="continuous" unit="N.m" displayUnit="kN.m" start="0.0" min="-10000000.0" max="10000000.0"/>
    <Float64 name="WoB" valueReference="1" description="Weight on bit" causality="input" variability="continuous" unit="t" start="0.0" min="0.0" max="500.0"/>
    <Float64 name="omega_1" valueReference="2" description="Motor (top-drive) speed" causality="output" variability="continuous" initial="calculated" unit="rad/s" displayUnit="rpm"/>
    <Float64 name="omega_2" valueReference="3" description="Bit (tool) speed" causality="output" variability="continuous" initial="calculated" unit="rad/s" displayUnit="rpm"/>
    <Float64 name="m" valueReference="4" description="String torque at the top" causality="output" variability="continuous" initial="calculated" unit="N.m" displayUnit="kN.m"/>
    <Float64 name="m_1" valueReference="5" description="Motor torque the drive reports, after torque and braking-power limits (shaft torque k_T m_1)" causality="output" variability="continuous" initial="calculated" unit="N.m" displayUnit="kN.m"/>
    <Float64 name="m_f2" valueReference="6" description="Bit friction torque" causality="output" variability="continuous" initial="calculated" unit="N.m" displayUnit="kN.m"/>
    <Float64 name="delta_alpha" valueReference="7" description="Total twist theta_1 - theta_2" causality="output" variability="continuous" initial="calculated" unit="rad"/>
    <Float64 name="theta_1" valueReference="8" description="Motor angle" causality="output" variability="continuous" initial="calculated" unit="rad"/>
    <Float64 name="theta_2" valueReference="9" description="Bit angle" causality="output" variability="continuous" initial="calculated" unit="rad"/>
    <Float64 name="P_1" valueReference="10" description="Motor shaft power k_T m_1 omega_1 (negative when braking)" causality="output" variability="continuous" initial="calculated" unit="W"/>
    <Boolean name="bit_stuck" valueReference="11" description="Bit held by static friction" causality="output" variability="discrete" initial="calculated"/>
    <Float64 name="Omega_01" valueReference="12" description="Motor-side natural frequency (bit fixed)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="rad/s" displayUnit="rpm"/>
    <Float64 name="Omega_02" valueReference="13" description="Tool-side natural frequency (top fixed)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="rad/s" displayUnit="rpm"/>
    <Float64 name="Omega_0" valueReference="14" description="Free-free natural frequency" causality="calculatedParameter" variability="fixed" initial="calculated" unit="rad/s" displayUnit="rpm"/>
    <Float64 name="l_dp" valueReference="15" description="Drill-pipe length" causality="parameter" variability="fixed" unit="m" start="3000.0" min="0.0" max="20000.0"/>
    <Float64 name="d_o_dp" valueReference="16" description="Drill-pipe outer diameter" causality="parameter" variability="fixed" unit="m" start="0.127" min="0.001" max="2.0"/>
    <Float64 name="d_i_dp" valueReference="17" description="Drill-pipe inner diameter" causality="parameter" variability="fixed" unit="m" start="0.1086" min="0.0" max="2.0"/>
    <Float64 name="l_hw" valueReference="18" description="HWDP length" causality="parameter" variability="fixed" unit="m" start="150.0" min="0.0" max="20000.0"/>
    <Float64 name="d_o_hw" valueReference="19" description="HWDP outer diameter" causality="parameter" variability="fixed" unit="m" start="0.127" min="0.001" max="2.0"/>
    <Float64 name="d_i_hw" valueReference="20" description="HWDP inner diameter" causality="parameter" variability="fixed" unit="m" start="0.0762" min="0.0" max="2.0"/>
    <Float64 name="l_c" valueReference="21" description="Drill-collar length" causality="parameter" variability="fixed" unit="m" start="150.0" min="0.0" max="20000.0"/>
    <Float64 name="d_o_c" valueReference="22" description="Drill-collar outer diameter" causality="parameter" variability="fixed" unit="m" start="0.2032" min="0.001" max="2.0"/>
    <Float64 name="d_i_c" valueReference="23" description="Drill-collar inner diameter" causality="parameter" variability="fixed" unit="m" start="0.0714" min="0.0" max="2.0"/>
    <Float64 name="J_tool" valueReference="24" description="Tool (bit + BHA lumped) inertia" causality="parameter" variability="fixed" unit="kg.m2" start="50.0" min="1e-6"/>
    <Float64 name="G" valueReference="25" description="Shear modulus of the string" causality="parameter" variability="fixed" unit="Pa" start="79300000000.0" min="1000000.0"/>
    <Float64 name="rho" valueReference="26" description="Density of the string" causality="parameter" variability="fixed" unit="kg/m3" start="7850.0" min="1.0"/>
    <Float64 name="J_1" valueReference="27" description="Top-drive inertia (drill-string side)" causality="parameter" variability="fixed" unit="kg.m2" start="3000.0" min="1e-6"/>
    <Float64 name="T_sigma" valueReference="28" description="Torque-loop lag time constant" causality="parameter" variability="fixed" unit="s" start="0.01" min="0.0" max="10.0"/>
    <Float64 name="M_max_drive" valueReference="29" description="Drive torque limit" causality="parameter" variability="fixed" unit="N.m" start="50000.0" min="0.001"/>
    <Float64 name="P_brake" valueReference="30" description="Converter braking-power limit" causality="parameter" variability="fixed" unit="W" start="150000.0" min="0.001"/>
    <Float64 name="k_T" valueReference="31" description="Torque-constant ratio: shaft torque over the commanded and reported torque m_1" causality="parameter" variability="fixed" unit="1" start="1.0" min="0.1" max="10.0"/>
    <Int32 name="n_dp" valueReference="32" description="Number of drill-pipe elements" causality="parameter" variability="fixed" start="40" min="1" max="2000"/>
    <Int32 name="n_hw" valueReference="33" description="Number of HWDP elements" causality="parameter" variability="fixed" start="4" min="1" max="2000"/>
    <Int32 name="n_c" valueReference="34" description="Number of drill-collar elements" causality="parameter" variability="fixed" start="4" min="1" max="2000"/>
    <Float64 name="zeta_s" valueReference="35" description="Stiffness-proportional damping ratio of the first fixed-top mode (damping_model 0 and 3)" causality="parameter" variability="fixed" unit="1" start="0.01" min="0.0" max="0.99"/>
    <Float64 name="h_max" valueReference="36" description="Upper bound of the fixed internal integration step" causality="parameter" variability="fixed" unit="s" start="0.001" min="1e-6" max="0.1"/>
    <Float64 name="mu_s" valueReference="37" description="Static friction coefficient" causality="parameter" variability="fixed" unit="1" start="0.8" min="0.0" max="10.0"/>
    <Float64 name="mu_c" valueReference="38" description="Coulomb friction coefficient" causality="parameter" variability="fixed" unit="1" start="0.5" min="0.0" max="10.0"/>
    <Float64 name="r_bit" valueReference="39" description="Effective bit radius" causality="parameter" variability="fixed" unit="m" start="0.108" min="0.0001" max="10.0"/>
    <Float64 name="omega_str" valueReference="40" description="Stribeck velocity" causality="parameter" variability="fixed" unit="rad/s" start="1.1" min="1e-6"/>
    <Float64 name="omega_init" valueReference="41" description="Initial speed of the whole string" causality="parameter" variability="fixed" unit="rad/s" start="0.0" min="-100.0" max="100.0"/>
    <Int32 name="damping_model" valueReference="42" description="Damping model: 0 stiffness-proportional (zeta_s), 1 constant modal (zeta_modal), 2 mass-proportional drag (zeta_mass), 3 Rayleigh (zeta_s + zeta_mass)" causality="parameter" variability="fixed" start="0" min="0" max="3"/>
    <Float64 name="zeta_modal" valueReference="43" description="Damping ratio of every flexible free-free mode (damping_model 1)" causality="parameter" variability="fixed" unit="1" start="0.01" min="0.0" max="0.99"/>
    <Float64 name="zeta_mass" valueReference="44" description="Mass-proportional damping ratio of the first fixed-top mode (damping_model 2 and 3)" causality="parameter" variability="fixed" unit="1" start="0.01" min="0.0" max="0.99"/>
    <Float64 name="mu_wall" valueReference="45" description="Sliding friction coefficient of the string on the borehole wall" causality="parameter" variability="fixed" unit="1" start="0.25" min="0.0" max="10.0"/>
    <Float64 name="mu_wall_s" valueReference="46" description="Static friction coefficient of the string on the borehole wall (&gt;= mu_wall)" causality="parameter" variability="fixed" unit="1" start="0.3" min="0.0" max="10.0"/>
    <Float64 name="w_side" valueReference="47" description="Side force of the string on the wall per length (0: vertical, no wall contact)" causality="parameter" variability="fixed" unit="N/m" start="0.0" min="0.0" max="1000000.0"/>
    <Float64 name="c_off" valueReference="48" description="Viscous off-bottom torque of the whole string per unit speed" causality="parameter" variability="fixed" unit="N.m.s/rad" start="0.0" min="0.0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="3" dependencies=""/>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="5" dependencies=""/>
    <Output valueReference="6" dependencies=""/>
    <Output valueReference="7" dependencies=""/>
    <Output valueReference="8" dependencies=""/>
    <Output valueReference="9" dependencies=""/>
    <Output valueReference="10" dependencies=""/>
    <Output valueReference="11" dependencies=""/>
    <InitialUnknown valueReference="2"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="6"/>
    <InitialUnknown valueReference="7"/>
    <InitialUnknown valueReference="8"/>
    <InitialUnknown valueReference="9"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="14"/>
  </ModelStructure>
</fmiModelDescription>
