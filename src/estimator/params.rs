//! Every parameter of the estimator, with its default, unit and meaning.
//!
//! The table in [`PARAMS`] is the single source of truth for the FMU's parameters:
//! `fmi2::variables` turns each row into a `<ScalarVariable>`. Adding a parameter here
//! adds it to the FMU.
//!
//! Defaults come from the paper's Table 1 (actuator) and Table 2 (vehicle). Values the
//! paper does not give are documented choices, marked "choice" in the description.

/// How an FMI host sees a parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamKind {
    Real,
    Integer,
    Boolean,
}

/// One row of the parameter table. Values travel as `f64`; integers and booleans are
/// exactly representable.
#[derive(Clone, Copy, Debug)]
pub struct ParamSpec {
    /// FMI variable name (flat camelCase, a public contract).
    pub name: &'static str,
    pub kind: ParamKind,
    /// FMI unit name ("" for Integer/Boolean; "1" for dimensionless Real).
    pub unit: &'static str,
    /// Safe to change between steps (FMI `variability="tunable"`).
    pub tunable: bool,
    pub min: f64,
    pub max: f64,
    pub description: &'static str,
    pub get: fn(&Params) -> f64,
    pub set: fn(&mut Params, f64),
}

macro_rules! params {
    ($( $field:ident : $ty:ident = $default:expr ; $name:literal, $kind:ident, $unit:literal,
        $tunable:literal, [$min:expr, $max:expr], $desc:literal ; )*) => {
        /// All estimator parameters. See [`PARAMS`] for units and meaning.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Params {
            $( #[doc = $desc] pub $field: $ty, )*
        }

        impl Default for Params {
            fn default() -> Self {
                Self { $( $field: $default, )* }
            }
        }

        /// Each field and its FMI name: the field is the name in snake case.
        #[cfg(test)]
        const FIELD_NAMES: &[(&str, &str)] = &[$( (stringify!($field), $name), )*];

        /// The parameter table, in FMI value-reference order.
        pub const PARAMS: &[ParamSpec] = &[
            $( ParamSpec {
                name: $name,
                kind: ParamKind::$kind,
                unit: $unit,
                tunable: $tunable,
                min: $min,
                max: $max,
                description: $desc,
                get: |p| params!(@get $ty, p.$field),
                set: |p, v| p.$field = params!(@set $ty, v),
            }, )*
        ];
    };
    (@get f64, $e:expr) => { $e };
    (@get i32, $e:expr) => { $e as f64 };
    (@get bool, $e:expr) => { if $e { 1.0 } else { 0.0 } };
    (@set f64, $v:expr) => { $v };
    (@set i32, $v:expr) => { $v as i32 };
    (@set bool, $v:expr) => { $v != 0.0 };
}

params! {
    // --- Vehicle (Table 2) ---
    vehicle_mass: f64 = 1765.0; "vehicleMass", Real, "kg", false, [100.0, 1.0e5], "Vehicle mass (Table 2).";
    cg_to_front_axle: f64 = 1.2; "cgToFrontAxle", Real, "m", false, [0.1, 10.0], "Distance from the CG to the front axle (Table 2).";
    cg_to_rear_axle: f64 = 1.4; "cgToRearAxle", Real, "m", false, [0.1, 10.0], "Distance from the CG to the rear axle (Table 2).";
    cg_height: f64 = 0.5; "cgHeight", Real, "m", false, [0.0, 5.0], "CG height (Table 2).";
    track_width: f64 = 1.6; "trackWidth", Real, "m", false, [0.5, 5.0], "Track width, same front and rear (Table 2).";
    wheel_radius: f64 = 0.354; "wheelRadius", Real, "m", false, [0.1, 2.0], "Wheel rolling radius (Table 2).";
    longitudinal_stiffness: f64 = 10_803_737.0; "longitudinalStiffness", Real, "N", false, [1.0e3, 1.0e9], "Dugoff longitudinal slip stiffness C_x per wheel (Table 2; printed unit N/rad, used per unit slip).";
    cornering_stiffness: f64 = 105_344.0; "corneringStiffness", Real, "N/rad", false, [1.0e3, 1.0e7], "Dugoff cornering stiffness C_y per wheel (Table 2).";
    yaw_inertia: f64 = 2965.0; "yawInertia", Real, "kg.m2", false, [10.0, 1.0e6], "Yaw moment of inertia; choice: m*a*b, the paper omits it.";
    gravity: f64 = 9.81; "gravity", Real, "m/s2", false, [1.0, 20.0], "Gravitational acceleration.";

    // --- Steer-by-wire actuator (Table 1) ---
    motor_inertia: f64 = 0.00085; "motorInertia", Real, "kg.m2", false, [1.0e-6, 1.0], "Motor rotor inertia J_m (Table 1).";
    motor_damping: f64 = 0.00022; "motorDamping", Real, "N.m.s/rad", false, [0.0, 10.0], "Motor viscous damping B_m (Table 1).";
    shaft_stiffness: f64 = 20_000.0; "shaftStiffness", Real, "N.m/rad", false, [1.0, 1.0e7], "Drive shaft torsional stiffness K_m (Table 1).";
    gearbox_ratio: f64 = 16.5; "gearboxRatio", Real, "1", false, [1.0, 1000.0], "Gearbox reduction ratio G_m (Table 1).";
    pinion_radius: f64 = 0.0078; "pinionRadius", Real, "m", false, [1.0e-4, 0.1], "Pinion pitch circle radius r_p (Table 1).";
    rack_mass: f64 = 2.25; "rackMass", Real, "kg", false, [0.01, 100.0], "Rack mass m_r (Table 1).";
    rack_damping: f64 = 651.0; "rackDamping", Real, "N.s/m", false, [0.0, 1.0e5], "Rack viscous damping B_r (Table 1).";
    rack_to_wheel_ratio: f64 = 8.0; "rackToWheelRatio", Real, "rad/m", false, [0.1, 100.0], "Kinematic ratio delta = ratio * X_r; choice: 8 rad/m (about +-35 deg over +-75 mm of rack travel).";

    // --- Filter (AUKF / UKF, Section 3.1) ---
    filter_type: i32 = 1; "filterType", Integer, "", false, [0.0, 1.0], "0: plain UKF, 1: AUKF (adaptive weighting, Sage-Husa noise estimator).";
    mu_initial: f64 = 0.5; "muInitial", Real, "1", false, [0.05, 1.2], "Initial mu estimate per wheel; choice: 0.5 (the paper starts at 0).";
    mu_initial_variance: f64 = 1.0; "muInitialVariance", Real, "1", false, [1.0e-6, 10.0], "Initial variance of each wheel's mu (the paper's P_0 = I).";
    wheel_mu_correlation: f64 = 0.99; "wheelMuCorrelation", Real, "1", false, [0.0, 0.999], "Correlation between the four wheel mu's in P0 and Q; choice: 0.99, one road under all wheels (the paper's P0 = I is 0). Keeps the mean mu observable when H (3 rows, 4 wheels) leaves a wheel-split direction unobserved.";
    wheel_split_time: f64 = 0.5; "wheelSplitTime", Real, "s", true, [1.0e-2, 1.0e4], "Time constant with which the wheel mu's revert to their common mean (process model: common random walk plus a mean-reverting split); choice: 0.5 s. A pure random walk integrates any small model error into the left/right split, which 3 measurements barely observe.";
    process_noise_mu: f64 = 1.0e-6; "processNoiseMu", Real, "1", true, [1.0e-12, 1.0], "Random-walk process noise variance of the common mu per step, the nominal Q (the Sage-Husa Q-hat is 1x..100x of it, in its shape); choice: 1e-6, about 0.03 per second at 1 kHz.";
    meas_noise_ax: f64 = 0.05; "measNoiseAx", Real, "m2/s4", true, [1.0e-8, 100.0], "Measurement noise variance of a_x; choice: 0.05 (0.22 m/s2 1-sigma: IMU noise plus tire-model error).";
    meas_noise_ay: f64 = 0.05; "measNoiseAy", Real, "m2/s4", true, [1.0e-8, 100.0], "Measurement noise variance of a_y; choice: 0.05 (0.22 m/s2 1-sigma: IMU noise plus tire-model error).";
    meas_noise_yaw_acc: f64 = 1.0; "measNoiseYawAcc", Real, "rad2/s4", true, [1.0e-8, 100.0], "Measurement noise variance of the filtered yaw acceleration; choice: 1.0, its white-noise equivalent: a 0.002 rad/s gyro at 1 kHz gives about 0.1 rad2/s4 through the 20 ms derivative filter, correlated over about 2 tau/dt = 40 samples, which the white-noise filter must see as about 10x larger.";
    mu_min: f64 = 0.05; "muMin", Real, "1", false, [0.0, 1.0], "Lower clamp of mu.";
    mu_max: f64 = 1.2; "muMax", Real, "1", false, [0.5, 2.0], "Upper clamp of mu.";
    ut_alpha: f64 = 1.0; "utAlpha", Real, "1", false, [1.0e-4, 1.0], "Unscented transform spread alpha.";
    ut_beta: f64 = 2.0; "utBeta", Real, "1", false, [0.0, 10.0], "Unscented transform prior-knowledge beta.";
    ut_kappa: f64 = 0.0; "utKappa", Real, "1", false, [-3.0, 10.0], "Unscented transform secondary scaling kappa.";
    divergence_threshold: f64 = 3.0; "divergenceThreshold", Real, "1", true, [1.0, 100.0], "Covariance-matching divergence threshold zeta (> 1) on the innovation ratio y'y/tr(P_yy) averaged over 2*max(yawAccFilterTime, loadTransferFilterTime) = 0.1 s (deviation: the paper tests one sample, which coloured innovations fire). Choice: 3; even if the colour left only 3 independent samples in the window, consistent data exceeds it with probability 2.9 % (chi2_3 > 9).";
    innovation_decay: f64 = 0.95; "innovationDecay", Real, "1", true, [0.0, 0.9999], "Decay coefficient b of the running innovation covariance.";
    forgetting_factor: f64 = 0.98; "forgettingFactor", Real, "1", true, [0.5, 0.9999], "Sage-Husa forgetting factor c.";
    load_transfer_filter_time: f64 = 0.05; "loadTransferFilterTime", Real, "s", true, [1.0e-4, 1.0], "Time constant of the low-pass on a_x, a_y, yaw rate, v_x and wheel speeds at which the wheel loads, slips and H are evaluated; choice: 0.05 s, the body's roll time scale. Raw signals would put the same noise into H and y, whose correlation biases mu (errors in variables).";
    slip_ratio_noise: f64 = 5.0e-5; "slipRatioNoise", Real, "1", true, [0.0, 0.1], "1-sigma of a slip-ratio error common to all wheels that the signals' own noise cannot reveal (speed-sensor scale, rolling-radius error); added to the online estimate of the slip noise (from the raw-minus-low-passed slip ratios). H is the expectation of the Dugoff forces over that slip error (3-point unscented rule) and the force spread enters R. Choice: 5e-5 (0.7 mm/s at 14 m/s); an unneeded floor biases mu high at high utilisation.";
    yaw_acc_filter_time: f64 = 0.02; "yawAccFilterTime", Real, "s", true, [1.0e-4, 1.0], "Time constant of the filtered yaw-rate derivative; choice: 0.02 s, noise of a raw difference falls by about 30x at 1 kHz.";

    // --- Rack-force ESO (Section 3.3.1) ---
    eso_motor_angle_noise: f64 = 2.0e-4; "esoMotorAngleNoise", Real, "rad", false, [1.0e-9, 1.0], "Motor-angle sensor noise std used to choose the ESO gains.";
    eso_rack_position_noise: f64 = 2.0e-6; "esoRackPositionNoise", Real, "m", false, [1.0e-10, 1.0e-2], "Rack-position sensor noise std used to choose the ESO gains.";
    eso_motor_torque_noise: f64 = 0.02; "esoMotorTorqueNoise", Real, "N.m", false, [1.0e-9, 10.0], "Motor-torque noise std used to choose the ESO gains.";
    eso_force_rate_noise: f64 = 3.0e4; "esoForceRateNoise", Real, "N/s", false, [1.0, 1.0e9], "Drift of the rack-force rate used to choose the ESO gains (the rate is a random walk whose std grows by this much in 1 s); sets its bandwidth. Choice: 3e4 N/s minimises the noisy 2 Hz, 1 kN tracking error.";

    // --- Rack-force table inversion (Section 3.3.2) ---
    rack_force_resolution: f64 = 40.0; "rackForceResolution", Real, "N", true, [0.0, 1.0e5], "Neighbouring curves whose force differs by less than this per 0.2 of mu are not distinguishable: mu from rack force is not identifiable between them.";

    // --- Segmented fusion (Section 4.1.2) ---
    angle_low: f64 = 0.048520; "angleLow", Real, "rad", true, [0.0, 0.5], "Below this |delta| mu comes from the AUKF (2.78 deg).";
    angle_high: f64 = 0.055851; "angleHigh", Real, "rad", true, [0.0, 0.5], "Above this |delta| mu comes from the rack force (3.2 deg).";
    smooth_blend: bool = false; "smoothBlend", Boolean, "", true, [0.0, 1.0], "Smooth blend (rack weight ramping linearly across the band) instead of the paper's hard switch.";
    angle_hysteresis: f64 = 0.0035; "angleHysteresis", Real, "rad", true, [0.0, 0.1], "Hysteresis on the segment thresholds, for the hard switch and the smooth blend (a play operator on |delta|: rising, a threshold switches at exactly its value, as printed in the paper, falling at -h); choice: 0.2 deg, 6x the hil delta noise (the paper has none; 0 gives its switch exactly).";

    // --- Validity / excitation gate (docs/method.md#excitation-gate) ---
    min_speed: f64 = 3.0; "minSpeed", Real, "m/s", true, [0.0, 50.0], "Below this speed (or reversing) the estimate is held.";
    min_sensitivity: f64 = 5.0; "minSensitivity", Real, "1", true, [0.0, 1.0e4], "Minimum |dh/dmu| for the AUKF to move mu, as ||R^-1/2 H 1||: how many measurement-noise sigmas a unit change of the road mu moves [a_x, a_y, yaw acc]. Choice: 5 (a 0.2 change of mu is one sigma per sample); straight driving reads below 1.";
    min_tire_utilisation: f64 = 0.5; "minTireUtilisation", Real, "1", true, [0.0, 1.0], "Minimum friction utilisation sqrt(a_x^2 + a_y^2)/(mu_hat g) for the AUKF to move mu: a physical tire hides mu in its linear range. Choice: 0.5 (at 0.33 a peak-scaled plant still read mu 12 % high). Set 0 for a plant whose whole tire curve scales with mu (CarSim-like force mode).";
    recovery_time: f64 = 0.2; "recoveryTime", Real, "s", true, [0.0, 10.0], "Sane input must persist this long before validity returns.";
    max_valid_std: f64 = 0.1; "maxValidStd", Real, "1", true, [0.0, 10.0], "The estimate is flagged valid only while its 1-sigma (muStd) is at most this; choice.";

    // --- Sampling ---
    internal_step_size: f64 = 0.001; "internalStepSize", Real, "s", false, [1.0e-4, 0.01], "Fixed rate of the estimator; doStep runs every tick that falls inside the step.";

    // --- Rack-path validity (appended: earlier value references stay stable) ---
    rack_quasi_static_rate: f64 = 0.035; "rackQuasiStaticRate", Real, "rad/s", true, [0.0, 10.0], "The rack mu is supported only while the ESO's rack speed, as front-wheel angle rate (rackToWheelRatio * |dX_r/dt|), is at most this (and has been, with small innovations, for five ESO error time constants): the tables are quasi-static, calibrated by slow sweeps. Choice: 0.035 rad/s (2 deg/s), the fastest calibration sweep (15 deg * 1.05 in 8 s).";
    rack_quasi_static_innovation: f64 = 3.0; "rackQuasiStaticInnovation", Real, "1", true, [1.0, 1.0e6], "The rack mu is supported only while the running mean (over one ESO error time constant) of the ESO's normalized innovation squared per channel is at most this (1 on consistent data). Choice: 3; noise alone exceeds it with probability below 1e-6, an actuator transient the model does not follow does not.";

    // --- AUKF honesty (appended: earlier value references stay stable) ---
    tire_model_error: f64 = 0.12; "tireModelError", Real, "1", true, [0.0, 1.0], "Relative error of the Dugoff tire model's normalized force at full friction utilisation, growing linearly from 0 with the utilisation; enters the AUKF's muStd as a bias bound that no averaging removes. Choice: 0.12. Measured on the force-mode plant (a_y row: Magic-Formula vs Dugoff F0 force sums at the plant's own slip angles and loads, last 2 s of the 8 paper levels): |error|/utilisation 0.036-0.137, RMS 0.104; it predicts the sim AUKF bias to 0.3 points.";

    // --- Fusion honesty (appended: earlier value references stay stable) ---
    max_valid_rel_std: f64 = 0.05; "maxValidRelStd", Real, "1", true, [0.0, 10.0], "The estimate is flagged valid only while its 1-sigma (muStd) is also at most this share of the fused mu: 2 sigma inside the paper's +-10 % band. Choice: 0.05; maxValidStd (absolute) alone let a 0.32 road pass with sigma at 31 % of mu.";
    variance_weighted_blend: bool = true; "varianceWeightedBlend", Boolean, "", true, [0.0, 1.0], "Between angleLow and angleHigh (hard switch) weigh the AUKF and the rack mu by their inverse variances instead of the paper's plain average (false gives the paper's average).";

    // --- Rack-path honesty (appended: earlier value references stay stable) ---
    rack_table_force_error: f64 = 15.0; "rackTableForceError", Real, "N", true, [0.0, 1.0e5], "1-sigma of a calibrated table's force against the held quasi-static rack force (calibration sweep and interpolation between the curves); enters the rack muStd, where no averaging reduces it. rackForceResolution stays the identifiability limit. Choice: 15 N, the calibration's measured sweep-versus-hold error with margin (docs/experiments.md).";

    // --- ESO noise learning (appended: earlier value references stay stable) ---
    eso_noise_learning_time: f64 = 0.0; "esoNoiseLearningTime", Real, "s", true, [0.0, 100.0], "Time over which the ESO learns its sensor noise from its innovations while the rack is slow (the esoMotorAngleNoise, esoRackPositionNoise and esoMotorTorqueNoise values are the initial guess; the gains, the rack muStd and the quasi-static innovation test follow the learned noise); 0 keeps the parameters. Default 0 (off): why, and what 1 s gives, in docs/method.md#eso-noise-learning.";

    // --- Tire model option (appended: earlier value references stay stable) ---
    tire_model: i32 = 0; "tireModel", Integer, "", false, [0.0, 1.0], "Tire model of the AUKF's normalized forces F0: 0 Dugoff with cornering/longitudinalStiffness (the paper's), 1 Magic Formula (MF 5.2 / PAC2002 pure and combined slip) read from tireFile. A .tir file that cannot be read fails fmi2ExitInitializationMode with the reason.";
    tire_file_error: f64 = 0.05; "tireFileError", Real, "1", true, [0.0, 1.0], "With tireModel 1: 1-sigma relative error of the .tir file's normalized force against the real tire, at any friction utilisation (a stiffness error shows in the linear range, a peak error near saturation, and both map 1:1 onto mu); enters the AUKF's muStd as a bias bound that no averaging removes, in place of tireModelError. Choice: 0.05, so that a file of unknown fit quality alone never makes the small-angle estimate valid (maxValidRelStd 0.05); set it to the fit's known error.";

    // --- Table check (appended: earlier value references stay stable) ---
    rack_table_check: bool = false; "rackTableCheck", Boolean, "", true, [0.0, 1.0], "True: the rack mu is valid only once the table monitor has checked the table against the car (0.2 s of steady driving where the table's curves coincide, fitting, once the ESO noise left in the monitor's mean is at most rackTableForceError); until then a table from another car cannot give a valid rack mu. False: the table is trusted until the monitor finds a mismatch (tableMismatch).";

    // --- Held host samples (appended: earlier value references stay stable) ---
    eso_held_input: bool = true; "esoHeldInput", Boolean, "", false, [0.0, 1.0], "True (default): at a host step longer than internalStepSize the ESO design allows for the motor torque the host did not hand over (learned from the held samples), so the rack path can validate at held host steps; there the rack mu also waits until the table monitor has checked the table against the car, as with rackTableCheck, because the held torque leaves the monitor too weak to flag another car's table in time (docs/method.md#held-input). False: the sensor-noise design at every host step, under which the rack path rarely validates beyond 1 ms. No effect at a 1 ms host step.";

    // --- Motor torque timing (appended: earlier value references stay stable) ---
    motor_torque_interval_mean: bool = false; "motorTorqueIntervalMean", Boolean, "", false, [0.0, 1.0], "True: motorTorque is the mean motor torque over the interval since the previous sample (an average over the communication step before the FMU, or an ECU's filtered current signal), and the ESO predicts each interval with it. False (default): motorTorque is an instantaneous sample, held over the next interval. The actuator's controller moves T_m at every one of its ticks; a held instantaneous sample misses the rest of the interval, which at host steps of 5-20 ms leaves the rack force too noisy to validate, while the interval mean keeps it close to the 1 ms result (docs/method.md#held-input, Interval-mean torque).";

    // --- The grip in use, muLowerBound (appended: earlier value references stay stable) ---
    acceleration_noise: f64 = 0.05; "accelerationNoise", Real, "m/s2", true, [0.0, 10.0], "1-sigma white noise of one longitudinal or lateral acceleration sample (the sensor's, not a model error): muLowerBound's mean over 50 ms is shortened by 5 sigma of its samples' mean. Choice: 0.05 m/s2, an automotive MEMS IMU at 1 kHz (docs/method.md#mu-lower-bound).";
    acceleration_bias_limit: f64 = 0.05; "accelerationBiasLimit", Real, "m/s2", true, [0.0, 10.0], "Largest offset of the longitudinal or lateral acceleration signal (calibration, temperature, mounting): muLowerBound is shortened by it. The signals must be in the road plane (roll and pitch compensated): a body-fixed sensor reads g*sin(roll) more in a turn. Choice: 0.05 m/s2 (5 mg).";
    drag_area: f64 = 1.0; "dragArea", Real, "m2", true, [0.0, 20.0], "Upper bound of the drag area C_d*A: while braking, muLowerBound leaves out the deceleration the air (at 1.4 kg/m3) and the rolling resistance (0.015 g) can supply. Too large only weakens the bound. Choice: 1.0 m2, above passenger cars and SUVs (0.5-0.9).";
}

impl Params {
    /// Checks every value against its range and the cross-parameter rules.
    pub fn validate(&self) -> Result<(), String> {
        for spec in PARAMS {
            let v = (spec.get)(self);
            if !v.is_finite() || v < spec.min || v > spec.max {
                return Err(format!(
                    "parameter {} = {} outside [{}, {}]",
                    spec.name, v, spec.min, spec.max
                ));
            }
        }
        if self.mu_min >= self.mu_max {
            return Err(format!(
                "muMin {} must be below muMax {}",
                self.mu_min, self.mu_max
            ));
        }
        if self.angle_low > self.angle_high {
            return Err(format!(
                "angleLow {} must not exceed angleHigh {}",
                self.angle_low, self.angle_high
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_field_is_its_fmi_name_in_snake_case() {
        for (field, name) in FIELD_NAMES {
            let mut snake = String::new();
            for c in name.chars() {
                if c.is_ascii_uppercase() {
                    snake.push('_');
                }
                snake.push(c.to_ascii_lowercase());
            }
            assert_eq!(*field, snake, "field of {name}");
        }
    }
}
