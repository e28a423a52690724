//! The three-DOF four-wheel vehicle model (paper Section 2.2): wheel loads, slip angles and
//! ratios, the measurement matrix H with `[a_x, a_y, ṙ] = H·μ`, and the filtered yaw-rate
//! derivative that provides the measured ṙ. Deviations: docs/method.md#measurement-matrix,
//! #operating-point, #slip-ratio-error and #yaw-acceleration.
//!
//! Frame: x forward, y left, yaw counter-clockwise. Wheel order FL, FR, RL, RR; the left
//! wheels sit at y = +t/2. Only the front wheels steer (δ positive to the left).

use nalgebra::{SMatrix, SVector};

use crate::estimator::params::Params;
use crate::estimator::signals::Inputs;
use crate::estimator::state_io::StateVisitor;
use crate::estimator::tire::dugoff;
use crate::estimator::tire::force::{TireForce, MAX_SLIP_RATIO};
use crate::estimator::tire::TireModel;

/// H: rows a_x, a_y, ṙ; columns the wheel μ's FL, FR, RL, RR.
pub type MeasurementMatrix = SMatrix<f64, 3, 4>;

/// Averaging time of the online slip-noise estimate: 1000 samples at 1 kHz (a ±5 % 1-σ
/// variance estimate) and short against a change of road or speed sensor quality.
pub const SLIP_NOISE_WINDOW: f64 = 1.0;

/// Wheel-centre positions (x_i, y_i) relative to the CG [m].
pub fn wheel_positions(p: &Params) -> [(f64, f64); 4] {
    let half = 0.5 * p.track_width;
    [
        (p.cg_to_front_axle, half),
        (p.cg_to_front_axle, -half),
        (-p.cg_to_rear_axle, half),
        (-p.cg_to_rear_axle, -half),
    ]
}

/// Steer angle of each wheel [rad]: both fronts at δ (no Ackermann, as in the paper).
pub fn wheel_steer(delta: f64) -> [f64; 4] {
    [delta, delta, 0.0, 0.0]
}

/// Vertical loads [N] with quasi-static longitudinal and lateral load transfer.
/// The lateral transfer is split between the axles in proportion to their static load;
/// a left turn (a_y > 0) unloads the left wheels. Loads never go negative (wheel lift).
pub fn wheel_loads(p: &Params, a_x: f64, a_y: f64) -> [f64; 4] {
    let wb = p.cg_to_front_axle + p.cg_to_rear_axle;
    let m = p.vehicle_mass;
    let front = m * (p.gravity * p.cg_to_rear_axle - a_x * p.cg_height) / wb;
    let rear = m * (p.gravity * p.cg_to_front_axle + a_x * p.cg_height) / wb;
    let lat_front = m * a_y * p.cg_height * p.cg_to_rear_axle / (p.track_width * wb);
    let lat_rear = m * a_y * p.cg_height * p.cg_to_front_axle / (p.track_width * wb);
    [
        0.5 * front - lat_front,
        0.5 * front + lat_front,
        0.5 * rear - lat_rear,
        0.5 * rear + lat_rear,
    ]
    .map(|f| f.max(0.0))
}

/// Velocity of each wheel centre in the body frame (v_x − r y_i, v_y + r x_i), with
/// v_y = v_x tan β.
fn wheel_velocities(p: &Params, v_x: f64, beta: f64, yaw_rate: f64) -> [(f64, f64); 4] {
    let v_y = v_x * beta.tan();
    wheel_positions(p).map(|(x, y)| (v_x - yaw_rate * y, v_y + yaw_rate * x))
}

/// Slip angles α_i = δ_i − atan(v_wy / v_wx) [rad]. Caller guarantees v_x > 0 (the gate
/// holds the estimate below `minSpeed`); a non-positive wheel speed gives α = 0.
pub fn slip_angles(p: &Params, delta: f64, v_x: f64, beta: f64, yaw_rate: f64) -> [f64; 4] {
    let steer = wheel_steer(delta);
    let vel = wheel_velocities(p, v_x, beta, yaw_rate);
    std::array::from_fn(|i| {
        let (vx, vy) = vel[i];
        if vx > 0.0 {
            steer[i] - (vy / vx).atan()
        } else {
            0.0
        }
    })
}

/// Slip ratios λ = (ω R_w − v_w)/max(ω R_w, v_w), with v_w the wheel-centre speed along
/// the wheel heading. Bounded to ±`MAX_SLIP_RATIO`; zero when both speeds vanish.
pub fn slip_ratios(
    p: &Params,
    delta: f64,
    v_x: f64,
    beta: f64,
    yaw_rate: f64,
    wheel_speed: &[f64; 4],
) -> [f64; 4] {
    let steer = wheel_steer(delta);
    let vel = wheel_velocities(p, v_x, beta, yaw_rate);
    std::array::from_fn(|i| {
        let (vx, vy) = vel[i];
        let v_w = vx * steer[i].cos() + vy * steer[i].sin();
        let v_r = wheel_speed[i] * p.wheel_radius;
        let scale = v_r.max(v_w);
        if scale > 1e-3 {
            ((v_r - v_w) / scale).clamp(-MAX_SLIP_RATIO, MAX_SLIP_RATIO)
        } else {
            0.0
        }
    })
}

/// Normalized tire forces F0 (Dugoff at μ = 1) of the four wheels.
pub fn normalized_forces(
    p: &Params,
    loads: &[f64; 4],
    slip_ratio: &[f64; 4],
    slip_angle: &[f64; 4],
) -> [TireForce; 4] {
    std::array::from_fn(|i| {
        dugoff::normalized(
            loads[i],
            p.longitudinal_stiffness,
            p.cornering_stiffness,
            slip_ratio[i],
            slip_angle[i],
        )
    })
}

/// A wheel's normalized force given a slip-ratio estimate λ̂ whose error has 1-σ `sigma`,
/// by the three-point unscented (Gauss–Hermite) rule over λ ∈ {λ̂, λ̂ ± √3σ}:
/// `mean` = E[F0], `slope` = the secant ∂F0/∂λ over ±√3σ (the part of the error that is
/// linear in the slip error, and hence correlated between wheels as the slip errors are),
/// `curvature` = the remaining 1-σ (uncorrelated). Var[F0] = (slope σ)² + curvature².
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UncertainForce {
    pub mean: TireForce,
    pub slope: TireForce,
    pub curvature: TireForce,
}

/// [`UncertainForce`] of each wheel. The mean, not F0(λ̂), goes into H: Dugoff is strongly
/// nonlinear in λ at Table 2's C_x (saturated after 2·10⁻⁴ of slip), so with a noisy λ̂
/// F0(λ̂) is biased away from the true force (Jensen) and, where λ̂ happens to lie in the
/// saturated range, the point secant would claim a small spread for a force that is mostly
/// noise.
pub fn uncertain_forces(
    tire: &TireModel,
    loads: &[f64; 4],
    slip_ratio: &[f64; 4],
    slip_angle: &[f64; 4],
    sigma: &[f64; 4],
) -> [UncertainForce; 4] {
    let root3 = 3.0_f64.sqrt();
    std::array::from_fn(|i| {
        let wheel = tire.wheel(loads[i], slip_angle[i]);
        let at = |l: f64| wheel.normalized(l.clamp(-MAX_SLIP_RATIO, MAX_SLIP_RATIO));
        let h = root3 * sigma[i].max(0.0);
        let (c, hi, lo) = (
            at(slip_ratio[i]),
            at(slip_ratio[i] + h),
            at(slip_ratio[i] - h),
        );
        let (qx, qy) = (hi.fx + lo.fx - 2.0 * c.fx, hi.fy + lo.fy - 2.0 * c.fy);
        let slope = if h > 0.0 {
            TireForce {
                fx: (hi.fx - lo.fx) / (2.0 * h),
                fy: (hi.fy - lo.fy) / (2.0 * h),
            }
        } else {
            TireForce { fx: 0.0, fy: 0.0 }
        };
        UncertainForce {
            mean: TireForce {
                fx: c.fx + qx / 6.0,
                fy: c.fy + qy / 6.0,
            },
            slope,
            curvature: TireForce {
                fx: qx / 18.0_f64.sqrt(),
                fy: qy / 18.0_f64.sqrt(),
            },
        }
    })
}

/// A slip counts as resolved from this many noise σ on: the prior variance is λ̂² − (3σ)²,
/// so a noise excursion (3σ: 0.3 % of samples) does not pass as drive slip.
pub const SLIP_RESOLVED_SIGMAS: f64 = 3.0;

/// Posterior of the slip ratios given their low-passed estimate λ̂ with error covariance
/// `cov`, by positive-part James–Stein (empirical Bayes) shrinkage toward free rolling:
/// per wheel the prior variance is s² = max(0, λ̂² − (kσ)²) with k = [`SLIP_RESOLVED_SIGMAS`],
/// the posterior mean λ̂ s²/(s² + σ²) and 1-σ σ s/√(s² + σ²); the cross terms scale with
/// the 1-σ's. At constant speed the true slip (drag only, ~10⁻⁵) is far below the noise:
/// without the prior, E[F0] over λ̂ ± σ averages the noise twice and, through Dugoff's
/// combined slip, lowers F0_y and raises μ (docs/method.md#slip-ratio-error). A resolved slip
/// (|λ̂| ≫ σ) passes unchanged.
pub fn shrink_slip_ratios(
    lambda: &[f64; 4],
    cov: &SMatrix<f64, 4, 4>,
) -> ([f64; 4], SMatrix<f64, 4, 4>) {
    let mut scale = [0.0; 4];
    let shrunk = std::array::from_fn(|i| {
        let var = cov[(i, i)].max(0.0);
        let prior =
            (lambda[i] * lambda[i] - SLIP_RESOLVED_SIGMAS * SLIP_RESOLVED_SIGMAS * var).max(0.0);
        if prior + var <= 0.0 {
            scale[i] = 1.0;
            return lambda[i];
        }
        scale[i] = (prior / (prior + var)).sqrt();
        lambda[i] * prior / (prior + var)
    });
    (
        shrunk,
        SMatrix::<f64, 4, 4>::from_fn(|i, j| cov[(i, j)] * scale[i] * scale[j]),
    )
}

/// Measurement matrix H of eq. 33, derived from the force and moment sums (the printed
/// h(3,·) entries have garbled signs and a wrong wheel index; docs/method.md#measurement-matrix):
/// column i = [F_X,i/m, F_Y,i/m, (x_i F_Y,i − y_i F_X,i)/I_z], with the wheel force
/// rotated into the body frame by the wheel's steer angle.
pub fn measurement_matrix(p: &Params, delta: f64, f0: &[TireForce; 4]) -> MeasurementMatrix {
    let steer = wheel_steer(delta);
    let pos = wheel_positions(p);
    let mut h = MeasurementMatrix::zeros();
    for i in 0..4 {
        let (s, c) = steer[i].sin_cos();
        let f_x = f0[i].fx * c - f0[i].fy * s;
        let f_y = f0[i].fx * s + f0[i].fy * c;
        let (x, y) = pos[i];
        h.set_column(
            i,
            &SVector::<f64, 3>::new(
                f_x / p.vehicle_mass,
                f_y / p.vehicle_mass,
                (x * f_y - y * f_x) / p.yaw_inertia,
            ),
        );
    }
    h
}

/// The signals low-passed into the operating point, in the order [`Slips::at`] reads
/// them: a_x, a_y, r, v_x, ω_FL, ω_FR, ω_RL, ω_RR.
pub fn operating_point_signals(u: &Inputs) -> [f64; 8] {
    let w = u.wheel_speed;
    [
        u.longitudinal_acceleration,
        u.lateral_acceleration,
        u.yaw_rate,
        u.vehicle_speed,
        w[0],
        w[1],
        w[2],
        w[3],
    ]
}

/// Loads, slip angles and slip ratios at the low-passed operating point, and the
/// raw-minus-low-passed slip ratios that feed [`SlipNoiseEstimator::update`].
///
/// The operating point `op` is [`operating_point_signals`] through [`LowPass`]: with the raw
/// signals the same noise would sit in H and in y, and their correlation drives the weakly
/// observed left/right μ split (errors in variables). δ and β stay raw: a lagging δ in a
/// steering step makes α too small while a_y already responds, which throws μ to its upper
/// clamp (docs/method.md#operating-point).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slips {
    pub delta: f64,
    pub loads: [f64; 4],
    pub slip_angle: [f64; 4],
    pub slip_ratio: [f64; 4],
    pub residual: [f64; 4],
}

impl Slips {
    /// None below `minSpeed` or at a non-positive low-passed speed, where slips are undefined.
    pub fn at(p: &Params, u: &Inputs, op: &[f64; 8]) -> Option<Self> {
        let [ax_op, ay_op, r_op, vx_op, w_fl, w_fr, w_rl, w_rr] = *op;
        if !(u.vehicle_speed >= p.min_speed && vx_op > 0.0) {
            return None;
        }
        let (d, beta) = (u.front_wheel_angle, u.sideslip_angle);
        let loads = wheel_loads(p, ax_op, ay_op);
        let slip_angle = slip_angles(p, d, vx_op, beta, r_op);
        let slip_ratio = slip_ratios(p, d, vx_op, beta, r_op, &[w_fl, w_fr, w_rl, w_rr]);
        let raw = slip_ratios(p, d, u.vehicle_speed, beta, u.yaw_rate, &u.wheel_speed);
        Some(Self {
            delta: d,
            loads,
            slip_angle,
            slip_ratio,
            residual: std::array::from_fn(|i| raw[i] - slip_ratio[i]),
        })
    }
}

/// One sample's measurement model y = [a_x, a_y, ṙ] = H μ + v, v ~ N(0, R(μ)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    pub h: MeasurementMatrix,
    /// How the slip-ratio error moves H; `None` where no slips are evaluated (below minSpeed).
    slip: Option<SlipTerms>,
}

/// H built from the slopes and from the curvature parts of [`UncertainForce`], and the
/// covariance of the slip-ratio error.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SlipTerms {
    slope: MeasurementMatrix,
    curvature: MeasurementMatrix,
    cov: SMatrix<f64, 4, 4>,
}

impl Measurement {
    /// H = 0 and R the nominal R: no slips are evaluated ([`Slips::at`] gave None).
    pub fn unexcited() -> Self {
        Self {
            h: MeasurementMatrix::zeros(),
            slip: None,
        }
    }

    /// H at the operating point's slips, with `online_cov` the slip-ratio error covariance
    /// that [`SlipNoiseEstimator::update`] returns for this sample. `slipRatioNoise` adds a
    /// common error the signals' noise cannot reveal (speed-sensor scale, rolling-radius
    /// error). The noise left in the slip ratios enters R (see [`Measurement::noise`]), so a
    /// slip that is mostly noise cannot steer the wheel μ's.
    pub fn new(
        p: &Params,
        tire: &TireModel,
        slips: &Slips,
        online_cov: &SMatrix<f64, 4, 4>,
    ) -> Self {
        let d = slips.delta;
        let cov =
            online_cov + SMatrix::<f64, 4, 4>::repeat(p.slip_ratio_noise * p.slip_ratio_noise);
        let (lambda, cov) = shrink_slip_ratios(&slips.slip_ratio, &cov);
        let sigma: [f64; 4] = std::array::from_fn(|i| cov[(i, i)].max(0.0).sqrt());
        let forces = uncertain_forces(tire, &slips.loads, &lambda, &slips.slip_angle, &sigma);
        Self {
            h: measurement_matrix(p, d, &forces.map(|f| f.mean)),
            slip: Some(SlipTerms {
                slope: measurement_matrix(p, d, &forces.map(|f| f.slope)),
                curvature: measurement_matrix(p, d, &forces.map(|f| f.curvature)),
                cov,
            }),
        }
    }

    /// R = `nominal` + the slip errors' effect on H μ at the wheel μ's `mu`: the linear part
    /// with the slip errors' correlation, the curvature part per wheel.
    pub fn noise(&self, nominal: &SMatrix<f64, 3, 3>, mu: &SVector<f64, 4>) -> SMatrix<f64, 3, 3> {
        let mut r = *nominal;
        if let Some(s) = &self.slip {
            let mu = SMatrix::<f64, 4, 4>::from_diagonal(mu);
            let slope = s.slope * mu;
            let curvature = s.curvature * mu;
            r += slope * s.cov * slope.transpose() + curvature * curvature.transpose();
        }
        r
    }
}

/// Filtered yaw-rate derivative ṙ ≈ s/(τ s + 1)·r, discretized by backward Euler so it is
/// stable for every step size. A raw difference would amplify IMU noise by 1/Δt.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct YawAccelerationFilter {
    last_rate: f64,
    output: f64,
    primed: bool,
}

impl YawAccelerationFilter {
    /// Advances by one sample of yaw rate `r` [rad/s]; returns the filtered ṙ [rad/s²].
    pub fn update(&mut self, r: f64, dt: f64, tau: f64) -> f64 {
        if self.primed {
            self.output = (tau * self.output + (r - self.last_rate)) / (tau + dt);
        } else {
            self.output = 0.0;
            self.primed = true;
        }
        self.last_rate = r;
        self.output
    }

    /// Forgets the history, e.g. after invalid input: the next sample re-primes it.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    pub fn output(&self) -> f64 {
        self.output
    }

    /// The dynamic state, in its serialized order; `primed` travels as an f64 word (1 or 0).
    pub fn visit_state<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), String> {
        v.f64(&mut self.last_rate)?;
        v.f64(&mut self.output)?;
        let mut primed = if self.primed { 1.0 } else { 0.0 };
        v.f64(&mut primed)?;
        self.primed = primed != 0.0;
        Ok(())
    }
}

/// First-order low-pass 1/(τ s + 1) on N signals, backward Euler so it is stable for
/// every step size. Used for the operating point (a_x, a_y, r) at which H is evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowPass<const N: usize> {
    state: [f64; N],
    primed: bool,
}

impl<const N: usize> Default for LowPass<N> {
    fn default() -> Self {
        Self {
            state: [0.0; N],
            primed: false,
        }
    }
}

impl<const N: usize> LowPass<N> {
    pub fn update(&mut self, x: [f64; N], dt: f64, tau: f64) -> [f64; N] {
        if self.primed {
            for (s, v) in self.state.iter_mut().zip(x) {
                *s = (tau * *s + dt * v) / (tau + dt);
            }
        } else {
            self.state = x;
            self.primed = true;
        }
        self.state
    }

    pub fn reset(&mut self) {
        *self = Self::default();
    }

    pub fn visit_state<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), String> {
        v.f64s(&mut self.state)?;
        v.bool(&mut self.primed)
    }
}

/// Online estimate of the error covariance of the low-passed slip ratios, from the signals'
/// own noise: the exponentially weighted covariance of the raw-minus-low-passed residual
/// r = λ_raw − λ_op, converted to the low-passed λ's covariance assuming white raw noise.
/// For a first-order low-pass y_k = (1 − a) y_{k−1} + a x_k on white x of variance σ²,
/// Var(x − y) = 2(1 − a)² σ²/(2 − a) and Var(y) = a σ²/(2 − a), so
/// Cov(λ_op) = Cov(r) · a / (2(1 − a)²). True slip dynamics faster than the low-pass also
/// land in r, which only errs on the cautious side. The cross-wheel terms matter: a
/// vehicle-speed error is common to all wheels, a wheel-speed error to one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlipNoiseEstimator {
    cov: SMatrix<f64, 4, 4>,
    /// Weight collected so far (bias correction of the exponential average at start-up).
    weight: f64,
}

impl Default for SlipNoiseEstimator {
    fn default() -> Self {
        Self {
            cov: SMatrix::zeros(),
            weight: 0.0,
        }
    }
}

impl SlipNoiseEstimator {
    /// Feeds this sample's slip residual into the estimate, then builds the measurement
    /// model with the updated covariance. Where no slips are evaluated ([`Slips::at`] is
    /// None) the estimate waits and H = 0.
    pub fn update_and_measure(
        &mut self,
        p: &Params,
        tire: &TireModel,
        u: &Inputs,
        op: &[f64; 8],
        dt: f64,
    ) -> Measurement {
        match Slips::at(p, u, op) {
            Some(slips) => {
                let online = self.update(
                    &slips.residual,
                    dt,
                    SLIP_NOISE_WINDOW,
                    p.load_transfer_filter_time,
                );
                Measurement::new(p, tire, &slips, &online)
            }
            None => Measurement::unexcited(),
        }
    }

    /// Adds one residual; `window` is the averaging time [s], `lp_tau` the low-pass' time
    /// constant. Returns the covariance of the low-passed slip ratios.
    pub fn update(
        &mut self,
        residual: &[f64; 4],
        dt: f64,
        window: f64,
        lp_tau: f64,
    ) -> SMatrix<f64, 4, 4> {
        let r = SVector::<f64, 4>::from_column_slice(residual);
        let w = dt / (window + dt);
        self.cov = self.cov * (1.0 - w) + r * r.transpose() * w;
        self.weight = self.weight * (1.0 - w) + w;
        self.low_passed_cov(dt, lp_tau)
    }

    /// Covariance of the low-passed slip ratios (zero before any residual).
    pub fn low_passed_cov(&self, dt: f64, lp_tau: f64) -> SMatrix<f64, 4, 4> {
        if self.weight <= 0.0 {
            return SMatrix::zeros();
        }
        let a = dt / (lp_tau + dt);
        self.cov / self.weight * (a / (2.0 * (1.0 - a) * (1.0 - a)))
    }

    pub fn visit_state<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), String> {
        v.f64s(self.cov.as_mut_slice())?;
        v.f64(&mut self.weight)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn static_loads_sum_to_weight_and_transfer_the_right_way() {
        let p = Params::default();
        let w = p.vehicle_mass * p.gravity;
        let z = wheel_loads(&p, 0.0, 0.0);
        assert!((z.iter().sum::<f64>() - w).abs() < 1e-9 * w);
        // Left turn: left wheels unload; braking: fronts gain load. Sum unchanged.
        let z = wheel_loads(&p, -2.0, 3.0);
        assert!(z[0] < z[1] && z[2] < z[3]);
        assert!(
            z[0] + z[1]
                > (p.vehicle_mass * p.gravity * p.cg_to_rear_axle
                    / (p.cg_to_front_axle + p.cg_to_rear_axle))
        );
        assert!((z.iter().sum::<f64>() - w).abs() < 1e-9 * w);
    }

    #[test]
    fn straight_free_rolling_has_no_slip() {
        let p = Params::default();
        let v = 20.0;
        let omega = [v / p.wheel_radius; 4];
        assert_eq!(slip_angles(&p, 0.0, v, 0.0, 0.0), [0.0; 4]);
        for l in slip_ratios(&p, 0.0, v, 0.0, 0.0, &omega) {
            assert!(l.abs() < 1e-15);
        }
    }

    #[test]
    fn yaw_filter_tracks_a_ramp_slope() {
        // A yaw-rate ramp of 0.5 rad/s² must read 0.5 after ≫ τ (error decays as e^{-t/τ}).
        let mut f = YawAccelerationFilter::default();
        let (dt, tau) = (1e-3, 0.02);
        let mut out = 0.0;
        for k in 0..500 {
            out = f.update(0.5 * k as f64 * dt, dt, tau);
        }
        assert!((out - 0.5).abs() < 1e-6, "{out}");
    }
}
