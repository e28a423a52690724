//! The force a tire model gives and the slip-ratio bound every model evaluates within.

/// Slip ratios are kept inside this bound so that `1/(1 − λ)` stays finite: a wheel at
/// |λ| = 0.95 is locked or spinning and carries no information a Dugoff tire could use.
pub const MAX_SLIP_RATIO: f64 = 0.95;

/// Longitudinal and lateral tire force in the wheel frame [N].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TireForce {
    pub fx: f64,
    pub fy: f64,
}
