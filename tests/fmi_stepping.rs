//! Sub-stepping, communication-step independence, time checks, bad inputs, FMU state
//! round trips and instance independence across threads.

mod fmi_support;

use fmi_support::*;
use RoadAdhesionEstimator::fmi2::api::*;
use RoadAdhesionEstimator::fmi2::types::*;

/// Simulated time of the manoeuvre: 2 s covers two full sweeps through all segments.
const DURATION: f64 = 2.0;

/// Runs the manoeuvre to `DURATION` with communication step `h` and returns the
/// outputs at every multiple of 50 ms (the common grid of all step sizes tested).
fn outputs_on_50ms_grid(h: f64) -> Vec<Vec<f64>> {
    let f = Fmu::initialized();
    let per_50ms = (0.05 / h).round() as usize;
    let steps = (DURATION / h).round() as usize;
    let (trace, _) = run_sampled(&f, 0.0, steps, |_| h, true);
    trace
        .into_iter()
        .skip(per_50ms - 1)
        .step_by(per_50ms)
        .collect()
}

#[test]
fn communication_steps_from_0_1_to_50_ms_give_the_same_estimate() {
    let reference = outputs_on_50ms_grid(0.001);
    assert_eq!(reference.len(), 40);
    // The estimate must move, or the comparison says nothing.
    assert!(
        reference
            .iter()
            .any(|o| (o[0] - reference[0][0]).abs() > 1e-6),
        "mu never moved"
    );
    for h in [0.0001, 0.0005, 0.002, 0.005, 0.01, 0.025, 0.05] {
        let other = outputs_on_50ms_grid(h);
        // Tolerance 0: the host sets a sample every 50 ms and holds it, so every step size
        // processes the same samples at the same ticks: bit-identical.
        assert_eq!(other, reference, "communication step {h} s");
    }
}

#[test]
fn variable_communication_steps_give_the_same_estimate_as_fixed_ones() {
    // One constant sample, set once and held by the host: any step pattern runs the same
    // ticks on it (it is processed again every MAX_INTERVAL of holding).
    let inputs = cornering(20.0, 0.07);
    let step_through = |steps: &[f64]| {
        let f = Fmu::initialized();
        assert_eq!(f.set_reals(&input_names(), &inputs), fmi2OK);
        let mut t = 0.0;
        for &h in steps {
            assert_eq!(f.do_step(t, h), fmi2OK);
            t += h;
        }
        f.outputs()
    };
    let fixed = step_through(&[0.001; 1000]);
    // 0.1 ms .. 50 ms in an irregular pattern summing to 1 s.
    let pattern = [0.0001, 0.0499, 0.0003, 0.0127, 0.05, 0.0370];
    let mut steps = Vec::new();
    let mut total = 0.0;
    'fill: loop {
        for &h in &pattern {
            if total + h > 1.0 - 1e-12 {
                break 'fill;
            }
            steps.push(h);
            total += h;
        }
    }
    steps.push(1.0 - total);
    let variable = step_through(&steps);
    // Same 1000 ticks with the same inputs: bit-identical.
    assert_eq!(variable, fixed);
}

#[test]
fn ticks_fall_in_the_half_open_step_interval() {
    // Steps of 0.4 ms: ticks at 1, 2, 3 ms fall into the steps ending at 1.2, 2.0, 3.2 ms.
    let f = Fmu::initialized();
    let g = Fmu::initialized();
    let inputs = cornering(20.0, 0.07);
    assert_eq!(f.set_reals(&input_names(), &inputs), fmi2OK);
    assert_eq!(g.set_reals(&input_names(), &inputs), fmi2OK);
    assert_eq!(g.do_step(0.0, 0.001), fmi2OK);
    let one_tick = g.outputs();
    assert_eq!(f.do_step(0.0, 0.0004), fmi2OK);
    assert_eq!(f.do_step(0.0004, 0.0004), fmi2OK);
    assert_ne!(f.outputs(), one_tick, "no tick before 1 ms");
    assert_eq!(f.do_step(0.0008, 0.0004), fmi2OK);
    assert_eq!(f.outputs(), one_tick, "the 1 ms tick ran in (0.8, 1.2] ms");
}

#[test]
fn step_size_and_time_checks() {
    let f = Fmu::initialized();
    for h in [0.0, -0.001, f64::NAN, f64::INFINITY] {
        assert_eq!(f.do_step(0.0, h), fmi2Error, "h = {h}");
        assert!(
            f.last_message().contains("must be finite and > 0"),
            "{}",
            f.last_message()
        );
    }
    assert_eq!(f.do_step(f64::NAN, 0.001), fmi2Error);
    assert_eq!(f.do_step(0.0, 0.01), fmi2OK);
    // Jitter below half a tick: accepted with a warning.
    f.clear_log();
    assert_eq!(f.do_step(0.01 + 2e-7, 0.01), fmi2Warning);
    let m = f.messages();
    assert!(
        m.iter()
            .any(|l| l.category == "logStatusWarning"
                && l.message.contains("differs from the FMU time")),
        "{m:?}"
    );
    let mut st = fmi2OK;
    unsafe { assert_eq!(fmi2GetStatus(f.c, fmi2DoStepStatus, &mut st), fmi2OK) };
    assert_eq!(st, fmi2Warning);
    // Round-off (1e-15 s) is silent.
    assert_eq!(f.do_step(0.02 + 2e-7 + 1e-15, 0.01), fmi2OK);
    // A gap of several ticks is refused.
    assert_eq!(f.do_step(0.5, 0.01), fmi2Error);
    assert!(f.last_message().contains("does not continue"));
}

#[test]
fn a_start_time_other_than_zero_shifts_the_tick_grid() {
    let f = new_fmu();
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(f.c, fmi2False, 0.0, 100.0, fmi2True, 101.0),
            fmi2OK
        );
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
    }
    let g = Fmu::initialized();
    let inputs = cornering(20.0, 0.07);
    for (fmu, t0) in [(&f, 100.0), (&g, 0.0)] {
        assert_eq!(fmu.set_reals(&input_names(), &inputs), fmi2OK);
        assert_eq!(fmu.do_step(t0, 0.05), fmi2OK);
    }
    // Both ran 50 ticks with the same inputs.
    assert_eq!(f.outputs(), g.outputs());
}

#[test]
fn non_finite_and_absurd_inputs_never_reach_an_output() {
    let f = Fmu::initialized();
    run(&f, 0.0, 50, |_| 0.01);
    let t = 0.5;
    let held_mu = f.real("mu");
    for (k, bad) in [f64::NAN, f64::INFINITY, -f64::INFINITY, 1e300]
        .into_iter()
        .enumerate()
    {
        let names = input_names();
        for (i, name) in names.iter().enumerate() {
            let mut inputs = manoeuvre(t);
            inputs[i] = bad;
            assert_eq!(f.set_reals(&names, &inputs), fmi2OK);
            let start = t + (k * names.len() + i) as f64 * 0.01;
            assert_eq!(f.do_step(start, 0.01), fmi2OK);
            let out = f.outputs();
            assert!(
                out.iter().all(|x| x.is_finite()),
                "{name} = {bad}: outputs {out:?}"
            );
            assert!(
                !f.boolean("valid"),
                "{name} = {bad}: a garbage input must make the estimate invalid"
            );
            assert_eq!(
                f.real("mu"),
                held_mu,
                "{name} = {bad}: mu is held at its last value"
            );
        }
    }
}

#[test]
fn state_round_trip_continues_bit_for_bit_in_a_fresh_instance() {
    let a = Fmu::initialized();
    assert_eq!(
        a.set_real("processNoiseMu", 2e-6),
        fmi2OK,
        "a non-default tunable travels in the state"
    );
    let (_, t) = run(&a, 0.0, 50, |_| 0.01);
    let bytes = a.serialize();
    let (expected, _) = run(&a, t, 50, |_| 0.01);

    // A fresh instance, never initialized: the state carries the state machine too.
    let b = new_fmu();
    assert_eq!(b.restore(&bytes), fmi2OK, "{}", b.last_message());
    assert_eq!(b.real("processNoiseMu"), 2e-6);
    let (continued, _) = run(&b, t, 50, |_| 0.01);
    assert_eq!(continued, expected);

    // Rolling back the same instance works too (fmi2Get/SetFMUstate without serializing).
    unsafe {
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(b.c, &mut state), fmi2OK);
        let (first, t2) = run(&b, t + 0.5, 20, |_| 0.01);
        assert_eq!(fmi2SetFMUstate(b.c, state), fmi2OK);
        let (again, t3) = run(&b, t + 0.5, 20, |_| 0.01);
        assert_eq!(again, first);
        assert_eq!(t2, t3);
        // Reusing an existing state object overwrites it in place.
        let before = state;
        assert_eq!(fmi2GetFMUstate(b.c, &mut state), fmi2OK);
        assert_eq!(state, before);
        assert_eq!(fmi2FreeFMUstate(b.c, &mut state), fmi2OK);
        assert!(state.is_null());
        assert_eq!(
            fmi2FreeFMUstate(b.c, &mut state),
            fmi2OK,
            "freeing NULL is a no-op"
        );
    }
}

#[test]
fn serialized_state_is_checked_before_use() {
    let a = Fmu::initialized();
    run(&a, 0.0, 10, |_| 0.01);
    let bytes = a.serialize();
    let b = Fmu::initialized();
    let before = b.outputs();

    let truncated = &bytes[..bytes.len() - 1];
    assert_eq!(b.restore(truncated), fmi2Error);
    assert!(
        b.last_message().contains("truncated"),
        "{}",
        b.last_message()
    );

    let mut flipped = bytes.clone();
    let mid = flipped.len() / 2;
    flipped[mid] ^= 0x10;
    assert_eq!(b.restore(&flipped), fmi2Error);
    assert!(
        b.last_message().contains("checksum"),
        "{}",
        b.last_message()
    );

    let mut other_version = bytes.clone();
    other_version[8..12].copy_from_slice(&0u32.to_le_bytes());
    assert_eq!(b.restore(&other_version), fmi2Error);
    assert!(
        b.last_message().contains("format version 0"),
        "{}",
        b.last_message()
    );

    assert_eq!(b.restore(b"not a state"), fmi2Error);
    assert_eq!(b.outputs(), before, "a refused restore changes nothing");

    unsafe {
        let mut size = 0;
        assert_eq!(
            fmi2SerializedFMUstateSize(b.c, std::ptr::null_mut(), &mut size),
            fmi2Error
        );
        assert_eq!(fmi2SetFMUstate(b.c, std::ptr::null_mut()), fmi2Error);
        assert_eq!(fmi2GetFMUstate(b.c, std::ptr::null_mut()), fmi2Error);
        // A buffer smaller than the state is refused.
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(b.c, &mut state), fmi2OK);
        let mut small = vec![0 as fmi2Byte; 8];
        assert_eq!(
            fmi2SerializeFMUstate(b.c, state, small.as_mut_ptr(), small.len()),
            fmi2Error
        );
        fmi2FreeFMUstate(b.c, &mut state);
    }
}

#[test]
fn a_state_saved_with_a_user_table_is_refused_when_the_table_changed() {
    let dir = scratch_dir("user-table");
    let table = dir.join("my_table.json");
    std::fs::copy(fixtures().join("rack_table.json"), &table).unwrap();
    let a = new_fmu();
    assert_eq!(
        a.set_string("rackTableFile", &table.display().to_string()),
        fmi2OK
    );
    assert_eq!(a.init(), fmi2OK);
    run(&a, 0.0, 10, |_| 0.01);
    let bytes = a.serialize();
    let b = new_fmu();
    assert_eq!(b.restore(&bytes), fmi2OK, "{}", b.last_message());
    assert_eq!(b.string("rackTableFile"), table.display().to_string());
    let text = std::fs::read_to_string(&table).unwrap();
    std::fs::write(&table, text.replace("SYNTHETIC", "EDITED")).unwrap();
    let c = new_fmu();
    assert_eq!(c.restore(&bytes), fmi2Error);
    assert!(
        c.last_message()
            .contains("differs from the one the state was saved with"),
        "{}",
        c.last_message()
    );
}

#[test]
fn two_instances_on_two_threads_equal_one_after_the_other() {
    // Different parameters per instance, so shared state would show.
    let scenario = |filter_type: i32| {
        let f = new_fmu();
        assert_eq!(f.set_integer("filterType", filter_type), fmi2OK);
        assert_eq!(f.init(), fmi2OK);
        run(&f, 0.0, 200, |_| 0.005).0
    };
    let sequential = (scenario(0), scenario(1));
    assert_ne!(
        sequential.0, sequential.1,
        "the two scenarios must differ for the test to mean anything"
    );
    let ukf = std::thread::spawn(move || scenario(0));
    let aukf = std::thread::spawn(move || scenario(1));
    let parallel = (ukf.join().unwrap(), aukf.join().unwrap());
    assert_eq!(parallel, sequential);
}

#[test]
fn internal_step_size_sets_the_tick_rate() {
    let at_rate = |ts: f64, h: f64| {
        let f = new_fmu();
        assert_eq!(f.set_real("internalStepSize", ts), fmi2OK);
        assert_eq!(f.init(), fmi2OK);
        run_sampled(&f, 0.0, (0.5 / h).round() as usize, |_| h, true)
            .0
            .pop()
            .unwrap()
    };
    let half_ms = at_rate(0.0005, 0.0005);
    // Same rate, other communication step, the same held 50 ms samples: bit-identical.
    assert_eq!(at_rate(0.0005, 0.01), half_ms);
    // The parameter is live: another rate gives another trajectory.
    assert_ne!(at_rate(0.001, 0.01), half_ms);
}

#[test]
fn a_tunable_change_takes_effect_at_the_next_tick() {
    let f = Fmu::initialized();
    let inputs = cornering(20.0, 0.05); // between angleLow (2.78 deg) and angleHigh (3.2 deg)
    assert_eq!(f.set_reals(&input_names(), &inputs), fmi2OK);
    assert_eq!(f.do_step(0.0, 0.01), fmi2OK);
    assert_eq!(
        f.integer("segment"),
        1,
        "blend between the default thresholds"
    );
    assert_eq!(
        f.set_reals(&["angleLow", "angleHigh"], &[0.01, 0.02]),
        fmi2OK
    );
    assert_eq!(f.do_step(0.01, 0.01), fmi2OK);
    assert_eq!(
        f.integer("segment"),
        2,
        "0.05 rad is above the new angleHigh"
    );
}
