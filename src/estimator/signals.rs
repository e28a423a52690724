//! The estimator's signals: the inputs of one sample, the outputs it publishes, and the
//! segment that produced μ, and one source's estimate as fusion reads it ([`Source`]).

use super::state_io::StateVisitor;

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

impl Inputs {
    /// a_y − v_x·r [m/s²]: v_x·β̇, zero while the car corners steadily.
    pub fn sideslip_acceleration(&self) -> f64 {
        self.lateral_acceleration - self.vehicle_speed * self.yaw_rate
    }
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
    /// The rack table does not fit the car ([`super::rack::monitor`]).
    pub table_mismatch: bool,
    /// The monitor's normalized mismatch statistic z.
    pub table_mismatch_stat: f64,
    /// The grip the car uses now, a lower bound of μ ([`super::grip`]).
    pub mu_lower_bound: f64,
}

impl Segment {
    fn from_word(w: u64) -> Result<Self, String> {
        match w {
            0 => Ok(Segment::Aukf),
            1 => Ok(Segment::Blend),
            2 => Ok(Segment::Rack),
            s => Err(format!("estimator state: segment {s} is not 0, 1 or 2")),
        }
    }
}

impl Outputs {
    /// The published outputs, in their serialized order (held across invalid input, so
    /// they are state).
    pub fn visit_state<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), String> {
        v.f64(&mut self.mu)?;
        v.f64(&mut self.mu_aukf)?;
        v.f64s(&mut self.mu_wheel)?;
        v.f64(&mut self.mu_rack)?;
        v.f64(&mut self.mu_std)?;
        v.f64(&mut self.rack_force)?;
        let mut segment = self.segment as u64;
        v.u64(&mut segment)?;
        self.segment = Segment::from_word(segment)?;
        v.bool(&mut self.valid)?;
        v.bool(&mut self.table_mismatch)?;
        v.f64(&mut self.table_mismatch_stat)?;
        v.f64(&mut self.mu_lower_bound)
    }
}

/// One source's estimate for fusion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Source {
    pub mu: f64,
    pub std: f64,
    pub valid: bool,
}
