//! The interface tables of `docs/fmi.md` (and so of the FMU's `documentation/`),
//! rendered from the variable table so that the documentation cannot drift from it.

use super::variables::{variables, Causality, Start, Variability, Variable};

/// Markers around the generated part of `docs/fmi.md`.
pub const BEGIN_MARKER: &str =
    "<!-- BEGIN generated interface tables: `cargo run -p build-fmu` rewrites this part -->";
pub const END_MARKER: &str = "<!-- END generated interface tables -->";

fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

fn unit(v: &Variable) -> String {
    match (v.unit, v.display_unit) {
        ("", _) => "-".into(),
        (u, "") => u.into(),
        (u, d) => format!("{u} (shown in {d})"),
    }
}

fn start(v: &Variable) -> String {
    match &v.start {
        Some(Start::Number(x)) => format!("{x}"),
        Some(Start::Text(t)) => format!("\"{t}\""),
        None => "-".into(),
    }
}

fn range(v: &Variable) -> String {
    match (v.min, v.max) {
        (Some(lo), Some(hi)) => format!("[{lo}, {hi}]"),
        _ => "-".into(),
    }
}

fn table(out: &mut String, title: &str, causality: Causality) {
    out.push_str(&format!("\n### {title}\n\n"));
    let params = causality == Causality::Parameter;
    if params {
        out.push_str("| name | vr | type | unit | start | range | tunable | description |\n|---|---|---|---|---|---|---|---|\n");
    } else {
        out.push_str(
            "| name | vr | type | unit | start | description |\n|---|---|---|---|---|---|\n",
        );
    }
    for v in variables().iter().filter(|v| v.causality == causality) {
        let common = format!(
            "| `{}` | {} | {} | {} | {} |",
            v.name,
            v.vr,
            v.ty.xml_name(),
            cell(&unit(v)),
            cell(&start(v))
        );
        if params {
            let tunable = if v.variability == Variability::Tunable {
                "yes"
            } else {
                "no"
            };
            out.push_str(&format!(
                "{common} {} | {tunable} | {} |\n",
                range(v),
                cell(v.description)
            ));
        } else {
            out.push_str(&format!("{common} {} |\n", cell(v.description)));
        }
    }
}

/// The generated block, markers included.
pub fn interface_markdown() -> String {
    let mut out = String::from(BEGIN_MARKER);
    out.push('\n');
    table(&mut out, "Inputs", Causality::Input);
    table(&mut out, "Outputs", Causality::Output);
    table(&mut out, "Parameters", Causality::Parameter);
    out.push('\n');
    out.push_str(END_MARKER);
    out
}

/// `doc` with its generated block replaced by the current one; `None` when the
/// markers are missing.
pub fn splice(doc: &str) -> Option<String> {
    let begin = doc.find(BEGIN_MARKER)?;
    let end = doc[begin..].find(END_MARKER)? + begin + END_MARKER.len();
    Some(format!(
        "{}{}{}",
        &doc[..begin],
        interface_markdown(),
        &doc[end..]
    ))
}
