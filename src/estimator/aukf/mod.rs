//! The AUKF path: the four-wheel μ filter's set-up from the parameters, one sample's
//! excitation gate ([`aukf_excitation`]) and update, and the 1-σ it publishes. The filter
//! itself is [`ukf`], the vehicle model it runs on [`vehicle`].

use nalgebra::{SMatrix, SVector, Vector3};

pub mod ukf;
pub mod vehicle;

use super::params::Params;
use super::signals::{Inputs, Source};
use super::state_io::StateVisitor;
use super::tire::TireModel;
use super::validity::RecoveryTimer;
use ukf::{Adaptive, Bounds, SigmaSpread, Ukf};
use vehicle::{LowPass, SlipNoiseEstimator, YawAccelerationFilter};

/// Why the AUKF may not move μ this sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hold {
    /// v_x below `minSpeed`, standstill or reversing: slip quantities are undefined.
    Speed,
    /// ‖R^{-1/2} H 1‖ below `minSensitivity`: the measurement barely depends on μ.
    Sensitivity,
    /// Friction utilisation below `minTireUtilisation`: a physical tire is in its linear
    /// range, where the force does not depend on μ at all.
    Utilisation,
}

/// The AUKF's excitation gate (the paper has none: docs/method.md#excitation-gate).
/// Friction utilisation is measured at the vehicle level,
/// sqrt(a_x² + a_y²)/(μ̂ g) with μ̂ the current mean estimate: it needs no tire model, and
/// it is exactly what a μ-scaled plant ("force" mode, set minTireUtilisation = 0) does not
/// need. Using μ̂ means a μ over-estimate under-reads utilisation, so the gate errs on the
/// side of holding.
pub fn aukf_excitation(
    p: &Params,
    v_x: f64,
    sensitivity: f64,
    a_x: f64,
    a_y: f64,
    mu_hat: f64,
) -> Result<(), Hold> {
    if v_x.is_nan() || v_x < p.min_speed || v_x <= 0.0 {
        return Err(Hold::Speed);
    }
    if sensitivity.is_nan() || sensitivity < p.min_sensitivity {
        return Err(Hold::Sensitivity);
    }
    let utilisation = a_x.hypot(a_y) / (mu_hat.max(p.mu_min) * p.gravity);
    if utilisation.is_nan() || utilisation < p.min_tire_utilisation {
        return Err(Hold::Utilisation);
    }
    Ok(())
}

/// The four-wheel μ filter: 4 states, 3 measurements (a_x, a_y, ṙ), 9 sigma points.
pub type MuFilter = Ukf<4, 3, 9>;

/// Bounds of the Sage–Husa scale s of Q̂ = s·Q. Q̂ may grow 100× (σ per step 10× nominal)
/// but not shrink below the nominal Q: q_μ is the design's bound on how fast the road may
/// change, and a smaller Q̂ fitted to coloured innovations shrinks P, and so muStd, below
/// the plain UKF's (docs/method.md#sage-husa).
const Q_HAT_FLOOR: f64 = 1.0;
const Q_HAT_CEILING: f64 = 1.0e2;
/// The AUKF's divergence statistic is averaged over this many of the longer of the two
/// low-pass times the measurement passes through (yaw-acceleration filter, operating point):
/// the innovation's colour and its model-error bursts last about that long, a real μ change
/// longer. The choice of 2 (0.1 s) trades two failure modes (docs/method.md#divergence-test).
const DIVERGENCE_WINDOW_TIME_CONSTANTS: f64 = 2.0;
/// Largest adaptive weighting ρ_k of one step.
const RHO_MAX: f64 = 100.0;
/// Averaging time of the normalized innovation squared that scales muStd: long against the
/// yaw-acceleration filter's 20 ms correlation, short against a steering segment.
const CONSISTENCY_WINDOW: f64 = 0.5;
/// One sample's NIS counts at most this much: a single outlier (a 10σ spike) must not flag
/// a whole window as untrusted.
const NIS_CEILING: f64 = 100.0;
/// Time constant [s] of the recent mean of μ̂, whose distance from μ̂ enters muStd: the
/// divergence test's window, so a jump within it counts, a drift over a steering segment
/// hardly does (docs/method.md#mu-change-aukf).
const RECENT_MU_TIME: f64 = 0.1;

/// σ²·(c·11ᵀ + (1 − c)·I): equal variances σ² per wheel, correlation c between wheels.
fn wheel_covariance(variance: f64, correlation: f64) -> SMatrix<f64, 4, 4> {
    (SMatrix::<f64, 4, 4>::repeat(correlation)
        + SMatrix::<f64, 4, 4>::identity() * (1.0 - correlation))
        * variance
}

fn nominal_measurement_noise(p: &Params) -> SMatrix<f64, 3, 3> {
    SMatrix::<f64, 3, 3>::from_diagonal(&Vector3::new(
        p.meas_noise_ax,
        p.meas_noise_ay,
        p.meas_noise_yaw_acc,
    ))
}

/// The divergence-averaging window in samples of `dt`.
fn divergence_window(p: &Params, dt: f64) -> f64 {
    DIVERGENCE_WINDOW_TIME_CONSTANTS * p.yaw_acc_filter_time.max(p.load_transfer_filter_time) / dt
}

/// The filter's settings derived from the parameters.
struct FilterSettings {
    q: SMatrix<f64, 4, 4>,
    r: SMatrix<f64, 3, 3>,
    spread: SigmaSpread,
    adaptive: Adaptive,
    bounds: Bounds,
}

impl FilterSettings {
    fn from_params(p: &Params) -> Self {
        Self {
            q: wheel_covariance(p.process_noise_mu, p.wheel_mu_correlation),
            r: nominal_measurement_noise(p),
            spread: SigmaSpread {
                alpha: p.ut_alpha,
                beta: p.ut_beta,
                kappa: p.ut_kappa,
            },
            adaptive: Adaptive {
                enabled: p.filter_type == 1,
                zeta: p.divergence_threshold,
                decay_b: p.innovation_decay,
                forget_c: p.forgetting_factor,
                rho_max: RHO_MAX,
                q_min: Q_HAT_FLOOR,
                q_max: Q_HAT_CEILING,
                detect_window: divergence_window(p, p.internal_step_size),
            },
            bounds: Bounds {
                x_min: p.mu_min,
                x_max: p.mu_max,
                p_max: p.mu_initial_variance.max(1.0),
            },
        }
    }
}

/// Sensitivity of the measurement to the common μ: how many measurement-noise σ a unit
/// change of it moves y, ‖R^{-1/2} H 1‖ (0 when R is not positive definite). Forces that
/// are mostly slip noise (or unmodelled drag balanced by a tiny drive slip) do not count.
fn sensitivity(h: &vehicle::MeasurementMatrix, r: &SMatrix<f64, 3, 3>) -> f64 {
    let Some(chol) = r.cholesky() else {
        return 0.0;
    };
    let h1 = h * SVector::<f64, 4>::repeat(1.0);
    chol.l()
        .solve_lower_triangular(&h1)
        .map_or(0.0, |z| z.norm())
}

/// The AUKF path's state: the filter, the signal conditioning in front of it and the
/// statistics behind its σ.
#[derive(Clone, Debug)]
pub struct Aukf {
    pub(super) filter: MuFilter,
    /// The F0 model (`tireModel`), fixed for the instance's life.
    tire: TireModel,
    pub(super) yaw_acc: YawAccelerationFilter,
    /// Low-passed (a_x, a_y, r, v_x, ω_fl, ω_fr, ω_rl, ω_rr): the operating point at which
    /// loads, slips and H are evaluated ([`vehicle::Slips`]).
    pub(super) operating_point: LowPass<8>,
    /// Online error covariance of the operating point's slip ratios.
    pub(super) slip_noise: SlipNoiseEstimator,
    /// Running mean of the AUKF's normalized innovation squared ỹᵀ P_yy⁻¹ ỹ / 3 (1 when the
    /// filter's covariance is consistent with what it observes).
    pub(super) consistency: f64,
    /// Friction utilisation √(a_x² + a_y²)/(μ̂ g) at the operating point, in [0, 1].
    pub(super) utilisation: f64,
    /// How long the AUKF has been updating without a break. One update can swing μ̂ and
    /// shrink σ at once (the first sample after a steering step), so the AUKF source counts
    /// as supported only after `recoveryTime` of continuous updates, like the input check.
    pub(super) support: RecoveryTimer,
    /// Mean of μ̂ over the last [`RECENT_MU_TIME`].
    pub(super) recent_mu: f64,
}

impl Aukf {
    pub fn new(p: &Params, tire: TireModel) -> Self {
        let s = FilterSettings::from_params(p);
        let x0 = SVector::<f64, 4>::repeat(p.mu_initial);
        let p0 = wheel_covariance(p.mu_initial_variance, p.wheel_mu_correlation);
        Self {
            filter: Ukf::new(x0, p0, s.q, s.r, s.spread, s.adaptive, s.bounds),
            tire,
            yaw_acc: YawAccelerationFilter::default(),
            operating_point: LowPass::default(),
            slip_noise: SlipNoiseEstimator::default(),
            consistency: 1.0,
            utilisation: 0.0,
            support: RecoveryTimer::default(),
            recent_mu: p.mu_initial,
        }
    }

    /// Re-derives the filter settings from new parameters; the dynamic state is kept.
    pub fn set_params(&mut self, p: &Params) {
        let s = FilterSettings::from_params(p);
        let f = &mut self.filter;
        f.q = s.q;
        f.r = s.r;
        f.set_spread(s.spread);
        f.adaptive = s.adaptive;
        f.bounds = s.bounds;
    }

    pub fn filter(&self) -> &MuFilter {
        &self.filter
    }

    /// Unusable input: the signal conditioning forgets its history and the support timer
    /// restarts; μ and its covariance are held.
    pub fn hold(&mut self) {
        self.yaw_acc.reset();
        self.operating_point.reset();
        self.support.observe(false, 0.0);
    }

    /// One sample: AUKF predict + update when the excitation gate allows it (and the yaw
    /// acceleration has settled); otherwise μ is held and its covariance ages. Returns
    /// whether the AUKF source is supported this sample.
    pub fn step(&mut self, p: &Params, u: &Inputs, yaw_settled: bool, dt: f64) -> bool {
        let yaw_acc = self.yaw_acc.update(u.yaw_rate, dt, p.yaw_acc_filter_time);
        let op = self.operating_point.update(
            vehicle::operating_point_signals(u),
            dt,
            p.load_transfer_filter_time,
        );
        let updated = self.update(p, u, yaw_acc, &op, yaw_settled, dt);
        // A fired divergence test (a change of μ, docs/method.md#mu-change-aukf) restarts the
        // support time, like a break in the updates: the inflated P must re-converge first.
        self.support.observe(updated && !self.filter.diverged, dt);
        let mu = self.filter.x.mean();
        self.recent_mu += dt / (RECENT_MU_TIME + dt) * (mu - self.recent_mu);
        updated && self.support.recovered(p)
    }

    fn update(
        &mut self,
        p: &Params,
        u: &Inputs,
        yaw_acc: f64,
        op: &[f64; 8],
        yaw_settled: bool,
        dt: f64,
    ) -> bool {
        // processNoiseMu is per internal tick; a sample `dt` apart carries dt / Ts of it.
        self.filter.q = wheel_covariance(
            p.process_noise_mu * dt / p.internal_step_size,
            p.wheel_mu_correlation,
        );
        let (a_x, a_y) = (u.longitudinal_acceleration, u.lateral_acceleration);
        let mu_hat = self.filter.x.mean();
        self.utilisation =
            (op[0].hypot(op[1]) / (mu_hat.max(p.mu_min) * p.gravity)).clamp(0.0, 1.0);
        let model = self.slip_noise.update_and_measure(p, &self.tire, u, op, dt);
        let (h, r) = (
            model.h,
            model.noise(&nominal_measurement_noise(p), &self.filter.x),
        );
        let sensitivity = sensitivity(&h, &r);
        let gate = aukf_excitation(p, u.vehicle_speed, sensitivity, a_x, a_y, mu_hat);
        if gate.is_err() || !yaw_settled {
            self.filter.age();
            return false;
        }
        let y = Vector3::new(a_x, a_y, yaw_acc);
        self.filter.r = r;
        // The window is a time; a host may step at any dt.
        self.filter.adaptive.detect_window = divergence_window(p, dt);
        // Process: the common μ is a random walk; each wheel's deviation from it decays
        // with `wheelSplitTime` (deviation: docs/method.md#prior). Measurement y = H μ
        // (linear in μ: F = μ F0).
        let decay = (-dt / p.wheel_split_time).exp();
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

    /// The AUKF's μ (the mean of the wheels) and its 1-σ for fusion (deviations:
    /// docs/method.md#consistency-sigma and #tire-model-bound).
    ///
    /// The variance of the mean of the four wheels, 1ᵀ P 1 / 16, is scaled by the innovation
    /// consistency when that says the filter is overconfident (covariance matching): P alone
    /// trusts the model, and a biased H (slip noise, unmodelled forces) shows only as
    /// innovations larger than P_yy predicts. Added to it is the tire-model bias bound
    /// μ̂·tireModelError·utilisation: a Dugoff curve fitted to another tire's forces is off
    /// by a share of μ that grows with how far into the curve the tire works, and no number
    /// of samples averages that away. Added too is μ̂'s distance from its recent mean: an
    /// estimate that moved that far within 0.1 s (a change of μ, a burst of model error) is
    /// at least that uncertain (docs/method.md#mu-change-aukf).
    pub fn source(&self, p: &Params, valid: bool) -> Source {
        let x = &self.filter.x;
        Source {
            mu: x.mean(),
            std: (self.filter.p.sum() / 16.0 * self.consistency.max(1.0))
                .max(0.0)
                .sqrt()
                .hypot(self.tire_model_bias(p, x.mean()))
                .hypot(x.mean() - self.recent_mu),
            valid,
        }
    }

    /// The tire model's bias bound on μ̂ = `mean`: Dugoff's grows with the utilisation
    /// (`tireModelError`), a `.tir` file's fit error holds at every utilisation
    /// (`tireFileError`, docs/method.md#tire-file-error). Multiplied left to right
    /// (μ̂ · error · utilisation): the order is part of the published bits.
    fn tire_model_bias(&self, p: &Params, mean: f64) -> f64 {
        match self.tire {
            TireModel::Dugoff { .. } => mean * p.tire_model_error * self.utilisation,
            TireModel::MagicFormula(_) => mean * p.tire_file_error,
        }
    }

    /// The signal conditioning and σ statistics, in their serialized order (the filter and
    /// the support timer are visited by the estimator, where the format places them).
    pub fn visit_conditioning<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), String> {
        self.yaw_acc.visit_state(v)?;
        self.operating_point.visit_state(v)?;
        self.slip_noise.visit_state(v)?;
        v.f64(&mut self.consistency)?;
        v.f64(&mut self.utilisation)?;
        v.f64(&mut self.recent_mu)?;
        // A mean of μ̂, which the ranges of muMin, muMax and muInitial keep inside [0, 2].
        if V::LOADING && !(0.0..=2.0).contains(&self.recent_mu) {
            return Err(format!(
                "estimator state: recent AUKF mu {} outside [0, 2]",
                self.recent_mu
            ));
        }
        Ok(())
    }
}
