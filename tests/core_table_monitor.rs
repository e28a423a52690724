//! The table–vehicle consistency monitor on synthetic forces through the whole estimator:
//! the real ESO under hil sensor noise (θ_m 2e-4 rad, X_r 2 µm, T_m 0.02 N·m, δ 3e-4 rad)
//! holding a synthetic rack force, and a table that fits it or is scaled. The test point is
//! 80 km/h at 0.18°, where the force (≈ 200 N) is what our own table's coincident region
//! holds at its edge from 20 to 90 km/h, so the scaled tables are detected no more easily
//! than on the real car.

use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use test_kit::rack::{table_speeds, with_vehicle_record, CurveFamily, TABLE_MU};
use test_kit::scenario::Scenario;
use RoadAdhesionEstimator::estimator::rack::monitor::{PERSISTENCE, RAISE_AT};
use RoadAdhesionEstimator::estimator::{Estimator, Inputs, Outputs, Params, RackTable, Segment};

const DT: f64 = 1.0e-3;
const SPEED: f64 = 80.0 / 3.6;
const SMALL: f64 = 0.0032;

/// The core family with its force scaled by `scale` (tanh curves: the amplitude scales the
/// whole curve).
fn family(scale: f64) -> CurveFamily {
    CurveFamily {
        amplitude: scale * CurveFamily::CORE.amplitude,
        ..CurveFamily::CORE
    }
}

fn table_json(scale: f64) -> String {
    let angles: Vec<f64> = (0..=150).map(|i| i as f64 * 0.002).collect();
    family(scale).table_json(&TABLE_MU, &table_speeds(), &angles, "scaled test table")
}

fn table(scale: f64) -> RackTable {
    RackTable::from_json_str(&table_json(scale)).unwrap()
}

/// A steady turn at `delta` on μ 0.85 whose actuator holds the core family's force.
fn turn(delta: f64) -> Scenario {
    Scenario {
        delta,
        speed: SPEED,
        ..Scenario::cornering(0.85)
    }
    .steady(&Params::default())
}

struct Drive {
    e: Estimator,
    rng: StdRng,
    noise: Normal<f64>,
    t: f64,
}

impl Drive {
    fn new(table_scale: f64, seed: u64) -> Self {
        Self::with_table(table(table_scale), seed)
    }

    fn with_table(table: RackTable, seed: u64) -> Self {
        Drive {
            e: Estimator::new(Params::default(), table).unwrap(),
            rng: StdRng::seed_from_u64(seed),
            noise: Normal::new(0.0, 1.0).unwrap(),
            t: 0.0,
        }
    }

    /// The inputs of a steady turn (a_y = v_x r: the sideslip holds) with hil noise.
    fn noisy(&mut self, mut u: Inputs) -> Inputs {
        let mut n = || self.noise.sample(&mut self.rng);
        u.lateral_acceleration = u.vehicle_speed * u.yaw_rate + 0.05 * n();
        u.yaw_rate += 0.003 * n();
        u.front_wheel_angle += 3.0e-4 * n();
        u.motor_angle += 2.0e-4 * n();
        u.rack_position += 2.0e-6 * n();
        u.motor_torque += 0.02 * n();
        u
    }

    /// Drives `seconds` of scenario `s`, calling `each` with the time and the outputs.
    fn run(&mut self, s: &Scenario, seconds: f64, mut each: impl FnMut(f64, &Outputs)) {
        let p = Params::default();
        for _ in 0..(seconds / DT).round() as usize {
            let u = self.noisy(s.inputs(&p, 0.0));
            let o = self.e.step(&u, DT);
            self.t += DT;
            each(self.t, &o);
        }
    }

    /// Time from now until the flag first reads `raised`, within `seconds`.
    fn until(&mut self, s: &Scenario, raised: bool, seconds: f64) -> Option<f64> {
        let start = self.t;
        let mut at = None;
        self.run(s, seconds, |t, o| {
            if o.table_mismatch == raised && at.is_none() {
                at = Some(t - start);
            }
        });
        at
    }
}

#[test]
fn a_consistent_table_never_raises_the_flag() {
    // 200 s of evidence per table (4000 persistence windows, 2·10⁵ ESO samples): the exact
    // table and tables off by the whole stated error, ±15 N at the test force (scale
    // 1 ± 15/200). With ESO noise alone the mean's σ is ≈ 2 N, so z stays within ≈ 1 ± 0.2
    // and RAISE_AT = 2 is ≈ 7σ of the noise away even at the stated error.
    let s = turn(SMALL);
    let force = CurveFamily::CORE.force(0.85, SPEED, SMALL);
    assert!((force - 200.0).abs() < 15.0, "test force {force} N");
    for (seed, scale) in [(1, 1.0), (2, 1.0 + 15.0 / force), (3, 1.0 - 15.0 / force)] {
        let mut d = Drive::new(scale, seed);
        let (mut raised, mut worst) = (0usize, 0.0f64);
        d.run(&s, 200.0, |t, o| {
            raised += o.table_mismatch as usize;
            if t > 1.0 {
                worst = worst.max(o.table_mismatch_stat.abs());
            }
        });
        eprintln!("table scale {scale:.4}: 200 s, max |z| {worst:.3}, raised {raised} samples");
        assert_eq!(raised, 0, "table scale {scale}: raised {raised} samples");
        assert!(
            worst < 0.7 * RAISE_AT,
            "table scale {scale}: |z| up to {worst}"
        );
        assert!(worst > 0.0, "no evidence was taken");
    }
}

#[test]
fn a_table_scaled_by_0_8_or_1_25_is_flagged_within_1_s() {
    let s = turn(SMALL);
    for (seed, scale) in [(4, 0.8), (5, 1.25)] {
        let mut d = Drive::new(scale, seed);
        // From start-up: the ESO settles, the means fill, then PERSISTENCE.
        let t = d.until(&s, true, 1.0);
        let t = t.unwrap_or_else(|| panic!("table scale {scale}: not flagged within 1 s"));
        assert!(t >= PERSISTENCE, "table scale {scale}: flagged after {t} s");
        let z = d.e.outputs().table_mismatch_stat;
        eprintln!("table scale {scale}: flagged after {t:.3} s, z {z:.2}");
        // The table too weak reads the car's force above it (z > 0), too strong below.
        assert_eq!(z > 0.0, scale < 1.0, "table scale {scale}: z = {z}");
    }
}

#[test]
fn the_flag_holds_without_evidence_and_clears_once_the_force_fits() {
    let mut d = Drive::new(0.8, 6);
    let small = turn(SMALL);
    assert!(d.until(&small, true, 1.0).is_some());
    // Straight driving: the table's force is below its error there, no evidence either way.
    let straight = turn(0.0);
    let mut dropped = 0;
    d.run(&straight, 5.0, |_, o| dropped += !o.table_mismatch as usize);
    assert_eq!(dropped, 0, "the flag dropped without evidence");
    // The car now holds the table's own force (a load removed): the weighted mean decays
    // with MEMORY from z ≈ 2.7 to CLEAR_AT in ≈ 0.5 s, then PERSISTENCE.
    let fitting = Scenario {
        rack: family(0.8),
        ..small
    };
    let t = d.until(&fitting, false, 2.0).expect("cleared");
    eprintln!("cleared {t:.3} s after the force fits");
    assert!(t < 1.2, "cleared after {t} s");
}

#[test]
fn the_rack_mu_is_not_valid_while_the_flag_is_raised() {
    // Rack segment at 5° (10 m/s) after 1 s of small-angle driving: with the fitting table the rack μ
    // turns valid; with the 1.25 table, never.
    let large = Scenario::rack_turn(0.85);
    for (scale, seed) in [(1.0, 7), (1.25, 8)] {
        let mut d = Drive::new(scale, seed);
        d.run(&turn(SMALL), 1.0, |_, _| {});
        let (mut valid, mut flagged, mut rack) = (0usize, 0usize, 0usize);
        d.run(&large, 2.0, |_, o| {
            valid += o.valid as usize;
            flagged += o.table_mismatch as usize;
            rack += (o.segment == Segment::Rack) as usize;
        });
        assert_eq!(rack, 2000);
        if scale == 1.0 {
            assert_eq!(flagged, 0);
            assert!(valid > 1000, "fitting table: {valid} valid samples of 2000");
        } else {
            assert_eq!(flagged, 2000, "the flag must hold in the rack segment");
            assert_eq!(valid, 0, "1.25 table: {valid} valid samples");
        }
    }
}

#[test]
fn a_table_recorded_for_another_vehicle_never_gives_a_valid_rack_mu() {
    // The run above, with the fitting table's forces: recorded for this vehicle, the rack μ
    // turns valid as without a record; recorded for another mass, tableMismatch stands before
    // the first step and throughout, and the rack μ is never valid although the forces fit
    // (the runtime monitor does not clear it). The AUKF path is untouched, bit for bit.
    let large = Scenario::rack_turn(0.85);
    let mut aukf = Vec::new();
    for mass in [1765.0, 1500.0] {
        let record = [("vehicleMass", mass), ("rackToWheelRatio", 8.0)];
        let json = with_vehicle_record(&table_json(1.0), &record);
        let mut d = Drive::with_table(RackTable::from_json_str(&json).unwrap(), 7);
        let other = mass != Params::default().vehicle_mass;
        assert_eq!(d.e.outputs().table_mismatch, other, "before the first step");
        let (mut valid, mut flagged, mut mu_aukf) = (0usize, 0usize, Vec::new());
        d.run(&turn(SMALL), 1.0, |_, o| {
            flagged += o.table_mismatch as usize;
            mu_aukf.push(o.mu_aukf.to_bits());
        });
        d.run(&large, 2.0, |_, o| {
            valid += o.valid as usize;
            flagged += o.table_mismatch as usize;
            mu_aukf.push(o.mu_aukf.to_bits());
        });
        if other {
            assert_eq!(flagged, 3000, "the mismatch must stand for the whole run");
            assert_eq!(valid, 0, "another vehicle's table: {valid} valid samples");
            assert!(aukf == mu_aukf, "the AUKF path changed");
        } else {
            assert_eq!(flagged, 0);
            assert!(
                valid > 1000,
                "this vehicle's table: {valid} valid samples of 2000"
            );
            aukf = mu_aukf;
        }
    }
}

#[test]
fn the_vehicle_record_is_compared_again_on_new_parameters_and_survives_a_state() {
    let json = with_vehicle_record(&table_json(1.0), &[("vehicleMass", 1765.0)]);
    let t = RackTable::from_json_str(&json).unwrap();
    let other = Params {
        vehicle_mass: 1500.0,
        ..Params::default()
    };
    let mut e = Estimator::new(Params::default(), t.clone()).unwrap();
    assert!(!e.outputs().table_mismatch);
    let u = turn(SMALL).inputs(&Params::default(), 0.0);
    e.step(&u, DT);
    e.set_params(other).unwrap();
    assert!(e.step(&u, DT).table_mismatch);
    e.set_params(Params::default()).unwrap();
    assert!(!e.step(&u, DT).table_mismatch);
    // The comparison is the parameters' and the table's, not the dynamic state's: a state
    // saved with a matching record loads into an estimator of another vehicle as a mismatch,
    // and back.
    let mut saved = Vec::new();
    e.save_state(&mut saved);
    let mut twin = Estimator::new(other, t).unwrap();
    twin.load_state(&saved).unwrap();
    assert!(twin.step(&u, DT).table_mismatch);
    e.load_state(&saved).unwrap();
    assert!(!e.step(&u, DT).table_mismatch);
}

#[test]
fn a_saved_state_continues_the_monitor_exactly() {
    let mut d = Drive::new(1.25, 9);
    let s = turn(SMALL);
    d.run(&s, 0.5, |_, _| {});
    let mut saved = Vec::new();
    d.e.save_state(&mut saved);
    let mut twin = Estimator::new(Params::default(), table(1.25)).unwrap();
    twin.load_state(&saved).unwrap();
    let p = Params::default();
    for _ in 0..500 {
        let u = d.noisy(s.inputs(&p, 0.0));
        let (a, b) = (d.e.step(&u, DT), twin.step(&u, DT));
        assert_eq!(a.table_mismatch, b.table_mismatch);
        assert_eq!(
            a.table_mismatch_stat.to_bits(),
            b.table_mismatch_stat.to_bits()
        );
    }
    assert!(
        d.e.outputs().table_mismatch,
        "the run crossed the rising edge"
    );
}

/// The SbW loop's white torque dither per tick [N·m], as on our roadsim plant (the brush
/// plant's 0.17 leaves the rack μ's σ beyond the validity limit at 2 ms).
const DITHER: f64 = 0.095;

/// Drives `seconds` of `s` with the host handing over every `n`-th tick's sample and holding
/// it in between; returns the valid samples and the rack-segment ones. A held sample's torque
/// is one tick's, not the interval's mean the actuator moved on: beyond 1 tick it carries
/// the dither the mean averages away.
fn held_drive(d: &mut Drive, s: &Scenario, n: usize, seconds: f64) -> (usize, usize) {
    let p = Params::default();
    let (mut valid, mut rack) = (0usize, 0usize);
    for k in 0..(seconds / DT).round() as usize {
        let o = if k % n == 0 {
            let mut u = d.noisy(s.inputs(&p, 0.0));
            if n > 1 {
                u.motor_torque += DITHER * d.noise.sample(&mut d.rng);
            }
            d.e.step(&u, DT)
        } else {
            d.e.hold(DT)
        };
        valid += o.valid as usize;
        rack += (o.segment == Segment::Rack) as usize;
    }
    (valid, rack)
}

#[test]
fn at_a_held_host_step_the_rack_mu_waits_for_a_checked_table() {
    // A 2 ms host: the held-input design's force noise leaves the monitor too weak to flag
    // another car's table in time, so the rack μ needs a check first even with
    // rackTableCheck off. After 3 s straight (no evidence: the table's force there is below
    // its error) the rack turn is never valid; after 3 s of small-angle driving (the check) it
    // is, for as long as its σ passes the validity limit (274 of 2000 samples at 2 ms on this
    // seed). At 1 ms the turn needs no check.
    let large = Scenario::rack_turn(0.85);
    let mut counts = Vec::new();
    for (lead_in, seed) in [(turn(0.0), 10), (turn(SMALL), 11)] {
        let mut d = Drive::new(1.0, seed);
        held_drive(&mut d, &lead_in, 2, 3.0);
        assert!(
            d.e.observer().held_design(),
            "the held-input design is in use"
        );
        let (valid, rack) = held_drive(&mut d, &large, 2, 2.0);
        assert_eq!(rack, 2000);
        counts.push(valid);
    }
    assert_eq!(
        counts[0], 0,
        "unchecked table at 2 ms: {} valid samples",
        counts[0]
    );
    assert!(
        counts[1] > 100,
        "checked table at 2 ms: {} valid samples of 2000",
        counts[1]
    );
    let mut d = Drive::new(1.0, 12);
    let (valid, _) = held_drive(&mut d, &large, 1, 2.0);
    assert!(
        valid > 1000,
        "1 ms, unchecked: {valid} valid samples of 2000"
    );
}
