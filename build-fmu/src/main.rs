//! `build-fmu`: one command from the source tree to `RoadAdhesionEstimator.fmu`.
//!
//! 1. checks the rack-force table (`resources/rack_table.json`, or `--rack-table`);
//! 2. regenerates `modelDescription/modelDescription.xml` and the interface tables of
//!    `docs/fmi.md` from the variable table (the only page that carries them);
//! 3. builds the release cdylib;
//! 4. zips modelDescription.xml, binaries/linux64/, resources/ and
//!    documentation/index.html (rendered from `docs/fmi.md`).
//!
//! Usage: `cargo run --release -p build-fmu -- --out dist/RoadAdhesionEstimator.fmu
//! [--rack-table PATH]`; `--sync-only` does steps 2 only (no build, no archive). `--rack-table` packages another table as
//! `resources/rack_table.json`, e.g. the synthetic test fixture to bootstrap the first
//! calibration run (which itself needs an FMU).

mod markdown;

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};
use RoadAdhesionEstimator::estimator::RackTable;
use RoadAdhesionEstimator::fmi2::interface_doc;
use RoadAdhesionEstimator::fmi2::model_description::{model_description_xml, MODEL_IDENTIFIER};

struct Args {
    out: PathBuf,
    rack_table: Option<PathBuf>,
    /// Only regenerate the committed model description and docs tables.
    sync_only: bool,
}

/// The one page that carries the generated interface tables, rendered as documentation/index.html.
const INTERFACE_PAGE: &str = "docs/fmi.md";

fn parse_args() -> Result<Args, String> {
    let mut out = None;
    let mut rack_table = None;
    let mut sync_only = false;
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = Some(PathBuf::from(it.next().ok_or("--out needs a path")?)),
            "--rack-table" => rack_table = Some(PathBuf::from(it.next().ok_or("--rack-table needs a path")?)),
            "--sync-only" => sync_only = true,
            "-h" | "--help" => {
                return Err("usage: build-fmu [--out dist/RoadAdhesionEstimator.fmu] [--rack-table PATH] [--sync-only]".into())
            }
            other => return Err(format!("unknown argument {other:?} (try --help)")),
        }
    }
    let out = out.unwrap_or_else(|| PathBuf::from(format!("dist/{MODEL_IDENTIFIER}.fmu")));
    Ok(Args {
        out,
        rack_table,
        sync_only,
    })
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("build-fmu lives in the workspace")
        .to_path_buf()
}

fn read(path: &Path) -> Result<Vec<u8>, String> {
    fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))
}

fn write_if_changed(path: &Path, content: &str) -> Result<(), String> {
    if fs::read_to_string(path).ok().as_deref() != Some(content) {
        fs::write(path, content).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        println!("build-fmu: updated {}", path.display());
    }
    Ok(())
}

/// The table to ship, checked with the same parser the FMU uses at instantiate.
fn rack_table(root: &Path, arg: Option<&Path>) -> Result<Vec<u8>, String> {
    let path = arg
        .map(Path::to_path_buf)
        .unwrap_or_else(|| root.join("resources/rack_table.json"));
    if !path.is_file() {
        return Err(format!(
            "{} is missing. Produce it with `make calibrate`, or package another table with \
             --rack-table PATH (e.g. tests/fixtures/fmi/rack_table.json to bootstrap the calibration).",
            path.display()
        ));
    }
    let bytes = read(&path)?;
    let text =
        String::from_utf8(bytes.clone()).map_err(|_| format!("{} is not UTF-8", path.display()))?;
    RackTable::from_json_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(bytes)
}

fn build_library(root: &Path) -> Result<PathBuf, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .args([
            "build",
            "--release",
            "--lib",
            "-p",
            "road_adhesion_estimator",
        ])
        .current_dir(root)
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if !status.success() {
        return Err(format!("cargo build of the library failed ({status})"));
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let lib = target
        .join("release")
        .join(format!("lib{MODEL_IDENTIFIER}.so"));
    if !lib.is_file() {
        return Err(format!("{} not found after the build", lib.display()));
    }
    Ok(lib)
}

/// `resources/` of the FMU: the chosen table as rack_table.json, other shipped
/// rack_table*.json variants, and the format README.
fn resource_files(root: &Path, table: Vec<u8>) -> Result<Vec<(String, Vec<u8>)>, String> {
    let dir = root.join("resources");
    let mut files = vec![("resources/rack_table.json".to_string(), table)];
    let mut names: Vec<String> = fs::read_dir(&dir)
        .map_err(|e| format!("cannot list {}: {e}", dir.display()))?
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with("rack_table") && n.ends_with(".json") && n != "rack_table.json")
        .collect();
    names.sort();
    names.push("README.md".into());
    for name in names {
        files.push((format!("resources/{name}"), read(&dir.join(&name))?));
    }
    Ok(files)
}

fn write_fmu(out: &Path, entries: &[(String, Vec<u8>)]) -> Result<(), String> {
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs::create_dir_all(parent)
            .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
    }
    let tmp = out.with_extension("fmu.partial");
    let file =
        fs::File::create(&tmp).map_err(|e| format!("cannot create {}: {e}", tmp.display()))?;
    let mut zip = ZipWriter::new(file);
    // Fixed timestamps: the same sources give the same archive.
    let options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default())
        .unix_permissions(0o644);
    let zerr = |e: zip::result::ZipError| format!("writing {}: {e}", tmp.display());
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), options).map_err(zerr)?;
        zip.write_all(bytes)
            .map_err(|e| format!("writing {}: {e}", tmp.display()))?;
    }
    zip.finish().map_err(zerr)?;
    fs::rename(&tmp, out)
        .map_err(|e| format!("cannot move {} to {}: {e}", tmp.display(), out.display()))?;
    Ok(())
}

fn run() -> Result<(), String> {
    let args = parse_args()?;
    let root = root();
    let xml = model_description_xml();
    write_if_changed(&root.join("modelDescription/modelDescription.xml"), &xml)?;
    let path = root.join(INTERFACE_PAGE);
    let text =
        fs::read_to_string(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let doc = interface_doc::splice(&text)
        .ok_or_else(|| format!("{} lacks the generated-table markers", path.display()))?;
    write_if_changed(&path, &doc)?;
    if args.sync_only {
        return Ok(());
    }
    let table = rack_table(&root, args.rack_table.as_deref())?;

    let lib = build_library(&root)?;
    let mut entries = vec![
        ("modelDescription.xml".to_string(), xml.into_bytes()),
        (
            format!("binaries/linux64/{MODEL_IDENTIFIER}.so"),
            read(&lib)?,
        ),
    ];
    entries.extend(resource_files(&root, table)?);
    entries.push((
        "documentation/index.html".into(),
        markdown::to_html(MODEL_IDENTIFIER, &doc).into_bytes(),
    ));
    write_fmu(&args.out, &entries)?;
    println!(
        "build-fmu: wrote {} ({} entries)",
        args.out.display(),
        entries.len()
    );
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("build-fmu: error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_table_fails_with_what_to_do() {
        let e = rack_table(Path::new("/nonexistent-root"), None).unwrap_err();
        assert!(
            e.contains("/nonexistent-root/resources/rack_table.json is missing"),
            "{e}"
        );
        assert!(
            e.contains("make calibrate") && e.contains("--rack-table"),
            "{e}"
        );
    }

    #[test]
    fn an_invalid_table_fails_with_the_parser_reason() {
        let path =
            std::env::temp_dir().join(format!("build-fmu-bad-table-{}.json", std::process::id()));
        fs::write(
            &path,
            r#"{"format": "road-adhesion-rack-table", "version": 2}"#,
        )
        .unwrap();
        let e = rack_table(Path::new("/"), Some(&path)).unwrap_err();
        fs::remove_file(&path).unwrap();
        assert!(e.starts_with(&path.display().to_string()), "{e}");
    }

    #[test]
    fn the_fixture_table_is_accepted() {
        assert!(rack_table(
            &root(),
            Some(&root().join("tests/fixtures/fmi/rack_table.json"))
        )
        .is_ok());
    }
}
