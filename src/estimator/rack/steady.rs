//! When the ESO force counts as steady for the table monitor (docs/method.md#table-monitor):
//! δ and F̂_e pre-averaged since the ESO last settled at speed, and two tests of the force's
//! rate on them, the difference of an exponential pair of means and the least-squares slope
//! over a window, either of which must hold while the car corners steadily. For a held-input
//! ESO design each test widens by its rate's own noise.

use super::observer::RackForceObserver;
use super::windows::{mean_difference_variance, pair_means, RATE_BLOCKS, RATE_WINDOW};
use crate::estimator::signals::Inputs;

/// Largest |dF̂_e/dt| [N/s] at which the car counts as in steady state. The table holds the
/// steady force; while the force moves, the vehicle's yaw and sideslip and the tire's
/// relaxation lag or lead it, on the test plant by about 70 ms of the rate. At this limit
/// that is at most 7 N, half the table's error (`rackTableForceError`). The rates' own noise
/// at the hil preset and 1 ms is a quarter of the limit or less.
pub const RATE_LIMIT: f64 = 100.0;

/// Largest |a_y − v_x r| [m/s²] of the pre-mean, and largest |β| [rad], at which the car
/// counts as cornering steadily, as the table's calibration did: v_x β̇ = a_y − v_x r, so
/// 0.2 m/s² is a sideslip rate of 0.5°/s at 80 km/h (the hil IMU and gyro biases add
/// 0.04), and a steady turn inside the coincident region has |β| well below 3°. A car
/// that drifts or spins through small δ fails one of them.
pub const SIDESLIP_ACCELERATION_LIMIT: f64 = 0.2;
pub const SIDESLIP_LIMIT: f64 = 0.05;

/// Time [s] the window's rate test must hold, its window full: half the window, as the
/// pair's holds for its slow mean's span ([`pair_means`]). The windows it covers then span
/// 0.45 s, and a slope passes at a turning point only while the window's middle is within
/// limit / |F̈| of it, so the hold shuts out any oscillation with |F̈| above
/// 2 · [`RATE_LIMIT`] / 0.15 s ≈ 1300 N/s², which a double lane change at highway speed
/// exceeds several times. A shorter hold lets in samples at the friction limit, where the
/// force flattens while δ moves on and a fitting table reads as a mismatch (the double lane
/// changes of the robustness campaign, `examples/robustness_campaign.py`,
/// results/robustness.md). A ringing transient has no weight in the slope only at the
/// window's middle, and moves off it within a few samples.
pub const WINDOW_HOLD: f64 = 0.5 * RATE_WINDOW;

/// The force's error for the rate tests, for a held-input ESO design: the long-run variances
/// the pair and the window see (`RackForceObserver::force_rate_variances`) and the sample
/// interval (None for any other design: the limit's own allowance, ≈ 25 N/s at 1 ms, is for
/// that). Each test widens by two σ of its rate's noise: without it a held host's force noise
/// puts the rate test out of reach and the monitor gets no evidence
/// (docs/method.md#held-input).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateNoise {
    pub pair: f64,
    pub window: f64,
    pub dt: f64,
}

pub(super) fn rate_noise(observer: &RackForceObserver, dt: f64) -> Option<RateNoise> {
    observer.held_design().then(|| {
        let (pair, window) = observer.force_rate_variances();
        RateNoise { pair, window, dt }
    })
}

/// Two σ [N/s] of the exponential pair's rate, the difference of the pair's two
/// means of the force ([`pair_means`]) over their lag.
fn pair_rate_noise(noise: Option<RateNoise>) -> f64 {
    noise.map_or(0.0, |n| {
        let (fast, slow) = pair_means(n.dt);
        2.0 * mean_difference_variance(n.pair, n.dt, fast, slow).sqrt() / (slow - fast)
    })
}

/// Two σ [N/s] of the window's slope: L·dt / Σ dt·(a − ā)² for white error of long-run
/// variance L.
fn window_rate_noise(noise: Option<RateNoise>, spread: f64) -> f64 {
    noise.map_or(0.0, |n| 2.0 * (n.window * n.dt / spread).sqrt())
}

/// Sums of one block of the rate window, each sample weighted by its interval, ages a from
/// now [s]: Σ dt, Σ dt·a, Σ dt·a², Σ dt·F, Σ dt·a·F.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RateBlock {
    pub span: f64,
    pub age: f64,
    pub age_sq: f64,
    pub force: f64,
    pub age_force: f64,
}

impl RateBlock {
    /// Every sample in the block grows `dt` older.
    fn age_by(&mut self, dt: f64) {
        self.age_sq += 2.0 * dt * self.age + dt * dt * self.span;
        self.age += dt * self.span;
        self.age_force += dt * self.force;
    }

    fn add(&mut self, other: &RateBlock) {
        self.span += other.span;
        self.age += other.age;
        self.age_sq += other.age_sq;
        self.force += other.force;
        self.age_force += other.age_force;
    }
}

/// The least-squares slope of F̂_e over the last [`RATE_WINDOW`], kept as [`RATE_BLOCKS`]
/// whole blocks and the one being filled (`blocks[0]`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RateWindow {
    pub blocks: [RateBlock; RATE_BLOCKS + 1],
}

impl RateWindow {
    /// Adds a sample held over `dt`.
    pub fn add(&mut self, force: f64, dt: f64) {
        if self.blocks[0].span >= RATE_WINDOW / RATE_BLOCKS as f64 * (1.0 - 1e-9) {
            self.blocks.copy_within(0..RATE_BLOCKS, 1);
            self.blocks[0] = RateBlock::default();
        }
        self.blocks.iter_mut().for_each(|b| b.age_by(dt));
        let b = &mut self.blocks[0];
        b.span += dt;
        b.force += dt * force;
    }

    /// The slope dF/dt [N/s] over the window and the spread of its samples' times,
    /// Σ dt·(a − ā)² [s³]; None below two samples.
    pub fn slope(&self) -> Option<(f64, f64)> {
        let mut s = RateBlock::default();
        self.blocks.iter().for_each(|b| s.add(b));
        if s.span <= 0.0 {
            return None;
        }
        let spread = s.age_sq - s.age * s.age / s.span;
        // Regressed on age, the slope is −dF/dt.
        (spread > 0.0).then(|| (-(s.age_force - s.age * s.force / s.span) / spread, spread))
    }
}

/// δ and F̂_e averaged since the ESO last settled at speed: plain means while that is shorter
/// than their time constants (so nothing from before the stretch is mixed in), exponential
/// after; and the rate window over the same stretch.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PreMean {
    pub delta: f64,
    pub force: f64,
    pub force_slow: f64,
    /// a_y − v_x r [m/s²].
    pub sideslip_acceleration: f64,
    /// How long the means have run without a break [s].
    pub since: f64,
    /// How long the exponential pair's rate test has held without a break [s].
    pub steady_for: f64,
    /// How long the window's rate test has held without a break, its window full [s].
    pub window_steady_for: f64,
    pub window: RateWindow,
}

impl PreMean {
    /// Adds a sample; returns the pre-means (δ̄, F̄_e) once the force is steady
    /// ([`RATE_LIMIT`]) by either rate test: the exponential pair's, held for the slow mean's
    /// span and that mean spanning it ([`pair_means`]), or the window's for [`WINDOW_HOLD`].
    /// The pair forgets a short transient (a turn-in at low speed) sooner, the window a slow
    /// settling (the yaw at 80–110 km/h). `noise` ([`rate_noise`]) widens both tests by their rate's
    /// own noise where the ESO's design says it is larger than the limit allows for.
    pub fn add(
        &mut self,
        u: &Inputs,
        force: f64,
        dt: f64,
        noise: Option<RateNoise>,
    ) -> Option<(f64, f64)> {
        if self.since == 0.0 {
            self.window = RateWindow::default();
        }
        self.since += dt;
        let (fast, slow) = pair_means(dt);
        let w = dt / self.since.min(fast);
        self.delta += w * (u.front_wheel_angle - self.delta);
        self.force += w * (force - self.force);
        let a = u.sideslip_acceleration();
        self.sideslip_acceleration += w * (a - self.sideslip_acceleration);
        self.force_slow += dt / self.since.min(slow) * (force - self.force_slow);
        let rate = (self.force - self.force_slow) / (slow - fast);
        self.window.add(force, dt);
        let cornering = self.sideslip_acceleration.abs() <= SIDESLIP_ACCELERATION_LIMIT
            && u.sideslip_angle.abs() <= SIDESLIP_LIMIT;
        self.steady_for = if rate.abs() <= RATE_LIMIT + pair_rate_noise(noise) {
            self.steady_for + dt
        } else {
            0.0
        };
        let window_steady = self.since >= RATE_WINDOW
            && self.window.slope().is_some_and(|(rate, spread)| {
                rate.abs() <= RATE_LIMIT + window_rate_noise(noise, spread)
            });
        self.window_steady_for = if window_steady {
            self.window_steady_for + dt
        } else {
            0.0
        };
        let steady = (self.since >= slow && self.steady_for >= slow)
            || self.window_steady_for >= WINDOW_HOLD;
        (steady && cornering).then_some((self.delta, self.force))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1.0e-3;

    /// The window's rate is the least-squares slope at any host step, and it forgets what
    /// lies before the window.
    #[test]
    fn the_window_rate_is_the_slope_of_the_window_alone() {
        for dt in [1.0e-3_f64, 5.0e-3, 20.0e-3] {
            let mut w = RateWindow::default();
            let n = (1.0 / dt).round() as usize;
            for k in 0..n {
                let t = k as f64 * dt;
                // A 10 kN spike at 0.2 s, then a ramp of 200 N/s.
                let spike = if (0.2..0.2 + 2.0 * dt).contains(&t) {
                    1.0e4
                } else {
                    0.0
                };
                w.add(50.0 + 200.0 * t + spike, dt);
            }
            let (rate, spread) = w.slope().expect("a slope");
            assert!((rate - 200.0).abs() < 1e-6, "dt {dt}: {rate} N/s");
            // Σ dt·(a − ā)² of a window of 0.30–0.35 s: about its length³ / 12.
            let len: f64 = w.blocks.iter().map(|b| b.span).sum();
            let most = (RATE_BLOCKS + 1) as f64 * (RATE_WINDOW / RATE_BLOCKS as f64 + dt);
            assert!(len >= RATE_WINDOW && len <= most, "{len} s");
            assert!(
                (spread / (len.powi(3) / 12.0) - 1.0).abs() < 0.1,
                "{spread}"
            );
        }
    }

    /// The evidence gate after a turn-in at 110 km/h: the ESO force rings for 40 ms, then
    /// settles on the yaw's time (0.15 s) from 60 N below the steady force, noise-free. The
    /// true rate is below the limit 0.21 s after the turn-in (0.15 s · ln 4). The exponential
    /// pair alone, its tail holding the settling's rise, gives evidence at 0.62 s; the window
    /// passes once it lies past the steep part and holds: 0.55 s.
    #[test]
    fn a_settling_turn_in_is_evidence_soon_after_its_rate_falls_below_the_limit() {
        let u = Inputs {
            front_wheel_angle: 0.002,
            vehicle_speed: 110.0 / 3.6,
            ..Inputs::default()
        };
        let force = |s: f64| {
            if s < 0.0 {
                0.0
            } else if s < 0.04 {
                1000.0 * (2.0 * std::f64::consts::PI * s / 0.02).sin()
            } else {
                114.0 - 60.0 * (-s / 0.15).exp()
            }
        };
        let mut m = PreMean::default();
        let (mut broken, mut first) = (false, None);
        for k in 0..3000 {
            let s = (k + 1) as f64 * DT - 1.0;
            let steady = m.add(&u, force(s), DT, None).is_some();
            broken |= s >= 0.0 && !steady;
            if broken && steady && first.is_none() {
                first = Some(s);
            }
        }
        let s = first.expect("evidence after the turn-in");
        assert!(s <= 0.58, "evidence {s} s after the turn-in");
    }
}
