//! The segmented road-adhesion estimator: plain Rust, no FFI, no I/O and no heap
//! allocation in [`Estimator::step`].
//!
//! CONTRACT (used by `fmi2`, do not change signatures without updating it):
//! - `Inputs`, `Outputs`, `Segment` ([`signals`]);
//! - `Estimator::new(Params, RackTable) -> Result<Estimator, String>` (Dugoff tires), and
//!   `Estimator::with_tire(Params, RackTable, Option<MagicFormula>)` (the `tireModel` choice);
//! - `Estimator::step(&mut self, &Inputs, dt) -> Outputs` (a new sample; any dt in [1e-4, 1e-2] s);
//! - `Estimator::hold(&mut self, dt) -> Outputs` (a tick on which the host holds the last sample);
//! - `Estimator::outputs(&self) -> Outputs` (last published outputs);
//! - `Estimator::params(&self) -> &Params`, `set_params(&mut self, Params) -> Result<(), String>`
//!   (for tunable changes mid-run; re-derives what depends on them);
//! - `Estimator::save_state(&self, &mut Vec<u8>)` and `load_state(&mut self, &[u8]) -> Result<(), String>`:
//!   the dynamic state only (parameters travel separately), little-endian, self-delimiting.
//! - `RackTable::from_json_str(&str) -> Result<RackTable, String>` ([`rack::table`]).

pub mod aukf;
pub mod fusion;
pub mod grip;
pub mod linalg;
pub mod params;
pub mod plausibility;
pub mod rack;
pub mod sample_hold;
pub mod signals;
mod state_io;
pub mod tire;
pub mod validity;

pub use aukf::MuFilter;
pub use params::{ParamKind, ParamSpec, Params, PARAMS};
pub use rack::table::RackTable;
pub use signals::{Inputs, Outputs, Segment};

use std::sync::Arc;

use aukf::Aukf;
use fusion::{SegmentSelector, Weighting};
use grip::GripUsed;
use plausibility::Plausibility;
use rack::monitor::{self, TableMonitor};
use rack::mu::RackMuAverage;
use rack::observer::RackForceObserver;
use sample_hold::SampleInterval;
use signals::Source;
use state_io::{StateReader, StateVisitor, StateWriter};
use tire::magic_formula::MagicFormula;
use tire::TireModel;
use validity::RecoveryTimer;

/// Marks the start of a saved estimator state ("RAESTAT1", little-endian).
const STATE_MAGIC: u64 = u64::from_le_bytes(*b"RAESTAT1");

/// The segmented estimator: AUKF at small steering angles, rack force at large ones.
#[derive(Clone, Debug)]
pub struct Estimator {
    params: Params,
    /// Shared, so that cloning an estimator (state save and load) copies no table.
    table: Arc<RackTable>,
    aukf: Aukf,
    observer: RackForceObserver,
    selector: SegmentSelector,
    /// Time since the inputs were last unusable.
    recovery: RecoveryTimer,
    /// μ identified from the rack force and its 1-σ (held while not identifiable).
    rack_mu: RackMuAverage,
    /// Time since the last sample, held ticks included ([`sample_hold`]).
    interval: SampleInterval,
    /// The last sample was usable (a held tick extends its recovery time only then).
    sane: bool,
    /// Whether the table fits the car where μ cannot matter.
    monitor: TableMonitor,
    /// Whether the car moves as the models assume (no spin, drift or skid).
    plausibility: Plausibility,
    /// The grip in use: `muLowerBound`.
    grip: GripUsed,
    outputs: Outputs,
    steps: u64,
}

impl Estimator {
    /// An estimator with the paper's Dugoff tire model (`tireModel` must be 0).
    pub fn new(params: Params, table: RackTable) -> Result<Estimator, String> {
        Self::with_tire(params, table, None)
    }

    /// An estimator with the tire model `tireModel` selects: Dugoff (0), or the Magic
    /// Formula `magic_formula` read from `tireFile` (1, which then must be given).
    pub fn with_tire(
        params: Params,
        table: RackTable,
        magic_formula: Option<MagicFormula>,
    ) -> Result<Estimator, String> {
        params.validate()?;
        let tire = match (params.tire_model, magic_formula) {
            (0, _) => TireModel::dugoff(&params),
            (_, Some(mf)) => TireModel::MagicFormula(Arc::new(mf)),
            (_, None) => return Err("tireModel = 1 needs a Magic Formula tire (tireFile)".into()),
        };
        let mut monitor = TableMonitor::default();
        monitor.compare_vehicle(&params, &table);
        let mut e = Estimator {
            aukf: Aukf::new(&params, tire),
            observer: RackForceObserver::new(&params, params.internal_step_size),
            selector: SegmentSelector::default(),
            recovery: RecoveryTimer::default(),
            rack_mu: RackMuAverage::new(
                params.mu_initial.clamp(params.mu_min, params.mu_max),
                params.mu_initial_variance.sqrt(),
            ),
            interval: SampleInterval::default(),
            sane: false,
            monitor,
            plausibility: Plausibility::default(),
            grip: GripUsed::default(),
            outputs: Outputs::default(),
            steps: 0,
            params,
            table: Arc::new(table),
        };
        e.outputs = e.publish(
            Weighting {
                w_rack: 0.0,
                segment: Segment::Aukf,
            },
            false,
            false,
        );
        Ok(e)
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Replaces the parameters (e.g. tunables changed between steps) and re-derives the
    /// filter settings and the observer design; the dynamic state is kept.
    pub fn set_params(&mut self, params: Params) -> Result<(), String> {
        params.validate()?;
        if params.tire_model != self.params.tire_model {
            return Err("tireModel is fixed once the estimator is built".into());
        }
        self.aukf.set_params(&params);
        self.observer.set_params(&params);
        self.monitor.compare_vehicle(&params, &self.table);
        self.params = params;
        Ok(())
    }

    pub fn outputs(&self) -> Outputs {
        self.outputs
    }

    pub fn rack_table(&self) -> &RackTable {
        &self.table
    }

    pub fn filter(&self) -> &MuFilter {
        self.aukf.filter()
    }

    pub fn observer(&self) -> &RackForceObserver {
        &self.observer
    }

    /// One sample, one tick of `dt` after the last tick. Unusable input (non-finite, absurd,
    /// or a bad `dt`) never reaches the filters or the outputs: the last outputs are held
    /// with `valid = false`, and validity returns only after `recoveryTime` of sane input.
    pub fn step(&mut self, u: &Inputs, dt: f64) -> Outputs {
        let tick = validity::usable_tick(dt).filter(|_| validity::inputs_are_sane(u));
        self.sane = tick.is_some();
        self.steps += 1;
        let Some(dt) = tick else {
            self.recovery.observe(false, 0.0);
            self.observer.hold();
            self.aukf.hold();
            self.plausibility.restart();
            self.rack_mu.hold();
            self.interval.restart();
            self.grip.restart();
            self.outputs.valid = false;
            self.outputs.mu_lower_bound = self.grip.bound;
            return self.outputs;
        };
        // Every path runs over the time since the previous sample ([`sample_hold`]).
        let dt = self.interval.take(dt);
        self.recovery.observe(true, dt);
        let p = &self.params;
        self.grip.observe(p, u, dt);
        let force = self
            .observer
            .step(u.motor_angle, u.rack_position, u.motor_torque, dt);
        // Neither path learns or is valid while the car leaves the motion its models
        // describe, nor for `recoveryTime` after (docs/method.md#plausibility-gate). The
        // AUKF's signal conditioning forgets the violation, as it forgets unusable input.
        let plausible = self.plausibility.update(p, u, dt).is_ok();
        if !plausible {
            self.aukf.hold();
        }
        let settled = self.plausibility.settled(p);
        let yaw_settled = validity::yaw_settled(&self.recovery, p)
            && validity::yaw_settled(self.plausibility.timer(), p);
        let aukf_valid = self.aukf.step(p, u, yaw_settled && plausible, dt) && settled;
        let rack_valid = if settled {
            self.rack_mu
                .observe(p, &self.table, &self.observer, u, force, dt)
        } else {
            self.rack_mu.interrupt();
            false
        };
        self.observer
            .observe_scatter(settled && self.rack_mu.cornering_steadily(), dt);
        self.monitor
            .observe(p, &self.table, &self.observer, u, force, dt);
        let rack_valid =
            monitor::rack_trusted(rack_valid, &self.monitor, self.observer.held_design(), p);
        let weighting = self.selector.weigh(u.front_wheel_angle.abs(), p);
        self.outputs = self.publish(weighting, aukf_valid, rack_valid);
        self.outputs
    }

    /// The held sample is due to be processed again at the next tick ([`sample_hold`]).
    pub fn sample_due(&self, dt: f64) -> bool {
        self.interval.due(dt)
    }

    /// One tick of `dt` without a new sample (the host holds the last one): the outputs are
    /// held, and the next [`Estimator::step`] runs over the whole time since the last sample.
    pub fn hold(&mut self, dt: f64) -> Outputs {
        self.steps += 1;
        if let Some(dt) = validity::usable_tick(dt).filter(|_| self.sane) {
            self.interval.hold(dt);
        }
        self.outputs
    }

    fn publish(&self, w: Weighting, aukf_valid: bool, rack_valid: bool) -> Outputs {
        let p = &self.params;
        let aukf = self.aukf.source(p, aukf_valid);
        let rack = Source {
            mu: self.rack_mu.mu,
            std: self.rack_mu.std,
            valid: rack_valid,
        };
        let w = fusion::variance_weighted(w, &aukf, &rack, p);
        let fused = fusion::fuse(aukf, rack, &w);
        let x = &self.aukf.filter().x;
        Outputs {
            mu: fused.mu,
            mu_aukf: aukf.mu,
            mu_wheel: [x[0], x[1], x[2], x[3]],
            mu_rack: self.rack_mu.mu,
            mu_std: fused.std,
            rack_force: self.observer.rack_force(),
            segment: w.segment,
            valid: fusion::published(
                fused.valid,
                self.recovery.recovered(p),
                fused.mu,
                fused.std,
                p,
            ),
            table_mismatch: self.monitor.mismatch(),
            table_mismatch_stat: self.monitor.stat,
            mu_lower_bound: self.grip.bound,
        }
    }

    /// Every dynamic quantity, once, in the serialized order.
    fn visit_state<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), String> {
        v.u64(&mut self.steps)?;
        v.f64(&mut self.recovery.sane_for)?;
        v.f64(&mut self.aukf.support.sane_for)?;
        self.aukf.filter.visit_state(v)?;
        self.observer.visit_state(v)?;
        self.aukf.visit_conditioning(v)?;
        self.selector.visit_state(v)?;
        let (mu_min, mu_max) = (self.params.mu_min, self.params.mu_max);
        self.rack_mu.visit_state(v, mu_min, mu_max)?;
        self.interval.visit_state(v)?;
        v.bool(&mut self.sane)?;
        self.monitor.visit_state(v)?;
        self.plausibility.visit_state(v)?;
        self.grip.visit_state(v)?;
        self.outputs.visit_state(v)
    }

    /// Appends the dynamic state: magic, payload length in bytes, then the payload words.
    pub fn save_state(&self, out: &mut Vec<u8>) {
        let start = out.len();
        out.extend_from_slice(&STATE_MAGIC.to_le_bytes());
        // Payload length, patched below.
        out.extend_from_slice(&0u64.to_le_bytes());
        // Visiting needs `&mut`; the copy shares the table and allocates nothing else.
        let mut copy = self.clone();
        copy.visit_state(&mut StateWriter::new(out))
            .expect("writing a state cannot fail");
        let payload = (out.len() - start - 16) as u64;
        out[start + 8..start + 16].copy_from_slice(&payload.to_le_bytes());
    }

    /// Restores a state written by [`Estimator::save_state`]; rejects a buffer of the wrong
    /// length or format without touching the current state.
    pub fn load_state(&mut self, data: &[u8]) -> Result<(), String> {
        let mut expected = Vec::new();
        self.save_state(&mut expected);
        if data.len() != expected.len() {
            return Err(format!(
                "estimator state has {} bytes, expected {} (saved by a different build?)",
                data.len(),
                expected.len()
            ));
        }
        let mut r = StateReader::new(data);
        let (mut magic, mut payload) = (0, 0);
        r.u64(&mut magic)?;
        if magic != STATE_MAGIC {
            return Err("estimator state does not start with the RAESTAT1 marker".into());
        }
        r.u64(&mut payload)?;
        if payload as usize != r.remaining() {
            return Err(format!(
                "estimator state declares {payload} payload bytes but holds {}",
                r.remaining()
            ));
        }
        let mut next = self.clone();
        next.visit_state(&mut r)?;
        *self = next;
        Ok(())
    }

    /// Number of samples stepped so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }
}
