//! The rack-force path: the steer-by-wire actuator's extended state observer, the rack-force
//! tables and their inversion to μ, the rack μ's average with its μ-change tests, and the
//! table monitor that checks the table against the car.
//!
//! Bottom to top (ARCHITECTURE.md): [`windows`] (every averaging span), [`table`] and
//! [`inversion`], [`design`], [`noise`], [`held_torque`], [`observer`], [`mu_change`],
//! [`mu`], [`steady`], [`monitor`]. No module here imports this one.

pub mod design;
pub mod held_torque;
pub mod inversion;
pub mod monitor;
pub mod mu;
pub mod mu_change;
pub mod noise;
pub mod observer;
pub mod steady;
pub mod table;
pub mod windows;
