//! The FMI 2.0 CS lifecycle through the exported C functions: the state machine, every
//! illegal call order, argument checks, instantiate refusals, logging and reset.

mod fmi_support;

use std::ffi::CString;
use std::os::raw::c_char;

use fmi_support::*;
use RoadAdhesionEstimator::fmi2::api::*;
use RoadAdhesionEstimator::fmi2::types::*;

fn status_of(f: &Fmu, call: &str) -> fmi2Status {
    let c = f.c;
    let mut r = 0.0;
    let mut st = fmi2OK;
    let mut b = 0;
    unsafe {
        match call {
            "SetupExperiment" => fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
            "EnterInitializationMode" => fmi2EnterInitializationMode(c),
            "ExitInitializationMode" => fmi2ExitInitializationMode(c),
            "DoStep" => fmi2DoStep(c, 0.0, 0.001, fmi2True),
            "Terminate" => fmi2Terminate(c),
            "GetReal" => fmi2GetReal(c, &vr("mu"), 1, &mut r),
            "SetReal" => fmi2SetReal(c, &vr("vehicleSpeed"), 1, &10.0),
            "GetStatus" => fmi2GetStatus(c, fmi2DoStepStatus, &mut st),
            "GetBooleanStatus" => fmi2GetBooleanStatus(c, fmi2Terminated, &mut b),
            _ => unreachable!(),
        }
    }
}

const CALLS: &[&str] = &[
    "SetupExperiment",
    "EnterInitializationMode",
    "ExitInitializationMode",
    "DoStep",
    "Terminate",
    "GetReal",
    "SetReal",
    "GetStatus",
    "GetBooleanStatus",
];

/// Brings a fresh instance to a named state.
fn in_state(state: &str) -> Fmu {
    let f = new_fmu();
    unsafe {
        match state {
            "instantiated" => {}
            "initializationMode" => assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK),
            "stepComplete" => assert_eq!(f.init(), fmi2OK),
            "terminated" => {
                assert_eq!(f.init(), fmi2OK);
                assert_eq!(fmi2Terminate(f.c), fmi2OK);
            }
            _ => unreachable!(),
        }
    }
    f
}

/// FMI 2.0.x table 2 (Co-Simulation state machine), restricted to the calls above.
fn allowed(state: &str, call: &str) -> bool {
    match state {
        "instantiated" => matches!(
            call,
            "SetupExperiment" | "EnterInitializationMode" | "SetReal"
        ),
        "initializationMode" => matches!(call, "ExitInitializationMode" | "GetReal" | "SetReal"),
        "stepComplete" => matches!(
            call,
            "DoStep" | "Terminate" | "GetReal" | "SetReal" | "GetStatus" | "GetBooleanStatus"
        ),
        "terminated" => matches!(call, "GetReal" | "GetStatus" | "GetBooleanStatus"),
        _ => unreachable!(),
    }
}

#[test]
fn every_call_in_every_state_follows_the_state_machine() {
    for state in [
        "instantiated",
        "initializationMode",
        "stepComplete",
        "terminated",
    ] {
        for call in CALLS {
            let f = in_state(state);
            let s = status_of(&f, call);
            if allowed(state, call) {
                assert_eq!(s, fmi2OK, "{call} in {state}: {}", f.last_message());
            } else {
                assert_eq!(s, fmi2Error, "{call} in {state} must be refused");
                let m = f.last_message();
                assert!(
                    m.contains("not allowed in state"),
                    "{call} in {state} logged {m:?}"
                );
            }
        }
    }
}

#[test]
fn a_refused_call_leaves_the_instance_usable() {
    let f = new_fmu();
    assert_eq!(f.do_step(0.0, 0.001), fmi2Error);
    assert_eq!(f.init(), fmi2OK);
    assert_eq!(f.do_step(0.0, 0.001), fmi2OK);
}

#[test]
fn full_lifecycle_with_reset() {
    let f = Fmu::initialized();
    assert!(f.real("mu").is_finite());
    let (_, t) = run(&f, 0.0, 100, |_| 0.01);
    let mut last = 0.0;
    unsafe {
        assert_eq!(
            fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, &mut last),
            fmi2OK
        );
        // The host's time and the FMU's agree to round-off of 100 additions.
        assert!(
            (last - t).abs() < 1e-12,
            "last successful time {last} vs {t}"
        );
        let mut terminated = fmi2True;
        assert_eq!(
            fmi2GetBooleanStatus(f.c, fmi2Terminated, &mut terminated),
            fmi2OK
        );
        assert_eq!(terminated, fmi2False);
        let mut st = fmi2Error;
        assert_eq!(fmi2GetStatus(f.c, fmi2DoStepStatus, &mut st), fmi2OK);
        assert_eq!(st, fmi2OK);
        assert_eq!(fmi2GetStatus(f.c, fmi2PendingStatus, &mut st), fmi2Error);
        let mut i = 0;
        assert_eq!(
            fmi2GetIntegerStatus(f.c, fmi2DoStepStatus, &mut i),
            fmi2Error
        );
        let mut s: fmi2String = std::ptr::null();
        assert_eq!(
            fmi2GetStringStatus(f.c, fmi2PendingStatus, &mut s),
            fmi2Error
        );
        assert_eq!(fmi2Terminate(f.c), fmi2OK);
        assert!(
            f.real("mu").is_finite(),
            "outputs stay readable after terminate"
        );
        assert_eq!(f.set_real("vehicleSpeed", 3.0), fmi2Error);

        // Reset: back to instantiated, start values everywhere.
        assert_eq!(fmi2Reset(f.c), fmi2OK);
        assert_eq!(
            status_of(&f, "GetReal"),
            fmi2Error,
            "instantiated again: no Get before initialization"
        );
        assert_eq!(f.set_real("muInitial", 0.9), fmi2OK);
        assert_eq!(fmi2Reset(f.c), fmi2OK);
        assert_eq!(f.init(), fmi2OK);
        assert_eq!(f.real("vehicleSpeed"), 0.0);
        assert_eq!(f.real("muInitial"), 0.5);
        assert_eq!(f.string("rackTableFile"), "");
        assert_eq!(
            fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, &mut last),
            fmi2OK
        );
        assert_eq!(last, 0.0);
    }
}

#[test]
fn inquiry_functions() {
    unsafe {
        assert_eq!(
            std::ffi::CStr::from_ptr(fmi2GetTypesPlatform())
                .to_str()
                .unwrap(),
            "default"
        );
        assert_eq!(
            std::ffi::CStr::from_ptr(fmi2GetVersion()).to_str().unwrap(),
            "2.0"
        );
    }
}

#[test]
fn null_instance_is_an_error_not_a_crash() {
    let null = std::ptr::null_mut();
    let mut v = 0.0;
    unsafe {
        assert_eq!(fmi2DoStep(null, 0.0, 0.001, fmi2True), fmi2Error);
        assert_eq!(fmi2GetReal(null, &vr("mu"), 1, &mut v), fmi2Error);
        assert_eq!(fmi2EnterInitializationMode(null), fmi2Error);
        assert_eq!(
            fmi2SetDebugLogging(null, fmi2True, 0, std::ptr::null()),
            fmi2Error
        );
        assert_eq!(fmi2Reset(null), fmi2Error);
        fmi2FreeInstance(null);
    }
}

#[test]
fn null_and_zero_length_arrays() {
    let f = Fmu::initialized();
    let mut v = [0.0; 2];
    unsafe {
        // Zero-length arrays may arrive as NULL (hosts pass NULL for empty arrays).
        assert_eq!(
            fmi2GetReal(f.c, std::ptr::null(), 0, std::ptr::null_mut()),
            fmi2OK
        );
        assert_eq!(
            fmi2SetReal(f.c, std::ptr::null(), 0, std::ptr::null()),
            fmi2OK
        );
        assert_eq!(
            fmi2GetInteger(f.c, std::ptr::null(), 0, std::ptr::null_mut()),
            fmi2OK
        );
        assert_eq!(
            fmi2SetBoolean(f.c, std::ptr::null(), 0, std::ptr::null()),
            fmi2OK
        );
        assert_eq!(
            fmi2GetString(f.c, std::ptr::null(), 0, std::ptr::null_mut()),
            fmi2OK
        );
        // NULL with nvr > 0 is an error that names the argument.
        assert_eq!(
            fmi2GetReal(f.c, std::ptr::null(), 2, v.as_mut_ptr()),
            fmi2Error
        );
        assert!(
            f.last_message().contains("vr is NULL"),
            "{}",
            f.last_message()
        );
        let vrs = [vr("mu"), vr("muStd")];
        assert_eq!(
            fmi2GetReal(f.c, vrs.as_ptr(), 2, std::ptr::null_mut()),
            fmi2Error
        );
        assert!(f.last_message().contains("value is NULL"));
        assert_eq!(
            fmi2SetReal(f.c, vrs.as_ptr(), 2, std::ptr::null()),
            fmi2Error
        );
        let strings: [*const c_char; 1] = [std::ptr::null()];
        assert_eq!(
            fmi2SetString(f.c, &vr("rackTableFile"), 1, strings.as_ptr()),
            fmi2Error
        );
        // The valid two-element read works.
        assert_eq!(fmi2GetReal(f.c, vrs.as_ptr(), 2, v.as_mut_ptr()), fmi2OK);
        assert!(v.iter().all(|x| x.is_finite()));
    }
}

#[test]
fn unknown_value_references_and_type_mismatches_are_named() {
    let f = Fmu::initialized();
    let mut r = 0.0;
    let mut i = 0;
    unsafe {
        for bad in [13u32, 99, 114, 5000, u32::MAX] {
            assert_eq!(fmi2GetReal(f.c, &bad, 1, &mut r), fmi2Error);
            assert!(
                f.last_message()
                    .contains(&format!("unknown value reference {bad}")),
                "{}",
                f.last_message()
            );
            assert_eq!(fmi2SetReal(f.c, &bad, 1, &1.0), fmi2Error);
        }
        assert_eq!(fmi2GetReal(f.c, &vr("segment"), 1, &mut r), fmi2Error);
        assert!(
            f.last_message().contains("segment) is Integer, not Real"),
            "{}",
            f.last_message()
        );
        assert_eq!(fmi2GetInteger(f.c, &vr("mu"), 1, &mut i), fmi2Error);
    }
}

#[test]
fn setting_rules_for_outputs_ranges_and_tunability() {
    let f = new_fmu();
    assert_eq!(f.set_real("mu", 0.3), fmi2Error, "outputs cannot be set");
    assert!(f.last_message().contains("is an output"));
    // Out of [min, max] (vehicleMass in [100, 1e5]) and NaN parameters are refused.
    assert_eq!(f.set_real("vehicleMass", 50.0), fmi2Error);
    assert!(
        f.last_message()
            .contains("vehicleMass = 50 outside [100, 100000]"),
        "{}",
        f.last_message()
    );
    assert_eq!(f.set_real("vehicleMass", f64::NAN), fmi2Error);
    assert_eq!(f.set_integer("filterType", 2), fmi2Error);
    // A rejected multi-value set changes nothing (all or none).
    assert_eq!(
        f.set_reals(&["vehicleMass", "cgHeight"], &[1500.0, -1.0]),
        fmi2Error
    );
    assert_eq!(f.set_real("vehicleMass", 1500.0), fmi2OK);
    assert_eq!(f.set_integer("filterType", 0), fmi2OK);
    assert_eq!(f.init(), fmi2OK);
    assert_eq!(f.real("vehicleMass"), 1500.0);
    assert_eq!(f.integer("filterType"), 0);
    assert_eq!(
        f.real("cgHeight"),
        0.5,
        "cgHeight untouched by the refused set"
    );
    // After initialization: fixed parameters refused, tunables accepted.
    assert_eq!(f.set_real("vehicleMass", 1600.0), fmi2Error);
    assert!(
        f.last_message().contains("fixed parameter"),
        "{}",
        f.last_message()
    );
    assert_eq!(f.set_string("rackTableFile", "other.json"), fmi2Error);
    assert_eq!(f.set_real("angleHigh", 0.07), fmi2OK);
    assert_eq!(f.real("angleHigh"), 0.07);
    assert_eq!(f.set_boolean("smoothBlend", true), fmi2OK);
    assert!(f.boolean("smoothBlend"));
    // A tunable change that breaks a cross-parameter rule (angleLow <= angleHigh) is refused.
    assert_eq!(f.set_real("angleLow", 0.2), fmi2Error);
    assert_eq!(f.real("angleLow"), 0.04852);
    // Inputs accept any value, NaN included.
    assert_eq!(f.set_real("vehicleSpeed", f64::NAN), fmi2OK);
}

#[test]
fn a_bad_parameter_combination_fails_at_exit_initialization() {
    let f = new_fmu();
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(f.set_real("muMin", 0.9), fmi2OK);
        assert_eq!(f.set_real("muMax", 0.6), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2Error);
        assert!(f.last_message().contains("muMin"), "{}", f.last_message());
        // Still in initialization mode: the host can correct it.
        assert_eq!(f.set_real("muMax", 1.2), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
    }
}

#[test]
fn instantiate_refuses_wrong_guid_type_name_with_a_logged_reason() {
    let log = instantiate(Options {
        guid: Some("{00000000-0000-0000-0000-000000000000}"),
        ..Default::default()
    })
    .err()
    .unwrap();
    assert!(
        log.iter()
            .any(|l| l.status == fmi2Error && l.message.contains("GUID mismatch")),
        "{log:?}"
    );
    let log = instantiate(Options {
        guid: None,
        ..Default::default()
    })
    .err()
    .unwrap();
    assert!(log.iter().any(|l| l.message.contains("fmuGUID is NULL")));
    let log = instantiate(Options {
        fmu_type: fmi2ModelExchange,
        ..Default::default()
    })
    .err()
    .unwrap();
    assert!(log.iter().any(|l| l.message.contains("Co-Simulation only")));
    let log = instantiate(Options {
        name: "",
        ..Default::default()
    })
    .err()
    .unwrap();
    assert!(log.iter().any(|l| l.message.contains("instanceName")));
    let guid = CString::new(RoadAdhesionEstimator::fmi2::model_description::guid()).unwrap();
    let uri = CString::new(file_uri(&fixtures())).unwrap();
    let c = unsafe {
        fmi2Instantiate(
            c"x".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            uri.as_ptr(),
            std::ptr::null(),
            0,
            0,
        )
    };
    assert!(c.is_null(), "NULL callback functions are refused");
    // Errors are reported even with loggingOn = false.
    let log = instantiate(Options {
        guid: Some("{bad}"),
        logging_on: false,
        ..Default::default()
    })
    .err()
    .unwrap();
    assert!(
        log.iter().any(|l| l.category == "logStatusError"),
        "{log:?}"
    );
}

#[test]
fn missing_or_corrupt_table_makes_instantiate_return_null() {
    let empty = scratch_dir("no-table");
    let uri = file_uri(&empty);
    let log = instantiate(Options {
        resources: Some(&uri),
        ..Default::default()
    })
    .err()
    .unwrap();
    assert!(
        log.iter()
            .any(|l| l.message.contains("no rack_table.json found")),
        "{log:?}"
    );

    let corrupt = scratch_dir("corrupt-table");
    let good = std::fs::read_to_string(fixtures().join("rack_table.json")).unwrap();
    std::fs::write(corrupt.join("rack_table.json"), &good[..good.len() / 2]).unwrap();
    let uri = file_uri(&corrupt);
    let log = instantiate(Options {
        resources: Some(&uri),
        ..Default::default()
    })
    .err()
    .unwrap();
    assert!(
        log.iter()
            .any(|l| l.status == fmi2Error && l.message.contains("rack_table.json")),
        "{log:?}"
    );

    // Valid JSON, invalid table: the core's reason is passed on.
    let invalid = scratch_dir("invalid-table");
    std::fs::write(
        invalid.join("rack_table.json"),
        good.replace("\"version\": 2", "\"version\": 7")
            .replace("\"version\":2", "\"version\":7"),
    )
    .unwrap();
    let uri = file_uri(&invalid);
    let log = instantiate(Options {
        resources: Some(&uri),
        ..Default::default()
    })
    .err()
    .unwrap();
    assert!(log.iter().any(|l| l.message.contains("version")), "{log:?}");

    // Over the size limit: refused before parsing.
    let big = scratch_dir("big-table");
    let file = std::fs::File::create(big.join("rack_table.json")).unwrap();
    file.set_len(RoadAdhesionEstimator::fmi2::resources::MAX_TABLE_BYTES + 1)
        .unwrap();
    let uri = file_uri(&big);
    let log = instantiate(Options {
        resources: Some(&uri),
        ..Default::default()
    })
    .err()
    .unwrap();
    assert!(log.iter().any(|l| l.message.contains("exceeds")), "{log:?}");
}

#[test]
fn resource_location_forms() {
    // A directory with a space and a percent sign, to exercise percent-decoding.
    let dir = scratch_dir("odd name 100%");
    std::fs::copy(
        fixtures().join("rack_table.json"),
        dir.join("rack_table.json"),
    )
    .unwrap();
    let path = dir.display().to_string();
    let encoded = path.replace('%', "%25").replace(' ', "%20");
    for uri in [
        format!("file:{encoded}"),
        format!("file://{encoded}"),
        format!("file://localhost{encoded}"),
        format!("file://{encoded}/"),
        path.clone(),
    ] {
        let f = instantiate(Options {
            resources: Some(&uri),
            ..Default::default()
        });
        assert!(f.is_ok(), "{uri}: {:?}", f.err());
    }
    // Unusable locations fall back to the folder beside the library; for the test
    // binary there is none, so instantiate fails, but it says it tried.
    let log = instantiate(Options {
        resources: Some("http://example.com/resources"),
        ..Default::default()
    })
    .err()
    .unwrap();
    assert!(
        log.iter()
            .any(|l| l.status == fmi2Warning && l.message.contains("not a file: URI")),
        "{log:?}"
    );
    let log = instantiate(Options {
        resources: Some("file://otherhost/x"),
        ..Default::default()
    })
    .err()
    .unwrap();
    assert!(
        log.iter().any(|l| l.message.contains("remote host")),
        "{log:?}"
    );
}

#[test]
fn a_table_whose_mu_curves_are_more_than_0_1_apart_is_warned_about_at_initialization() {
    // The fixture's curves are 0.2 apart; between such curves the rack μ erred by up to 15 %
    // within a muStd of 2 %.
    let f = new_fmu();
    assert_eq!(f.init(), fmi2OK);
    let warned = |f: &Fmu| {
        f.messages()
            .iter()
            .any(|l| l.category == "logStatusWarning" && l.message.contains("curves are up to"))
    };
    assert!(warned(&f), "{:?}", f.messages());
    // The shipped table's are 0.1 apart.
    let shipped = file_uri(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources"));
    let f = instantiate(Options {
        resources: Some(&shipped),
        ..Default::default()
    })
    .unwrap_or_else(|log| panic!("{log:?}"));
    assert_eq!(f.init(), fmi2OK);
    assert!(!warned(&f), "{:?}", f.messages());
}

#[test]
fn rack_table_file_is_applied_at_exit_initialization() {
    // Relative to the resources folder.
    let f = new_fmu();
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(f.set_string("rackTableFile", "rack_table.json"), fmi2OK);
        assert_eq!(f.string("rackTableFile"), "rack_table.json");
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
    }
    // As a file: URI.
    let f = new_fmu();
    let uri = file_uri(&fixtures().join("rack_table.json"));
    unsafe {
        assert_eq!(f.set_string("rackTableFile", &uri), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
    }
    // Missing: fmi2Error at exit, with the path in the message, and still in init mode.
    let f = new_fmu();
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(
            f.set_string("rackTableFile", "/nonexistent/table.json"),
            fmi2OK
        );
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2Error);
        assert!(
            f.last_message().contains("/nonexistent/table.json"),
            "{}",
            f.last_message()
        );
        assert_eq!(f.set_string("rackTableFile", ""), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
    }
}

#[test]
fn debug_logging_categories_and_escaping() {
    let f = instantiate(Options {
        logging_on: false,
        ..Default::default()
    })
    .unwrap();
    assert!(
        f.messages().is_empty(),
        "loggingOn = false: no event messages"
    );
    let cat = |s: &str| CString::new(s).unwrap();
    unsafe {
        let events = cat("logEvents");
        let p = [events.as_ptr()];
        assert_eq!(fmi2SetDebugLogging(f.c, fmi2True, 1, p.as_ptr()), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        let m = f.messages();
        assert!(
            m.iter().any(|l| l.category == "logEvents"
                && l.status == fmi2OK
                && l.instance == "estimator"),
            "{m:?}"
        );

        // Unknown category: error, nothing changed.
        let bogus = cat("logBogus");
        let p = [bogus.as_ptr()];
        assert_eq!(
            fmi2SetDebugLogging(f.c, fmi2False, 1, p.as_ptr()),
            fmi2Error
        );
        assert!(f
            .last_message()
            .contains("unknown log category \"logBogus\""));

        // nCategories = 0 switches every category, errors included.
        assert_eq!(
            fmi2SetDebugLogging(f.c, fmi2False, 0, std::ptr::null()),
            fmi2OK
        );
        f.clear_log();
        assert_eq!(f.do_step(0.0, 0.001), fmi2Error);
        assert!(f.messages().is_empty());
        assert_eq!(
            fmi2SetDebugLogging(f.c, fmi2True, 0, std::ptr::null()),
            fmi2OK
        );
        assert_eq!(f.do_step(0.0, 0.001), fmi2Error);
        assert_eq!(f.messages().last().unwrap().category, "logStatusError");

        // A message with '%' (here from a file name) is escaped for printf.
        assert_eq!(f.set_string("rackTableFile", "/no/100%_table.json"), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2Error);
        assert!(
            f.last_message().contains("100%%_table.json"),
            "{}",
            f.last_message()
        );
    }
}

#[test]
fn unsupported_functions_log_and_refuse() {
    let f = Fmu::initialized();
    let mut x = [0.0; 1];
    let mut b = 0;
    unsafe {
        assert_eq!(
            fmi2GetDirectionalDerivative(
                f.c,
                std::ptr::null(),
                0,
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null_mut()
            ),
            fmi2Error
        );
        assert_eq!(
            fmi2SetRealInputDerivatives(
                f.c,
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null()
            ),
            fmi2Error
        );
        assert_eq!(
            fmi2GetRealOutputDerivatives(
                f.c,
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null_mut()
            ),
            fmi2Error
        );
        assert_eq!(fmi2CancelStep(f.c), fmi2Error);
        assert_eq!(fmi2EnterEventMode(f.c), fmi2Error);
        assert_eq!(fmi2NewDiscreteStates(f.c, std::ptr::null_mut()), fmi2Error);
        assert_eq!(fmi2EnterContinuousTimeMode(f.c), fmi2Error);
        assert_eq!(
            fmi2CompletedIntegratorStep(f.c, fmi2True, &mut b, &mut b),
            fmi2Error
        );
        assert_eq!(fmi2SetTime(f.c, 0.0), fmi2Error);
        assert_eq!(fmi2SetContinuousStates(f.c, x.as_ptr(), 1), fmi2Error);
        assert_eq!(fmi2GetDerivatives(f.c, x.as_mut_ptr(), 1), fmi2Error);
        assert_eq!(fmi2GetEventIndicators(f.c, x.as_mut_ptr(), 1), fmi2Error);
        assert_eq!(fmi2GetContinuousStates(f.c, x.as_mut_ptr(), 1), fmi2Error);
        assert_eq!(
            fmi2GetNominalsOfContinuousStates(f.c, x.as_mut_ptr(), 1),
            fmi2Error
        );
        assert!(f.last_message().contains("Co-Simulation only"));
    }
    // And the instance is still fine.
    assert_eq!(f.do_step(0.0, 0.001), fmi2OK);
}
