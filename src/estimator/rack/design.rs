//! The ESO's design for one sampling interval (docs/method.md#eso-gains): the actuator
//! model extended by F_e and Ḟ_e, its exact zero-order-hold discretization
//! (#eso-discretization), the steady-state Kalman gain for a noise model, and the long-run
//! variances of the force error the means built on F̂_e see (docs/method.md#rack-sigma). The
//! observer that runs a design is [`super::observer`].

use nalgebra::{Matrix2, SMatrix, SVector};

use super::windows::{self, mean_difference_variance};
use crate::estimator::linalg::expm_balanced;
use crate::estimator::params::Params;

/// Observer state count: θ_m, θ̇_m, X_r, Ẋ_r, F_e, Ḟ_e.
pub const NX: usize = 6;
pub type StateMatrix = SMatrix<f64, NX, NX>;
pub type StateVector = SVector<f64, NX>;
type Augmented = SMatrix<f64, { NX + 1 }, { NX + 1 }>;
/// Index of F_e in the state.
pub const FORCE: usize = 4;
const FORCE_RATE: usize = 5;

/// Output matrix C: the ESO measures θ_m (state 0) and X_r (state 2).
pub(super) fn output_matrix() -> SMatrix<f64, 2, NX> {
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
    /// The same for the μ-change test's short mean ([`windows::short_mean_weight`]).
    pub force_short_run_variance: f64,
    /// The same for the table monitor's two rate tests, each as the long-run variance of
    /// white error that would give its rate the variance the design's correlation gives it:
    /// the difference of the [`windows::PRE_MEAN`] and [`windows::SLOW_MEAN`]
    /// means, and the slope over [`windows::RATE_WINDOW`].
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
    pub(super) fn sensor_noise_share(self, ticks: usize) -> f64 {
        match self {
            TorqueSample::Instant => 1.0,
            TorqueSample::IntervalMean => 1.0 / ticks.max(1) as f64,
        }
    }
}

/// Ticks of `tick` [s] in a sampling interval `dt` (a host step's tick sum differs from
/// the multiple in its last bits).
pub(super) fn ticks_in(dt: f64, tick: f64) -> usize {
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
        design.force_long_run_variance = errors.mean_long_run(dt / windows::averaging_time(dt));
        design.force_short_run_variance = errors.mean_long_run(windows::short_mean_weight(dt));
        if held_var > 0.0 {
            // Only a held-input design's rate tests allow for their noise (`super::steady`).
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
    /// linear in the noise, so S = Σ σ_i² S_i + S_F ([`super::noise::fit`]).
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
        let (fast, slow) = windows::pair_means(dt);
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
    /// whole blocks ([`windows::window_samples`]): Σ_ij x_i x_j γ(|i − j|) / Σ x², x the
    /// samples' centred ages, which is what white error of that long-run variance gives the
    /// slope, × Σ x².
    fn window_long_run(&self, dt: f64) -> f64 {
        let n = windows::window_samples(dt).max(2);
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
