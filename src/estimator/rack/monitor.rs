//! The table–vehicle consistency monitor: where the table's μ curves coincide, μ cannot
//! matter, so the observed rack force must match the table to within the table's stated
//! error. A persistent mismatch (another car's table, a tire change, a heavy load) raises
//! `tableMismatch`, and the rack μ is not valid while it is raised
//! (docs/method.md#table-monitor).
//!
//! Evidence is a sample where the car is at `minSpeed` or faster, the ESO force is
//! quasi-static and steady ([`super::steady`]: by either of two rate tests, the car
//! cornering steadily, as the table holds steady cornering), and at the pre-mean δ̄ every
//! curve has data, their spread is at most `rackTableForceError` and the table's force is at
//! least that error. Its residual r = sign(δ̄)·F̄_e − F̄ (F̄_e the pre-mean ESO force, F̄ the
//! midpoint of the curves at (|δ̄|, v)) enters a mean weighted by F̄ and by an exponential
//! forgetting over [`MEMORY`] of evidence time. The statistic is that mean over its 1-σ for
//! a consistent table, z = r̄ / √(σ_T² + σ_ESO²): σ_T the table's error (it does not
//! average away), σ_ESO the ESO noise as it survives the mean. The flag rises after |z| ≥
//! [`RAISE_AT`] and clears after |z| ≤ [`CLEAR_AT`], each held for [`PERSISTENCE`] of
//! evidence. Without evidence everything is held: straight driving neither raises nor clears.
//!
//! A table whose vehicle record differs from the parameters is another vehicle's: the
//! mismatch stands from the start, for the whole run, whatever the evidence
//! (docs/method.md#table-vehicle-record).

use super::observer::{rack_usable, RackForceObserver};
use super::steady::{rate_noise, PreMean};
use super::table::{RackTable, MAX_CURVES};
use crate::estimator::params::Params;
use crate::estimator::signals::Inputs;
use crate::estimator::state_io::StateVisitor;

/// |z| at which the flag rises: a mismatch of twice the table's stated 1-σ. The measured
/// error of a calibrated table is at most half of that 1-σ (docs/method.md#rack-sigma), so a
/// consistent table stays below this (the largest |z| of the campaign's own tables is in
/// results/robustness.md, *Criteria*); a 20 % scale error reaches it where the force is
/// 120–150 N, which the shipped table's coincident region (`resources/rack_table.json`)
/// holds from 20 to 90 km/h.
pub const RAISE_AT: f64 = 2.0;

/// |z| at which a raised flag clears: the table's own 1-σ. The gap to [`RAISE_AT`] keeps the
/// flag from chattering on a mismatch near the threshold.
pub const CLEAR_AT: f64 = 1.0;

/// Evidence time [s] a crossing must hold before the flag changes: 70 correlation times of
/// the ESO error (≈ 3 ms) and 4× its settling allowance, so no noise burst and no single
/// transient toggles it, and well inside the 1 s a wrong table may take to be flagged.
pub const PERSISTENCE: f64 = 0.2;

/// Time constant [s] of the forgetting over evidence time: long against the ESO noise (its
/// residue is ≈ 2 N, far below σ_T), short enough that a table that fits again clears in
/// about 0.8 s of evidence (|z| from 3 to 1 in ln 3 · 0.5 s, then [`PERSISTENCE`]).
pub const MEMORY: f64 = 0.5;

/// The monitor's state: the weighted sums, the statistic and the flag.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TableMonitor {
    /// Σ w g r, Σ w g and Σ (w g)² over the evidence, each sample's w its share of the
    /// forgetting and g its table force [N·N, N, N²].
    weighted_residual: f64,
    weight: f64,
    weight_sq: f64,
    /// Normalized mismatch z (0 before any evidence; held without evidence).
    pub stat: f64,
    /// The table does not fit the car.
    pub raised: bool,
    /// Evidence time for which z has been past the threshold that toggles the flag [s].
    crossing_for: f64,
    /// Coincident evidence time with the flag down and |z| below [`RAISE_AT`] [s].
    fitting_for: f64,
    /// The table has been checked against the car: [`PERSISTENCE`] of coincident evidence
    /// that fits. Cleared while the flag is raised.
    pub checked: bool,
    pre_mean: PreMean,
    /// The table's vehicle record differs from the parameters: derived from them and the
    /// table ([`TableMonitor::compare_vehicle`]), so not part of the dynamic state.
    vehicle_differs: bool,
}

/// One sample of evidence: the residual and its weight (the table's force there) [N].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evidence {
    pub residual: f64,
    pub weight: f64,
    /// Taken where the curves coincide: evidence that can also confirm the table.
    pub coincident: bool,
}

/// The evidence in the pre-means (δ̄, F̄_e), if any. Where the curves coincide to within
/// `rackTableForceError` σ_T (every curve has data, the spread is ≤ σ_T): the residual against
/// their midpoint, both ways. Elsewhere only a force above the envelope of the curves, against
/// its top curve, and only where the top two curves (both with data) are within σ_T: the
/// force has saturated in μ there, so (F concave in μ) a road one grid step above the table's
/// top μ reads at most σ_T above it. A force inside the envelope fits some μ and is no
/// evidence either way; one below it may be a road below the table's lowest μ. Below a table
/// force of σ_T there is none (no relative mismatch short of 100 % can show, and the sign of δ
/// is noise). The weight is the table force the residual is taken against.
pub fn evidence(
    p: &Params,
    table: &RackTable,
    speed: f64,
    delta: f64,
    force: f64,
) -> Option<Evidence> {
    let mut f = [0.0; MAX_CURVES];
    table.curves_at(delta.abs(), speed, &mut f)?;
    let f = &f[..table.mu_values().len()];
    let (lo, hi) = f
        .iter()
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    let error = p.rack_table_force_error;
    let folded = if delta < 0.0 { -force } else { force };
    let coincident = f.iter().all(|x| x.is_finite()) && hi - lo <= error;
    let saturated = match f {
        [.., below, top] => (top - below).abs() <= error && *top >= hi,
        _ => false,
    };
    let reference = if coincident {
        0.5 * (lo + hi)
    } else if folded > hi && saturated {
        hi
    } else {
        return None;
    };
    (reference >= error).then_some(Evidence {
        residual: folded - reference,
        weight: reference,
        coincident,
    })
}

impl TableMonitor {
    /// Compares the table's vehicle record with `p` (no record: nothing differs); at
    /// construction and whenever the parameters change.
    pub fn compare_vehicle(&mut self, p: &Params, table: &RackTable) {
        self.vehicle_differs = table.vehicle_differences(p).next().is_some();
    }

    /// `tableMismatch`: the vehicle record differs, or the runtime flag is raised.
    pub fn mismatch(&self) -> bool {
        self.vehicle_differs || self.raised
    }

    /// Takes this sample's evidence, if any ([`TableMonitor::raised`] and
    /// [`TableMonitor::suspect`] read the outcome). The pre-means run while the car is at
    /// `minSpeed` or faster (below it the tire's relaxation time makes the force lag the
    /// table) and the ESO is settled; evidence also needs the ESO force to be quasi-static. A
    /// brief lapse of the quasi-static test (an innovation burst) does not restart the means:
    /// their rate test covers a moving force.
    pub fn observe(
        &mut self,
        p: &Params,
        table: &RackTable,
        observer: &RackForceObserver,
        u: &Inputs,
        force: f64,
        dt: f64,
    ) {
        let v = u.vehicle_speed;
        if !(v >= p.min_speed && observer.settled()) {
            self.pre_mean.since = 0.0;
            return;
        }
        let steady = self.pre_mean.add(u, force, dt, rate_noise(observer, dt));
        let Some((delta, force)) = steady.filter(|_| rack_usable(v, observer.quasi_static()))
        else {
            return;
        };
        if let Some(e) = evidence(p, table, v, delta, force) {
            self.update(
                e,
                observer.force_std().powi(2),
                observer.force_long_run_variance(),
                p.rack_table_force_error,
                dt,
            );
        }
    }

    /// The table is suspect: its vehicle record differs, the flag is raised, or |z| is past
    /// [`RAISE_AT`] and has not yet held for [`PERSISTENCE`]. Without evidence z is held, so a
    /// mismatch whose evidence ends (the car steers out of the coincident region) before the
    /// persistence stays suspect: the persistence keeps noise from toggling the flag, and the
    /// rack μ need not wait for it.
    pub fn suspect(&self) -> bool {
        self.mismatch() || self.stat.abs() >= RAISE_AT
    }

    /// Adds one sample of evidence over `dt`. `force_var` is the ESO's one-sample error
    /// variance P⁺ [N²], `force_long_run_var` its long-run variance [N²], `table_error` the
    /// table's 1-σ [N].
    pub fn update(
        &mut self,
        e: Evidence,
        force_var: f64,
        force_long_run_var: f64,
        table_error: f64,
        dt: f64,
    ) {
        let w = (dt / MEMORY).min(1.0);
        let wg = w * e.weight;
        self.weighted_residual = (1.0 - w) * self.weighted_residual + wg * e.residual;
        self.weight = (1.0 - w) * self.weight + wg;
        self.weight_sq = (1.0 - w).powi(2) * self.weight_sq + wg * wg;
        let mut powerful = false;
        if self.weight > 0.0 {
            let mean = self.weighted_residual / self.weight;
            // Correlated noise, as in the rack μ's σ: the long-run variance times the mean's
            // Σ of squared normalized weights, never more than one sample's own variance.
            let share = self.weight_sq / (self.weight * self.weight);
            let noise_var = force_var.min(force_long_run_var * share);
            let sd = (table_error * table_error + noise_var).sqrt();
            powerful = noise_var <= table_error * table_error;
            self.stat = if sd > 0.0 { mean / sd } else { 0.0 };
        }
        let crossing = if self.raised {
            self.stat.abs() <= CLEAR_AT
        } else {
            self.stat.abs() >= RAISE_AT
        };
        self.crossing_for = if crossing {
            self.crossing_for + dt
        } else {
            0.0
        };
        if self.crossing_for >= PERSISTENCE {
            self.raised = !self.raised;
            self.crossing_for = 0.0;
        }
        // Only a test that could see a mismatch confirms the table, and only a table that
        // reads within its own 1-σ: with the ESO's noise in the mean at most the table's own
        // error, a mismatch of 1.5 σ_T reads |z| ≥ 1.06. Between CLEAR_AT and RAISE_AT the
        // table is neither flagged nor confirmed: another car's table can read just below
        // RAISE_AT, and confirming it would make its rack μ valid however far off (the
        // robustness campaign's cases with another plant's table, results/robustness.md).
        let fits = e.coincident && powerful && !self.raised && self.stat.abs() <= CLEAR_AT;
        self.fitting_for = if fits { self.fitting_for + dt } else { 0.0 };
        self.checked = !self.raised && (self.checked || self.fitting_for >= PERSISTENCE);
    }

    /// The dynamic state, in its serialized order. A loaded state the monitor cannot reach
    /// is refused: a negative weight or time, or Σ(w g)² beyond (Σ w g)².
    pub fn visit_state<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), String> {
        v.f64(&mut self.weighted_residual)?;
        v.f64(&mut self.weight)?;
        v.f64(&mut self.weight_sq)?;
        v.f64(&mut self.stat)?;
        v.bool(&mut self.raised)?;
        v.f64(&mut self.crossing_for)?;
        v.f64(&mut self.fitting_for)?;
        v.bool(&mut self.checked)?;
        v.f64(&mut self.pre_mean.delta)?;
        v.f64(&mut self.pre_mean.force)?;
        v.f64(&mut self.pre_mean.force_slow)?;
        v.f64(&mut self.pre_mean.sideslip_acceleration)?;
        v.f64(&mut self.pre_mean.since)?;
        v.f64(&mut self.pre_mean.steady_for)?;
        v.f64(&mut self.pre_mean.window_steady_for)?;
        for b in &mut self.pre_mean.window.blocks {
            v.f64(&mut b.span)?;
            v.f64(&mut b.age)?;
            v.f64(&mut b.age_sq)?;
            v.f64(&mut b.force)?;
            v.f64(&mut b.age_force)?;
        }
        if V::LOADING
            && !(self.weight >= 0.0
                && self.weight_sq >= 0.0
                && self.weight_sq <= self.weight * self.weight * (1.0 + 1e-12)
                && self.crossing_for >= 0.0
                && self.crossing_for < PERSISTENCE
                && self.fitting_for >= 0.0
                && !(self.checked && self.raised)
                && self.pre_mean.since >= 0.0
                && self.pre_mean.steady_for >= 0.0
                && self.pre_mean.window_steady_for >= 0.0
                && self
                    .pre_mean
                    .window
                    .blocks
                    .iter()
                    .all(|b| b.span >= 0.0 && b.age >= 0.0 && b.age_sq >= 0.0))
        {
            return Err(format!(
                "estimator state: table monitor (weight {}, Σ squared weights {}, crossing for {} s) is unreachable",
                self.weight, self.weight_sq, self.crossing_for
            ));
        }
        Ok(())
    }
}

/// Every parameter that differs from the table's vehicle record, with both values
/// ("vehicleMass 1500 in the table, 1765 here; ..."), for the log; None when it holds or the
/// table has none.
pub fn vehicle_mismatch(table: &RackTable, p: &Params) -> Option<String> {
    let differs: Vec<String> = table
        .vehicle_differences(p)
        .map(|d| format!("{} {} in the table, {} here", d.name, d.table, d.instance))
        .collect();
    (!differs.is_empty()).then(|| differs.join("; "))
}

/// The rack μ counts only while the table monitor does not suspect the table, and, with
/// `rackTableCheck` or under a held-input ESO design, only once the monitor has checked the
/// table against the car (docs/method.md#table-monitor): a held-input design's force noise
/// leaves the monitor too weak to find another car's table before the rack μ is used
/// (docs/method.md#held-input).
pub fn rack_trusted(
    supported: bool,
    monitor: &TableMonitor,
    held_design: bool,
    p: &Params,
) -> bool {
    let check_required = p.rack_table_check || held_design;
    supported && !monitor.suspect() && (monitor.checked || !check_required)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ESO noise as at the hil preset: P⁺ = (27 N)², long-run variance 2.2 P⁺ (the design's
    /// undiscounted sum; the rack mean's own reads 2.5).
    const P_POST: f64 = 27.0 * 27.0;
    const LONG_RUN: f64 = 2.2 * P_POST;
    const SIGMA_T: f64 = 15.0;
    const DT: f64 = 1.0e-3;

    /// Feeds `e` for `seconds`; returns when the flag first stood raised [s].
    fn feed_evidence(m: &mut TableMonitor, e: Evidence, seconds: f64) -> Option<f64> {
        let mut first = None;
        for k in 0..(seconds / DT).round() as usize {
            m.update(e, P_POST, LONG_RUN, SIGMA_T, DT);
            if m.raised && first.is_none() {
                first = Some((k + 1) as f64 * DT);
            }
        }
        first
    }

    fn feed(m: &mut TableMonitor, residual: f64, weight: f64, seconds: f64) -> Option<f64> {
        let e = Evidence {
            residual,
            weight,
            coincident: true,
        };
        feed_evidence(m, e, seconds)
    }

    #[test]
    fn a_constant_mismatch_toggles_after_the_persistence() {
        let mut m = TableMonitor::default();
        // 45 N is 3 σ_T: |z| ≥ 2 from the first samples on (noise-free evidence).
        let t = feed(&mut m, 45.0, 150.0, 1.0).expect("raised");
        assert!((t - PERSISTENCE).abs() < 0.01, "raised after {t} s");
        // The ESO's residue after 1 s of evidence adds < 1 % to σ_T.
        assert!(m.stat > 2.97 && m.stat <= 3.0, "z = {}", m.stat);
        // The table fits again: z decays with MEMORY to 1, then PERSISTENCE.
        let mut cleared = None;
        for k in 0..2000 {
            m.update(
                Evidence {
                    residual: 0.0,
                    weight: 150.0,
                    coincident: true,
                },
                P_POST,
                LONG_RUN,
                SIGMA_T,
                DT,
            );
            if !m.raised && cleared.is_none() {
                cleared = Some((k + 1) as f64 * DT);
            }
        }
        // At most ln 3 memory time constants (the weights still grow, which speeds it up),
        // then the persistence.
        let bound = MEMORY * 3.0_f64.ln() + PERSISTENCE;
        let t = cleared.expect("cleared");
        assert!(
            t > PERSISTENCE && t <= bound,
            "cleared after {t} s, bound {bound}"
        );
    }

    #[test]
    fn a_mismatch_within_the_table_error_never_raises() {
        let mut m = TableMonitor::default();
        // 1.9 σ_T for a minute: below RAISE_AT, and the weight changes nothing.
        for g in [20.0, 200.0] {
            assert_eq!(feed(&mut m, 28.5, g, 60.0), None);
        }
        assert!(m.stat < RAISE_AT);
    }

    #[test]
    fn zero_weight_evidence_moves_nothing() {
        let mut m = TableMonitor::default();
        feed(&mut m, -60.0, 150.0, 0.1);
        let z = m.stat;
        // Weightless residuals (any size) leave the weighted mean and its σ as they were.
        feed(&mut m, 1.0e4, 0.0, 5.0);
        assert!((m.stat - z).abs() < 1e-9 * z.abs(), "{} vs {z}", m.stat);
    }
    /// Curves μ 0.2, 0.6, 1.0 at one speed (10 m/s): F = 10⁴ δ up to 0.02 rad, where all
    /// coincide, then 200 + 10⁴ g(μ) (δ − 0.02), diverging, with g 0.2, 0.975, 1.0 (saturating:
    /// the top two are 10 N apart at 0.06 rad), the top curve raised by `top` [N] beyond
    /// 0.02 rad. `lowest`: the μ 0.2 curve has data.
    fn fanned(lowest: bool, top: f64) -> RackTable {
        let angles: Vec<f64> = (0..=10).map(|i| i as f64 * 0.01).collect();
        let mu = [0.2, 0.6, 1.0];
        let force = |m: f64, a: f64| {
            let g = [(0.2, 0.2), (0.6, 0.975), (1.0, 1.0)]
                .iter()
                .find(|x| x.0 == m)
                .unwrap()
                .1;
            if a <= 0.02 {
                1.0e4 * a
            } else {
                200.0 + 1.0e4 * g * (a - 0.02) + if m == 1.0 { top } else { 0.0 }
            }
        };
        let has = |m: f64| lowest || m > 0.2;
        let curves: Vec<Vec<Option<f64>>> = mu
            .iter()
            .map(|&m| {
                angles
                    .iter()
                    .map(|&a| has(m).then(|| force(m, a)))
                    .collect()
            })
            .collect();
        let max: Vec<Option<f64>> = mu.iter().map(|&m| has(m).then_some(0.1)).collect();
        let json = serde_json::json!({
            "format": "road-adhesion-rack-table", "version": 2, "mu": mu, "speeds": [10.0],
            "angles": angles, "maxAngle": [max], "force": [curves],
        });
        RackTable::from_json_str(&json.to_string()).unwrap()
    }

    #[test]
    fn evidence_is_the_midpoint_where_the_curves_coincide_and_the_saturated_top_elsewhere() {
        let p = Params::default();
        let t = fanned(true, 0.0);
        // Coincident at 0.015 rad (150 N): the residual is against the midpoint, both ways,
        // and a left turn folds.
        let e = evidence(&p, &t, 10.0, -0.015, -170.0).expect("coincident evidence");
        assert!((e.residual - 20.0).abs() < 1e-9 && e.coincident, "{e:?}");
        let e = evidence(&p, &t, 10.0, 0.015, 120.0).expect("coincident evidence");
        assert!((e.residual + 30.0).abs() < 1e-9 && e.coincident, "{e:?}");
        // At 0.06 rad the curves span 280..600 N, the top two 10 N apart (saturated).
        // Inside is no evidence either way, above is against the top curve.
        assert_eq!(evidence(&p, &t, 10.0, 0.06, 450.0), None);
        let e = evidence(&p, &t, 10.0, 0.06, 700.0).expect("above");
        assert!((e.residual - 100.0).abs() < 1e-9 && (e.weight - 600.0).abs() < 1e-9);
        assert!(!e.coincident);
        // Below the lowest curve: a road below the table's range, no evidence.
        assert_eq!(evidence(&p, &t, 10.0, 0.06, 200.0), None);
        // Below the table's error in force (1 mrad, 10 N): no evidence at all.
        assert_eq!(evidence(&p, &t, 10.0, 0.001, 40.0), None);
    }

    #[test]
    fn above_an_unsaturated_top_or_without_every_curve_the_evidence_is_narrower() {
        let p = Params::default();
        // The top two curves 30 N apart at 0.06 rad: a road above μ 1.0 may read above it.
        let t = fanned(true, 20.0);
        assert_eq!(evidence(&p, &t, 10.0, 0.06, 700.0), None);
        // μ 0.2 has no data: the other curves' coincidence is not the table's (μ 0.2 may
        // depart first), but a force above the saturated top still counts.
        let t = fanned(false, 0.0);
        assert_eq!(evidence(&p, &t, 10.0, 0.015, 120.0), None);
        let e = evidence(&p, &t, 10.0, 0.015, 200.0).expect("above");
        assert!((e.residual - 50.0).abs() < 1e-9 && !e.coincident);
        assert!(evidence(&p, &t, 10.0, 0.06, 700.0).is_some());
    }

    fn take(m: &mut TableMonitor, residual: f64, coincident: bool, seconds: f64) {
        let e = Evidence {
            residual,
            weight: 150.0,
            coincident,
        };
        feed_evidence(m, e, seconds);
    }

    #[test]
    fn the_table_counts_as_checked_after_the_persistence_of_fitting_coincident_evidence() {
        let mut m = TableMonitor::default();
        // Envelope evidence that fits (a force at the edge) checks nothing.
        take(&mut m, 5.0, false, 1.0);
        assert!(!m.checked);
        take(&mut m, 5.0, true, PERSISTENCE - 0.01);
        assert!(!m.checked);
        take(&mut m, 5.0, true, 0.02);
        assert!(m.checked);
        // A mismatch raises the flag and the check is gone.
        take(&mut m, 60.0, false, 1.0);
        assert!(m.raised && !m.checked);
    }

    #[test]
    fn a_mismatch_whose_evidence_ends_before_the_persistence_is_suspect() {
        let mut m = TableMonitor::default();
        // 45 N (3 σ_T): |z| ≥ 2 within a few samples, the flag only after PERSISTENCE.
        take(&mut m, 45.0, true, 0.5 * PERSISTENCE);
        assert!(!m.raised && m.suspect(), "z = {}", m.stat);
        let mut fits = TableMonitor::default();
        take(&mut fits, 5.0, true, 0.5 * PERSISTENCE);
        assert!(!fits.suspect(), "z = {}", fits.stat);
    }

    #[test]
    fn evidence_too_noisy_to_show_a_mismatch_checks_nothing() {
        // A held host's ESO: 100× the hil noise. Fitting evidence confirms the table only once
        // the mean has cut that noise to σ_T², share ≤ σ_T² / (100 × LONG_RUN) = 1.4e-3: a
        // plain mean's 1/n after 0.71 s, later with the forgetting; then PERSISTENCE.
        let e = Evidence {
            residual: 5.0,
            weight: 150.0,
            coincident: true,
        };
        let mut m = TableMonitor::default();
        let mut checked_at = None;
        for k in 0..3000 {
            m.update(e, 100.0 * P_POST, 100.0 * LONG_RUN, SIGMA_T, DT);
            if m.checked && checked_at.is_none() {
                checked_at = Some((k + 1) as f64 * DT);
            }
        }
        let t = checked_at.expect("checked within 3 s");
        assert!(t > 0.71 + PERSISTENCE && t < 3.0, "checked after {t} s");
    }

    #[test]
    fn a_table_between_its_own_sigma_and_the_flag_is_neither_flagged_nor_confirmed() {
        // A constant residual of 1.5 σ_T with little ESO noise: z settles at ≈ 1.5, between
        // CLEAR_AT and RAISE_AT, where the flag stays down and the table is not confirmed
        // either; 0.9 σ_T confirms it.
        let run = |residual: f64| {
            let e = Evidence {
                residual,
                weight: 150.0,
                coincident: true,
            };
            let mut m = TableMonitor::default();
            for _ in 0..3000 {
                m.update(e, P_POST, LONG_RUN, SIGMA_T, DT);
            }
            m
        };
        let m = run(1.5 * SIGMA_T);
        assert!(m.stat > CLEAR_AT && m.stat < RAISE_AT, "z {}", m.stat);
        assert!(!m.raised && !m.checked, "{m:?}");
        let m = run(0.9 * SIGMA_T);
        assert!(m.checked && !m.raised, "{m:?}");
    }
}
