//! `modelDescription.xml`, generated from the variable table with quick-xml.
//!
//! The GUID is the SHA-256 of the description written with an empty `guid`, so it
//! changes exactly when the interface does, and the binary computes the same value at
//! run time from the same table (checked in `fmi2Instantiate`).

use std::io;
use std::sync::OnceLock;

use quick_xml::events::{BytesDecl, BytesText, Event};
use quick_xml::Writer;
use sha2::{Digest, Sha256};

use super::logger::LOG_CATEGORIES;
use super::variables::{
    base_units, variables, Causality, Initial, Start, VarType, Variability, DISPLAY_UNITS,
};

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
        format!(
            "{{{}-{}-{}-{}-{}}}",
            &h[0..8],
            &h[8..12],
            &h[12..16],
            &h[16..20],
            &h[20..32]
        )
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

type Xml = Writer<Vec<u8>>;
type Attrs<'a> = [(&'a str, String)];

fn attrs<'a>(pairs: &[(&'a str, &str)]) -> Vec<(&'a str, String)> {
    pairs.iter().map(|(n, v)| (*n, v.to_string())).collect()
}

/// `<name a="..."/>`
fn empty(w: &mut Xml, name: &str, attrs: &Attrs) -> io::Result<()> {
    w.create_element(name)
        .with_attributes(attrs.iter().map(|(n, v)| (*n, v.as_str())))
        .write_empty()?;
    Ok(())
}

/// `<name a="...">children</name>`
fn parent(
    w: &mut Xml,
    name: &str,
    attrs: &Attrs,
    children: impl FnOnce(&mut Xml) -> io::Result<()>,
) -> io::Result<()> {
    w.create_element(name)
        .with_attributes(attrs.iter().map(|(n, v)| (*n, v.as_str())))
        .write_inner_content(children)?;
    Ok(())
}

fn write_document(w: &mut Xml, guid: &str) -> io::Result<()> {
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    let root = attrs(&[
        ("fmiVersion", "2.0"),
        ("modelName", MODEL_IDENTIFIER),
        ("guid", guid),
        ("description", env!("CARGO_PKG_DESCRIPTION")),
        ("version", env!("CARGO_PKG_VERSION")),
        (
            "generationTool",
            concat!(
                "road_adhesion_estimator ",
                env!("CARGO_PKG_VERSION"),
                " (build-fmu)"
            ),
        ),
        ("variableNamingConvention", "flat"),
        ("numberOfEventIndicators", "0"),
    ]);
    parent(w, "fmiModelDescription", &root, |w| {
        write_cosimulation(w)?;
        write_units(w)?;
        write_log_categories(w)?;
        let experiment = attrs(&[
            ("startTime", "0"),
            ("stopTime", DEFAULT_STOP_TIME),
            ("stepSize", DEFAULT_STEP_SIZE),
        ]);
        empty(w, "DefaultExperiment", &experiment)?;
        write_variables(w)?;
        write_structure(w)
    })
}

/// Capability flags, each true only where the implementation does it (a host relies on them).
fn write_cosimulation(w: &mut Xml) -> io::Result<()> {
    let flags = attrs(&[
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
    ]);
    empty(w, "CoSimulation", &flags)
}

fn write_units(w: &mut Xml) -> io::Result<()> {
    parent(w, "UnitDefinitions", &[], |w| {
        for unit in used_units() {
            let base = base_units(unit).ok_or_else(|| {
                io::Error::new(
                    io::ErrorKind::InvalidData,
                    format!("unit {unit} has no SI decomposition"),
                )
            })?;
            parent(w, "Unit", &attrs(&[("name", unit)]), |w| {
                let exponents = [
                    ("kg", base.kg),
                    ("m", base.m),
                    ("s", base.s),
                    ("rad", base.rad),
                ];
                let base_attrs: Vec<(&str, String)> = exponents
                    .iter()
                    .filter(|(_, e)| *e != 0)
                    .map(|(n, e)| (*n, e.to_string()))
                    .collect();
                empty(w, "BaseUnit", &base_attrs)?;
                for (name, _, factor) in DISPLAY_UNITS.iter().filter(|d| d.1 == unit) {
                    empty(
                        w,
                        "DisplayUnit",
                        &[("name", name.to_string()), ("factor", format!("{factor}"))],
                    )?;
                }
                Ok(())
            })?;
        }
        Ok(())
    })
}

fn write_log_categories(w: &mut Xml) -> io::Result<()> {
    parent(w, "LogCategories", &[], |w| {
        for (name, description) in LOG_CATEGORIES {
            empty(
                w,
                "Category",
                &attrs(&[("name", name), ("description", description)]),
            )?;
        }
        Ok(())
    })
}

fn write_variables(w: &mut Xml) -> io::Result<()> {
    parent(w, "ModelVariables", &[], |w| {
        for (index, v) in variables().iter().enumerate() {
            w.write_event(Event::Comment(BytesText::new(&format!(
                " index {} ",
                index + 1
            ))))?;
            let mut sv = attrs(&[
                ("name", v.name),
                ("valueReference", &v.vr.to_string()),
                ("description", v.description),
                ("causality", causality(v.causality)),
                ("variability", variability(v.variability)),
            ]);
            match v.initial {
                Some(Initial::Exact) => sv.push(("initial", "exact".into())),
                Some(Initial::Calculated) => sv.push(("initial", "calculated".into())),
                None => {}
            }
            let mut ty: Vec<(&str, String)> = Vec::new();
            if !v.unit.is_empty() {
                ty.push(("unit", v.unit.to_string()));
            }
            if !v.display_unit.is_empty() {
                ty.push(("displayUnit", v.display_unit.to_string()));
            }
            match &v.start {
                Some(Start::Number(x)) => ty.push(("start", number(v.ty, *x))),
                Some(Start::Text(t)) => ty.push(("start", t.to_string())),
                None => {}
            }
            ty.extend(v.min.map(|m| ("min", number(v.ty, m))));
            ty.extend(v.max.map(|m| ("max", number(v.ty, m))));
            parent(w, "ScalarVariable", &sv, |w| empty(w, v.ty.xml_name(), &ty))?;
        }
        Ok(())
    })
}

/// 1-based indices of the outputs in `<ModelVariables>`.
fn output_indices() -> Vec<String> {
    variables()
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| (i + 1).to_string())
        .collect()
}

/// Outputs come from the last internal tick, so they have no direct feedthrough from
/// the inputs (`dependencies=""`). All outputs are `initial="calculated"`, so all are
/// initial unknowns, depending on all parameters (no `dependencies` attribute).
fn write_structure(w: &mut Xml) -> io::Result<()> {
    debug_assert!(variables()
        .iter()
        .all(|v| v.causality != Causality::Output || v.initial == Some(Initial::Calculated)));
    let outputs = output_indices();
    parent(w, "ModelStructure", &[], |w| {
        parent(w, "Outputs", &[], |w| {
            for index in &outputs {
                empty(
                    w,
                    "Unknown",
                    &attrs(&[
                        ("index", index),
                        ("dependencies", ""),
                        ("dependenciesKind", ""),
                    ]),
                )?;
            }
            Ok(())
        })?;
        parent(w, "InitialUnknowns", &[], |w| {
            for index in &outputs {
                empty(w, "Unknown", &attrs(&[("index", index)]))?;
            }
            Ok(())
        })
    })
}
