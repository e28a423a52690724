//! The vehicle-plausibility gate in the whole estimator: no `valid` from either path while
//! the car spins, and validity back once it drives steadily again.

use test_kit::rack::core_table;
use test_kit::scenario::Scenario;
use RoadAdhesionEstimator::estimator::{Estimator, Inputs, Outputs, Params, Segment};

const DT: f64 = 1.0e-3;

/// Model-consistent data: no tire-model error to bound (see core_estimator.rs).
fn params() -> Params {
    Params {
        tire_model_error: 0.0,
        ..Params::default()
    }
}

fn drive(e: &mut Estimator, seconds: f64, u: impl Fn(f64) -> Inputs) -> Vec<(f64, Outputs)> {
    (0..(seconds / DT).round() as usize)
        .map(|k| {
            let t = k as f64 * DT;
            (t, e.step(&u(t), DT))
        })
        .collect()
}

/// The spin of the independent plant on top of a turn's inputs: β growing from 49° to 57°
/// over the second, a_y 1.7 m/s² while v_x·r is 11 m/s². Steering, wheel speeds and the
/// actuator keep the turn's values: what the rack and the wheels report in a spin depends
/// on the car, and the gate must not need them. `with_beta = false`: a car without a
/// sideslip sensor (β input 0).
fn spin(mut u: Inputs, t: f64, with_beta: bool) -> Inputs {
    u.yaw_rate = 11.0 / u.vehicle_speed;
    u.lateral_acceleration = 1.7;
    u.sideslip_angle = if with_beta {
        (49.0 + 8.0 * t).to_radians()
    } else {
        0.0
    };
    u
}

/// In each segment (AUKF at 2.3°, rack at 5°): converged and valid on a steady turn, then a
/// 1 s spin. Required: not one valid sample in the spin with the β input; without it, none
/// after the rate check's low-pass has crossed its limit (τ ln(β̇/(β̇ − 0.25 rad/s)) with
/// τ = loadTransferFilterTime: 16 ms for this spin's β̇ of 0.93 rad/s at 10 m/s, 39 ms at
/// 20 m/s); and valid again within 1 s of steady driving after it (recoveryTime 0.2 s for
/// the gate, then the AUKF's yaw filter and its own 0.2 s of updates; 1 s is margin). A
/// plain validity rule keeps the rack path valid through the spin: the actuator still
/// holds the turn's force.
#[test]
fn no_valid_sample_in_a_spin_and_validity_returns_after_it() {
    let p = params();
    for (s, segment) in [
        (Scenario::cornering(0.6), Segment::Aukf),
        (Scenario::rack_turn(0.6), Segment::Rack),
    ] {
        let mut e = Estimator::new(p, core_table()).unwrap();
        let before = drive(&mut e, 2.0, |t| s.inputs(&p, t));
        let (_, last) = before.last().unwrap();
        assert!(
            last.valid && last.segment == segment,
            "{segment:?}: {last:?}"
        );
        for with_beta in [true, false] {
            let mut e = e.clone();
            let during = drive(&mut e, 1.0, |t| spin(s.inputs(&p, 2.0 + t), t, with_beta));
            let latency = if with_beta {
                0.0
            } else {
                let rate = (1.7 / s.speed - 11.0 / s.speed).abs();
                p.load_transfer_filter_time * (rate / (rate - 0.25)).ln()
            };
            let valid = during
                .iter()
                .filter(|(t, o)| o.valid && *t >= latency)
                .count();
            let after = drive(&mut e, 1.0, |t| s.inputs(&p, 3.0 + t));
            let back = after.iter().position(|(_, o)| o.valid);
            println!("{segment:?}, β input {with_beta}: {valid} valid in the spin, valid again after {back:?} ms");
            assert_eq!(valid, 0, "{segment:?}, β input {with_beta}");
            let (_, o) = after.last().unwrap();
            assert!(
                back.is_some() && o.valid && (o.mu - 0.6).abs() < 0.05,
                "{segment:?}, β input {with_beta}: {o:?}"
            );
        }
    }
}

/// The gate's state travels with the estimator's: a state saved mid-spin continues exactly.
#[test]
fn a_state_saved_in_a_spin_continues_exactly() {
    let p = params();
    let s = Scenario::rack_turn(0.6);
    let mut a = Estimator::new(p, core_table()).unwrap();
    drive(&mut a, 1.0, |t| s.inputs(&p, t));
    drive(&mut a, 0.1, |t| spin(s.inputs(&p, 1.0 + t), t, true));
    let mut blob = Vec::new();
    a.save_state(&mut blob);
    let mut b = Estimator::new(p, core_table()).unwrap();
    b.load_state(&blob).unwrap();
    let ta = drive(&mut a, 0.5, |t| s.inputs(&p, 1.1 + t));
    let tb = drive(&mut b, 0.5, |t| s.inputs(&p, 1.1 + t));
    assert_eq!(ta, tb);
    assert!(ta.iter().any(|(_, o)| o.valid), "recovers within 0.5 s");
}
