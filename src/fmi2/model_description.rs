//! `modelDescription.xml`, generated from the variable table with quick-xml.
//!
//! The GUID is the SHA-256 of the description written with an empty `guid`, so it
//! changes exactly when the interface does, and the binary computes the same value at
//! run time from the same table (checked in `fmi2Instantiate`).

use std::io;
use std::sync::OnceLock;

use quick_xml::events::{BytesDecl, Event};
use quick_xml::Writer;
use sha2::{Digest, Sha256};

use super::logger::LOG_CATEGORIES;
use super::variables::{base_units, variables, Causality, Initial, Start, VarType, Variability, DISPLAY_UNITS};

pub const MODEL_IDENTIFIER: &str = "RoadAdhesionEstimator";

/// `<DefaultExperiment>`: 10 s at a 10 ms communication step (ten internal ticks).
const DEFAULT_STOP_TIME: &str = "10";
const DEFAULT_STEP_SIZE: &str = "0.01";

/// The GUID this binary was built for (and checks at instantiate).
pub fn guid() -> &'static str {
    static GUID: OnceLock<String> = OnceLock::new();
    GUID.get_or_init(|| {
        let digest = Sha256::digest(render("").as_bytes());
        let h: String = digest[..16].iter().map(|b| format!("{b:02x}")).collect();
        format!("{{{}-{}-{}-{}-{}}}", &h[0..8], &h[8..12], &h[12..16], &h[16..20], &h[20..32])
    })
}

/// The complete `modelDescription.xml`.
pub fn model_description_xml() -> String {
    render(guid())
}

fn number(ty: VarType, v: f64) -> String {
    match ty {
        VarType::Integer => format!("{}", v as i64),
        VarType::Boolean => (if v != 0.0 { "true" } else { "false" }).to_string(),
        _ => format!("{v}"),
    }
}

fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
    }
}

fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

/// Units in order of first use; every one must decompose into SI base units.
fn used_units() -> Vec<&'static str> {
    let mut units: Vec<&'static str> = Vec::new();
    for v in variables() {
        if !v.unit.is_empty() && !units.contains(&v.unit) {
            units.push(v.unit);
        }
    }
    units
}

fn render(guid: &str) -> String {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    write_document(&mut w, guid).expect("writing XML into a Vec cannot fail");
    let mut xml = String::from_utf8(w.into_inner()).expect("quick-xml writes UTF-8");
    xml.push('\n');
    xml
}

fn write_document(w: &mut Writer<Vec<u8>>, guid: &str) -> io::Result<()> {
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    w.create_element("fmiModelDescription")
        .with_attributes([
            ("fmiVersion", "2.0"),
            ("modelName", MODEL_IDENTIFIER),
            ("guid", guid),
            ("description", env!("CARGO_PKG_DESCRIPTION")),
            ("version", env!("CARGO_PKG_VERSION")),
            ("generationTool", concat!("road_adhesion_estimator ", env!("CARGO_PKG_VERSION"), " (build-fmu)")),
            ("variableNamingConvention", "flat"),
            ("numberOfEventIndicators", "0"),
        ])
        .write_inner_content(|w| {
            write_cosimulation(w)?;
            write_units(w)?;
            write_log_categories(w)?;
            w.create_element("DefaultExperiment")
                .with_attributes([("startTime", "0"), ("stopTime", DEFAULT_STOP_TIME), ("stepSize", DEFAULT_STEP_SIZE)])
                .write_empty()?;
            write_variables(w)?;
            write_structure(w)
        })?;
    Ok(())
}

/// Capability flags, each true only where the implementation does it (checklist 9).
fn write_cosimulation(w: &mut Writer<Vec<u8>>) -> io::Result<()> {
    w.create_element("CoSimulation")
        .with_attributes([
            ("modelIdentifier", MODEL_IDENTIFIER),
            ("needsExecutionTool", "false"),
            ("canHandleVariableCommunicationStepSize", "true"),
            ("canInterpolateInputs", "false"),
            ("maxOutputDerivativeOrder", "0"),
            ("canRunAsynchronuously", "false"),
            ("canBeInstantiatedOnlyOncePerProcess", "false"),
            ("canNotUseMemoryManagementFunctions", "true"),
            ("canGetAndSetFMUstate", "true"),
            ("canSerializeFMUstate", "true"),
            ("providesDirectionalDerivative", "false"),
        ])
        .write_empty()?;
    Ok(())
}

fn write_units(w: &mut Writer<Vec<u8>>) -> io::Result<()> {
    w.create_element("UnitDefinitions").write_inner_content(|w| {
        for unit in used_units() {
            let base = base_units(unit)
                .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidData, format!("unit {unit} has no SI decomposition")))?;
            w.create_element("Unit").with_attribute(("name", unit)).write_inner_content(|w| {
                let exps = [("kg", base.kg), ("m", base.m), ("s", base.s), ("rad", base.rad)];
                let attrs: Vec<(&str, String)> =
                    exps.iter().filter(|(_, e)| *e != 0).map(|(n, e)| (*n, e.to_string())).collect();
                w.create_element("BaseUnit")
                    .with_attributes(attrs.iter().map(|(n, e)| (*n, e.as_str())))
                    .write_empty()?;
                for (name, _, factor) in DISPLAY_UNITS.iter().filter(|d| d.1 == unit) {
                    w.create_element("DisplayUnit")
                        .with_attributes([("name", *name), ("factor", format!("{factor}").as_str())])
                        .write_empty()?;
                }
                Ok(())
            })?;
        }
        Ok(())
    })?;
    Ok(())
}

fn write_log_categories(w: &mut Writer<Vec<u8>>) -> io::Result<()> {
    w.create_element("LogCategories").write_inner_content(|w| {
        for (name, description) in LOG_CATEGORIES {
            w.create_element("Category")
                .with_attributes([("name", *name), ("description", *description)])
                .write_empty()?;
        }
        Ok(())
    })?;
    Ok(())
}

fn write_variables(w: &mut Writer<Vec<u8>>) -> io::Result<()> {
    w.create_element("ModelVariables").write_inner_content(|w| {
        for (index, v) in variables().iter().enumerate() {
            w.write_event(Event::Comment(quick_xml::events::BytesText::new(&format!(" index {} ", index + 1))))?;
            let vr = v.vr.to_string();
            let mut attrs = vec![
                ("name", v.name.to_string()),
                ("valueReference", vr),
                ("description", v.description.to_string()),
                ("causality", causality(v.causality).to_string()),
                ("variability", variability(v.variability).to_string()),
            ];
            if let Some(initial) = v.initial {
                let s = match initial {
                    Initial::Exact => "exact",
                    Initial::Calculated => "calculated",
                };
                attrs.push(("initial", s.to_string()));
            }
            let mut type_attrs: Vec<(&str, String)> = Vec::new();
            if !v.unit.is_empty() {
                type_attrs.push(("unit", v.unit.to_string()));
            }
            if !v.display_unit.is_empty() {
                type_attrs.push(("displayUnit", v.display_unit.to_string()));
            }
            match &v.start {
                Some(Start::Number(x)) => type_attrs.push(("start", number(v.ty, *x))),
                Some(Start::Text(t)) => type_attrs.push(("start", t.to_string())),
                None => {}
            }
            if let Some(min) = v.min {
                type_attrs.push(("min", number(v.ty, min)));
            }
            if let Some(max) = v.max {
                type_attrs.push(("max", number(v.ty, max)));
            }
            w.create_element("ScalarVariable")
                .with_attributes(attrs.iter().map(|(n, s)| (*n, s.as_str())))
                .write_inner_content(|w| {
                    w.create_element(v.ty.xml_name())
                        .with_attributes(type_attrs.iter().map(|(n, s)| (*n, s.as_str())))
                        .write_empty()?;
                    Ok(())
                })?;
        }
        Ok(())
    })?;
    Ok(())
}

/// Outputs come from the last internal tick, so they have no direct feedthrough from
/// the inputs (`dependencies=""`); as initial unknowns they depend on all parameters.
fn write_structure(w: &mut Writer<Vec<u8>>) -> io::Result<()> {
    let outputs: Vec<String> = variables()
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| (i + 1).to_string())
        .collect();
    let initial_unknowns: Vec<String> = variables()
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            v.causality == Causality::Output && v.initial == Some(Initial::Calculated)
        })
        .map(|(i, _)| (i + 1).to_string())
        .collect();
    w.create_element("ModelStructure").write_inner_content(|w| {
        w.create_element("Outputs").write_inner_content(|w| {
            for index in &outputs {
                w.create_element("Unknown")
                    .with_attributes([("index", index.as_str()), ("dependencies", ""), ("dependenciesKind", "")])
                    .write_empty()?;
            }
            Ok(())
        })?;
        w.create_element("InitialUnknowns").write_inner_content(|w| {
            for index in &initial_unknowns {
                w.create_element("Unknown").with_attribute(("index", index.as_str())).write_empty()?;
            }
            Ok(())
        })?;
        Ok(())
    })?;
    Ok(())
}
