<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="RoadAdhesionEstimator" guid="{96b2bf08-b5df-9e87-31db-02930dda7750}" description="Segmented tire-road friction (mu) estimator for steer-by-wire cars, shipped as an FMI 2.0 Co-Simulation FMU" version="0.1.0" generationTool="road_adhesion_estimator 0.1.0 (build-fmu)" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="RoadAdhesionEstimator" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
      <DisplayUnit name="km/h" factor="3.6"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="N/rad">
      <BaseUnit kg="1" m="1" s="-2" rad="-1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="N.s/m">
      <BaseUnit kg="1" s="-1"/>
    </Unit>
    <Unit name="rad/m">
      <BaseUnit m="-1" rad="1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="m2/s4">
      <BaseUnit m="2" s="-4"/>
    </Unit>
    <Unit name="rad2/s4">
      <BaseUnit s="-4" rad="2"/>
    </Unit>
    <Unit name="N/s">
      <BaseUnit kg="1" m="1" s="-3"/>
    </Unit>
    <Unit name="m2">
      <BaseUnit m="2"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Lifecycle: instantiation, initialization, parameter changes, FMU state save and restore, reset."/>
    <Category name="logStatusWarning" description="Calls that succeed with fmi2Warning, e.g. communication-point jitter, and warnings about the estimate: the rack table does not fit the car (tableMismatch rose)."/>
    <Category name="logStatusError" description="Calls rejected with fmi2Error, with the reason."/>
    <Category name="logStatusFatal" description="Internal faults (fmi2Fatal); the instance can only be freed."/>
    <Category name="logAll" description="All of the categories above."/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.01"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="frontWheelAngle" valueReference="0" description="Front wheel steering angle delta, positive to the left." causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="vehicleSpeed" valueReference="1" description="Longitudinal vehicle speed v_x." causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" start="0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="longitudinalAcceleration" valueReference="2" description="Longitudinal acceleration a_x at the CG." causality="input" variability="continuous">
      <Real unit="m/s2" start="0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="lateralAcceleration" valueReference="3" description="Lateral acceleration a_y at the CG." causality="input" variability="continuous">
      <Real unit="m/s2" start="0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="yawRate" valueReference="4" description="Yaw rate r." causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s" start="0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="sideslipAngle" valueReference="5" description="Vehicle sideslip angle beta at the CG." causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="wheelSpeedFL" valueReference="6" description="Spin speed of the front-left wheel." causality="input" variability="continuous">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="wheelSpeedFR" valueReference="7" description="Spin speed of the front-right wheel." causality="input" variability="continuous">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="wheelSpeedRL" valueReference="8" description="Spin speed of the rear-left wheel." causality="input" variability="continuous">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="wheelSpeedRR" valueReference="9" description="Spin speed of the rear-right wheel." causality="input" variability="continuous">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="motorAngle" valueReference="10" description="Steer-by-wire motor angle theta_m." causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="rackPosition" valueReference="11" description="Rack position X_r." causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="motorTorque" valueReference="12" description="Steer-by-wire motor torque T_m." causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="mu" valueReference="100" description="Fused tire-road friction coefficient (the estimate to use)." causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="muAukf" valueReference="101" description="Mean of the four AUKF wheel estimates." causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="muFL" valueReference="102" description="AUKF estimate of the front-left wheel." causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="muFR" valueReference="103" description="AUKF estimate of the front-right wheel." causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="muRL" valueReference="104" description="AUKF estimate of the rear-left wheel." causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="muRR" valueReference="105" description="AUKF estimate of the rear-right wheel." causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="muRack" valueReference="106" description="Estimate from the rack-force tables." causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="muStd" valueReference="107" description="1-sigma confidence of mu." causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="rackForce" valueReference="108" description="Rack force F_e from the extended state observer." causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="segment" valueReference="109" description="Which method produced mu: 0 AUKF, 1 blend, 2 rack force." causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="valid" valueReference="110" description="The current excitation supports the estimate; false while it is held." causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="tableMismatch" valueReference="111" description="The rack-force table does not fit the car: where its mu curves coincide, the observed rack force has stayed beyond the table&apos;s error (tableMismatchStat); the rack mu is not valid while it is raised. Clears after the force fits again. Also true for the whole run when the table&apos;s vehicle record differs from the parameters (logged at initialization)." causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="tableMismatchStat" valueReference="112" description="Observed minus table rack force where the table&apos;s mu curves coincide, weighted mean over the last 0.5 s of such driving, in 1-sigma of a consistent table (rackTableForceError and the ESO noise). tableMismatch rises at |value| &gt;= 2 and clears at &lt;= 1, each held 0.2 s; held where there is no such driving." causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="muLowerBound" valueReference="113" description="The grip the car is using now, a lower bound of mu that needs no excitation, table or tire model: the resultant of the tire forces over m*g, from the mean longitudinal and lateral acceleration of the last 50 ms less their noise (accelerationNoise), bias (accelerationBiasLimit) and, while braking, drag and rolling resistance (dragArea). On a level road the road grips at least this much whenever valid is false too; 0 after unusable input." causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="vehicleMass" valueReference="1000" description="Vehicle mass (Table 2)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="1765" min="100" max="100000"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="cgToFrontAxle" valueReference="1001" description="Distance from the CG to the front axle (Table 2)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.2" min="0.1" max="10"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="cgToRearAxle" valueReference="1002" description="Distance from the CG to the rear axle (Table 2)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.4" min="0.1" max="10"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="cgHeight" valueReference="1003" description="CG height (Table 2)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.5" min="0" max="5"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="trackWidth" valueReference="1004" description="Track width, same front and rear (Table 2)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.6" min="0.5" max="5"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="wheelRadius" valueReference="1005" description="Wheel rolling radius (Table 2)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.354" min="0.1" max="2"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="longitudinalStiffness" valueReference="1006" description="Dugoff longitudinal slip stiffness C_x per wheel (Table 2; printed unit N/rad, used per unit slip)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" start="10803737" min="1000" max="1000000000"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="corneringStiffness" valueReference="1007" description="Dugoff cornering stiffness C_y per wheel (Table 2)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/rad" start="105344" min="1000" max="10000000"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="yawInertia" valueReference="1008" description="Yaw moment of inertia; choice: m*a*b, the paper omits it." causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="2965" min="10" max="1000000"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="gravity" valueReference="1009" description="Gravitational acceleration." causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="9.81" min="1" max="20"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="motorInertia" valueReference="1010" description="Motor rotor inertia J_m (Table 1)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="0.00085" min="0.000001" max="1"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="motorDamping" valueReference="1011" description="Motor viscous damping B_m (Table 1)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" start="0.00022" min="0" max="10"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="shaftStiffness" valueReference="1012" description="Drive shaft torsional stiffness K_m (Table 1)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" start="20000" min="1" max="10000000"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="gearboxRatio" valueReference="1013" description="Gearbox reduction ratio G_m (Table 1)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="16.5" min="1" max="1000"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="pinionRadius" valueReference="1014" description="Pinion pitch circle radius r_p (Table 1)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.0078" min="0.0001" max="0.1"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="rackMass" valueReference="1015" description="Rack mass m_r (Table 1)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="2.25" min="0.01" max="100"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="rackDamping" valueReference="1016" description="Rack viscous damping B_r (Table 1)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" start="651" min="0" max="100000"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="rackToWheelRatio" valueReference="1017" description="Kinematic ratio delta = ratio * X_r; choice: 8 rad/m (about +-35 deg over +-75 mm of rack travel)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/m" start="8" min="0.1" max="100"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="filterType" valueReference="1018" description="0: plain UKF, 1: AUKF (adaptive weighting, Sage-Husa noise estimator)." causality="parameter" variability="fixed" initial="exact">
      <Integer start="1" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="muInitial" valueReference="1019" description="Initial mu estimate per wheel; choice: 0.5 (the paper starts at 0)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.5" min="0.05" max="1.2"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="muInitialVariance" valueReference="1020" description="Initial variance of each wheel&apos;s mu (the paper&apos;s P_0 = I)." causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="1" min="0.000001" max="10"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="wheelMuCorrelation" valueReference="1021" description="Correlation between the four wheel mu&apos;s in P0 and Q; choice: 0.99, one road under all wheels (the paper&apos;s P0 = I is 0). Keeps the mean mu observable when H (3 rows, 4 wheels) leaves a wheel-split direction unobserved." causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.99" min="0" max="0.999"/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="wheelSplitTime" valueReference="1022" description="Time constant with which the wheel mu&apos;s revert to their common mean (process model: common random walk plus a mean-reverting split); choice: 0.5 s. A pure random walk integrates any small model error into the left/right split, which 3 measurements barely observe." causality="parameter" variability="tunable" initial="exact">
      <Real unit="s" start="0.5" min="0.01" max="10000"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="processNoiseMu" valueReference="1023" description="Random-walk process noise variance of the common mu per step, the nominal Q (the Sage-Husa Q-hat is 1x..100x of it, in its shape); choice: 1e-6, about 0.03 per second at 1 kHz." causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" start="0.000001" min="0.000000000001" max="1"/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="measNoiseAx" valueReference="1024" description="Measurement noise variance of a_x; choice: 0.05 (0.22 m/s2 1-sigma: IMU noise plus tire-model error)." causality="parameter" variability="tunable" initial="exact">
      <Real unit="m2/s4" start="0.05" min="0.00000001" max="100"/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="measNoiseAy" valueReference="1025" description="Measurement noise variance of a_y; choice: 0.05 (0.22 m/s2 1-sigma: IMU noise plus tire-model error)." causality="parameter" variability="tunable" initial="exact">
      <Real unit="m2/s4" start="0.05" min="0.00000001" max="100"/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="measNoiseYawAcc" valueReference="1026" description="Measurement noise variance of the filtered yaw acceleration; choice: 1.0, its white-noise equivalent: a 0.002 rad/s gyro at 1 kHz gives about 0.1 rad2/s4 through the 20 ms derivative filter, correlated over about 2 tau/dt = 40 samples, which the white-noise filter must see as about 10x larger." causality="parameter" variability="tunable" initial="exact">
      <Real unit="rad2/s4" start="1" min="0.00000001" max="100"/>
    </ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable name="muMin" valueReference="1027" description="Lower clamp of mu." causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.05" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 56 -->
    <ScalarVariable name="muMax" valueReference="1028" description="Upper clamp of mu." causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="1.2" min="0.5" max="2"/>
    </ScalarVariable>
    <!-- index 57 -->
    <ScalarVariable name="utAlpha" valueReference="1029" description="Unscented transform spread alpha." causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="1" min="0.0001" max="1"/>
    </ScalarVariable>
    <!-- index 58 -->
    <ScalarVariable name="utBeta" valueReference="1030" description="Unscented transform prior-knowledge beta." causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="2" min="0" max="10"/>
    </ScalarVariable>
    <!-- index 59 -->
    <ScalarVariable name="utKappa" valueReference="1031" description="Unscented transform secondary scaling kappa." causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0" min="-3" max="10"/>
    </ScalarVariable>
    <!-- index 60 -->
    <ScalarVariable name="divergenceThreshold" valueReference="1032" description="Covariance-matching divergence threshold zeta (&gt; 1) on the innovation ratio y&apos;y/tr(P_yy) averaged over 2*max(yawAccFilterTime, loadTransferFilterTime) = 0.1 s (deviation: the paper tests one sample, which coloured innovations fire). Choice: 3; even if the colour left only 3 independent samples in the window, consistent data exceeds it with probability 2.9 % (chi2_3 &gt; 9)." causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" start="3" min="1" max="100"/>
    </ScalarVariable>
    <!-- index 61 -->
    <ScalarVariable name="innovationDecay" valueReference="1033" description="Decay coefficient b of the running innovation covariance." causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" start="0.95" min="0" max="0.9999"/>
    </ScalarVariable>
    <!-- index 62 -->
    <ScalarVariable name="forgettingFactor" valueReference="1034" description="Sage-Husa forgetting factor c." causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" start="0.98" min="0.5" max="0.9999"/>
    </ScalarVariable>
    <!-- index 63 -->
    <ScalarVariable name="loadTransferFilterTime" valueReference="1035" description="Time constant of the low-pass on a_x, a_y, yaw rate, v_x and wheel speeds at which the wheel loads, slips and H are evaluated; choice: 0.05 s, the body&apos;s roll time scale. Raw signals would put the same noise into H and y, whose correlation biases mu (errors in variables)." causality="parameter" variability="tunable" initial="exact">
      <Real unit="s" start="0.05" min="0.0001" max="1"/>
    </ScalarVariable>
    <!-- index 64 -->
    <ScalarVariable name="slipRatioNoise" valueReference="1036" description="1-sigma of a slip-ratio error common to all wheels that the signals&apos; own noise cannot reveal (speed-sensor scale, rolling-radius error); added to the online estimate of the slip noise (from the raw-minus-low-passed slip ratios). H is the expectation of the Dugoff forces over that slip error (3-point unscented rule) and the force spread enters R. Choice: 5e-5 (0.7 mm/s at 14 m/s); an unneeded floor biases mu high at high utilisation." causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" start="0.00005" min="0" max="0.1"/>
    </ScalarVariable>
    <!-- index 65 -->
    <ScalarVariable name="yawAccFilterTime" valueReference="1037" description="Time constant of the filtered yaw-rate derivative; choice: 0.02 s, noise of a raw difference falls by about 30x at 1 kHz." causality="parameter" variability="tunable" initial="exact">
      <Real unit="s" start="0.02" min="0.0001" max="1"/>
    </ScalarVariable>
    <!-- index 66 -->
    <ScalarVariable name="esoMotorAngleNoise" valueReference="1038" description="Motor-angle sensor noise std used to choose the ESO gains." causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" start="0.0002" min="0.000000001" max="1"/>
    </ScalarVariable>
    <!-- index 67 -->
    <ScalarVariable name="esoRackPositionNoise" valueReference="1039" description="Rack-position sensor noise std used to choose the ESO gains." causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.000002" min="0.0000000001" max="0.01"/>
    </ScalarVariable>
    <!-- index 68 -->
    <ScalarVariable name="esoMotorTorqueNoise" valueReference="1040" description="Motor-torque noise std used to choose the ESO gains." causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="0.02" min="0.000000001" max="10"/>
    </ScalarVariable>
    <!-- index 69 -->
    <ScalarVariable name="esoForceRateNoise" valueReference="1041" description="Drift of the rack-force rate used to choose the ESO gains (the rate is a random walk whose std grows by this much in 1 s); sets its bandwidth. Choice: 3e4 N/s minimises the noisy 2 Hz, 1 kN tracking error." causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/s" start="30000" min="1" max="1000000000"/>
    </ScalarVariable>
    <!-- index 70 -->
    <ScalarVariable name="rackForceResolution" valueReference="1042" description="Neighbouring curves whose force differs by less than this per 0.2 of mu are not distinguishable: mu from rack force is not identifiable between them." causality="parameter" variability="tunable" initial="exact">
      <Real unit="N" start="40" min="0" max="100000"/>
    </ScalarVariable>
    <!-- index 71 -->
    <ScalarVariable name="angleLow" valueReference="1043" description="Below this |delta| mu comes from the AUKF (2.78 deg)." causality="parameter" variability="tunable" initial="exact">
      <Real unit="rad" displayUnit="deg" start="0.04852" min="0" max="0.5"/>
    </ScalarVariable>
    <!-- index 72 -->
    <ScalarVariable name="angleHigh" valueReference="1044" description="Above this |delta| mu comes from the rack force (3.2 deg)." causality="parameter" variability="tunable" initial="exact">
      <Real unit="rad" displayUnit="deg" start="0.055851" min="0" max="0.5"/>
    </ScalarVariable>
    <!-- index 73 -->
    <ScalarVariable name="smoothBlend" valueReference="1045" description="Smooth blend (rack weight ramping linearly across the band) instead of the paper&apos;s hard switch." causality="parameter" variability="tunable" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 74 -->
    <ScalarVariable name="angleHysteresis" valueReference="1046" description="Hysteresis on the segment thresholds, for the hard switch and the smooth blend (a play operator on |delta|: rising, a threshold switches at exactly its value, as printed in the paper, falling at -h); choice: 0.2 deg, 6x the hil delta noise (the paper has none; 0 gives its switch exactly)." causality="parameter" variability="tunable" initial="exact">
      <Real unit="rad" displayUnit="deg" start="0.0035" min="0" max="0.1"/>
    </ScalarVariable>
    <!-- index 75 -->
    <ScalarVariable name="minSpeed" valueReference="1047" description="Below this speed (or reversing) the estimate is held." causality="parameter" variability="tunable" initial="exact">
      <Real unit="m/s" displayUnit="km/h" start="3" min="0" max="50"/>
    </ScalarVariable>
    <!-- index 76 -->
    <ScalarVariable name="minSensitivity" valueReference="1048" description="Minimum |dh/dmu| for the AUKF to move mu, as ||R^-1/2 H 1||: how many measurement-noise sigmas a unit change of the road mu moves [a_x, a_y, yaw acc]. Choice: 5 (a 0.2 change of mu is one sigma per sample); straight driving reads below 1." causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" start="5" min="0" max="10000"/>
    </ScalarVariable>
    <!-- index 77 -->
    <ScalarVariable name="minTireUtilisation" valueReference="1049" description="Minimum friction utilisation sqrt(a_x^2 + a_y^2)/(mu_hat g) for the AUKF to move mu: a physical tire hides mu in its linear range. Choice: 0.5 (at 0.33 a peak-scaled plant still read mu 12 % high). Set 0 for a plant whose whole tire curve scales with mu (CarSim-like force mode)." causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" start="0.5" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 78 -->
    <ScalarVariable name="recoveryTime" valueReference="1050" description="Sane input must persist this long before validity returns." causality="parameter" variability="tunable" initial="exact">
      <Real unit="s" start="0.2" min="0" max="10"/>
    </ScalarVariable>
    <!-- index 79 -->
    <ScalarVariable name="maxValidStd" valueReference="1051" description="The estimate is flagged valid only while its 1-sigma (muStd) is at most this; choice." causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" start="0.1" min="0" max="10"/>
    </ScalarVariable>
    <!-- index 80 -->
    <ScalarVariable name="internalStepSize" valueReference="1052" description="Fixed rate of the estimator; doStep runs every tick that falls inside the step." causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.001" min="0.0001" max="0.01"/>
    </ScalarVariable>
    <!-- index 81 -->
    <ScalarVariable name="rackQuasiStaticRate" valueReference="1053" description="The rack mu is supported only while the ESO&apos;s rack speed, as front-wheel angle rate (rackToWheelRatio * |dX_r/dt|), is at most this (and has been, with small innovations, for five ESO error time constants): the tables are quasi-static, calibrated by slow sweeps. Choice: 0.035 rad/s (2 deg/s), the fastest calibration sweep (15 deg * 1.05 in 8 s)." causality="parameter" variability="tunable" initial="exact">
      <Real unit="rad/s" start="0.035" min="0" max="10"/>
    </ScalarVariable>
    <!-- index 82 -->
    <ScalarVariable name="rackQuasiStaticInnovation" valueReference="1054" description="The rack mu is supported only while the running mean (over one ESO error time constant) of the ESO&apos;s normalized innovation squared per channel is at most this (1 on consistent data). Choice: 3; noise alone exceeds it with probability below 1e-6, an actuator transient the model does not follow does not." causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" start="3" min="1" max="1000000"/>
    </ScalarVariable>
    <!-- index 83 -->
    <ScalarVariable name="tireModelError" valueReference="1055" description="Relative error of the Dugoff tire model&apos;s normalized force at full friction utilisation, growing linearly from 0 with the utilisation; enters the AUKF&apos;s muStd as a bias bound that no averaging removes. Choice: 0.12. Measured on the force-mode plant (a_y row: Magic-Formula vs Dugoff F0 force sums at the plant&apos;s own slip angles and loads, last 2 s of the 8 paper levels): |error|/utilisation 0.036-0.137, RMS 0.104; it predicts the sim AUKF bias to 0.3 points." causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" start="0.12" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 84 -->
    <ScalarVariable name="maxValidRelStd" valueReference="1056" description="The estimate is flagged valid only while its 1-sigma (muStd) is also at most this share of the fused mu: 2 sigma inside the paper&apos;s +-10 % band. Choice: 0.05; maxValidStd (absolute) alone let a 0.32 road pass with sigma at 31 % of mu." causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" start="0.05" min="0" max="10"/>
    </ScalarVariable>
    <!-- index 85 -->
    <ScalarVariable name="varianceWeightedBlend" valueReference="1057" description="Between angleLow and angleHigh (hard switch) weigh the AUKF and the rack mu by their inverse variances instead of the paper&apos;s plain average (false gives the paper&apos;s average)." causality="parameter" variability="tunable" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 86 -->
    <ScalarVariable name="rackTableForceError" valueReference="1058" description="1-sigma of a calibrated table&apos;s force against the held quasi-static rack force (calibration sweep and interpolation between the curves); enters the rack muStd, where no averaging reduces it. rackForceResolution stays the identifiability limit. Choice: 15 N, the calibration&apos;s measured sweep-versus-hold error with margin (docs/experiments.md)." causality="parameter" variability="tunable" initial="exact">
      <Real unit="N" start="15" min="0" max="100000"/>
    </ScalarVariable>
    <!-- index 87 -->
    <ScalarVariable name="esoNoiseLearningTime" valueReference="1059" description="Time over which the ESO learns its sensor noise from its innovations while the rack is slow (the esoMotorAngleNoise, esoRackPositionNoise and esoMotorTorqueNoise values are the initial guess; the gains, the rack muStd and the quasi-static innovation test follow the learned noise); 0 keeps the parameters. Default 0 (off): why, and what 1 s gives, in docs/method.md#eso-noise-learning." causality="parameter" variability="tunable" initial="exact">
      <Real unit="s" start="0" min="0" max="100"/>
    </ScalarVariable>
    <!-- index 88 -->
    <ScalarVariable name="tireModel" valueReference="1060" description="Tire model of the AUKF&apos;s normalized forces F0: 0 Dugoff with cornering/longitudinalStiffness (the paper&apos;s), 1 Magic Formula (MF 5.2 / PAC2002 pure and combined slip) read from tireFile. A .tir file that cannot be read fails fmi2ExitInitializationMode with the reason." causality="parameter" variability="fixed" initial="exact">
      <Integer start="0" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 89 -->
    <ScalarVariable name="tireFileError" valueReference="1061" description="With tireModel 1: 1-sigma relative error of the .tir file&apos;s normalized force against the real tire, at any friction utilisation (a stiffness error shows in the linear range, a peak error near saturation, and both map 1:1 onto mu); enters the AUKF&apos;s muStd as a bias bound that no averaging removes, in place of tireModelError. Choice: 0.05, so that a file of unknown fit quality alone never makes the small-angle estimate valid (maxValidRelStd 0.05); set it to the fit&apos;s known error." causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" start="0.05" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 90 -->
    <ScalarVariable name="rackTableCheck" valueReference="1062" description="True: the rack mu is valid only once the table monitor has checked the table against the car (0.2 s of steady driving where the table&apos;s curves coincide, fitting, once the ESO noise left in the monitor&apos;s mean is at most rackTableForceError); until then a table from another car cannot give a valid rack mu. False: the table is trusted until the monitor finds a mismatch (tableMismatch)." causality="parameter" variability="tunable" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 91 -->
    <ScalarVariable name="esoHeldInput" valueReference="1063" description="True (default): at a host step longer than internalStepSize the ESO design allows for the motor torque the host did not hand over (learned from the held samples), so the rack path can validate at held host steps; there the rack mu also waits until the table monitor has checked the table against the car, as with rackTableCheck, because the held torque leaves the monitor too weak to flag another car&apos;s table in time (docs/method.md#held-input). False: the sensor-noise design at every host step, under which the rack path rarely validates beyond 1 ms. No effect at a 1 ms host step." causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 92 -->
    <ScalarVariable name="motorTorqueIntervalMean" valueReference="1064" description="True: motorTorque is the mean motor torque over the interval since the previous sample (an average over the communication step before the FMU, or an ECU&apos;s filtered current signal), and the ESO predicts each interval with it. False (default): motorTorque is an instantaneous sample, held over the next interval. The actuator&apos;s controller moves T_m at every one of its ticks; a held instantaneous sample misses the rest of the interval, which at host steps of 5-20 ms leaves the rack force too noisy to validate, while the interval mean keeps it close to the 1 ms result (docs/method.md#held-input, Interval-mean torque)." causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 93 -->
    <ScalarVariable name="accelerationNoise" valueReference="1065" description="1-sigma white noise of one longitudinal or lateral acceleration sample (the sensor&apos;s, not a model error): muLowerBound&apos;s mean over 50 ms is shortened by 5 sigma of its samples&apos; mean. Choice: 0.05 m/s2, an automotive MEMS IMU at 1 kHz (docs/method.md#mu-lower-bound)." causality="parameter" variability="tunable" initial="exact">
      <Real unit="m/s2" start="0.05" min="0" max="10"/>
    </ScalarVariable>
    <!-- index 94 -->
    <ScalarVariable name="accelerationBiasLimit" valueReference="1066" description="Largest offset of the longitudinal or lateral acceleration signal (calibration, temperature, mounting): muLowerBound is shortened by it. The signals must be in the road plane (roll and pitch compensated): a body-fixed sensor reads g*sin(roll) more in a turn. Choice: 0.05 m/s2 (5 mg)." causality="parameter" variability="tunable" initial="exact">
      <Real unit="m/s2" start="0.05" min="0" max="10"/>
    </ScalarVariable>
    <!-- index 95 -->
    <ScalarVariable name="dragArea" valueReference="1067" description="Upper bound of the drag area C_d*A: while braking, muLowerBound leaves out the deceleration the air (at 1.4 kg/m3) and the rolling resistance (0.015 g) can supply. Too large only weakens the bound. Choice: 1.0 m2, above passenger cars and SUVs (0.5-0.9)." causality="parameter" variability="tunable" initial="exact">
      <Real unit="m2" start="1" min="0" max="20"/>
    </ScalarVariable>
    <!-- index 96 -->
    <ScalarVariable name="rackTableFile" valueReference="2000" description="Rack-force table: empty for resources/rack_table.json, else a path (relative to the FMU&apos;s resources folder) or file: URI." causality="parameter" variability="fixed" initial="exact">
      <String start=""/>
    </ScalarVariable>
    <!-- index 97 -->
    <ScalarVariable name="tireFile" valueReference="2001" description="Magic Formula .tir file read when tireModel = 1: empty for resources/paper_car.tir (the paper&apos;s car), else a path (relative to the FMU&apos;s resources folder) or file: URI." causality="parameter" variability="fixed" initial="exact">
      <String start=""/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="14" dependencies="" dependenciesKind=""/>
      <Unknown index="15" dependencies="" dependenciesKind=""/>
      <Unknown index="16" dependencies="" dependenciesKind=""/>
      <Unknown index="17" dependencies="" dependenciesKind=""/>
      <Unknown index="18" dependencies="" dependenciesKind=""/>
      <Unknown index="19" dependencies="" dependenciesKind=""/>
      <Unknown index="20" dependencies="" dependenciesKind=""/>
      <Unknown index="21" dependencies="" dependenciesKind=""/>
      <Unknown index="22" dependencies="" dependenciesKind=""/>
      <Unknown index="23" dependencies="" dependenciesKind=""/>
      <Unknown index="24" dependencies="" dependenciesKind=""/>
      <Unknown index="25" dependencies="" dependenciesKind=""/>
      <Unknown index="26" dependencies="" dependenciesKind=""/>
      <Unknown index="27" dependencies="" dependenciesKind=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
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
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
