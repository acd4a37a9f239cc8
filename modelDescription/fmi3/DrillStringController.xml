<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="DrillStringController" instantiationToken="{e344f023-81b2-0fe8-b70d-02437a8bee43}" description="Drill-string active damping: PI speed controller with estimator-based drill-string torque feedback, damping-optimum tuning, back-spin prevention and auto-tuning" version="0.1.0" generationTool="drillstring 0.1.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="DrillStringController" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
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
    <Float64 name="time" valueReference="87" description="Simulation time" causality="independent" variability="continuous"/>
    <Float64 name="omega_R_op" valueReference="0" description="Operator&apos;s speed reference" causality="input" variability="continuous" unit="rad/s" displayUnit="rpm" start="0.0" min="-100.0" max="100.0"/>
    <Float64 name="omega_1" valueReference="1" description="Measured motor speed" causality="input" variability="continuous" unit="rad/s" displayUnit="rpm" start="0.0" min="-1000.0" max="1000.0"/>
    <Float64 name="m_1" valueReference="2" description="Measured motor torque (used if use_measured_torque)" causality="input" variability="continuous" unit="N.m" displayUnit="kN.m" start="0.0" min="-10000000.0" max="10000000.0"/>
    <Float64 name="M_max_op" valueReference="3" description="Operator&apos;s torque limit" causality="input" variability="continuous" unit="N.m" displayUnit="kN.m" start="50000.0" min="0.0" max="10000000.0"/>
    <Boolean name="autotune" valueReference="4" description="Rising edge starts auto-tuning" causality="input" variability="discrete" start="false"/>
    <Boolean name="bit_on_bottom" valueReference="5" description="Driller&apos;s indication: bit on bottom" causality="input" variability="discrete" start="false"/>
    <Float64 name="m_1R" valueReference="6" description="Motor torque command" causality="output" variability="discrete" initial="calculated" unit="N.m" displayUnit="kN.m"/>
    <Float64 name="m_hat" valueReference="7" description="Estimated drill-string torque" causality="output" variability="discrete" initial="calculated" unit="N.m" displayUnit="kN.m"/>
    <Float64 name="omega_R" valueReference="8" description="Speed reference in use (after back-spin logic)" causality="output" variability="discrete" initial="calculated" unit="rad/s" displayUnit="rpm"/>
    <Float64 name="M_max" valueReference="9" description="Torque limit in use" causality="output" variability="discrete" initial="calculated" unit="N.m" displayUnit="kN.m"/>
    <Float64 name="Omega_01_hat" valueReference="10" description="Motor-side natural frequency in use" causality="output" variability="discrete" initial="calculated" unit="rad/s" displayUnit="rpm"/>
    <Float64 name="Omega_02_hat" valueReference="11" description="Tool-side natural frequency in use" causality="output" variability="discrete" initial="calculated" unit="rad/s" displayUnit="rpm"/>
    <Float64 name="J_2_hat" valueReference="12" description="Tool-side inertia in use" causality="output" variability="discrete" initial="calculated" unit="kg.m2"/>
    <Float64 name="c_hat" valueReference="13" description="String stiffness in use" causality="output" variability="discrete" initial="calculated" unit="N.m/rad"/>
    <Float64 name="K_R" valueReference="14" description="Speed-controller proportional gain" causality="output" variability="discrete" initial="calculated" unit="N.m.s/rad"/>
    <Float64 name="T_I" valueReference="15" description="Speed-controller integral time" causality="output" variability="discrete" initial="calculated" unit="s"/>
    <Float64 name="K_m" valueReference="16" description="Torque-feedback gain" causality="output" variability="discrete" initial="calculated" unit="1"/>
    <Float64 name="K_1e" valueReference="17" description="Estimator speed gain" causality="output" variability="discrete" initial="calculated" unit="1/s"/>
    <Float64 name="K_2e" valueReference="18" description="Estimator torque gain" causality="output" variability="discrete" initial="calculated" unit="N.m/rad"/>
    <Float64 name="K_3e" valueReference="19" description="Estimator torque-derivative gain" causality="output" variability="discrete" initial="calculated" unit="N.m/(rad.s)"/>
    <Int32 name="backspin_state" valueReference="20" description="0 normal, 1 torque-saturated/holding, 2 controlled release, 3 returning" causality="output" variability="discrete" initial="calculated" min="0" max="3"/>
    <Int32 name="autotune_state" valueReference="21" description="0 idle, 1 identifying Omega_02, 2 waiting for bit on bottom, 3 identifying Omega_01, 4 done, 5 waiting for bit off bottom, 6 identifying J_1 (start rotation), -1 failed" causality="output" variability="discrete" initial="calculated" min="-1" max="6"/>
    <Float64 name="J_1_hat" valueReference="22" description="Top-drive inertia in use (identified, less the bias; fallback fraction of it while the watchdog holds the fallback)" causality="output" variability="discrete" initial="calculated" unit="kg.m2"/>
    <Float64 name="J_1_id" valueReference="23" description="Last accepted identification of J_1 / k_T (0 before the first)" causality="output" variability="discrete" initial="calculated" unit="kg.m2"/>
    <Float64 name="T_sigma_hat" valueReference="24" description="Torque-lag time constant in use (identified from the reported torque m_1 on a start, or the parameter T_sigma)" causality="output" variability="discrete" initial="calculated" unit="s"/>
    <Int32 name="J_1_ident" valueReference="25" description="Last J_1 identification: 0 none, 1 accepted, 2 running, -1 bit on bottom, -2 string ringing, -3 window too short, -4 impedance off, -5 residual, -6 interrupted, -7 saturated, -8 implausible" causality="output" variability="discrete" initial="calculated" min="-8" max="2"/>
    <Int32 name="watchdog_state" valueReference="26" description="0 full design, 1 fallback tuning for fallback_ratio J_1 (chattering command detected), 2 soft-speed PI (the fallback chattered too)" causality="output" variability="discrete" initial="calculated" min="0" max="2"/>
    <Float64 name="J_2" valueReference="27" description="Design tool-side inertia" causality="calculatedParameter" variability="fixed" initial="calculated" unit="kg.m2"/>
    <Float64 name="c" valueReference="28" description="Design string stiffness" causality="calculatedParameter" variability="fixed" initial="calculated" unit="N.m/rad"/>
    <Float64 name="T" valueReference="29" description="Controller sample time" causality="parameter" variability="fixed" unit="s" start="0.005" min="0.0001" max="0.1"/>
    <Float64 name="l_dp" valueReference="30" description="Drill-pipe length" causality="parameter" variability="fixed" unit="m" start="3000.0" min="0.0" max="20000.0"/>
    <Float64 name="d_o_dp" valueReference="31" description="Drill-pipe outer diameter" causality="parameter" variability="fixed" unit="m" start="0.127" min="0.001" max="2.0"/>
    <Float64 name="d_i_dp" valueReference="32" description="Drill-pipe inner diameter" causality="parameter" variability="fixed" unit="m" start="0.1086" min="0.0" max="2.0"/>
    <Float64 name="l_hw" valueReference="33" description="HWDP length" causality="parameter" variability="fixed" unit="m" start="150.0" min="0.0" max="20000.0"/>
    <Float64 name="d_o_hw" valueReference="34" description="HWDP outer diameter" causality="parameter" variability="fixed" unit="m" start="0.127" min="0.001" max="2.0"/>
    <Float64 name="d_i_hw" valueReference="35" description="HWDP inner diameter" causality="parameter" variability="fixed" unit="m" start="0.0762" min="0.0" max="2.0"/>
    <Float64 name="l_c" valueReference="36" description="Drill-collar length" causality="parameter" variability="fixed" unit="m" start="150.0" min="0.0" max="20000.0"/>
    <Float64 name="d_o_c" valueReference="37" description="Drill-collar outer diameter" causality="parameter" variability="fixed" unit="m" start="0.2032" min="0.001" max="2.0"/>
    <Float64 name="d_i_c" valueReference="38" description="Drill-collar inner diameter" causality="parameter" variability="fixed" unit="m" start="0.0714" min="0.0" max="2.0"/>
    <Float64 name="J_tool" valueReference="39" description="Tool (bit + BHA lumped) inertia" causality="parameter" variability="fixed" unit="kg.m2" start="50.0" min="1e-6"/>
    <Float64 name="G" valueReference="40" description="Shear modulus of the string" causality="parameter" variability="fixed" unit="Pa" start="79300000000.0" min="1000000.0"/>
    <Float64 name="rho" valueReference="41" description="Density of the string" causality="parameter" variability="fixed" unit="kg/m3" start="7850.0" min="1.0"/>
    <Float64 name="J_1" valueReference="42" description="Top-drive inertia (drill-string side)" causality="parameter" variability="fixed" unit="kg.m2" start="3000.0" min="1e-6"/>
    <Float64 name="T_sigma" valueReference="43" description="Torque-loop lag time constant" causality="parameter" variability="fixed" unit="s" start="0.01" min="0.0" max="10.0"/>
    <Float64 name="J_2_override" valueReference="44" description="Design J_2 if &gt; 0 (0: computed from the geometry)" causality="parameter" variability="fixed" unit="kg.m2" start="0.0" min="0.0"/>
    <Float64 name="c_override" valueReference="45" description="Design c if &gt; 0 (0: computed from the geometry)" causality="parameter" variability="fixed" unit="N.m/rad" start="0.0" min="0.0"/>
    <Float64 name="D_2" valueReference="46" description="Damping-optimum ratio D_2 of the speed loop" causality="parameter" variability="fixed" unit="1" start="0.5" min="0.05" max="2.0"/>
    <Float64 name="D_3" valueReference="47" description="Damping-optimum ratio D_3 of the speed loop" causality="parameter" variability="fixed" unit="1" start="0.5" min="0.05" max="2.0"/>
    <Float64 name="D_4" valueReference="48" description="Damping-optimum ratio D_4 of the speed loop" causality="parameter" variability="fixed" unit="1" start="0.5" min="0.05" max="2.0"/>
    <Float64 name="D_2o" valueReference="49" description="Damping-optimum ratio D_2 of the estimator" causality="parameter" variability="fixed" unit="1" start="0.5" min="0.05" max="2.0"/>
    <Float64 name="D_3o" valueReference="50" description="Damping-optimum ratio D_3 of the estimator" causality="parameter" variability="fixed" unit="1" start="0.5" min="0.05" max="2.0"/>
    <Float64 name="r_EM" valueReference="51" description="Estimator-to-drive frequency ratio" causality="parameter" variability="fixed" unit="1" start="8.0" min="0.5" max="100.0"/>
    <Int32 name="mode" valueReference="52" description="0 stiff PI (published), 1 PI + torque feedback, 2 SoftTorque (published), 3 ZTorque (published), 4 stiff PI (damping optimum), 5 soft speed (K_R = Z)" causality="parameter" variability="fixed" start="1" min="0" max="5"/>
    <Float64 name="M_res" valueReference="53" description="Safe torque reserve kept for holding the string" causality="parameter" variability="fixed" unit="N.m" start="5000.0" min="0.0" max="10000000.0"/>
    <Float64 name="P_brake_ctrl" valueReference="54" description="Braking power the controller may use: reverse-speed bound and braking-torque limit" causality="parameter" variability="fixed" unit="W" start="120000.0" min="0.001"/>
    <Boolean name="backspin_prevention" valueReference="55" description="Back-spin prevention on" causality="parameter" variability="fixed" start="true"/>
    <Boolean name="use_measured_torque" valueReference="56" description="Estimator uses the measured m_1 instead of the modelled command" causality="parameter" variability="fixed" start="false"/>
    <Boolean name="identify_J_1" valueReference="57" description="Identify J_1 / k_T at each start of rotation from rest with the bit off bottom" causality="parameter" variability="fixed" start="true"/>
    <Float64 name="identify_accel_fraction" valueReference="58" description="Inertia torque of the identification ramp over the torque limit" causality="parameter" variability="fixed" unit="1" start="0.4" min="0.01" max="1.0"/>
    <Float64 name="identify_bias" valueReference="59" description="The inertia put in use is (1 - identify_bias) times the identified one" causality="parameter" variability="fixed" unit="1" start="0.015" min="0.0" max="0.5"/>
    <Float64 name="identify_Z_tolerance" valueReference="60" description="Accepted relative deviation of the identified string impedance from the geometry&apos;s" causality="parameter" variability="fixed" unit="1" start="0.25" min="0.01" max="1.0"/>
    <Float64 name="identify_max_residual" valueReference="61" description="Accepted identification fit residual over the peak torque" causality="parameter" variability="fixed" unit="1" start="0.03" min="0.001" max="1.0"/>
    <Boolean name="watchdog" valueReference="62" description="Loop-health watchdog: a chattering command switches to the fallback tuning" causality="parameter" variability="fixed" start="true"/>
    <Float64 name="fallback_ratio" valueReference="63" description="The fallback tuning assumes fallback_ratio times the inertia in use" causality="parameter" variability="fixed" unit="1" start="0.76" min="0.3" max="1.0"/>
    <Float64 name="autotune_delta_omega_a" valueReference="64" description="Auto-tune: speed step of experiment (a)" causality="parameter" variability="fixed" unit="rad/s" start="0.5" min="0.001" max="10.0"/>
    <Float64 name="autotune_delta_omega_b" valueReference="65" description="Auto-tune: motor speed swing of the torque pulse of experiment (b)" causality="parameter" variability="fixed" unit="rad/s" start="0.1" min="0.001" max="10.0"/>
    <Float64 name="autotune_omega_stop" valueReference="66" description="Auto-tune: speeds below this count as rotation stopped" causality="parameter" variability="fixed" unit="rad/s" start="0.05" min="0.0001" max="10.0"/>
    <Float64 name="autotune_min_periods" valueReference="67" description="Auto-tune: periods of the identified mode the estimator must have seen" causality="parameter" variability="fixed" unit="1" start="3.0" min="0.5" max="100.0"/>
    <Float64 name="autotune_timeout_periods" valueReference="68" description="Auto-tune: experiment timeout in expected periods" causality="parameter" variability="fixed" unit="1" start="30.0" min="1.0" max="1000.0"/>
    <Float64 name="autotune_settle_periods" valueReference="69" description="Auto-tune: expected periods a waiting condition must hold" causality="parameter" variability="fixed" unit="1" start="0.5" min="0.0" max="100.0"/>
    <Float64 name="autotune_wait_timeout" valueReference="70" description="Auto-tune: longest wait for the driller" causality="parameter" variability="fixed" unit="s" start="900.0" min="1.0" max="1000000.0"/>
    <Float64 name="autotune_freq_range" valueReference="71" description="Auto-tune: accepted ratio of identified to expected frequency" causality="parameter" variability="fixed" unit="1" start="3.5" min="1.01" max="100.0"/>
    <Float64 name="autotune_max_zeta" valueReference="72" description="Auto-tune: largest accepted damping ratio of an identified mode" causality="parameter" variability="fixed" unit="1" start="0.2" min="0.001" max="1.0"/>
    <Float64 name="autotune_max_hold_ratio" valueReference="73" description="Auto-tune: held-bit test of (b), |mean omega_1| over rms" causality="parameter" variability="fixed" unit="1" start="0.5" min="0.001" max="10.0"/>
    <Float64 name="autotune_abort_speed_factor" valueReference="74" description="Auto-tune: motor speed aborting (b), in units of autotune_delta_omega_b" causality="parameter" variability="fixed" unit="1" start="10.0" min="1.0" max="1000.0"/>
    <Boolean name="stuck_bit_hold" valueReference="75" description="Stuck-bit hold: with the bit stuck on bottom the stiff speed PI winds the string at the reference (mode 1)" causality="parameter" variability="fixed" start="true"/>
    <Int32 name="bit_stuck" valueReference="76" description="1 while the stuck-bit hold is on (bit speed estimate below 0.35 of the reference until it exceeds the reference), else 0" causality="output" variability="discrete" initial="calculated" min="0" max="1"/>
    <Boolean name="command_delayed" valueReference="77" description="The master passes m_1R to the drive one communication step late (Jacobi: both FMUs step from the values exchanged at the step&apos;s start); the estimator and the tuning then contain that delay. A start from rest with m_1 connected identifies it" causality="parameter" variability="fixed" start="false"/>
    <Int32 name="command_delay" valueReference="78" description="1 while the estimator and the tuning assume the drive gets each command one sample late (command_delayed, or identified from m_1 on a start; communication steps of T up to the longest sample time, 0.1 s), else 0" causality="output" variability="discrete" initial="calculated" min="0" max="1"/>
    <Float64 name="WoB" valueReference="79" description="Measured weight on bit (the driller&apos;s hook-load reading; used with bit_on_bottom)" causality="input" variability="continuous" unit="t" start="0.0" min="0.0" max="500.0"/>
    <Boolean name="WoB_feedforward" valueReference="80" description="Weight-on-bit feedforward: the bit torque a change of WoB brings goes into PI_m&apos;s integral part at once (mode 1)" causality="parameter" variability="fixed" start="true"/>
    <Float64 name="k_WoB" valueReference="81" description="Bit torque per tonne of WoB at the start (0: unknown until identified while drilling steadily)" causality="parameter" variability="fixed" unit="N.m/t" start="0.0" min="0.0" max="100000.0"/>
    <Float64 name="k_WoB_hat" valueReference="82" description="Bit torque per tonne of WoB in use by the feedforward (identified while drilling steadily, or k_WoB)" causality="output" variability="discrete" initial="calculated" unit="N.m/t"/>
    <Boolean name="breakaway_schedule" valueReference="83" description="Breakaway schedule: when the stuck-bit hold releases, the stiff speed PI brakes, then holds a plateau scaled by the released twist, then hands back to PI_m (mode 1; needs WoB and a known k_WoB)" causality="parameter" variability="fixed" start="true"/>
    <Int32 name="breakaway" valueReference="84" description="1 while the breakaway schedule runs (from the stuck-bit hold&apos;s release until PI_m takes over), else 0" causality="output" variability="discrete" initial="calculated" min="0" max="1"/>
    <Int32 name="on_bottom" valueReference="85" description="0 off bottom, else on bottom as the controller takes it, by: 1 bit_on_bottom (wired: seen true once), 2 the WoB reading (wired: seen at 1 t once; on from 1 t, off below 0.5 t), 3 the torque signature (string torque 3 % of M_max_op above the off-bottom torque learned at the reference, off below 1.5 %)" causality="output" variability="discrete" initial="calculated" min="0" max="3"/>
    <Float64 name="identify_speed" valueReference="86" description="Least speed the identification window ramps to: a start whose reference is lower when the motor leaves rest (a ramp, a staircase) is taken to it, then joins the operator&apos;s reference" causality="parameter" variability="fixed" unit="rad/s" start="4.0" min="0.1" max="100.0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="6" dependencies=""/>
    <Output valueReference="7" dependencies=""/>
    <Output valueReference="8" dependencies=""/>
    <Output valueReference="9" dependencies=""/>
    <Output valueReference="10" dependencies=""/>
    <Output valueReference="11" dependencies=""/>
    <Output valueReference="12" dependencies=""/>
    <Output valueReference="13" dependencies=""/>
    <Output valueReference="14" dependencies=""/>
    <Output valueReference="15" dependencies=""/>
    <Output valueReference="16" dependencies=""/>
    <Output valueReference="17" dependencies=""/>
    <Output valueReference="18" dependencies=""/>
    <Output valueReference="19" dependencies=""/>
    <Output valueReference="20" dependencies=""/>
    <Output valueReference="21" dependencies=""/>
    <Output valueReference="22" dependencies=""/>
    <Output valueReference="23" dependencies=""/>
    <Output valueReference="24" dependencies=""/>
    <Output valueReference="25" dependencies=""/>
    <Output valueReference="26" dependencies=""/>
    <Output valueReference="76" dependencies=""/>
    <Output valueReference="78" dependencies=""/>
    <Output valueReference="82" dependencies=""/>
    <Output valueReference="84" dependencies=""/>
    <Output valueReference="85" dependencies=""/>
    <InitialUnknown valueReference="6"/>
    <InitialUnknown valueReference="7"/>
    <InitialUnknown valueReference="8"/>
    <InitialUnknown valueReference="9"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="14"/>
    <InitialUnknown valueReference="15"/>
    <InitialUnknown valueReference="16"/>
    <InitialUnknown valueReference="17"/>
    <InitialUnknown valueReference="18"/>
    <InitialUnknown valueReference="19"/>
    <InitialUnknown valueReference="20"/>
    <InitialUnknown valueReference="21"/>
    <InitialUnknown valueReference="22"/>
    <InitialUnknown valueReference="23"/>
    <InitialUnknown valueReference="24"/>
    <InitialUnknown valueReference="25"/>
    <InitialUnknown valueReference="26"/>
    <InitialUnknown valueReference="27"/>
    <InitialUnknown valueReference="28"/>
    <InitialUnknown valueReference="76"/>
    <InitialUnknown valueReference="78"/>
    <InitialUnknown valueReference="82"/>
    <InitialUnknown valueReference="84"/>
    <InitialUnknown valueReference="85"/>
  </ModelStructure>
</fmiModelDescription>
