//! One source of truth: the committed model description and documentation match the
//! variable table, the description follows the rules hosts enforce, and the library
//! exports the FMI functions only.

use std::path::{Path, PathBuf};
use std::process::Command;

use RoadAdhesionEstimator::estimator::PARAMS;
use RoadAdhesionEstimator::fmi2::interface_doc;
use RoadAdhesionEstimator::fmi2::model_description::{guid, model_description_xml};
use RoadAdhesionEstimator::fmi2::variables::{
    base_units, variables, Causality, Initial, VarType, Variability,
};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

const REGENERATE: &str =
    "run `cargo run -p build-fmu -- --sync-only` (or `make fmu`) and commit the result";

/// The first line where `committed` and `generated` differ, for the failure message.
fn first_difference(committed: &str, generated: &str) -> String {
    let line = committed
        .lines()
        .zip(generated.lines())
        .position(|(a, b)| a != b);
    let line = line.unwrap_or(committed.lines().count().min(generated.lines().count()));
    format!(
        "line {}: committed {:?}, generated {:?}",
        line + 1,
        committed.lines().nth(line).unwrap_or("<end>"),
        generated.lines().nth(line).unwrap_or("<end>")
    )
}

#[test]
fn committed_model_description_is_the_generated_one() {
    let committed = std::fs::read_to_string(root().join("modelDescription/modelDescription.xml"))
        .unwrap_or_default();
    let generated = model_description_xml();
    assert!(
        committed == generated,
        "modelDescription/modelDescription.xml is stale ({}): {REGENERATE}",
        first_difference(&committed, &generated)
    );
}

#[test]
fn docs_interface_tables_are_the_generated_ones() {
    let doc = std::fs::read_to_string(root().join("docs/fmi.md")).unwrap();
    let spliced = interface_doc::splice(&doc).expect("docs/fmi.md has the generated-table markers");
    assert!(
        spliced == doc,
        "docs/fmi.md interface tables are stale ({}): {REGENERATE}",
        first_difference(&doc, &spliced)
    );
}

#[test]
fn readme_carries_no_generated_tables() {
    // docs/fmi.md is the tables' one home; `make fmu` must leave the tracked README alone.
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    assert!(
        !readme.contains(interface_doc::BEGIN_MARKER) && !readme.contains("| `muInitial` |"),
        "README.md holds generated interface rows; link docs/fmi.md instead"
    );
}

#[test]
fn guid_is_a_hash_of_the_description() {
    let xml = model_description_xml();
    assert!(xml.contains(&format!("guid=\"{}\"", guid())));
    // 128 bits of SHA-256 in registry format: {8-4-4-4-12} hex digits.
    let g = guid();
    assert_eq!(g.len(), 38);
    assert!(g.starts_with('{') && g.ends_with('}'));
}

#[test]
fn variable_table_follows_the_host_rules() {
    let vars = variables();
    let mut names: Vec<&str> = vars.iter().map(|v| v.name).collect();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), vars.len(), "names are unique");
    let mut vrs: Vec<u32> = vars.iter().map(|v| v.vr).collect();
    vrs.sort();
    vrs.dedup();
    assert_eq!(vrs.len(), vars.len(), "value references are unique");
    for v in vars {
        assert!(!v.name.contains('.'), "{}: flat names only", v.name);
        match v.causality {
            // Checklist 2: inputs carry a start and no initial.
            Causality::Input => assert!(v.initial.is_none() && v.start.is_some(), "{}", v.name),
            Causality::Output => assert!(
                v.initial == Some(Initial::Calculated) && v.start.is_none(),
                "{}",
                v.name
            ),
            Causality::Parameter => {
                assert!(
                    v.initial == Some(Initial::Exact) && v.start.is_some(),
                    "{}",
                    v.name
                );
                assert!(
                    matches!(v.variability, Variability::Fixed | Variability::Tunable),
                    "{}",
                    v.name
                );
            }
        }
        // Checklist 4: only Real variables are continuous.
        if v.variability == Variability::Continuous {
            assert_eq!(v.ty, VarType::Real, "{}", v.name);
        }
        // Checklist 6: every unit decomposes into SI base units.
        if !v.unit.is_empty() {
            assert!(
                base_units(v.unit).is_some(),
                "{}: unit {} undeclared",
                v.name,
                v.unit
            );
        }
    }
    // Every core parameter plus the files rackTableFile and tireFile, and the I/O names exactly.
    assert_eq!(
        vars.iter()
            .filter(|v| v.causality == Causality::Parameter)
            .count(),
        PARAMS.len() + 2
    );
    let io: Vec<&str> = vars
        .iter()
        .filter(|v| v.causality != Causality::Parameter)
        .map(|v| v.name)
        .collect();
    assert_eq!(
        io,
        [
            "frontWheelAngle",
            "vehicleSpeed",
            "longitudinalAcceleration",
            "lateralAcceleration",
            "yawRate",
            "sideslipAngle",
            "wheelSpeedFL",
            "wheelSpeedFR",
            "wheelSpeedRL",
            "wheelSpeedRR",
            "motorAngle",
            "rackPosition",
            "motorTorque",
            "mu",
            "muAukf",
            "muFL",
            "muFR",
            "muRL",
            "muRR",
            "muRack",
            "muStd",
            "rackForce",
            "segment",
            "valid",
            "tableMismatch",
            "tableMismatchStat",
            "muLowerBound"
        ]
    );
}

#[test]
fn model_structure_lists_every_output_once() {
    let xml = model_description_xml();
    let outputs = xml
        .split("<Outputs>")
        .nth(1)
        .unwrap()
        .split("</Outputs>")
        .next()
        .unwrap();
    let initial = xml
        .split("<InitialUnknowns>")
        .nth(1)
        .unwrap()
        .split("</InitialUnknowns>")
        .next()
        .unwrap();
    let n_out = variables()
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .count();
    assert_eq!(outputs.matches("<Unknown ").count(), n_out);
    assert_eq!(
        initial.matches("<Unknown ").count(),
        n_out,
        "outputs are calculated, so all are initial unknowns"
    );
    for (i, v) in variables().iter().enumerate() {
        if v.causality == Causality::Output {
            assert!(
                outputs.contains(&format!("index=\"{}\"", i + 1)),
                "{} missing from <Outputs>",
                v.name
            );
        }
    }
}

/// The cdylib cargo built next to this test binary (target/<profile>/).
fn cdylib() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent()
        .unwrap()
        .parent()
        .unwrap()
        .join("libRoadAdhesionEstimator.so")
}

#[test]
fn the_library_exports_the_fmi_functions_only() {
    let lib = cdylib();
    assert!(lib.is_file(), "{} not built", lib.display());
    let out = Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(&lib)
        .output()
        .expect("nm (binutils) is installed");
    assert!(out.status.success());
    let symbols: Vec<String> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().nth(2).map(str::to_string))
        .collect();
    let foreign: Vec<&String> = symbols.iter().filter(|s| !s.starts_with("fmi2")).collect();
    assert!(foreign.is_empty(), "non-FMI exports: {foreign:?}");
    // The 25 common and 9 Co-Simulation functions FMI 2.0 requires, and the 10 Model Exchange refusals.
    for required in [
        "fmi2GetTypesPlatform",
        "fmi2GetVersion",
        "fmi2SetDebugLogging",
        "fmi2Instantiate",
        "fmi2FreeInstance",
        "fmi2SetupExperiment",
        "fmi2EnterInitializationMode",
        "fmi2ExitInitializationMode",
        "fmi2Terminate",
        "fmi2Reset",
        "fmi2GetReal",
        "fmi2GetInteger",
        "fmi2GetBoolean",
        "fmi2GetString",
        "fmi2SetReal",
        "fmi2SetInteger",
        "fmi2SetBoolean",
        "fmi2SetString",
        "fmi2GetFMUstate",
        "fmi2SetFMUstate",
        "fmi2FreeFMUstate",
        "fmi2SerializedFMUstateSize",
        "fmi2SerializeFMUstate",
        "fmi2DeSerializeFMUstate",
        "fmi2GetDirectionalDerivative",
        "fmi2SetRealInputDerivatives",
        "fmi2GetRealOutputDerivatives",
        "fmi2DoStep",
        "fmi2CancelStep",
        "fmi2GetStatus",
        "fmi2GetRealStatus",
        "fmi2GetIntegerStatus",
        "fmi2GetBooleanStatus",
        "fmi2GetStringStatus",
    ] {
        assert!(
            symbols.iter().any(|s| s == required),
            "{required} not exported"
        );
    }
    assert_eq!(symbols.len(), 34 + 10, "{symbols:?}");
}
