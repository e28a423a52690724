//! One FMU instance: the FMI 2.0 Co-Simulation state machine ([`super::model_state`]), value
//! access by value reference, sub-stepping of the core at `internalStepSize`, and FMU state
//! save/restore. Knows nothing of C pointers; `api.rs` does that.

use std::ffi::{CStr, CString};
use std::path::PathBuf;

use super::fmu_state::{self, Snapshot};
use super::logger::{Category, Logger};
use super::model_description::guid;
use super::model_state::{Mask, ModelState};
use super::resources::{self, LoadedTable};
use super::types::{fmi2CoSimulation, fmi2Status, fmi2Type};
use super::variables::{by_vr, Binding, Causality, VarType, Variable, INPUTS, OUTPUTS};
use crate::estimator::rack::monitor;
use crate::estimator::rack::table::MAX_MU_STEP;
use crate::estimator::tire::magic_formula::MagicFormula;
use crate::estimator::{Estimator, Inputs, Params, PARAMS};

/// The result of a call that did not fail: `fmi2OK` or `fmi2Warning`.
pub type CallResult = Result<fmi2Status, String>;

/// A communication point this close to the FMU's time (relative) is round-off.
const TIME_ROUND_OFF: f64 = 1e-9;
/// A tick within this fraction of a tick of the step's end belongs to the step; covers
/// the round-off of `(t + h) / Ts` for a day of simulated time at 0.1 ms.
const TICK_ROUND_OFF: f64 = 1e-6;
/// Most internal ticks one `fmi2DoStep` may run: 1000 s at 1 ms, a few seconds of CPU.
/// A larger step (1e300 s, or an hour at 0.1 ms) is refused rather than left to run
/// for hours with the host blocked.
const MAX_TICKS_PER_STEP: f64 = 1.0e6;

pub struct Instance {
    pub logger: Logger,
    model_state: ModelState,
    resources: PathBuf,
    shipped: LoadedTable,
    run: Run,
}

/// Everything `fmi2Reset` returns to its start value.
struct Run {
    params: Params,
    rack_table_file: CString,
    tire_file: CString,
    inputs: Inputs,
    /// The host set an input since the last sample was processed.
    new_sample: bool,
    core: Estimator,
    /// Digest of the table the core was built with.
    active_digest: [u8; 32],
    /// Digest of the `.tir` file the core was built with (zeros for Dugoff).
    active_tire_digest: [u8; 32],
    /// Parameters or the table changed before initialization ended; rebuild on use.
    core_stale: bool,
    start_time: f64,
    /// Internal ticks executed since `start_time`.
    ticks: u64,
    /// The FMU's communication time: where the next `fmi2DoStep` must start.
    time: f64,
    last_successful_time: f64,
    last_step_status: fmi2Status,
}

impl Run {
    /// Start values everywhere, the core built from the defaults and the shipped table.
    fn at_start(shipped: &LoadedTable) -> Result<Run, String> {
        Ok(Run {
            params: Params::default(),
            rack_table_file: CString::default(),
            tire_file: CString::default(),
            inputs: start_inputs(),
            new_sample: true,
            core: Estimator::new(Params::default(), shipped.table.clone())?,
            active_digest: shipped.digest,
            active_tire_digest: [0; 32],
            core_stale: false,
            start_time: 0.0,
            ticks: 0,
            time: 0.0,
            last_successful_time: 0.0,
            last_step_status: fmi2Status::fmi2OK,
        })
    }
}

fn start_inputs() -> Inputs {
    let mut inputs = Inputs::default();
    for spec in INPUTS {
        (spec.set)(&mut inputs, spec.start);
    }
    inputs
}

impl Instance {
    /// `fmi2Instantiate` after the C strings are read. Every refusal is logged.
    pub fn new(
        logger: Logger,
        fmu_type: fmi2Type,
        fmu_guid: Option<&str>,
        resource_location: Option<&str>,
    ) -> Option<Instance> {
        match Self::try_new(&logger, fmu_type, fmu_guid, resource_location) {
            Ok((resources, shipped, run)) => {
                let inst = Instance {
                    logger,
                    model_state: ModelState::Instantiated,
                    resources,
                    shipped,
                    run,
                };
                inst.logger.log(
                    Category::Events,
                    &format!("instantiated, resources in {}", inst.resources.display()),
                );
                Some(inst)
            }
            Err(msg) => {
                logger.log(Category::Error, &format!("fmi2Instantiate: {msg}"));
                None
            }
        }
    }

    fn try_new(
        logger: &Logger,
        fmu_type: fmi2Type,
        fmu_guid: Option<&str>,
        resource_location: Option<&str>,
    ) -> Result<(PathBuf, LoadedTable, Run), String> {
        if logger.instance_name().to_bytes().is_empty() {
            return Err("instanceName is NULL or empty".into());
        }
        if fmu_type != fmi2CoSimulation {
            return Err(format!(
                "fmuType {fmu_type} not supported: this FMU is Co-Simulation only"
            ));
        }
        match fmu_guid {
            Some(g) if g == guid() => {}
            Some(g) => {
                return Err(format!(
                    "GUID mismatch: host passed {g}, this binary is {}",
                    guid()
                ))
            }
            None => return Err("fmuGUID is NULL".into()),
        }
        let mut warn = |w: String| logger.log(Category::Warning, &format!("fmi2Instantiate: {w}"));
        let resources = resources::resolve_resources_dir(resource_location, &mut warn)?;
        let shipped = resources::load_table(&resources.join(resources::TABLE_FILE))?;
        let run = Run::at_start(&shipped)?;
        Ok((resources, shipped, run))
    }

    pub fn model_state(&self) -> ModelState {
        self.model_state
    }

    /// Called after a panic was caught: only `fmi2FreeInstance` is left.
    pub fn set_fatal(&mut self) {
        self.model_state = ModelState::Fatal;
    }

    pub fn check_state(&self, function: &str, mask: Mask) -> Result<(), String> {
        self.model_state.check(function, mask)
    }

    fn event(&self, msg: &str) {
        self.logger.log(Category::Events, msg);
    }

    // ---- lifecycle --------------------------------------------------------------

    pub fn setup_experiment(&mut self, start_time: f64) -> CallResult {
        if !start_time.is_finite() {
            return Err(format!("startTime {start_time} is not finite"));
        }
        // stopTime is not needed: the estimator runs for as long as the host steps it.
        self.run.start_time = start_time;
        self.run.time = start_time;
        self.run.last_successful_time = start_time;
        Ok(fmi2Status::fmi2OK)
    }

    pub fn enter_initialization_mode(&mut self) -> CallResult {
        self.model_state = ModelState::InitializationMode;
        self.event("entered initialization mode");
        Ok(fmi2Status::fmi2OK)
    }

    /// Builds the core from the parameters set so far and the selected table; a bad
    /// `rackTableFile` or parameter combination fails here and leaves the instance in
    /// initialization mode so the host can correct it.
    pub fn exit_initialization_mode(&mut self) -> CallResult {
        self.run.params.validate()?;
        self.ensure_core()?;
        let step = self.run.core.rack_table().widest_mu_step();
        if step > MAX_MU_STEP {
            self.logger.log(
                Category::Warning,
                &format!("fmi2ExitInitializationMode: the rack table's mu curves are up to {step:.3} apart; between curves more than {MAX_MU_STEP:.1} apart the rack mu can err beyond its muStd (recalibrate with the default --mus)"),
            );
        }
        let core = &self.run.core;
        if let Some(d) = monitor::vehicle_mismatch(core.rack_table(), core.params()) {
            self.logger.log(Category::Warning, &format!("fmi2ExitInitializationMode: the rack table was calibrated for another vehicle ({d}): tableMismatch is true and the rack mu is invalid for this run; calibrate a table for this vehicle (docs/calibration.md)"));
        }
        self.run.ticks = 0;
        self.run.time = self.run.start_time;
        self.run.last_successful_time = self.run.start_time;
        self.model_state = ModelState::StepComplete;
        let tire = if self.run.params.tire_model == 1 {
            self.file_path(&self.run.tire_file, "tireFile", resources::TIRE_FILE)
                .map(|p| format!("Magic Formula from {}", p.display()))
                .unwrap_or_default()
        } else {
            "Dugoff".to_string()
        };
        self.event(&format!(
            "initialized: internalStepSize {} s, rack table {}, tire model {tire}",
            self.run.params.internal_step_size,
            self.file_path(
                &self.run.rack_table_file,
                "rackTableFile",
                resources::TABLE_FILE
            )
            .map(|p| p.display().to_string())
            .unwrap_or_default()
        ));
        Ok(fmi2Status::fmi2OK)
    }

    pub fn terminate(&mut self) -> CallResult {
        self.model_state = ModelState::Terminated;
        self.event(&format!("terminated at t = {}", self.run.time));
        Ok(fmi2Status::fmi2OK)
    }

    /// Back to the instantiated state with every start value.
    pub fn reset(&mut self) -> CallResult {
        self.run = Run::at_start(&self.shipped)?;
        self.model_state = ModelState::Instantiated;
        self.event("reset to the instantiated state");
        Ok(fmi2Status::fmi2OK)
    }

    // ---- stepping ----------------------------------------------------------------

    /// Runs every internal tick whose time `start + k Ts` falls in `(t, t + h]`: the first
    /// after the host set inputs processes them, the rest hold them; the outputs are those
    /// of the last tick (zero-order hold).
    ///
    /// Deviation (docs/method.md#fixed-rate-sampling): the paper states no sampling scheme; at a
    /// fixed ECU-like rate the same input samples give the same outputs whatever step the host
    /// takes, but fewer samples (a longer host step) still cost accuracy
    /// (docs/method.md#host-step-independence).
    pub fn do_step(&mut self, t: f64, h: f64) -> CallResult {
        if !t.is_finite() || !h.is_finite() || h <= 0.0 {
            return Err(format!(
                "step from t = {t} with h = {h}: h must be finite and > 0, t finite"
            ));
        }
        let ts = self.run.params.internal_step_size;
        let deviation = t - self.run.time;
        let mut status = fmi2Status::fmi2OK;
        if deviation.abs() > TIME_ROUND_OFF * t.abs().max(1.0) {
            if deviation.abs() > 0.5 * ts {
                return Err(format!(
                    "currentCommunicationPoint {t} does not continue from the FMU time {}",
                    self.run.time
                ));
            }
            self.logger.log(
                Category::Warning,
                &format!("fmi2DoStep: currentCommunicationPoint {t} differs from the FMU time {} by {deviation:e} s; continuing from {t}", self.run.time),
            );
            status = fmi2Status::fmi2Warning;
        }
        let end = t + h;
        let ticks = ((end - self.run.start_time) / ts + TICK_ROUND_OFF)
            .floor()
            .max(0.0);
        if ticks - self.run.ticks as f64 > MAX_TICKS_PER_STEP {
            return Err(format!("step from t = {t} with h = {h} would run more than {MAX_TICKS_PER_STEP:e} internal ticks; use smaller steps"));
        }
        let target = ticks as u64;
        let mismatch_before = self.run.core.outputs().table_mismatch;
        // Inputs the host set are one sample, however many ticks they are held: the next tick
        // processes them, later ones hold them until the sample falls due again
        // (`estimator::sample_hold`).
        while self.run.ticks < target {
            if self.run.new_sample || self.run.core.sample_due(ts) {
                self.run.core.step(&self.run.inputs, ts);
                self.run.new_sample = false;
            } else {
                self.run.core.hold(ts);
            }
            self.run.ticks += 1;
        }
        self.warn_on_table_mismatch(mismatch_before, end);
        self.run.time = end;
        self.run.last_successful_time = end;
        self.run.last_step_status = status;
        Ok(status)
    }

    /// One warning per rising edge of `tableMismatch` as the host sees it (at a
    /// communication point); the step itself succeeds, the estimate says it is invalid.
    fn warn_on_table_mismatch(&self, before: bool, t: f64) {
        let o = self.run.core.outputs();
        if o.table_mismatch && !before {
            self.logger.log(
                Category::Warning,
                &format!(
                    "fmi2DoStep: at t = {t} s the rack force does not fit the rack table where its mu curves coincide (tableMismatchStat {:.2}, limit {}): the table is for another car, tire or load; the rack mu is invalid until it fits again",
                    o.table_mismatch_stat,
                    crate::estimator::rack::monitor::RAISE_AT
                ),
            );
        }
    }

    pub fn do_step_status(&self) -> fmi2Status {
        self.run.last_step_status
    }

    pub fn last_successful_time(&self) -> f64 {
        self.run.last_successful_time
    }

    // ---- values --------------------------------------------------------------------

    fn variable(vr: u32, ty: VarType) -> Result<&'static Variable, String> {
        let v = by_vr(vr).ok_or_else(|| format!("unknown value reference {vr}"))?;
        if v.ty != ty {
            return Err(format!(
                "value reference {vr} ({}) is {}, not {}",
                v.name,
                v.ty.xml_name(),
                ty.xml_name()
            ));
        }
        Ok(v)
    }

    /// The value of a Real, Integer or Boolean variable as `f64`.
    pub fn get_number(&mut self, vr: u32, ty: VarType) -> Result<f64, String> {
        let v = Self::variable(vr, ty)?;
        Ok(match v.binding {
            Binding::Input(i) => (INPUTS[i].get)(&self.run.inputs),
            Binding::Param(i) => (PARAMS[i].get)(&self.run.params),
            Binding::Output(i) => {
                self.ensure_core()?;
                (OUTPUTS[i].get)(&self.run.core.outputs())
            }
            Binding::RackTableFile | Binding::TireFile => {
                unreachable!("a String variable is not a number")
            }
        })
    }

    pub fn get_string(&self, vr: u32) -> Result<&CStr, String> {
        let v = Self::variable(vr, VarType::String)?;
        Ok(match v.binding {
            Binding::TireFile => &self.run.tire_file,
            _ => &self.run.rack_table_file,
        })
    }

    /// Why the variable may not be set now, if it may not.
    fn refuse_set(&self, v: &Variable) -> Option<String> {
        match (v.causality, self.model_state) {
            (Causality::Output, _) => Some(format!("{} is an output and cannot be set", v.name)),
            (_, ModelState::StepComplete) if !v.settable_while_stepping() => Some(format!(
                "{} is a fixed parameter: set it before fmi2ExitInitializationMode",
                v.name
            )),
            _ => None,
        }
    }

    /// Sets Real, Integer or Boolean values, all or none. A parameter outside its
    /// [min, max] is refused; inputs take any value, NaN included (the core holds its
    /// estimate on non-finite inputs).
    pub fn set_numbers(&mut self, vrs: &[u32], values: &[f64], ty: VarType) -> CallResult {
        let mut params = self.run.params;
        let mut inputs = self.run.inputs;
        let mut params_changed = false;
        let mut inputs_set = false;
        for (&vr, &x) in vrs.iter().zip(values) {
            let v = Self::variable(vr, ty)?;
            if let Some(why) = self.refuse_set(v) {
                return Err(why);
            }
            match v.binding {
                Binding::Input(i) => {
                    (INPUTS[i].set)(&mut inputs, x);
                    inputs_set = true;
                }
                Binding::Param(i) => {
                    let spec = &PARAMS[i];
                    if !(x >= spec.min && x <= spec.max) {
                        return Err(format!(
                            "{} = {x} outside [{}, {}]",
                            spec.name, spec.min, spec.max
                        ));
                    }
                    (spec.set)(&mut params, x);
                    params_changed = true;
                }
                Binding::Output(_) | Binding::RackTableFile | Binding::TireFile => {
                    unreachable!("refused above or not a number")
                }
            }
        }
        if params_changed && params != self.run.params {
            if self.model_state == ModelState::StepComplete {
                // Tunables take effect at the next tick; the cross-parameter rules must hold.
                params.validate()?;
                self.run.core.set_params(params)?;
                // The next tick publishes under the new values: it processes the held sample.
                self.run.new_sample = true;
                self.event("tunable parameters changed");
            } else {
                self.run.core_stale = true;
            }
            self.run.params = params;
        }
        if inputs_set {
            self.run.new_sample = true;
        }
        self.run.inputs = inputs;
        Ok(fmi2Status::fmi2OK)
    }

    /// Sets `rackTableFile` and `tireFile`, all or none.
    pub fn set_strings(&mut self, vrs: &[u32], values: &[&str]) -> CallResult {
        let (mut table, mut tire) = (None, None);
        for (&vr, &s) in vrs.iter().zip(values) {
            let v = Self::variable(vr, VarType::String)?;
            if self.model_state == ModelState::StepComplete {
                return Err(format!(
                    "{} is a fixed parameter: set it before fmi2ExitInitializationMode",
                    v.name
                ));
            }
            let value = Some(CString::new(s).map_err(|_| format!("{} contains NUL", v.name))?);
            match v.binding {
                Binding::TireFile => tire = value,
                _ => table = value,
            }
        }
        for (new, old) in [
            (table, &mut self.run.rack_table_file),
            (tire, &mut self.run.tire_file),
        ] {
            if let Some(f) = new.filter(|f| f != old) {
                *old = f;
                self.run.core_stale = true;
            }
        }
        Ok(fmi2Status::fmi2OK)
    }

    // ---- the core and its table --------------------------------------------------

    /// Where the file setting `name` (`rackTableFile`, `tireFile`) points.
    fn file_path(&self, setting: &CStr, name: &str, default: &str) -> Result<PathBuf, String> {
        let setting = setting
            .to_str()
            .map_err(|_| format!("{name} is not UTF-8"))?;
        resources::file_path(&self.resources, setting, default).map_err(|e| format!("{name}: {e}"))
    }

    /// The table a `rackTableFile` setting selects, read from disk unless it is the
    /// shipped one.
    fn load_table(&self, setting: &CStr) -> Result<LoadedTable, String> {
        if setting.to_bytes().is_empty() {
            return Ok(self.shipped.clone());
        }
        let path = self.file_path(setting, "rackTableFile", resources::TABLE_FILE)?;
        resources::load_table(&path).map_err(|e| format!("rackTableFile: {e}"))
    }

    /// The Magic Formula a `tireFile` setting selects, when `params` ask for one (else
    /// `None`, with an all-zero digest).
    fn load_tire(
        &self,
        params: &Params,
        setting: &CStr,
    ) -> Result<(Option<MagicFormula>, [u8; 32]), String> {
        if params.tire_model != 1 {
            return Ok((None, [0; 32]));
        }
        let path = self.file_path(setting, "tireFile", resources::TIRE_FILE)?;
        let tire = resources::load_tire(&path).map_err(|e| format!("tireFile: {e}"))?;
        Ok((Some(tire.model), tire.digest))
    }

    fn ensure_core(&mut self) -> Result<(), String> {
        if self.run.core_stale {
            let table = self.load_table(&self.run.rack_table_file)?;
            let (tire, tire_digest) = self.load_tire(&self.run.params, &self.run.tire_file)?;
            self.run.core = Estimator::with_tire(self.run.params, table.table, tire)?;
            self.run.active_digest = table.digest;
            self.run.active_tire_digest = tire_digest;
            self.run.core_stale = false;
        }
        Ok(())
    }

    // ---- FMU state ---------------------------------------------------------------

    pub fn serialize_state(&mut self) -> Result<Vec<u8>, String> {
        self.ensure_core()?;
        let mut core = Vec::new();
        self.run.core.save_state(&mut core);
        let snapshot = Snapshot {
            model_state: self.model_state as u8,
            start_time: self.run.start_time,
            ticks: self.run.ticks,
            time: self.run.time,
            last_successful_time: self.run.last_successful_time,
            params: PARAMS.iter().map(|p| (p.get)(&self.run.params)).collect(),
            rack_table_file: self.run.rack_table_file.to_string_lossy().into_owned(),
            table_digest: self.run.active_digest,
            tire_file: self.run.tire_file.to_string_lossy().into_owned(),
            tire_digest: self.run.active_tire_digest,
            inputs: INPUTS.iter().map(|s| (s.get)(&self.run.inputs)).collect(),
            core,
        };
        Ok(fmu_state::encode(guid(), &snapshot))
    }

    /// Checks a serialized state without applying it.
    pub fn check_state_bytes(bytes: &[u8]) -> Result<(), String> {
        fmu_state::decode(guid(), bytes, PARAMS.len(), INPUTS.len()).map(|_| ())
    }

    /// Restores everything or nothing.
    pub fn restore_state(&mut self, bytes: &[u8]) -> CallResult {
        let s = fmu_state::decode(guid(), bytes, PARAMS.len(), INPUTS.len())?;
        let model_state = ModelState::from_u8(s.model_state)
            .ok_or_else(|| format!("FMU state has invalid model state {}", s.model_state))?;
        let mut params = Params::default();
        for (spec, &v) in PARAMS.iter().zip(&s.params) {
            (spec.set)(&mut params, v);
        }
        let mut inputs = Inputs::default();
        for (spec, &v) in INPUTS.iter().zip(&s.inputs) {
            (spec.set)(&mut inputs, v);
        }
        let rack_table_file = CString::new(s.rack_table_file)
            .map_err(|_| "FMU state: table file name has NUL".to_string())?;
        let table = self.load_table(&rack_table_file)?;
        if table.digest != s.table_digest {
            return Err(format!(
                "the rack table {} differs from the one the state was saved with",
                table.path.display()
            ));
        }
        let tire_file = CString::new(s.tire_file)
            .map_err(|_| "FMU state: tire file name has NUL".to_string())?;
        let (tire, tire_digest) = self.load_tire(&params, &tire_file)?;
        if tire_digest != s.tire_digest {
            return Err("the tire file differs from the one the state was saved with".to_string());
        }
        // Rebuilding the core is only needed when its parameters, table or tire differ.
        if self.run.core_stale
            || *self.run.core.params() != params
            || self.run.active_digest != table.digest
            || self.run.active_tire_digest != tire_digest
        {
            let mut core = Estimator::with_tire(params, table.table, tire)?;
            core.load_state(&s.core)?;
            self.run.core = core;
        } else {
            // A refused core state leaves the core untouched (load_state's contract); marking
            // it stale here would silently reset the estimate of a running instance.
            self.run.core.load_state(&s.core)?;
        }
        self.run.core_stale = false;
        self.run.active_digest = table.digest;
        self.run.active_tire_digest = tire_digest;
        self.run.tire_file = tire_file;
        self.run.params = params;
        self.run.inputs = inputs;
        self.run.new_sample = true;
        self.run.rack_table_file = rack_table_file;
        self.model_state = model_state;
        self.run.start_time = s.start_time;
        self.run.ticks = s.ticks;
        self.run.time = s.time;
        self.run.last_successful_time = s.last_successful_time;
        self.run.last_step_status = fmi2Status::fmi2OK;
        self.event(&format!("FMU state restored at t = {}", self.run.time));
        Ok(fmi2Status::fmi2OK)
    }
}
