//! Rack-force extended state observer on the steer-by-wire actuator (paper Section 3.3.1).
//!
//! Plant (Table 1 parameters):
//!
//! ```text
//! J_m θ̈_m + B_m θ̇_m + K_m (θ_m − G_m X_r / r_p) = T_m
//! m_r Ẍ_r + B_r Ẋ_r + F_e = K_m (θ_m − G_m X_r / r_p) · G_m / r_p
//! ```
//!
//! ESO states x = [θ_m, θ̇_m, X_r, Ẋ_r, F_e, Ḟ_e], measurements y = [θ_m, X_r], input
//! T_m. The observer is eq. 40 derived from the plant above (the printed eq. 40 drops B_r
//! and several signs; docs/method.md#eso-model): model term + output injection.
//!
//! Deviations, each explained at its anchor in docs/method.md:
//! - a second-order extended state: Ḟ_e as well as F_e, which removes the lag on ramps
//!   (#eso-extended-state);
//! - exact zero-order-hold discretization through the matrix exponential, once per step
//!   size: the shaft makes the actuator too stiff for any explicit integrator at
//!   millisecond steps (#eso-discretization);
//! - the gains are the steady-state Kalman gain of the discretized model for the noise in
//!   the `eso*` parameters, since eq. 41 gives no values and bandwidth-placed gains amplify
//!   the X_r noise into kilonewtons (#eso-gains). [`RackForceObserver::injection_gains`]
//!   expresses them in eq. 40's layout (Z_1…Z_6, plus the cross terms eq. 40 omits).
//! - the noise those gains are for is learned online from the innovations, the `eso*`
//!   parameters being the initial guess ([`super::noise`], #eso-noise-learning).
//! - over an interval a host held (more than one tick), the design allows for the held
//!   torque's error, learned from the torque samples ([`super::held_torque`], #held-input).
//!
//! The discretization, the gain and the variances that follow from them are the design's
//! ([`super::design`]); this module runs a design on the samples and keeps it current.

use nalgebra::SMatrix;

use super::design::{
    output_matrix, ticks_in, ActuatorModel, NoiseModel, ObserverDesign, StateVector, TorqueSample,
    FORCE, NX,
};
use super::held_torque::{self, HeldTorque};
use super::noise::{ForceScatter, NoiseLearner, NOISE_RANGE};
use crate::estimator::params::Params;
use crate::estimator::state_io::StateVisitor;
use crate::estimator::validity;

/// When the ESO force is the quasi-static force a rack table stores (the `rackQuasiStatic*`
/// parameters, already converted to rack units).
///
/// Deviation (the paper inverts the table whenever |δ| is large; docs/method.md#rack-quasi-static):
/// the tables are calibrated by slow δ sweeps, F_μ(δ; v) at Ẍ_r ≈ 0, and the ESO lags the
/// true force while the actuator accelerates or stops the rack. The force counts only while
/// |Ẋ_r| and the running ESO innovation are small, and only after that has held for the
/// observer's own settling allowance (the transient's force error must decay first).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuasiStaticLimits {
    /// Largest |Ẋ_r| [m/s].
    pub rack_speed: f64,
    /// Largest running mean of the normalized innovation squared per channel (1 on
    /// consistent data).
    pub innovation: f64,
}

impl QuasiStaticLimits {
    pub fn from_params(p: &Params) -> Self {
        Self {
            rack_speed: p.rack_quasi_static_rate / p.rack_to_wheel_ratio,
            innovation: p.rack_quasi_static_innovation,
        }
    }

    /// The rack is slow and the ESO's running innovation small this sample.
    pub fn admit(&self, rack_speed: f64, innovation_mean: f64) -> bool {
        rack_speed.abs() <= self.rack_speed && innovation_mean <= self.innovation
    }
}

/// The rack force may be inverted: the car does not reverse and the ESO force is the
/// quasi-static one the tables store.
pub fn rack_usable(vehicle_speed: f64, quasi_static: bool) -> bool {
    vehicle_speed >= 0.0 && quasi_static
}

/// The observer's own settling allowance: five slowest time constants (e⁻⁵ ≈ 0.7 % of an
/// initial error left).
const SETTLE_TIME_CONSTANTS: f64 = 5.0;

/// Innovations beyond this many steady-state 1-σ are a measurement jump (a dropout
/// ending, a glitch), which no steering motion explains: with the default noise that is
/// 0.2 rad of motor angle or 2 mm of rack in one sample. Without the restart the ESO rings
/// through ±1e6 N after a dropout (docs/method.md#eso-hostile-samples).
const JUMP_SIGMAS: f64 = 1000.0;

/// Two sampling intervals within this relative distance share a design: tick sums of a
/// host's step differ in the last bits, the Riccati solution does not.
const DESIGN_DT_TOLERANCE: f64 = 1.0e-9;

/// The rack-force ESO with its design cached for the current sampling interval.
#[derive(Clone, Debug, PartialEq)]
pub struct RackForceObserver {
    model: ActuatorModel,
    /// The noise the design is for: learned, starting at `initial` (docs/method.md#eso-noise-learning).
    noise: NoiseModel,
    /// The `eso*` parameters, the learning's initial guess.
    initial: NoiseModel,
    learner: NoiseLearner,
    scatter: ForceScatter,
    /// The held torque's error, learned on held intervals (docs/method.md#held-input).
    held_torque: HeldTorque,
    /// The observer's own rate, the estimator's tick (`internalStepSize`) [s]: an interval
    /// beyond it was held by the host.
    tick: f64,
    /// `esoNoiseLearningTime` [s]; 0 keeps the initial noise.
    learning_time: f64,
    /// `esoHeldInput`: whether held intervals learn the held torque's error.
    held_input: bool,
    /// What a T_m sample stands for: `motorTorqueIntervalMean` makes it the mean over the
    /// interval it ends.
    torque_sample: TorqueSample,
    limits: QuasiStaticLimits,
    design: ObserverDesign,
    /// The design of the interval used before `design`'s: a host whose samples alternate
    /// between two intervals (2.5 ms over 1 ms ticks) solves each Riccati equation once.
    spare: ObserverDesign,
    /// Predicted state x̂⁻ at the last sample.
    x_prior: StateVector,
    /// T_m of the last sample, held until the next one (zero-order hold) unless the samples
    /// are interval means.
    last_torque: f64,
    /// Filtered state x̂⁺ of the last sample.
    x_post: StateVector,
    synced: bool,
    since_sync: f64,
    /// Running mean (over one error time constant) of ỹᵀ S⁻¹ ỹ / 2.
    innovation_mean: f64,
    /// How long the rack has been quasi-static [s].
    static_for: f64,
}

impl RackForceObserver {
    pub fn new(p: &Params, dt: f64) -> Self {
        let model = ActuatorModel::new(p);
        let noise = NoiseModel::from_params(p);
        let design = ObserverDesign::new(&model, &noise, dt);
        Self {
            spare: design,
            learner: NoiseLearner::new(&design.innovation_covariance()),
            design,
            model,
            noise,
            initial: noise,
            scatter: ForceScatter::default(),
            held_torque: HeldTorque::default(),
            tick: dt,
            learning_time: p.eso_noise_learning_time,
            held_input: p.eso_held_input,
            torque_sample: if p.motor_torque_interval_mean {
                TorqueSample::IntervalMean
            } else {
                TorqueSample::Instant
            },
            limits: QuasiStaticLimits::from_params(p),
            x_prior: StateVector::zeros(),
            last_torque: 0.0,
            x_post: StateVector::zeros(),
            synced: false,
            since_sync: 0.0,
            innovation_mean: 1.0,
            static_for: 0.0,
        }
    }

    /// Re-derives the design when the actuator or noise parameters change.
    pub fn set_params(&mut self, p: &Params) {
        self.limits = QuasiStaticLimits::from_params(p);
        self.learning_time = p.eso_noise_learning_time;
        let model = ActuatorModel::new(p);
        let noise = NoiseModel::from_params(p);
        if model != self.model || noise != self.initial {
            self.model = model;
            self.initial = noise;
            self.noise = noise;
            self.design = ObserverDesign::new(&self.model, &self.noise, self.design.dt);
            self.spare = self.design;
            self.learner = NoiseLearner::new(&self.design.innovation_covariance());
            self.scatter = ForceScatter::default();
            self.held_torque = HeldTorque::default();
            self.since_sync = 0.0;
        }
    }

    /// The noise the current design is for (learned from the innovations).
    pub fn noise(&self) -> &NoiseModel {
        &self.noise
    }

    /// Re-derives the design for `noise` at the current interval; the other interval's
    /// design is solved again when next needed.
    fn redesign(&mut self, noise: NoiseModel) {
        self.noise = noise;
        self.replace_design(self.design.dt);
    }

    pub fn design(&self) -> &ObserverDesign {
        &self.design
    }

    fn held_time(&self, dt: f64) -> f64 {
        held_time(dt, self.tick)
    }

    /// The design for interval `dt` with the current noise and held-torque error.
    fn solve(&self, dt: f64) -> ObserverDesign {
        ObserverDesign::for_interval(
            &self.model,
            &self.noise,
            dt,
            self.held_time(dt),
            self.held_torque.design_var,
            self.torque_sample,
        )
    }

    /// Replaces the design by the one for interval `dt`; the spare is solved again when next
    /// needed, and the noise learning restarts at the new design's innovations.
    fn replace_design(&mut self, dt: f64) {
        self.design = self.solve(dt);
        self.spare.dt = f64::NAN;
        self.learner
            .restart_at(&self.design.innovation_covariance());
    }

    /// The held torque's error variance the designs allow for [N²·m²].
    pub fn held_torque_var(&self) -> f64 {
        self.held_torque.design_var
    }

    /// The current design allows for a held torque (the interval was held by the host).
    pub fn held_design(&self) -> bool {
        self.design.held_var > 0.0
    }

    /// Learns the held torque's error from the change of T_m over a held interval and
    /// re-derives the design when the learned variance moves a grid step
    /// ([`HeldTorque`]), with `esoHeldInput`. A one-tick interval holds nothing and learns
    /// nothing.
    fn learn_held_torque(&mut self, motor_torque: f64, dt: f64) {
        if !self.held_input || !self.synced || self.held_time(dt) == 0.0 {
            return;
        }
        let change = motor_torque - self.last_torque;
        // The current-sense noise is the sensor's: the parameter, not a learned σ_Tm (which
        // may hold some of the held error itself), as the sample carries it. At a 20 ms host
        // the change of interval means is hardly larger than 2σ_Tm² of one tick's noise, and
        // subtracting that would leave too little to learn from (docs/method.md#held-input).
        let noise_var = self.initial.sigma_torque.powi(2)
            * self
                .torque_sample
                .sensor_noise_share(ticks_in(dt, self.tick));
        if self.held_torque.observe(change, dt, noise_var) {
            self.replace_design(dt);
        }
    }

    /// One sample, `dt` after the previous one: predicts over `dt` with the previous T_m
    /// held (or, with `motorTorqueIntervalMean`, with this sample's T_m, the interval's mean
    /// torque), then corrects with (θ_m, X_r). Returns the filtered rack force F̂_e [N].
    ///
    /// The prediction runs at the sample, not after it, because the time to the next sample
    /// is only known when it arrives (a host's held samples, docs/method.md).
    pub fn step(
        &mut self,
        motor_angle: f64,
        rack_position: f64,
        motor_torque: f64,
        dt: f64,
    ) -> f64 {
        self.learn_held_torque(motor_torque, dt);
        self.use_design(dt);
        if self.synced {
            let input = if self.torque_sample == TorqueSample::IntervalMean {
                motor_torque
            } else {
                self.last_torque
            };
            self.x_prior = self.design.phi * self.x_post + self.design.gamma * input;
        } else {
            // Start (or restart after held input) from the measured positions, at rest,
            // keeping the last force so the output does not jump.
            self.x_prior = StateVector::from([
                motor_angle,
                0.0,
                rack_position,
                0.0,
                self.x_post[FORCE],
                0.0,
            ]);
            self.synced = true;
            self.since_sync = 0.0;
            self.static_for = 0.0;
        }
        let y = nalgebra::Vector2::new(motor_angle, rack_position);
        let mut innovation = y - output_matrix() * self.x_prior;
        let jump = self.is_jump(&innovation);
        if jump {
            // A sensor dropout or glitch, not motion: restart from the measurement at rest,
            // with the force that balances T_m (the last force is stale and rings through
            // ±1e5 N), and count as unsettled again.
            let at_rest = self.model.static_force(motor_torque);
            self.x_prior = StateVector::from([motor_angle, 0.0, rack_position, 0.0, at_rest, 0.0]);
            self.since_sync = 0.0;
            self.static_for = 0.0;
            innovation = nalgebra::Vector2::zeros();
        }
        self.x_post = self.x_prior + self.design.gain * innovation;
        self.last_torque = motor_torque;
        self.since_sync += dt;
        self.track_quasi_static(&innovation, dt);
        if !jump {
            self.learn_noise(&innovation, dt);
        }
        self.x_post[FORCE]
    }

    /// Feeds the force-scatter check this sample's F̂ ([`ForceScatter`]) where the force's users
    /// count it: the rack quasi-static and the car `cornering_steadily` (the rack μ's test; the
    /// table monitor's is alike). A quasi-static rack also carries real force changes, a μ
    /// change or the yaw settling after a steering step, which are not the design's error.
    pub fn observe_scatter(&mut self, cornering_steadily: bool, dt: f64) {
        let counts = cornering_steadily && self.quasi_static();
        // A held-input design's variances are not the measured ones either: its force
        // scatter is observed as a learned design's is (docs/method.md#held-input).
        let scatter_time = if self.learning_time > 0.0 || self.design.held_var == 0.0 {
            self.learning_time
        } else {
            held_torque::LEARNING_TIME
        };
        let long_run = self.design.force_long_run_variance;
        self.scatter
            .observe(self.x_post[FORCE], dt, long_run, counts, scatter_time);
    }

    /// Learns the sensor noise from the innovation while the rack is slow and the observer
    /// settled (a moving rack's innovations carry the force change the model lags), and
    /// re-derives the design when the fitted noise has moved ([`super::noise`]).
    fn learn_noise(&mut self, innovation: &nalgebra::Vector2<f64>, dt: f64) {
        if self.learning_time <= 0.0
            || !self.settled()
            || self.rack_speed().abs() > self.limits.rack_speed
        {
            return;
        }
        let s = self.design.innovation_covariance();
        if !self.learner.observe(innovation, &s, dt, self.learning_time) {
            return;
        }
        let allowance = self.limits.innovation;
        if let Some(noise) = self
            .learner
            .refit(&self.design, &self.noise, &self.initial, allowance)
        {
            self.redesign(noise);
        }
    }

    /// Makes `design` the one for sampling interval `dt`: kept, swapped with the spare, or
    /// solved (the spare keeps the one it replaces).
    fn use_design(&mut self, dt: f64) {
        let held_var = if self.held_time(dt) > 0.0 {
            self.held_torque.design_var
        } else {
            0.0
        };
        let same = |d: &ObserverDesign| {
            (d.dt - dt).abs() <= DESIGN_DT_TOLERANCE * dt && d.held_var == held_var
        };
        if same(&self.design) {
            return;
        }
        if !same(&self.spare) {
            self.spare = self.solve(dt);
        }
        std::mem::swap(&mut self.design, &mut self.spare);
    }

    /// Updates the innovation mean and the quasi-static timer. The mean runs over one error
    /// time constant: long enough that noise alone (mean 1, ≈ 2τ/dt degrees of freedom)
    /// stays far below the limit, short enough to follow the actuator transient.
    fn track_quasi_static(&mut self, innovation: &nalgebra::Vector2<f64>, dt: f64) {
        let s = self.innovation_covariance();
        let nis = s.try_inverse().map_or(0.0, |s_inv| {
            (innovation.transpose() * s_inv * innovation)[0] / 2.0
        });
        let w = dt / (self.design.time_constant() + dt);
        self.innovation_mean += w * (nis - self.innovation_mean);
        let still = self.limits.admit(self.rack_speed(), self.innovation_mean);
        self.static_for = if still { self.static_for + dt } else { 0.0 };
    }

    /// Steady-state innovation covariance of the current design.
    fn innovation_covariance(&self) -> SMatrix<f64, 2, 2> {
        self.design.innovation_covariance()
    }

    /// An innovation beyond [`JUMP_SIGMAS`] of its steady-state 1-σ on either channel.
    fn is_jump(&self, innovation: &nalgebra::Vector2<f64>) -> bool {
        let s = self.innovation_covariance();
        (0..2).any(|i| innovation[i].abs() > JUMP_SIGMAS * s[(i, i)].sqrt())
    }

    /// Input was unusable this sample: keep the last estimate and re-sync on the next good
    /// sample rather than integrating garbage.
    pub fn hold(&mut self) {
        self.synced = false;
    }

    pub fn rack_force(&self) -> f64 {
        self.x_post[FORCE]
    }

    /// Long-run variance of F̂_e's error from sensor noise [N²]
    /// ([`ObserverDesign::force_long_run_variance`]).
    pub fn force_long_run_variance(&self) -> f64 {
        self.design.force_long_run_variance * self.scatter_factor()
    }

    /// The same for the μ-change test's short mean
    /// ([`ObserverDesign::force_short_run_variance`]).
    pub fn force_short_run_variance(&self) -> f64 {
        self.design.force_short_run_variance * self.scatter_factor()
    }

    /// The same for the table monitor's rate tests, the pair's and the window's
    /// ([`ObserverDesign::force_pair_variance`]).
    pub fn force_rate_variances(&self) -> (f64, f64) {
        let k = self.scatter_factor();
        (
            self.design.force_pair_variance * k,
            self.design.force_window_variance * k,
        )
    }

    /// 1-σ of F̂_e from the design covariance [N].
    pub fn force_std(&self) -> f64 {
        (self.design.p_post[(FORCE, FORCE)] * self.scatter_factor()).sqrt()
    }

    /// The observed scatter of the force mean over the design's ([`ForceScatter`]), once the
    /// noise is learned; with the parameters' own noise the design's variances stand
    /// (docs/method.md#rack-sigma measured them).
    fn scatter_factor(&self) -> f64 {
        if self.noise == self.initial && self.design.held_var == 0.0 {
            1.0
        } else {
            self.scatter.ratio
        }
    }

    /// Settled once it has run on good input for five slowest error time constants.
    pub fn settled(&self) -> bool {
        self.synced && self.since_sync >= SETTLE_TIME_CONSTANTS * self.design.time_constant()
    }

    /// Estimated rack speed Ẋ_r [m/s].
    pub fn rack_speed(&self) -> f64 {
        self.x_post[3]
    }

    /// Running mean of the normalized innovation squared per channel (≈ 1 when the
    /// actuator behaves as the observer's model and noise say).
    pub fn innovation_mean(&self) -> f64 {
        self.innovation_mean
    }

    /// The force is the quasi-static one a rack table stores: settled, and the rack has been
    /// slow with small innovations for the settling allowance ([`QuasiStaticLimits`]).
    pub fn quasi_static(&self) -> bool {
        self.settled() && self.static_for >= SETTLE_TIME_CONSTANTS * self.design.time_constant()
    }

    /// Continuous-time injection gains equivalent to the discrete corrector,
    /// L = Φ K / dt (x̂̇ = A x̂ + b T_m + L (y − C x̂) to first order in dt). Eq. 40's six
    /// gains are Z_1 = L[0,0], Z_2 = L[1,0], Z_3 = L[2,1], Z_4 = L[3,1], Z_5 = L[4,0],
    /// Z_6 = L[4,1]; the Kalman design also fills the cross terms eq. 40 leaves at zero
    /// (L[0..4, other output]) and the Ḟ_e row L[5, ·].
    pub fn injection_gains(&self) -> SMatrix<f64, NX, 2> {
        self.design.phi * self.design.gain / self.design.dt
    }

    /// The dynamic state, in its serialized order; the design follows from the parameters.
    pub fn visit_state<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), String> {
        v.f64s(self.x_prior.as_mut_slice())?;
        v.f64s(self.x_post.as_mut_slice())?;
        v.f64(&mut self.last_torque)?;
        // A held T_m is a sample that passed the input check; anything else is no state
        // this observer reaches.
        if V::LOADING && !validity::motor_torque_is_sane(self.last_torque) {
            return Err(format!(
                "estimator state: held motor torque {} is not a sane sample",
                self.last_torque
            ));
        }
        v.bool(&mut self.synced)?;
        v.f64(&mut self.since_sync)?;
        v.f64(&mut self.innovation_mean)?;
        v.f64(&mut self.static_for)?;
        let before = self.noise;
        v.f64(&mut self.noise.sigma_theta)?;
        v.f64(&mut self.noise.sigma_xr)?;
        v.f64(&mut self.noise.sigma_torque)?;
        self.learner.visit_state(v)?;
        self.scatter.visit_state(v)?;
        let held_before = self.held_torque.design_var;
        self.held_torque
            .visit_state(v, self.initial.sigma_torque.powi(2))?;
        if V::LOADING {
            let (n, i) = (self.noise, self.initial);
            let inside = |x: f64, x0: f64| x >= x0 / NOISE_RANGE && x <= x0 * NOISE_RANGE;
            if !(inside(n.sigma_theta, i.sigma_theta)
                && inside(n.sigma_xr, i.sigma_xr)
                && inside(n.sigma_torque, i.sigma_torque))
            {
                return Err(format!(
                    "estimator state: learned ESO noise ({}, {}, {}) outside the learning range",
                    n.sigma_theta, n.sigma_xr, n.sigma_torque
                ));
            }
            if self.noise != before || self.held_torque.design_var != held_before {
                self.design = self.solve(self.design.dt);
                self.spare.dt = f64::NAN;
            }
        }
        Ok(())
    }
}

/// The part of a sample interval `dt` the host held [s]: all beyond one `tick` (0 at one tick
/// per sample).
pub fn held_time(dt: f64, tick: f64) -> f64 {
    let held = dt - tick;
    if held > DESIGN_DT_TOLERANCE * dt {
        held
    } else {
        0.0
    }
}
