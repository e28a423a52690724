//! The tire models the AUKF's measurement runs on (parameter `tireModel`): the paper's
//! normalized Dugoff tire ([`dugoff`]) or a `.tir` file's Magic Formula ([`magic_formula`]),
//! both giving the normalized forces F0 at μ = 1 ([`force::TireForce`]).

use std::sync::Arc;

pub mod dugoff;
pub mod force;
pub mod magic_formula;
mod magic_shape;
pub mod tir;
mod trig;

use crate::estimator::params::Params;
use dugoff::normalized;
use force::TireForce;
use magic_formula::{MagicFormula, WheelCurve};

/// Where the AUKF's normalized forces F0 come from (parameter `tireModel`).
#[derive(Clone, Debug, PartialEq)]
pub enum TireModel {
    /// The paper's normalized Dugoff model with `longitudinalStiffness` and
    /// `corneringStiffness` (`tireModel = 0`).
    Dugoff { c_x: f64, c_y: f64 },
    /// A `.tir` file's Magic Formula (`tireModel = 1`); shared, so that cloning an
    /// estimator (state save and load) copies no coefficients.
    MagicFormula(Arc<MagicFormula>),
}

/// One wheel's F0 curve over the slip ratio at a fixed load and slip angle: the 3-point rule
/// over the slip-ratio error evaluates it three times and shares what depends on the load.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WheelTire<'a> {
    Dugoff {
        fz: f64,
        c_x: f64,
        c_y: f64,
        alpha: f64,
    },
    MagicFormula(WheelCurve<'a>),
}

impl TireModel {
    /// Dugoff with the parameters' stiffnesses.
    pub fn dugoff(p: &Params) -> Self {
        TireModel::Dugoff {
            c_x: p.longitudinal_stiffness,
            c_y: p.cornering_stiffness,
        }
    }

    /// The curve of a wheel with load `fz` [N] and slip angle `alpha` [rad].
    #[inline]
    pub fn wheel(&self, fz: f64, alpha: f64) -> WheelTire<'_> {
        match self {
            TireModel::Dugoff { c_x, c_y } => WheelTire::Dugoff {
                fz,
                c_x: *c_x,
                c_y: *c_y,
                alpha,
            },
            TireModel::MagicFormula(mf) => WheelTire::MagicFormula(mf.at(fz, alpha)),
        }
    }
}

impl WheelTire<'_> {
    /// F0 at slip ratio `lambda`.
    #[inline]
    pub fn normalized(&self, lambda: f64) -> TireForce {
        match self {
            WheelTire::Dugoff {
                fz,
                c_x,
                c_y,
                alpha,
            } => normalized(*fz, *c_x, *c_y, lambda, *alpha),
            WheelTire::MagicFormula(curve) => curve.force(lambda),
        }
    }
}
