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
//!   parameters being the initial guess (`eso_noise`, #eso-noise-learning).
//! - over an interval a host held (more than one tick), the design allows for the held
//!   torque's error, learned from the torque samples (`held_input`, #held-input).

use nalgebra::{Matrix2, SMatrix, SVector};

use super::eso_noise::{mean_difference_variance, ForceScatter, NoiseLearner, NOISE_RANGE};
use super::held_input::{self, HeldTorque};
use super::linalg::expm_balanced;
use super::mu_change;
use super::params::Params;
use super::rack_mu;
use super::state_io::StateVisitor;
use super::table_monitor;
use super::validity::{self, QuasiStaticLimits};

/// Observer state count: θ_m, θ̇_m, X_r, Ẋ_r, F_e, Ḟ_e.
pub const NX: usize = 6;
pub type StateMatrix = SMatrix<f64, NX, NX>;
pub type StateVector = SVector<f64, NX>;
type Augmented = SMatrix<f64, { NX + 1 }, { NX + 1 }>;
/// Index of F_e in the state.
pub const FORCE: usize = 4;
const FORCE_RATE: usize = 5;

/// Output matrix C: the ESO measures θ_m (state 0) and X_r (state 2).
fn output_matrix() -> SMatrix<f64, 2, NX> {
    let mut c = SMatrix::<f64, 2, NX>::zeros();
    c[(0, 0)] = 1.0;
    c[(1, 2)] = 1.0;
    c
}

/// Continuous-time actuator model extended by F_e and Ḟ_e (F̈_e = 0): ẋ = A x + b T_m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorModel {
    pub a: StateMatrix,
    pub b: StateVector,
}

impl ActuatorModel {
    pub fn new(p: &Params) -> Self {
        // The plant's symbols (Table 1).
        let (j_m, b_m, k_m) = (p.motor_inertia, p.motor_damping, p.shaft_stiffness);
        let (m_r, b_r) = (p.rack_mass, p.rack_damping);
        let g = p.gearbox_ratio / p.pinion_radius; // rack metres → motor radians
        let mut a = StateMatrix::zeros();
        a[(0, 1)] = 1.0;
        a[(1, 0)] = -k_m / j_m;
        a[(1, 1)] = -b_m / j_m;
        a[(1, 2)] = k_m * g / j_m;
        a[(2, 3)] = 1.0;
        a[(3, 0)] = k_m * g / m_r;
        a[(3, 2)] = -k_m * g * g / m_r;
        a[(3, 3)] = -b_r / m_r;
        a[(3, FORCE)] = -1.0 / m_r;
        a[(FORCE, FORCE_RATE)] = 1.0;
        let mut b = StateVector::zeros();
        b[1] = 1.0 / j_m;
        Self { a, b }
    }

    /// The rack force that balances motor torque `t_m` at rest: F_e = T_m G_m / r_p
    /// (shaft twist K_m⁻¹ T_m, read from A: G_m/r_p = A[1,2] / −A[1,0]).
    pub fn static_force(&self, t_m: f64) -> f64 {
        t_m * self.a[(1, 2)] / -self.a[(1, 0)]
    }

    /// Zero-order-hold discretization over `dt`: x_{k+1} = Φ x_k + Γ T_m,k, from
    /// exp([[A, b], [0, 0]]·dt). Because F_e is a state, a plant simulation with a known,
    /// piecewise-constant rack force uses the same Φ (set x[4] = F_e).
    pub fn discretize(&self, dt: f64) -> (StateMatrix, StateVector) {
        let mut m = Augmented::zeros();
        m.fixed_view_mut::<NX, NX>(0, 0).copy_from(&(self.a * dt));
        m.fixed_view_mut::<NX, 1>(0, NX).copy_from(&(self.b * dt));
        let e = expm_balanced(&m);
        (
            e.fixed_view::<NX, NX>(0, 0).into_owned(),
            e.fixed_view::<NX, 1>(0, NX).into_owned(),
        )
    }
}

/// Noise model that decides the gains (the `eso*` parameters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseModel {
    /// Std of the θ_m and X_r samples.
    pub sigma_theta: f64,
    pub sigma_xr: f64,
    /// Std of the T_m samples (enters the model through Γ).
    pub sigma_torque: f64,
    /// Rack-force random walk: increment variance = force_rate² · dt per step [N²/s · s].
    pub force_rate: f64,
}

impl NoiseModel {
    pub fn from_params(p: &Params) -> Self {
        Self {
            sigma_theta: p.eso_motor_angle_noise,
            sigma_xr: p.eso_rack_position_noise,
            sigma_torque: p.eso_motor_torque_noise,
            force_rate: p.eso_force_rate_noise,
        }
    }
}

/// The discretized observer for one step size: Φ, Γ, the Kalman gain K and what follows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObserverDesign {
    pub dt: f64,
    pub phi: StateMatrix,
    pub gamma: StateVector,
    /// Corrector gain: x̂⁺ = x̂⁻ + K (y − C x̂⁻).
    pub gain: SMatrix<f64, NX, 2>,
    /// Steady-state a-priori and a-posteriori covariances (entry (FORCE, FORCE) of
    /// `p_post` is the F_e variance).
    pub p_prior: StateMatrix,
    pub p_post: StateMatrix,
    /// The design's process and measurement noise covariances.
    pub q: StateMatrix,
    pub r: SMatrix<f64, 2, 2>,
    /// Largest |eigenvalue| of the error dynamics Φ(I − K C).
    pub spectral_radius: f64,
    /// Long-run variance of the F_e error from sensor noise [N²] as the rack μ's mean sees it
    /// (`sensor_long_run_variances`): what that average of F̂_e keeps, over its Σw².
    pub force_long_run_variance: f64,
    /// The same for the μ-change test's short mean ([`mu_change::short_mean_weight`]).
    pub force_short_run_variance: f64,
    /// The same for the table monitor's two rate tests, each as the long-run variance of
    /// white error that would give its rate the variance the design's correlation gives it:
    /// the difference of the [`table_monitor::PRE_MEAN`] and [`table_monitor::SLOW_MEAN`]
    /// means, and the slope over [`table_monitor::RATE_WINDOW`].
    pub force_pair_variance: f64,
    pub force_window_variance: f64,
    /// Variance of the held torque's error the design allows for [N²·m²]: D, the variance
    /// of the change between consecutive samples less their noise (0 at one tick per
    /// sample; docs/method.md#held-input).
    pub held_var: f64,
    /// Its process noise (part of `q`), by what the sample stands for ([`TorqueSample`]).
    pub q_held: StateMatrix,
    /// Share of the current-sense noise variance σ_Tm² one T_m sample carries
    /// (`TorqueSample::sensor_noise_share`): 1 but for an interval mean.
    pub torque_noise_share: f64,
}

/// What the T_m sample of a held interval stands for (docs/method.md#held-input).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TorqueSample {
    /// One tick's torque, held over the interval: its error is bounded by a deviation
    /// held over the part of the interval after the sample, D · Γ(h − tick) Γ(h − tick)ᵀ.
    Instant,
    /// The mean torque over the interval's ticks (`motorTorqueIntervalMean`): what is left
    /// is each tick's deviation from the mean, [`interval_mean_noise`].
    IntervalMean,
}

impl TorqueSample {
    /// Share of one tick's current-sense noise variance a sample over `ticks` ticks carries:
    /// a mean of n ticks' readings holds 1/n of it.
    fn sensor_noise_share(self, ticks: usize) -> f64 {
        match self {
            TorqueSample::Instant => 1.0,
            TorqueSample::IntervalMean => 1.0 / ticks.max(1) as f64,
        }
    }
}

/// Ticks of `tick` [s] in a sampling interval `dt` (a host step's tick sum differs from
/// the multiple in its last bits).
fn ticks_in(dt: f64, tick: f64) -> usize {
    (dt / tick).round() as usize
}

/// Process noise of an interval of `ticks` ticks predicted with its mean torque. The true
/// input moves the state by Σ_k G_k T_k, G_k = Φ_tick^{n−k} Γ_tick; the mean moves it by
/// Σ_k G_k T̄, leaving Σ_k (G_k − Ḡ)(T_k − T̄). For ticks white with variance v (the SbW
/// loop's torque, docs/method.md#held-input) that is v Σ_k (G_k − Ḡ)(G_k − Ḡ)ᵀ, and the
/// means of consecutive intervals differ by D = 2v/n in variance, so v = n D / 2. A smooth
/// torque makes the means differ by more than white ticks of the same spread would, so read
/// this way the variance errs high (a ramp: 6× the Cauchy–Schwarz bound of its effect).
fn interval_mean_noise(
    model: &ActuatorModel,
    tick: f64,
    ticks: usize,
    change_var: f64,
) -> StateMatrix {
    let (phi, gamma) = model.discretize(tick);
    let effects = || std::iter::successors(Some(gamma), move |g| Some(phi * g)).take(ticks);
    let mean = effects().sum::<StateVector>() / ticks as f64;
    let spread = effects()
        .map(|g| (g - mean) * (g - mean).transpose())
        .sum::<StateMatrix>();
    spread * (ticks as f64 * change_var / 2.0)
}

impl ObserverDesign {
    /// Solves the discrete Riccati equation by fixed-point iteration of the Kalman
    /// recursion (Joseph form) until P⁻ stops changing. Convergence is geometric with the
    /// squared closed-loop spectral radius; the cap only guards against a non-stabilizable
    /// model, which the parameter ranges exclude.
    pub fn new(model: &ActuatorModel, noise: &NoiseModel, dt: f64) -> Self {
        Self::for_interval(model, noise, dt, 0.0, 0.0, TorqueSample::Instant)
    }

    /// The design for an interval `dt` of which `held` [s] had no new T_m sample (the host
    /// held it), the held torque's error variance being `held_var` [N²·m²], entering as
    /// `sample` says, and the sample carrying its share of the current-sense noise
    /// (docs/method.md#held-input). `held` = 0, or `held_var` = 0 with an instantaneous
    /// sample, is [`ObserverDesign::new`], bit for bit.
    pub fn for_interval(
        model: &ActuatorModel,
        noise: &NoiseModel,
        dt: f64,
        held: f64,
        held_var: f64,
        sample: TorqueSample,
    ) -> Self {
        let (phi, gamma) = model.discretize(dt);
        let c = output_matrix();
        let r = SMatrix::<f64, 2, 2>::from_diagonal(&nalgebra::Vector2::new(
            noise.sigma_theta.powi(2),
            noise.sigma_xr.powi(2),
        ));
        // T_m noise is held over the sample, so it enters exactly through Γ. Ḟ_e is a
        // random walk of intensity force_rate²/(1 s); integrated once more into F_e it gives
        // the standard integrated-random-walk covariance over dt.
        let torque_noise_share = if held > 0.0 {
            sample.sensor_noise_share(ticks_in(dt, dt - held))
        } else {
            1.0
        };
        let mut q = gamma * gamma.transpose() * (noise.sigma_torque.powi(2) * torque_noise_share);
        let qf = noise.force_rate.powi(2);
        q[(FORCE, FORCE)] += qf * dt.powi(3) / 3.0;
        q[(FORCE, FORCE_RATE)] += qf * dt.powi(2) / 2.0;
        q[(FORCE_RATE, FORCE)] += qf * dt.powi(2) / 2.0;
        q[(FORCE_RATE, FORCE_RATE)] += qf * dt;
        let mut q_held = StateMatrix::zeros();
        let held_var = if held > 0.0 { held_var } else { 0.0 };
        if held_var > 0.0 {
            q_held = match sample {
                TorqueSample::Instant => {
                    let (_, g_held) = model.discretize(held);
                    g_held * g_held.transpose() * held_var
                }
                TorqueSample::IntervalMean => {
                    let tick = dt - held;
                    interval_mean_noise(model, tick, ticks_in(dt, tick), held_var)
                }
            };
            q += q_held;
        }
        let mut p = q;
        let mut gain = SMatrix::<f64, NX, 2>::zeros();
        let mut p_post = q;
        for _ in 0..1_000_000 {
            let s = c * p * c.transpose() + r;
            let s_inv = s.try_inverse().unwrap_or_else(SMatrix::zeros);
            gain = p * c.transpose() * s_inv;
            let ikc = StateMatrix::identity() - gain * c;
            p_post = ikc * p * ikc.transpose() + gain * r * gain.transpose();
            let next = phi * p_post * phi.transpose() + q;
            let next = (next + next.transpose()) * 0.5;
            let change = (0..NX)
                .map(|i| ((next[(i, i)] - p[(i, i)]) / next[(i, i)]).abs())
                .fold(0.0, f64::max);
            p = next;
            if change < 1e-13 {
                break;
            }
        }
        let closed = phi * (StateMatrix::identity() - gain * c);
        let spectral_radius = closed
            .complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max);
        let mut design = Self {
            dt,
            phi,
            gamma,
            gain,
            p_prior: p,
            p_post,
            q,
            r,
            spectral_radius,
            force_long_run_variance: 0.0,
            force_short_run_variance: 0.0,
            force_pair_variance: 0.0,
            force_window_variance: 0.0,
            held_var,
            q_held,
            torque_noise_share,
        };
        let errors = design.sensor_error_correlation(noise);
        design.force_long_run_variance = errors.mean_long_run(dt / rack_mu::averaging_time(dt));
        design.force_short_run_variance = errors.mean_long_run(mu_change::short_mean_weight(dt));
        if held_var > 0.0 {
            // Only a held-input design's rate tests allow for their noise (`table_monitor`).
            design.force_pair_variance = errors.pair_long_run(dt);
            design.force_window_variance = errors.window_long_run(dt);
        }
        design
    }

    /// The filtered force error's autocovariance from sensor noise. With e⁺_{k+1} = A e⁺_k +
    /// (I − KC)Γ n_T − K v, A = (I − KC)Φ, the stationary covariance P_s solves
    /// P_s = A P_s Aᵀ + N and the lag-l covariance is A^l P_s. The design's force drift is
    /// left out: a constant (quasi-static) force has none (docs/method.md#rack-sigma).
    fn sensor_error_correlation(&self, noise: &NoiseModel) -> ErrorCorrelation {
        let c = output_matrix();
        let ikc = StateMatrix::identity() - self.gain * c;
        let a = ikc * self.phi;
        let g = ikc * self.gamma;
        let mut n = g * g.transpose() * (noise.sigma_torque.powi(2) * self.torque_noise_share)
            + self.gain * self.r * self.gain.transpose();
        if self.held_var > 0.0 {
            // The held torque's error is new at every sample, like the sensor noise.
            n += ikc * self.q_held * ikc.transpose();
        }
        ErrorCorrelation {
            a,
            stationary: stationary_covariance(&a, &n, &[FORCE]),
        }
    }

    /// Steady-state innovation covariance S = C P⁻ Cᵀ + R.
    pub fn innovation_covariance(&self) -> Matrix2<f64> {
        let c = output_matrix();
        c * self.p_prior * c.transpose() + self.r
    }

    /// The innovation covariance of this design's gain as four parts: per unit variance of
    /// θ_m noise, X_r noise and T_m current-sense noise (of which a sample carries its
    /// share), and the part of `noise`'s force-rate drift. With
    /// the gain fixed the prior error e⁻_{k+1} = Φ(I − KC) e⁻_k − ΦK v_k + Γ n_T + w_F is
    /// linear in the noise, so S = Σ σ_i² S_i + S_F ([`super::eso_noise::fit`]).
    pub fn innovation_parts(&self, noise: &NoiseModel) -> [Matrix2<f64>; 4] {
        let c = output_matrix();
        let a = self.error_dynamics();
        let phik = self.phi * self.gain;
        let unit = |i: usize| {
            let mut e = Matrix2::zeros();
            e[(i, i)] = 1.0;
            e
        };
        let part = |n: &StateMatrix, direct: Matrix2<f64>| {
            let p = stationary_covariance(&a, n, &[0, 2]);
            c * p * c.transpose() + direct
        };
        let sensor = |i: usize| part(&(phik * unit(i) * phik.transpose()), unit(i));
        let torque = self.gamma * self.gamma.transpose() * self.torque_noise_share;
        let force = self.q - torque * noise.sigma_torque.powi(2);
        [
            sensor(0),
            sensor(1),
            part(&torque, Matrix2::zeros()),
            part(&force, Matrix2::zeros()),
        ]
    }

    /// Error dynamics e⁻_{k+1} = Φ(I − K C) e⁻_k.
    pub fn error_dynamics(&self) -> StateMatrix {
        self.phi * (StateMatrix::identity() - self.gain * output_matrix())
    }

    /// Slowest time constant of the error dynamics [s]: −dt / ln ρ(Φ(I − KC)).
    pub fn time_constant(&self) -> f64 {
        -self.dt / self.spectral_radius.ln()
    }
}

/// The F_e error's autocovariance γ(l) = [A^l P_s]_FF, and the long-run variances the means
/// built on it see (docs/method.md#held-input, *The mean's own noise*). Each is the long-run
/// variance of white error that gives that mean its variance: P⁺ alone would under-read a
/// mean by the error's correlation, and the undiscounted Σ_l γ(l) misreads a mean whose
/// window is not long against it, as at a 20 ms host, where the error of an interval's held
/// torque swings back within a few samples.
struct ErrorCorrelation {
    a: StateMatrix,
    stationary: StateMatrix,
}

impl ErrorCorrelation {
    /// γ(0), the one-sample variance.
    fn variance(&self) -> f64 {
        self.stationary[(FORCE, FORCE)]
    }

    /// Σ_{l≥1} β^l γ(l): βA(I − βA)⁻¹ P_s.
    fn discounted_tail(&self, beta: f64) -> f64 {
        let discounted = self.a * beta;
        (StateMatrix::identity() - discounted)
            .try_inverse()
            .map_or(f64::INFINITY, |inv| {
                (discounted * inv * self.stationary)[(FORCE, FORCE)]
            })
    }

    /// For an exponential mean of weight α: γ(0) + 2 Σ_{l≥1} β^l γ(l), β = 1 − α. The mean's
    /// variance in steady state is exactly this × α / (2 − α), its Σ of squared weights.
    fn mean_long_run(&self, alpha: f64) -> f64 {
        self.variance() + 2.0 * self.discounted_tail(1.0 - alpha)
    }

    /// For the difference of the monitor's two exponential means at interval `dt`:
    /// Var(y_f − y_s) = V_f + V_s − 2 Cov, Cov = α_f α_s / (1 − β_f β_s) · (γ(0) + S_f + S_s)
    /// with S the discounted tails, over what white error of unit long-run variance gives
    /// ([`mean_difference_variance`]).
    fn pair_long_run(&self, dt: f64) -> f64 {
        let weight = |tau: f64| (dt / tau).min(1.0);
        let (fast, slow) = table_monitor::pair_means(dt);
        let (a_f, a_s) = (weight(fast), weight(slow));
        let (s_f, s_s) = (
            self.discounted_tail(1.0 - a_f),
            self.discounted_tail(1.0 - a_s),
        );
        let g0 = self.variance();
        let var = |a: f64, s: f64| a / (2.0 - a) * (g0 + 2.0 * s);
        let cov = a_f * a_s / (1.0 - (1.0 - a_f) * (1.0 - a_s)) * (g0 + s_f + s_s);
        let difference = var(a_f, s_f) + var(a_s, s_s) - 2.0 * cov;
        let white = mean_difference_variance(1.0, dt, fast, slow);
        difference / white
    }

    /// For the least-squares slope over the monitor's window at interval `dt`, its
    /// whole blocks ([`table_monitor::window_samples`]): Σ_ij x_i x_j γ(|i − j|) / Σ x², x the
    /// samples' centred ages, which is what white error of that long-run variance gives the
    /// slope, × Σ x².
    fn window_long_run(&self, dt: f64) -> f64 {
        let n = table_monitor::window_samples(dt).max(2);
        let centre = 0.5 * (n - 1) as f64;
        let x = |i: usize| i as f64 - centre;
        let spread: f64 = (0..n).map(|i| x(i) * x(i)).sum();
        let mut lag = self.stationary.column(FORCE).into_owned();
        let mut sum = 0.0;
        for l in 0..n {
            let weight: f64 = (0..n - l).map(|i| x(i) * x(i + l)).sum();
            sum += if l == 0 { weight } else { 2.0 * weight } * lag[FORCE];
            lag = self.a * lag;
        }
        sum / spread
    }
}

/// The stationary covariance P = Σ_k A^k N A^kᵀ of e_{k+1} = A e_k + n_k (Cov n = N) by Smith
/// doubling (2^j terms after j rounds), until the diagonal entries `watch` stop changing.
fn stationary_covariance(a: &StateMatrix, n: &StateMatrix, watch: &[usize]) -> StateMatrix {
    let mut ak = *a;
    let mut p_s = *n;
    for _ in 0..64 {
        let next = p_s + ak * p_s * ak.transpose();
        ak *= ak;
        let done = watch
            .iter()
            .all(|&i| (next[(i, i)] - p_s[(i, i)]).abs() <= 1e-15 * next[(i, i)]);
        p_s = next;
        if done {
            break;
        }
    }
    p_s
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

    /// The part of interval `dt` the host held [s]: all beyond one tick (0 at one tick per
    /// sample).
    fn held_time(&self, dt: f64) -> f64 {
        let held = dt - self.tick;
        if held > DESIGN_DT_TOLERANCE * dt {
            held
        } else {
            0.0
        }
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
        // may hold some of the held error itself), as the sample carries it. The full σ_Tm²
        // against a 20 ms host's change of interval means (1e-3 N²m², 2σ_Tm² = 8e-4) leaves
        // too little to learn from (docs/method.md#held-input).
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
            held_input::LEARNING_TIME
        };
        let long_run = self.design.force_long_run_variance;
        self.scatter
            .observe(self.x_post[FORCE], dt, long_run, counts, scatter_time);
    }

    /// Learns the sensor noise from the innovation while the rack is slow and the observer
    /// settled (a moving rack's innovations carry the force change the model lags), and
    /// re-derives the design when the fitted noise has moved ([`super::eso_noise`]).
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
