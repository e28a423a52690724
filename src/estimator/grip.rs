//! `muLowerBound`: the grip the car is using now, a lower bound of μ that needs no model of
//! the tire (docs/method.md#mu-lower-bound).
//!
//! The accelerometers measure the specific force: the tire forces plus the air drag, over
//! the mass. The road must grip at least what the tires transmit, and no wheel can pass
//! μ F_z, so on a level road μ ≥ |ΣF_tire| / (m g). The bound is that ratio from the mean
//! accelerations of the last [`WINDOW`], each component shortened by its noise and bias
//! allowance, and the longitudinal one by the most the drag and rolling resistance can
//! supply while braking. It holds on any tire, table or excitation; it is not an estimate of
//! μ, only what the car proves.

use super::params::Params;
use super::signals::Inputs;
use super::state_io::StateVisitor;

/// Span of the mean [s]: the order of a tire's force relaxation time (a relaxation length
/// of about 0.5 m at 10–30 m/s), so that the mean follows every change of force the tires
/// can make while the noise falls by the square root of its samples.
const WINDOW: f64 = 0.05;
/// Most samples the mean holds; below a 0.78 ms sample interval it spans less than
/// [`WINDOW`], with a noise allowance to match.
const MAX_SAMPLES: usize = 64;
/// One-sided z of the noise allowance: the mean passes the true force by noise in 3·10⁻⁷
/// of the samples, about once an hour at 1 kHz, and then only while the car is at the limit.
const Z: f64 = 5.0;
/// The densest air a car meets [kg/m³] (−20 °C at sea level): an upper bound of the drag.
const AIR_DENSITY_MAX: f64 = 1.4;
/// Rolling resistance coefficient of passenger-car tires on a paved road, upper end
/// (0.007–0.015): an upper bound of what the rolling resistance decelerates.
const ROLLING_RESISTANCE_MAX: f64 = 0.015;

/// The last samples' accelerations and the bound they give.
#[derive(Clone, Debug)]
pub struct GripUsed {
    ax: [f64; MAX_SAMPLES],
    ay: [f64; MAX_SAMPLES],
    /// Where the next sample goes.
    next: usize,
    /// Samples held (at most [`MAX_SAMPLES`]).
    count: usize,
    /// The published bound.
    pub bound: f64,
}

impl Default for GripUsed {
    fn default() -> Self {
        GripUsed {
            ax: [0.0; MAX_SAMPLES],
            ay: [0.0; MAX_SAMPLES],
            next: 0,
            count: 0,
            bound: 0.0,
        }
    }
}

impl GripUsed {
    /// Adds one usable sample, `dt` after the previous one, and updates [`GripUsed::bound`].
    pub fn observe(&mut self, p: &Params, u: &Inputs, dt: f64) {
        self.ax[self.next] = u.longitudinal_acceleration;
        self.ay[self.next] = u.lateral_acceleration;
        self.next = (self.next + 1) % MAX_SAMPLES;
        self.count = (self.count + 1).min(MAX_SAMPLES);
        let n = ((WINDOW / dt).round() as usize).clamp(1, self.count);
        let (mut sx, mut sy) = (0.0, 0.0);
        for k in 1..=n {
            let i = (self.next + MAX_SAMPLES - k) % MAX_SAMPLES;
            sx += self.ax[i];
            sy += self.ay[i];
        }
        let nf = n as f64;
        let v = u.vehicle_speed;
        let resistance = 0.5 * AIR_DENSITY_MAX * p.drag_area * v * v / p.vehicle_mass
            + ROLLING_RESISTANCE_MAX * p.gravity;
        self.bound = tire_share(sx / nf, sy / nf, allowance(p, n), resistance) / p.gravity;
    }

    /// Unusable input proves nothing: the bound falls to 0 and the mean starts afresh, so
    /// that no sample from before the gap speaks for the road after it.
    pub fn restart(&mut self) {
        self.count = 0;
        self.bound = 0.0;
    }

    pub fn visit_state<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), String> {
        v.f64s(&mut self.ax)?;
        v.f64s(&mut self.ay)?;
        let mut next = self.next as u64;
        let mut count = self.count as u64;
        v.u64(&mut next)?;
        v.u64(&mut count)?;
        if next as usize >= MAX_SAMPLES || count as usize > MAX_SAMPLES {
            return Err(format!(
                "grip state: index {next} or count {count} out of range"
            ));
        }
        self.next = next as usize;
        self.count = count as usize;
        v.f64(&mut self.bound)
    }
}

/// What a mean of `n` samples may read above the truth [m/s²]: 5σ of its noise and the bias.
fn allowance(p: &Params, n: usize) -> f64 {
    Z * p.acceleration_noise / (n as f64).sqrt() + p.acceleration_bias_limit
}

/// The least resultant tire acceleration [m/s²] that mean accelerations (`ax`, `ay`) prove,
/// each known to within `allowance`, with up to `resistance` of the longitudinal specific
/// force supplied by drag and rolling resistance instead of the tires.
///
/// The tires' longitudinal share is a_x + d for some d in [0, resistance]: while the car
/// speeds up it is at least a_x, while it brakes at least |a_x| − resistance.
fn tire_share(ax: f64, ay: f64, allowance: f64, resistance: f64) -> f64 {
    let traction = ax - allowance;
    let braking = -ax - allowance - resistance;
    let x = traction.max(braking).max(0.0);
    let y = (ay.abs() - allowance).max(0.0);
    x.hypot(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> Params {
        Params::default()
    }

    fn sample(ax: f64, ay: f64, v: f64) -> Inputs {
        Inputs {
            longitudinal_acceleration: ax,
            lateral_acceleration: ay,
            vehicle_speed: v,
            ..Inputs::default()
        }
    }

    #[test]
    fn steady_cornering_proves_its_lateral_acceleration_less_the_allowance() {
        let p = params();
        let mut g = GripUsed::default();
        for _ in 0..200 {
            g.observe(&p, &sample(0.0, 4.0, 20.0), 1e-3);
        }
        // 50 samples at 1 ms.
        let allowance = allowance(&p, 50);
        assert!((g.bound - (4.0 - allowance) / p.gravity).abs() < 1e-12);
    }

    #[test]
    fn braking_leaves_out_what_drag_and_rolling_resistance_can_supply() {
        let p = params();
        let mut g = GripUsed::default();
        for _ in 0..100 {
            g.observe(&p, &sample(-3.0, 0.0, 30.0), 1e-3);
        }
        let allowance = allowance(&p, 50);
        let resistance = 0.5 * AIR_DENSITY_MAX * p.drag_area * 900.0 / p.vehicle_mass
            + ROLLING_RESISTANCE_MAX * p.gravity;
        let expected = (3.0 - allowance - resistance) / p.gravity;
        assert!(
            (g.bound - expected).abs() < 1e-12,
            "{} vs {expected}",
            g.bound
        );
        // Coasting at the drag's own deceleration proves nothing.
        for _ in 0..100 {
            g.observe(&p, &sample(-0.3, 0.0, 30.0), 1e-3);
        }
        assert_eq!(g.bound, 0.0);
    }

    #[test]
    fn the_bound_never_passes_the_true_grip_under_the_stated_noise() {
        // The true tire acceleration is 0.5 g; the sensor adds white noise of the stated σ
        // and a bias of the stated limit. Over 2·10⁵ samples the bound stays below the truth
        // (a 5 σ allowance passes it with probability 3·10⁻⁷ a sample).
        let p = params();
        let mut g = GripUsed::default();
        let truth = 0.5 * p.gravity;
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut gauss = || {
            // Box–Muller on a xorshift stream: reproducible, no dependency.
            let mut uniform = || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64
            };
            let (a, b) = (uniform().max(1e-300), uniform());
            (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        };
        let mut worst: f64 = f64::NEG_INFINITY;
        for k in 0..200_000 {
            let ay = truth + p.acceleration_bias_limit + p.acceleration_noise * gauss();
            g.observe(&p, &sample(0.0, ay, 20.0), 1e-3);
            if k >= 50 {
                worst = worst.max(g.bound * p.gravity - truth);
            }
        }
        assert!(worst < 0.0, "the bound passed the truth by {worst} m/s2");
        // And it is useful: within twice the allowance of the truth.
        let allowance = allowance(&p, 50);
        assert!(
            worst > -2.0 * allowance,
            "worst {worst}, allowance {allowance}"
        );
    }

    #[test]
    fn a_gap_in_the_input_restarts_the_mean() {
        let p = params();
        let mut g = GripUsed::default();
        for _ in 0..100 {
            g.observe(&p, &sample(0.0, 8.0, 20.0), 1e-3);
        }
        g.restart();
        assert_eq!(g.bound, 0.0);
        // The first sample after the gap stands alone: the 8 m/s² before it do not count.
        g.observe(&p, &sample(0.0, 1.0, 20.0), 1e-3);
        let allowance = allowance(&p, 1);
        assert!((g.bound - (1.0 - allowance).max(0.0) / p.gravity).abs() < 1e-12);
    }

    #[test]
    fn a_held_host_step_spans_the_window_in_fewer_samples() {
        // At 20 ms the 50 ms window holds 3 samples (2.5 rounded up by `round`).
        let p = params();
        let mut g = GripUsed::default();
        for _ in 0..10 {
            g.observe(&p, &sample(0.0, 5.0, 20.0), 20e-3);
        }
        let allowance = allowance(&p, 3);
        assert!((g.bound - (5.0 - allowance) / p.gravity).abs() < 1e-12);
    }
}
