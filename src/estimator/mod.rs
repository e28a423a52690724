//! The segmented road-adhesion estimator: plain Rust, no FFI, no I/O and no heap
//! allocation in [`Estimator::step`].
//!
//! CONTRACT (used by `fmi2`, do not change signatures without updating it):
//! - `Inputs`, `Outputs`, `Segment` as below;
//! - `Estimator::new(Params, RackTable) -> Result<Estimator, String>`;
//! - `Estimator::step(&mut self, &Inputs, dt) -> Outputs` (any dt in [1e-4, 1e-2] s);
//! - `Estimator::outputs(&self) -> Outputs` (last published outputs);
//! - `Estimator::params(&self) -> &Params`, `set_params(&mut self, Params) -> Result<(), String>`
//!   (for tunable changes mid-run; re-derives what depends on them);
//! - `Estimator::save_state(&self, &mut Vec<u8>)` and `load_state(&mut self, &[u8]) -> Result<(), String>`:
//!   the dynamic state only (parameters travel separately), little-endian, self-delimiting.
//! - `rack_table::RackTable::from_json_str(&str) -> Result<RackTable, String>`.

pub mod fusion;
pub mod params;
pub mod rack_mu;
pub mod rack_observer;
pub mod rack_table;
mod state_io;
pub mod tire;
pub mod ukf;
pub mod vehicle;

pub use params::{ParamKind, ParamSpec, Params, PARAMS};
pub use rack_table::RackTable;

use nalgebra::{SMatrix, SVector, Vector3};

use fusion::{RecoveryTimer, SegmentSelector, Source, Weighting};
use rack_mu::RackMuAverage;
use rack_observer::RackForceObserver;
use rack_table::RackMu;
use state_io::{StateReader, StateWriter};
use ukf::{Adaptive, Bounds, SigmaSpread, Ukf};
use vehicle::{LowPass, SlipNoiseEstimator, YawAccelerationFilter};

/// Sensor and actuator signals for one sample (SI units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Inputs {
    /// Front wheel angle δ [rad], positive to the left.
    pub front_wheel_angle: f64,
    /// Longitudinal speed v_x [m/s].
    pub vehicle_speed: f64,
    pub longitudinal_acceleration: f64,
    pub lateral_acceleration: f64,
    pub yaw_rate: f64,
    pub sideslip_angle: f64,
    /// Wheel spin speeds FL, FR, RL, RR [rad/s].
    pub wheel_speed: [f64; 4],
    pub motor_angle: f64,
    pub rack_position: f64,
    pub motor_torque: f64,
}

/// Which method produced `mu`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(i32)]
pub enum Segment {
    #[default]
    Aukf = 0,
    Blend = 1,
    Rack = 2,
}

/// Estimator outputs for one sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outputs {
    /// Fused μ.
    pub mu: f64,
    /// Mean of the four AUKF wheel μ's.
    pub mu_aukf: f64,
    /// AUKF μ per wheel FL, FR, RL, RR.
    pub mu_wheel: [f64; 4],
    /// μ from the rack-force tables.
    pub mu_rack: f64,
    /// 1-σ confidence of the fused μ.
    pub mu_std: f64,
    /// ESO rack force F_e [N].
    pub rack_force: f64,
    pub segment: Segment,
    /// The excitation supports the current estimate.
    pub valid: bool,
}

/// The four-wheel μ filter: 4 states, 3 measurements (a_x, a_y, ṙ), 9 sigma points.
pub type MuFilter = Ukf<4, 3, 9>;

/// Marks the start of a saved estimator state ("RAESTAT1", little-endian).
const STATE_MAGIC: u64 = u64::from_le_bytes(*b"RAESTAT1");

/// Bounds of the Sage–Husa scale s of Q̂ = s·Q. Q̂ may grow 100× (σ per step 10× nominal)
/// but not shrink below the nominal Q: q_μ is the design's bound on how fast the road may
/// change, and a smaller Q̂ fitted to coloured innovations shrank P, and so muStd, below
/// the plain UKF's (peak plant, S2 HIL μ 0.32: 3370 valid samples >10 % off vs 3165).
const Q_HAT_FLOOR: f64 = 1.0;
const Q_HAT_CEILING: f64 = 1.0e2;
/// The AUKF's divergence statistic is averaged over this many of the longer of the two
/// low-pass times the measurement passes through (yaw-acceleration filter, operating point):
/// the innovation's colour and its model-error bursts (measured 10–40 ms on the HIL preset)
/// last about that long, a real μ change longer. 2 (0.1 s): at 1 (50 ms) synthetic 30 ms
/// bursts still fire the test (tests/core_filters.rs); the paper runs give the same
/// steady-state errors for 0.5–2, but at 2 the S2 sim μ 0.85 steering transient no longer
/// fires it and the filter leaves it more slowly (113 valid samples >10 % off vs 2).
const DIVERGENCE_WINDOW_TIME_CONSTANTS: f64 = 2.0;
/// Largest adaptive weighting ρ_k of one step.
const RHO_MAX: f64 = 100.0;
/// The yaw-rate derivative is trusted after this many filter time constants of sane
/// input (e⁻⁵ of a start-up transient left).
const YAW_SETTLE_TIME_CONSTANTS: f64 = 5.0;
/// Averaging time of the normalized innovation squared that scales muStd: long against the
/// yaw-acceleration filter's 20 ms correlation, short against a steering segment.
const CONSISTENCY_WINDOW: f64 = 0.5;
/// One sample's NIS counts at most this much: a single outlier (a 10σ spike) must not flag
/// a whole window as untrusted.
const NIS_CEILING: f64 = 100.0;

/// σ²·(c·11ᵀ + (1 − c)·I): equal variances σ² per wheel, correlation c between wheels.
fn wheel_covariance(variance: f64, correlation: f64) -> SMatrix<f64, 4, 4> {
    (SMatrix::<f64, 4, 4>::repeat(correlation)
        + SMatrix::<f64, 4, 4>::identity() * (1.0 - correlation))
        * variance
}

fn nominal_measurement_noise(p: &Params) -> SMatrix<f64, 3, 3> {
    SMatrix::<f64, 3, 3>::from_diagonal(&Vector3::new(p.r_ax, p.r_ay, p.r_rdot))
}

/// The divergence-averaging window in samples of `dt`.
fn divergence_window(p: &Params, dt: f64) -> f64 {
    DIVERGENCE_WINDOW_TIME_CONSTANTS * p.yaw_acc_tau.max(p.load_tau) / dt
}

fn filter_settings(
    p: &Params,
) -> (
    SMatrix<f64, 4, 4>,
    SMatrix<f64, 3, 3>,
    SigmaSpread,
    Adaptive,
    Bounds,
) {
    let q = wheel_covariance(p.q_mu, p.wheel_corr);
    let r = nominal_measurement_noise(p);
    let spread = SigmaSpread {
        alpha: p.ut_alpha,
        beta: p.ut_beta,
        kappa: p.ut_kappa,
    };
    let adaptive = Adaptive {
        enabled: p.filter_type == 1,
        zeta: p.zeta,
        decay_b: p.decay_b,
        forget_c: p.forget_c,
        rho_max: RHO_MAX,
        q_min: Q_HAT_FLOOR,
        q_max: Q_HAT_CEILING,
        detect_window: divergence_window(p, p.internal_step),
    };
    let bounds = Bounds {
        x_min: p.mu_min,
        x_max: p.mu_max,
        p_max: p.p0.max(1.0),
    };
    (q, r, spread, adaptive, bounds)
}

/// The segmented estimator: AUKF at small steering angles, rack force at large ones.
#[derive(Clone, Debug)]
pub struct Estimator {
    params: Params,
    table: RackTable,
    filter: MuFilter,
    observer: RackForceObserver,
    yaw_acc: YawAccelerationFilter,
    /// Low-passed (a_x, a_y, r, v_x, ω_fl, ω_fr, ω_rl, ω_rr): the operating point at which
    /// loads, slips and H are evaluated. δ and β stay raw: a lagging δ in a steering step
    /// makes α too small while a_y already responds, which threw μ to its upper clamp.
    operating_point: LowPass<8>,
    /// Online error covariance of the operating point's slip ratios.
    slip_noise: SlipNoiseEstimator,
    /// Running mean of the AUKF's normalized innovation squared ỹᵀ P_yy⁻¹ ỹ / 3 (1 when the
    /// filter's covariance is consistent with what it observes).
    consistency: f64,
    /// Friction utilisation √(a_x² + a_y²)/(μ̂ g) at the operating point, in [0, 1].
    utilisation: f64,
    selector: SegmentSelector,
    recovery: RecoveryTimer,
    /// How long the AUKF has been updating without a break. One update can swing μ̂ and
    /// shrink σ at once (the first sample after a steering step), so the AUKF source counts
    /// as supported only after `recoveryTime` of continuous updates, like the input check.
    aukf_support: RecoveryTimer,
    /// μ identified from the rack force and its 1-σ (held while not identifiable).
    rack_mu: RackMuAverage,
    outputs: Outputs,
    steps: u64,
}

impl Estimator {
    pub fn new(params: Params, table: RackTable) -> Result<Estimator, String> {
        params.validate()?;
        let (q, r, spread, adaptive, bounds) = filter_settings(&params);
        let x0 = SVector::<f64, 4>::repeat(params.mu_init);
        let p0 = wheel_covariance(params.p0, params.wheel_corr);
        let filter = Ukf::new(x0, p0, q, r, spread, adaptive, bounds);
        let mut e = Estimator {
            observer: RackForceObserver::new(&params, params.internal_step),
            filter,
            yaw_acc: YawAccelerationFilter::default(),
            operating_point: LowPass::default(),
            slip_noise: SlipNoiseEstimator::default(),
            consistency: 1.0,
            utilisation: 0.0,
            selector: SegmentSelector::default(),
            recovery: RecoveryTimer::default(),
            aukf_support: RecoveryTimer::default(),
            rack_mu: RackMuAverage::new(
                params.mu_init.clamp(params.mu_min, params.mu_max),
                params.p0.sqrt(),
            ),
            outputs: Outputs::default(),
            steps: 0,
            params,
            table,
        };
        e.outputs = e.publish(
            Weighting {
                w_rack: 0.0,
                segment: Segment::Aukf,
            },
            false,
            false,
        );
        Ok(e)
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Replaces the parameters (e.g. tunables changed between steps) and re-derives the
    /// filter settings and the observer design; the dynamic state is kept.
    pub fn set_params(&mut self, params: Params) -> Result<(), String> {
        params.validate()?;
        let (q, r, spread, adaptive, bounds) = filter_settings(&params);
        self.filter.q = q;
        self.filter.r = r;
        self.filter.set_spread(spread);
        self.filter.adaptive = adaptive;
        self.filter.bounds = bounds;
        self.observer.set_params(&params);
        self.params = params;
        Ok(())
    }

    pub fn outputs(&self) -> Outputs {
        self.outputs
    }

    pub fn rack_table(&self) -> &RackTable {
        &self.table
    }

    pub fn filter(&self) -> &MuFilter {
        &self.filter
    }

    pub fn observer(&self) -> &RackForceObserver {
        &self.observer
    }

    /// One sample. Unusable input (non-finite, absurd, or a bad `dt`) never reaches the
    /// filters or the outputs: the last outputs are held with `valid = false`, and validity
    /// returns only after `recoveryTime` of sane input.
    pub fn step(&mut self, u: &Inputs, dt: f64) -> Outputs {
        let sane = fusion::inputs_are_sane(u) && dt.is_finite() && dt > 0.0;
        let dt = if sane { dt.clamp(1.0e-4, 1.0e-2) } else { 0.0 };
        self.recovery.observe(sane, dt);
        self.steps += 1;
        if !sane {
            self.observer.hold();
            self.yaw_acc.reset();
            self.operating_point.reset();
            self.aukf_support.observe(false, 0.0);
            self.outputs.valid = false;
            return self.outputs;
        }
        let force = self
            .observer
            .step(u.motor_angle, u.rack_position, u.motor_torque, dt);
        let yaw_acc = self.yaw_acc.update(u.yaw_rate, dt, self.params.yaw_acc_tau);
        let operating_point = self.operating_point.update(
            vehicle::operating_point_signals(u),
            dt,
            self.params.load_tau,
        );
        let aukf_updated = self.step_aukf(u, yaw_acc, operating_point, dt);
        self.aukf_support.observe(aukf_updated, dt);
        let aukf_valid = aukf_updated && self.aukf_support.recovered(&self.params);
        let rack_valid = self.step_rack(u, force, dt);
        let weighting = self.selector.weigh(u.front_wheel_angle.abs(), &self.params);
        self.outputs = self.publish(weighting, aukf_valid, rack_valid);
        self.outputs
    }

    /// AUKF predict + update when the excitation gate allows it; otherwise μ is held and
    /// its covariance ages. Returns whether the estimate is supported this sample.
    /// H and R: [`vehicle::Measurement`].
    fn step_aukf(&mut self, u: &Inputs, yaw_acc: f64, operating_point: [f64; 8], dt: f64) -> bool {
        let p = &self.params;
        let yaw_settled = self.recovery.sane_for >= YAW_SETTLE_TIME_CONSTANTS * p.yaw_acc_tau;
        let (a_x, a_y) = (u.longitudinal_acceleration, u.lateral_acceleration);
        let v_x = u.vehicle_speed;
        let mu_hat = self.filter.x.mean();
        self.utilisation = (operating_point[0].hypot(operating_point[1])
            / (mu_hat.max(p.mu_min) * p.gravity))
            .clamp(0.0, 1.0);
        let model = vehicle::Measurement::build(p, u, &operating_point, &mut self.slip_noise, dt);
        let (h, r) = (
            model.h,
            model.noise(&nominal_measurement_noise(p), &self.filter.x),
        );
        let mut sensitivity = 0.0;
        // Sensitivity: how many measurement-noise σ a unit change of the common μ moves y,
        // ‖R^{-1/2} H 1‖. Forces that are mostly slip noise (or unmodelled drag balanced by
        // a tiny drive slip) do not count.
        if let Some(chol) = r.cholesky() {
            let h1 = h * SVector::<f64, 4>::repeat(1.0);
            sensitivity = chol
                .l()
                .solve_lower_triangular(&h1)
                .map_or(0.0, |z| z.norm());
        }
        let gate = fusion::aukf_excitation(p, v_x, sensitivity, a_x, a_y, mu_hat);
        if gate.is_err() || !yaw_settled {
            self.filter.age();
            return false;
        }
        let y = Vector3::new(a_x, a_y, yaw_acc);
        self.filter.r = r;
        // The window is a time; a host may step at any dt.
        self.filter.adaptive.detect_window = divergence_window(p, dt);
        // Process: the common μ is a random walk; each wheel's deviation from it decays
        // with `wheelSplitTime` (deviation from the paper's pure random walk). Measurement
        // y = H μ (linear in μ: F = μ F0).
        let decay = (-dt / p.split_tau).exp();
        self.filter.predict(|x| {
            let mean = x.mean();
            x.map(|v| mean + (v - mean) * decay)
        });
        let updated = self.filter.update(&y, |x| h * x);
        if updated {
            let w = dt / (CONSISTENCY_WINDOW + dt);
            self.consistency += w * (self.filter.nis.min(NIS_CEILING) - self.consistency);
        }
        updated
    }

    /// Inverts the observed rack force through the table and averages the result over the
    /// current quasi-static stretch ([`RackMuAverage`]); holds the last μ where it is not
    /// identifiable, the car reverses, or the ESO force is not the quasi-static force the
    /// tables store (steering transient, observer not settled).
    fn step_rack(&mut self, u: &Inputs, force: f64, dt: f64) -> bool {
        let p = &self.params;
        let d = u.front_wheel_angle;
        // Tables hold F_e at +|δ|; fold the sign so a left and a right turn read alike.
        let folded = if d < 0.0 { -force } else { force };
        let usable = u.vehicle_speed >= 0.0 && self.observer.quasi_static();
        let inverted = if usable {
            self.table
                .invert(folded, d.abs(), u.vehicle_speed, p.force_resolution)
        } else {
            RackMu::NotIdentifiable
        };
        match inverted {
            RackMu::Identified { mu, dmu_dforce } => {
                // Force uncertainty: the ESO's noise as it survives the mean, plus the table's
                // own measured error (`rackTableForceError`: calibration sweep vs held state
                // and interpolation between the curves), which no averaging removes.
                let o = &self.observer;
                let (var, long_run) = (o.force_std().powi(2), o.force_long_run_variance());
                self.rack_mu.update(
                    mu.clamp(p.mu_min, p.mu_max),
                    dmu_dforce,
                    var,
                    long_run,
                    p.table_force_error,
                    dt,
                );
                true
            }
            RackMu::NotIdentifiable => {
                self.rack_mu.interrupt();
                false
            }
        }
    }

    fn publish(&self, w: Weighting, aukf_valid: bool, rack_valid: bool) -> Outputs {
        let x = &self.filter.x;
        let aukf = Source {
            mu: x.mean(),
            // Variance of the mean of the four wheels, 1ᵀ P 1 / 16, scaled by the innovation
            // consistency when that says the filter is overconfident (covariance matching):
            // P alone trusts the model, and a biased H (slip noise, unmodelled forces) shows
            // only as innovations larger than P_yy predicts.
            // Plus the tire-model bias bound μ̂·tireModelError·utilisation: a Dugoff curve
            // fitted to another tire's forces is off by a share of μ that grows with how far
            // into the curve the tire works, and no number of samples averages that away.
            std: (self.filter.p.sum() / 16.0 * self.consistency.max(1.0))
                .max(0.0)
                .sqrt()
                .hypot(x.mean() * self.params.tire_model_error * self.utilisation),
            valid: aukf_valid,
        };
        let rack = Source {
            mu: self.rack_mu.mu,
            std: self.rack_mu.std,
            valid: rack_valid,
        };
        let w = fusion::variance_weighted(w, &aukf, &rack, &self.params);
        let fused = fusion::fuse(aukf, rack, &w);
        Outputs {
            mu: fused.mu,
            mu_aukf: aukf.mu,
            mu_wheel: [x[0], x[1], x[2], x[3]],
            mu_rack: self.rack_mu.mu,
            mu_std: fused.std,
            rack_force: self.observer.rack_force(),
            segment: w.segment,
            // σ limits: absolute, and relative to μ̂ (the paper's ±10 % claim needs 2σ inside it).
            valid: fused.valid
                && self.recovery.recovered(&self.params)
                && fused.std <= self.params.max_valid_std
                && fused.std <= self.params.max_valid_rel_std * fused.mu,
        }
    }

    /// Appends the dynamic state: magic, payload length in bytes, then the payload words.
    pub fn save_state(&self, out: &mut Vec<u8>) {
        let start = out.len();
        let mut w = StateWriter::new(out);
        w.u64(STATE_MAGIC);
        w.u64(0); // payload length, patched below
        w.u64(self.steps);
        w.f64(self.recovery.sane_for);
        w.f64(self.aukf_support.sane_for);
        self.filter.save(&mut w);
        self.observer.save(&mut w);
        w.f64s(&self.yaw_acc.words());
        self.operating_point.save(&mut w);
        self.slip_noise.save(&mut w);
        w.f64(self.consistency);
        w.f64(self.utilisation);
        w.f64(self.selector.play);
        w.bool(self.selector.primed);
        self.rack_mu.save(&mut w);
        let o = &self.outputs;
        w.f64s(&[o.mu, o.mu_aukf]);
        w.f64s(&o.mu_wheel);
        w.f64s(&[o.mu_rack, o.mu_std, o.rack_force]);
        w.u64(o.segment as u64);
        w.bool(o.valid);
        let payload = (out.len() - start - 16) as u64;
        out[start + 8..start + 16].copy_from_slice(&payload.to_le_bytes());
    }

    /// Restores a state written by [`Estimator::save_state`]; rejects a buffer of the wrong
    /// length or format without touching the current state.
    pub fn load_state(&mut self, data: &[u8]) -> Result<(), String> {
        let mut expected = Vec::new();
        self.save_state(&mut expected);
        if data.len() != expected.len() {
            return Err(format!(
                "estimator state has {} bytes, expected {} (saved by a different build?)",
                data.len(),
                expected.len()
            ));
        }
        let mut r = StateReader::new(data);
        if r.u64()? != STATE_MAGIC {
            return Err("estimator state does not start with the RAESTAT1 marker".into());
        }
        let payload = r.u64()? as usize;
        if payload != r.remaining() {
            return Err(format!(
                "estimator state declares {payload} payload bytes but holds {}",
                r.remaining()
            ));
        }
        let mut next = self.clone();
        next.steps = r.u64()?;
        next.recovery.sane_for = r.f64()?;
        next.aukf_support.sane_for = r.f64()?;
        next.filter.load(&mut r)?;
        next.observer.load(&mut r)?;
        let mut words = [0.0; 3];
        r.f64s(&mut words)?;
        next.yaw_acc = YawAccelerationFilter::from_words(words);
        next.operating_point.load(&mut r)?;
        next.slip_noise.load(&mut r)?;
        next.consistency = r.f64()?;
        next.utilisation = r.f64()?;
        next.selector.play = r.f64()?;
        next.selector.primed = r.bool()?;
        next.rack_mu
            .load(&mut r, next.params.mu_min, next.params.mu_max)?;
        let o = &mut next.outputs;
        o.mu = r.f64()?;
        o.mu_aukf = r.f64()?;
        r.f64s(&mut o.mu_wheel)?;
        o.mu_rack = r.f64()?;
        o.mu_std = r.f64()?;
        o.rack_force = r.f64()?;
        o.segment = match r.u64()? {
            0 => Segment::Aukf,
            1 => Segment::Blend,
            2 => Segment::Rack,
            s => return Err(format!("estimator state: segment {s} is not 0, 1 or 2")),
        };
        o.valid = r.bool()?;
        *self = next;
        Ok(())
    }

    /// Number of samples stepped so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }
}
