<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="esaa_plant" guid="{3f146e53-2faa-edaa-591e-8c19a9d0c754}" description="Array of 10 electromagnetic soft actuators: mass-spring-damper chain with thermal dynamics and seeded noise (cm, cN, s)" author="esaa" version="0.1.0" generationTool="esaa-plant-fmu 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="esaa_plant" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="cm"><BaseUnit m="1" factor="0.01"/></Unit>
    <Unit name="cm/s"><BaseUnit m="1" s="-1" factor="0.01"/></Unit>
    <Unit name="cm2"><BaseUnit m="2" factor="0.0001"/></Unit>
    <Unit name="cN"><BaseUnit kg="1" m="1" s="-2" factor="0.01"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Calls refused with fmi2Error or fmi2Fatal, with the reason"/>
    <Category name="logStatusWarning" description="Calls answered with fmi2Warning"/>
    <Category name="logCalls" description="Every fmi2SetupExperiment and fmi2DoStep call (verbose; enable it with fmi2SetDebugLogging)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="30.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="k1" valueReference="1" description="External link stiffness (between actuators, and actuator 1 to the wall)" causality="parameter" variability="fixed" initial="exact"><Real start="4.0" unit="N/m"/></ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="k2" valueReference="2" description="Internal link stiffness (the two masses of one actuator)" causality="parameter" variability="fixed" initial="exact"><Real start="0.343" unit="N/m"/></ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="c1" valueReference="3" description="External link damping" causality="parameter" variability="fixed" initial="exact"><Real start="0.318" unit="N.s/m"/></ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="c2" valueReference="4" description="Internal link damping" causality="parameter" variability="fixed" initial="exact"><Real start="0.053" unit="N.s/m"/></ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="m" valueReference="5" description="Mass of one coil" causality="parameter" variability="fixed" initial="exact"><Real start="0.00294" unit="kg"/></ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="alpha" valueReference="6" description="Parallel strands, rigidly linked (scales m, k and c)" causality="parameter" variability="fixed" initial="exact"><Real start="1.0"/></ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="V" valueReference="7" description="Continuous process-noise intensity on every state" causality="parameter" variability="fixed" initial="exact"><Real start="0.002"/></ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="W" valueReference="8" description="Measurement-noise variance of each sample of y" causality="parameter" variability="fixed" initial="exact"><Real start="0.01" unit="cm2"/></ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="noise_step" valueReference="9" description="Sample time of the band-limited process noise and of the measurement noise" causality="parameter" variability="fixed" initial="exact"><Real start="0.001" unit="s"/></ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="a" valueReference="10" description="Thermal decay rate of dT/dt = -a (T - T_amb) + b u^2" causality="parameter" variability="fixed" initial="exact"><Real start="0.1" unit="1/s"/></ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="b" valueReference="11" description="Heating gain per cN^2 of force" causality="parameter" variability="fixed" initial="exact"><Real start="1.0"/></ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="T_amb" valueReference="12" description="Ambient temperature (temperatures are rises above it unless calibrated)" causality="parameter" variability="fixed" initial="exact"><Real start="0.0"/></ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="u_max" valueReference="13" description="Force limit |u_i| &lt;= u_max; 0 means no limit" causality="parameter" variability="fixed" initial="exact"><Real start="0.0" unit="cN"/></ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="seed" valueReference="20" description="Seed of the noise generator (&gt;= 0): same seed, same noise" causality="parameter" variability="fixed" initial="exact"><Integer start="1"/></ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="noise" valueReference="30" description="Process and measurement noise on (false gives a deterministic plant)" causality="parameter" variability="fixed" initial="exact"><Boolean start="true"/></ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="actuators" valueReference="21" description="Number of actuators n, fixed when the FMU is generated" causality="local" variability="constant" initial="exact"><Integer start="10"/></ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="y" valueReference="40" description="Measured end displacement (contraction), with measurement noise" causality="output" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="y_true" valueReference="41" description="True end displacement x[2n]" causality="output" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="T[1]" valueReference="2001" description="Temperature of actuator 1" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="T[2]" valueReference="2002" description="Temperature of actuator 2" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="T[3]" valueReference="2003" description="Temperature of actuator 3" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="T[4]" valueReference="2004" description="Temperature of actuator 4" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="T[5]" valueReference="2005" description="Temperature of actuator 5" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="T[6]" valueReference="2006" description="Temperature of actuator 6" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="T[7]" valueReference="2007" description="Temperature of actuator 7" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="T[8]" valueReference="2008" description="Temperature of actuator 8" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="T[9]" valueReference="2009" description="Temperature of actuator 9" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="T[10]" valueReference="2010" description="Temperature of actuator 10" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="u[1]" valueReference="1001" description="Force of actuator 1; &gt; 0 contracts it" causality="input" variability="continuous"><Real start="0.0" unit="cN"/></ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="u[2]" valueReference="1002" description="Force of actuator 2; &gt; 0 contracts it" causality="input" variability="continuous"><Real start="0.0" unit="cN"/></ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="u[3]" valueReference="1003" description="Force of actuator 3; &gt; 0 contracts it" causality="input" variability="continuous"><Real start="0.0" unit="cN"/></ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="u[4]" valueReference="1004" description="Force of actuator 4; &gt; 0 contracts it" causality="input" variability="continuous"><Real start="0.0" unit="cN"/></ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="u[5]" valueReference="1005" description="Force of actuator 5; &gt; 0 contracts it" causality="input" variability="continuous"><Real start="0.0" unit="cN"/></ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="u[6]" valueReference="1006" description="Force of actuator 6; &gt; 0 contracts it" causality="input" variability="continuous"><Real start="0.0" unit="cN"/></ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="u[7]" valueReference="1007" description="Force of actuator 7; &gt; 0 contracts it" causality="input" variability="continuous"><Real start="0.0" unit="cN"/></ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="u[8]" valueReference="1008" description="Force of actuator 8; &gt; 0 contracts it" causality="input" variability="continuous"><Real start="0.0" unit="cN"/></ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="u[9]" valueReference="1009" description="Force of actuator 9; &gt; 0 contracts it" causality="input" variability="continuous"><Real start="0.0" unit="cN"/></ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="u[10]" valueReference="1010" description="Force of actuator 10; &gt; 0 contracts it" causality="input" variability="continuous"><Real start="0.0" unit="cN"/></ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="x[1]" valueReference="3001" description="Displacement of mass 1 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="x[2]" valueReference="3002" description="Displacement of mass 2 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="x[3]" valueReference="3003" description="Displacement of mass 3 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="x[4]" valueReference="3004" description="Displacement of mass 4 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="x[5]" valueReference="3005" description="Displacement of mass 5 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="x[6]" valueReference="3006" description="Displacement of mass 6 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="x[7]" valueReference="3007" description="Displacement of mass 7 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="x[8]" valueReference="3008" description="Displacement of mass 8 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="x[9]" valueReference="3009" description="Displacement of mass 9 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="x[10]" valueReference="3010" description="Displacement of mass 10 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="x[11]" valueReference="3011" description="Displacement of mass 11 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="x[12]" valueReference="3012" description="Displacement of mass 12 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="x[13]" valueReference="3013" description="Displacement of mass 13 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="x[14]" valueReference="3014" description="Displacement of mass 14 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="x[15]" valueReference="3015" description="Displacement of mass 15 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="x[16]" valueReference="3016" description="Displacement of mass 16 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable name="x[17]" valueReference="3017" description="Displacement of mass 17 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 56 -->
    <ScalarVariable name="x[18]" valueReference="3018" description="Displacement of mass 18 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 57 -->
    <ScalarVariable name="x[19]" valueReference="3019" description="Displacement of mass 19 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 58 -->
    <ScalarVariable name="x[20]" valueReference="3020" description="Displacement of mass 20 towards the wall" causality="local" variability="continuous" initial="calculated"><Real unit="cm"/></ScalarVariable>
    <!-- index 59 -->
    <ScalarVariable name="v[1]" valueReference="5001" description="Velocity of mass 1" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 60 -->
    <ScalarVariable name="v[2]" valueReference="5002" description="Velocity of mass 2" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 61 -->
    <ScalarVariable name="v[3]" valueReference="5003" description="Velocity of mass 3" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 62 -->
    <ScalarVariable name="v[4]" valueReference="5004" description="Velocity of mass 4" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 63 -->
    <ScalarVariable name="v[5]" valueReference="5005" description="Velocity of mass 5" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 64 -->
    <ScalarVariable name="v[6]" valueReference="5006" description="Velocity of mass 6" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 65 -->
    <ScalarVariable name="v[7]" valueReference="5007" description="Velocity of mass 7" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 66 -->
    <ScalarVariable name="v[8]" valueReference="5008" description="Velocity of mass 8" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 67 -->
    <ScalarVariable name="v[9]" valueReference="5009" description="Velocity of mass 9" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 68 -->
    <ScalarVariable name="v[10]" valueReference="5010" description="Velocity of mass 10" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 69 -->
    <ScalarVariable name="v[11]" valueReference="5011" description="Velocity of mass 11" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 70 -->
    <ScalarVariable name="v[12]" valueReference="5012" description="Velocity of mass 12" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 71 -->
    <ScalarVariable name="v[13]" valueReference="5013" description="Velocity of mass 13" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 72 -->
    <ScalarVariable name="v[14]" valueReference="5014" description="Velocity of mass 14" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 73 -->
    <ScalarVariable name="v[15]" valueReference="5015" description="Velocity of mass 15" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 74 -->
    <ScalarVariable name="v[16]" valueReference="5016" description="Velocity of mass 16" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 75 -->
    <ScalarVariable name="v[17]" valueReference="5017" description="Velocity of mass 17" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 76 -->
    <ScalarVariable name="v[18]" valueReference="5018" description="Velocity of mass 18" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 77 -->
    <ScalarVariable name="v[19]" valueReference="5019" description="Velocity of mass 19" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 78 -->
    <ScalarVariable name="v[20]" valueReference="5020" description="Velocity of mass 20" causality="local" variability="continuous" initial="calculated"><Real unit="cm/s"/></ScalarVariable>
    <!-- index 79 -->
    <ScalarVariable name="saturations" valueReference="22" description="Force samples clipped by u_max since the start" causality="local" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
      <Unknown index="20" dependencies=""/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="27" dependencies=""/>
      <Unknown index="28" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="27"/>
      <Unknown index="28"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
