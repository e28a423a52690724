//! A sample held over several ticks is one sample (docs/method.md#host-step-independence).
//!
//! A host that steps the FMU at h > `internalStepSize` holds its inputs over the h / Ts
//! internal ticks. Processing the held sample at every tick feeds the observers a staircase:
//! the ESO reads a rack that stops and jumps, the yaw-rate derivative reads a spike per
//! step, and the AUKF counts one measurement h / Ts times. So a tick on which the host has not set inputs since the last
//! sample is a held tick ([`SampleInterval::hold`]), and the next sample runs every observer
//! once, over the time since the previous sample. A host that sets its inputs once and steps
//! on holds a constant signal: that sample is processed again every [`MAX_INTERVAL`].

use super::state_io::StateVisitor;

/// Longest interval between two samples [s]: a sample held this long is processed again
/// (a constant input is a signal too). Twice the slowest host step the estimator is checked
/// at (20 ms) and above the 50 ms a host may step; short against any change of road.
pub const MAX_INTERVAL: f64 = 0.1;

/// A span of `time` [s] that holds at least `min_samples` intervals of `dt`: `time`, or
/// `min_samples`·dt where that is longer. A host step's interval is a sum of ticks a few ulps
/// off its nominal value, so the span grows only beyond `time` by more than that round-off
/// (0.1 s and 20 samples: unchanged up to 5 ms).
pub fn span(time: f64, min_samples: f64, dt: f64) -> f64 {
    let samples = min_samples * dt;
    if samples > time * (1.0 + 1.0e-6) {
        samples
    } else {
        time
    }
}

/// Time since the last sample [s], ticks without a new sample included.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SampleInterval {
    held: f64,
}

impl SampleInterval {
    /// A tick of `dt` without a new sample.
    pub fn hold(&mut self, dt: f64) {
        self.held = (self.held + dt).min(MAX_INTERVAL);
    }

    /// A new sample one tick of `dt` after the last tick: the interval since the previous
    /// sample. The same tick pattern gives the same bits every time (the ESO caches its
    /// design per interval).
    pub fn take(&mut self, dt: f64) -> f64 {
        let interval = (self.held + dt).min(MAX_INTERVAL);
        self.held = 0.0;
        interval
    }

    /// The held sample is due again: one more tick of `dt` reaches [`MAX_INTERVAL`].
    pub fn due(&self, dt: f64) -> bool {
        self.held + dt >= MAX_INTERVAL - 0.5 * dt
    }

    /// The input stream broke: the next sample starts afresh.
    pub fn restart(&mut self) {
        self.held = 0.0;
    }

    pub fn visit_state<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), String> {
        v.f64(&mut self.held)?;
        if V::LOADING && !(0.0..=MAX_INTERVAL).contains(&self.held) {
            return Err(format!(
                "estimator state: held time {} s outside [0, {MAX_INTERVAL}]",
                self.held
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 5 ms host over 1 ms ticks: each sample's interval is 5 ticks, bit-identical from
    /// sample to sample.
    #[test]
    fn held_ticks_add_to_the_next_sample() {
        let mut s = SampleInterval::default();
        let mut intervals = Vec::new();
        for k in 0..50 {
            if k % 5 == 0 {
                intervals.push(s.take(1e-3));
            } else {
                s.hold(1e-3);
            }
        }
        assert_eq!(
            intervals[0], 1e-3,
            "the first sample has the tick as interval"
        );
        let i = intervals[1];
        assert!((i - 5e-3).abs() < 1e-15);
        assert!(intervals[1..].iter().all(|&x| x.to_bits() == i.to_bits()));
    }

    #[test]
    fn the_interval_is_capped_and_restart_clears_it() {
        let mut s = SampleInterval::default();
        for _ in 0..1000 {
            s.hold(1e-3);
        }
        assert_eq!(s.take(1e-3), MAX_INTERVAL);
        s.hold(1e-3);
        s.restart();
        assert_eq!(s.take(1e-3), 1e-3);
    }

    #[test]
    fn state_round_trips_and_rejects_the_unreachable() {
        use crate::estimator::state_io::{StateReader, StateWriter};
        let mut s = SampleInterval::default();
        s.hold(3e-3);
        let mut buf = Vec::new();
        s.clone()
            .visit_state(&mut StateWriter::new(&mut buf))
            .unwrap();
        let mut t = SampleInterval::default();
        t.visit_state(&mut StateReader::new(&buf)).unwrap();
        assert_eq!(s, t);
        let mut bad = Vec::new();
        StateWriter::new(&mut bad).f64(&mut 1.0).unwrap();
        assert!(t.visit_state(&mut StateReader::new(&bad)).is_err());
    }
}
