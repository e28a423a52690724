//! `build-fmu`: one command from the source tree to `RoadAdhesionEstimator.fmu`.
//!
//! 1. checks the rack-force table (`resources/rack_table.json`, or `--rack-table`);
//! 2. regenerates `modelDescription/modelDescription.xml` and the interface tables of
//!    `docs/fmi.md` from the variable table (the only page that carries them);
//! 3. builds the release library for each platform (`--platforms`, default linux64;
//!    win64 is cross-built with Debian's toolchain, see docs/windows.md);
//! 4. zips modelDescription.xml, binaries/<platform>/, resources/ and
//!    documentation/index.html (rendered from `docs/fmi.md`).
//!
//! Usage: `cargo run --release -p build-fmu -- --out dist/RoadAdhesionEstimator.fmu
//! [--rack-table PATH] [--platforms linux64,win64]`; `--sync-only` does step 2 only (no
//! build, no archive). `--rack-table` packages another table as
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
    platforms: Vec<Platform>,
    /// Only regenerate the committed model description and docs tables.
    sync_only: bool,
}

/// An FMI 2.0 platform folder (`binaries/<folder>/`) this tool can build for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Platform {
    Linux64,
    Win64,
}

impl Platform {
    const ALL: [Platform; 2] = [Platform::Linux64, Platform::Win64];

    fn parse(name: &str) -> Result<Platform, String> {
        Self::ALL
            .into_iter()
            .find(|p| p.folder() == name)
            .ok_or_else(|| {
                let known: Vec<&str> = Self::ALL.iter().map(|p| p.folder()).collect();
                format!("unknown platform {name:?} (known: {})", known.join(", "))
            })
    }

    fn folder(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
        }
    }

    /// The binary's name inside `binaries/<folder>/`, as FMI 2.0 prescribes.
    fn file_name(self) -> String {
        match self {
            Platform::Linux64 => format!("{MODEL_IDENTIFIER}.so"),
            Platform::Win64 => format!("{MODEL_IDENTIFIER}.dll"),
        }
    }
}

/// `linux64,win64` into platforms, in order, each once.
fn parse_platforms(list: &str) -> Result<Vec<Platform>, String> {
    let mut out = Vec::new();
    for name in list.split(',').map(str::trim).filter(|n| !n.is_empty()) {
        let p = Platform::parse(name)?;
        if !out.contains(&p) {
            out.push(p);
        }
    }
    if out.is_empty() {
        return Err("--platforms needs at least one platform".into());
    }
    Ok(out)
}

/// The one page that carries the generated interface tables, rendered as documentation/index.html.
const INTERFACE_PAGE: &str = "docs/fmi.md";

fn parse_args() -> Result<Args, String> {
    let mut out = None;
    let mut rack_table = None;
    let mut sync_only = false;
    let mut platforms = vec![Platform::Linux64];
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = Some(PathBuf::from(it.next().ok_or("--out needs a path")?)),
            "--rack-table" => {
                rack_table = Some(PathBuf::from(it.next().ok_or("--rack-table needs a path")?))
            }
            "--platforms" => {
                platforms = parse_platforms(&it.next().ok_or("--platforms needs a list")?)?
            }
            "--sync-only" => sync_only = true,
            "-h" | "--help" => {
                return Err(
                    "usage: build-fmu [--out dist/RoadAdhesionEstimator.fmu] [--rack-table PATH] \
                     [--platforms linux64[,win64]] [--sync-only]"
                        .into(),
                )
            }
            other => return Err(format!("unknown argument {other:?} (try --help)")),
        }
    }
    let out = out.unwrap_or_else(|| PathBuf::from(format!("dist/{MODEL_IDENTIFIER}.fmu")));
    Ok(Args {
        out,
        rack_table,
        platforms,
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

fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"))
}

fn run_cargo(mut cmd: Command, what: &str) -> Result<(), String> {
    let status = cmd
        .status()
        .map_err(|e| format!("cannot run cargo for {what}: {e}"))?;
    if !status.success() {
        return Err(format!(
            "cargo build of the {what} library failed ({status})"
        ));
    }
    Ok(())
}

fn built(lib: PathBuf) -> Result<PathBuf, String> {
    if !lib.is_file() {
        return Err(format!("{} not found after the build", lib.display()));
    }
    Ok(lib)
}

/// The release library for `platform`, built if needed.
fn build_library(root: &Path, platform: Platform) -> Result<PathBuf, String> {
    match platform {
        Platform::Linux64 => build_linux64(root),
        Platform::Win64 => build_win64(root),
    }
}

fn build_linux64(root: &Path) -> Result<PathBuf, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.args([
        "build",
        "--release",
        "--lib",
        "-p",
        "road_adhesion_estimator",
    ])
    .current_dir(root);
    run_cargo(cmd, "linux64")?;
    built(
        target_dir(root)
            .join("release")
            .join(format!("lib{MODEL_IDENTIFIER}.so")),
    )
}

/// Debian's cross route to `x86_64-pc-windows-gnu`: its own rustc/cargo (rustup's stay
/// first on PATH and lack the target), the std sources for `-Zbuild-std`, and mingw's
/// linker. See docs/windows.md.
const WIN64_PACKAGES: &str = "rustc-web cargo-web rust-web-src gcc-mingw-w64-x86-64";
const WIN64_CARGO: &str = "/usr/bin/cargo";
const WIN64_RUSTC: &str = "/usr/bin/rustc";
const WIN64_STD_SOURCES: &str = "/usr/lib/rustlib/src/rust/library";
const WIN64_LINKER: &str = "x86_64-w64-mingw32-gcc";
const WIN64_TARGET: &str = "x86_64-pc-windows-gnu";

fn on_path(program: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|paths| std::env::split_paths(&paths).any(|d| d.join(program).is_file()))
}

/// Why the win64 build cannot run here, if it cannot.
fn win64_missing() -> Option<String> {
    let mut missing: Vec<&str> = [WIN64_CARGO, WIN64_RUSTC, WIN64_STD_SOURCES]
        .into_iter()
        .filter(|p| !Path::new(p).exists())
        .collect();
    if !on_path(WIN64_LINKER) {
        missing.push(WIN64_LINKER);
    }
    (!missing.is_empty()).then(|| {
        format!(
            "win64 needs the Debian cross toolchain, and {} is missing. Install it with \
             `apt-get install {WIN64_PACKAGES}` (docs/windows.md), or build linux64 alone \
             (`make fmu`).",
            missing.join(", ")
        )
    })
}

fn build_win64(root: &Path) -> Result<PathBuf, String> {
    if let Some(why) = win64_missing() {
        return Err(why);
    }
    // Its own target dir: std is rebuilt for the target, by another compiler.
    let target = target_dir(root).join("win");
    println!(
        "build-fmu: building win64 with {WIN64_CARGO} into {} (a clean build takes minutes)",
        target.display()
    );
    let mut cmd = Command::new(WIN64_CARGO);
    cmd.args([
        "build",
        "-Zbuild-std=std,panic_abort",
        "--target",
        WIN64_TARGET,
        "--release",
        "--lib",
        "-p",
        "road_adhesion_estimator",
    ])
    .current_dir(root)
    .env("RUSTC", WIN64_RUSTC)
    .env("RUSTDOC", "/usr/bin/rustdoc")
    // -Zbuild-std is unstable; Debian's stable compiler allows it with this.
    .env("RUSTC_BOOTSTRAP", "1")
    .env("CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER", WIN64_LINKER)
    .env("CARGO_TARGET_DIR", &target);
    run_cargo(cmd, "win64")?;
    built(
        target
            .join(WIN64_TARGET)
            .join("release")
            .join(format!("{MODEL_IDENTIFIER}.dll")),
    )
}

/// `resources/` of the FMU: the chosen table as rack_table.json, other shipped
/// rack_table*.json variants, the `.tir` tire files, and the format README.
fn resource_files(root: &Path, table: Vec<u8>) -> Result<Vec<(String, Vec<u8>)>, String> {
    let dir = root.join("resources");
    let mut files = vec![("resources/rack_table.json".to_string(), table)];
    let mut names: Vec<String> = fs::read_dir(&dir)
        .map_err(|e| format!("cannot list {}: {e}", dir.display()))?
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| {
            (n.starts_with("rack_table") && n.ends_with(".json") && n != "rack_table.json")
                || n.ends_with(".tir")
        })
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

    // Check every platform's toolchain before the first (slow) build.
    if args.platforms.contains(&Platform::Win64) {
        if let Some(why) = win64_missing() {
            return Err(why);
        }
    }
    let mut entries = vec![("modelDescription.xml".to_string(), xml.into_bytes())];
    for &platform in &args.platforms {
        let lib = build_library(&root, platform)?;
        entries.push((
            format!("binaries/{}/{}", platform.folder(), platform.file_name()),
            read(&lib)?,
        ));
    }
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
    fn platform_lists_parse_in_order_without_repeats() {
        assert_eq!(
            parse_platforms("linux64, win64,linux64"),
            Ok(vec![Platform::Linux64, Platform::Win64])
        );
        assert_eq!(parse_platforms("win64"), Ok(vec![Platform::Win64]));
        let e = parse_platforms("linux64,darwin64").unwrap_err();
        assert!(
            e.contains("darwin64") && e.contains("known: linux64, win64"),
            "{e}"
        );
        assert!(parse_platforms(" , ").is_err());
        assert_eq!(
            Platform::Win64.file_name(),
            format!("{MODEL_IDENTIFIER}.dll")
        );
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
