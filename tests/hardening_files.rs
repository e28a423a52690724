//! Hostile rack-table files, both ways a table is read:
//! - as the shipped `resources/rack_table.json`: `fmi2Instantiate` returns NULL and logs why;
//! - as `rackTableFile`: `fmi2ExitInitializationMode` returns fmi2Error and logs why, the
//!   instance stays in initialization mode, takes a corrected value, and frees cleanly.
//!
//! Each case names the specific reason it must log. The 100 MB file is written for the
//! test into the scratch dir (never committed) and must be refused without being read:
//! RSS may not grow by more than the 16 MiB read cap.

mod fmi_support;
mod hardening_support;

use std::io::Write;
use std::time::Instant;

use fmi_support::*;
use hardening_support::{report, rss_kib};
use RoadAdhesionEstimator::fmi2::api::*;

fn good_table() -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(fixtures().join("rack_table.json")).unwrap())
        .unwrap()
}

fn edited(edit: impl Fn(&mut serde_json::Value)) -> Vec<u8> {
    let mut t = good_table();
    edit(&mut t);
    t.to_string().into_bytes()
}

/// (case, file bytes, what the logged reason must contain).
fn cases() -> Vec<(&'static str, Vec<u8>, &'static str)> {
    let good = std::fs::read(fixtures().join("rack_table.json")).unwrap();
    let text = String::from_utf8(good.clone()).unwrap();
    vec![
        ("empty file", vec![], "invalid JSON"),
        ("truncated to 10 bytes", good[..10].to_vec(), "EOF"),
        (
            "truncated by one byte",
            good[..good.len() - 1].to_vec(),
            "EOF",
        ),
        (
            "NaN literal in force",
            text.replacen("[0.0,", "[NaN,", 1).into_bytes(),
            "invalid JSON",
        ),
        (
            "1e999 overflow in angles",
            marker(edited(|t| t["angles"][3] = serde_json::json!("X")), "1e999"),
            "invalid JSON",
        ),
        (
            "-1e999 in force",
            marker(
                edited(|t| t["force"][0][1][2] = serde_json::json!("X")),
                "-1e999",
            ),
            "invalid JSON",
        ),
        (
            "non-monotone angles",
            edited(|t| t["angles"][5] = t["angles"][3].clone()),
            "angles must be strictly increasing",
        ),
        (
            "non-monotone mu",
            edited(|t| t["mu"][1] = serde_json::json!(0.9)),
            "mu must be strictly increasing",
        ),
        (
            "descending speeds",
            edited(|t| t["speeds"][4] = serde_json::json!(-5.0)),
            "speeds must be strictly increasing",
        ),
        (
            "mu out of (0, 2]",
            edited(|t| t["mu"][4] = serde_json::json!(3.0)),
            "mu[4] = 3 outside (0, 2]",
        ),
        (
            "one speed block missing",
            edited(|t| {
                t["force"].as_array_mut().unwrap().pop();
            }),
            "speed blocks",
        ),
        (
            "one curve missing",
            edited(|t| {
                t["force"][2].as_array_mut().unwrap().pop();
            }),
            "force[2] has 4 curves, expected 5",
        ),
        (
            "one angle missing",
            edited(|t| {
                t["force"][1][3].as_array_mut().unwrap().pop();
            }),
            "force[1][3] has 40 values, expected 41",
        ),
        (
            "force not a number",
            edited(|t| t["force"][0][0][0] = serde_json::json!("x")),
            "invalid JSON",
        ),
        (
            "too many curves",
            edited(|t| {
                t["mu"] = serde_json::json!((1..=17).map(|i| i as f64 * 0.1).collect::<Vec<_>>())
            }),
            "mu has 17 values",
        ),
        (
            "wrong format tag",
            edited(|t| t["format"] = serde_json::json!("csv")),
            "format",
        ),
        (
            "unknown field",
            edited(|t| t["extra"] = serde_json::json!(1)),
            "unknown field",
        ),
        (
            "format version 1 (no per-curve maxAngle)",
            edited(|t| t["version"] = serde_json::json!(1)),
            "version 1 is not supported (expected 2 or 3)",
        ),
        (
            "a value past a curve's maxAngle",
            edited(|t| t["maxAngle"][1][2] = serde_json::json!(0.1)),
            "force[1][2][21] = ",
        ),
        (
            "null inside a curve's maxAngle",
            edited(|t| t["force"][3][0][7] = serde_json::Value::Null),
            "force[3][0][7] is null inside maxAngle",
        ),
        (
            "maxAngle row missing",
            edited(|t| {
                t["maxAngle"].as_array_mut().unwrap().pop();
            }),
            "maxAngle has 4 speed rows, expected 5",
        ),
        ("not UTF-8", vec![0xff, 0xfe, b'{', b'}'], "not UTF-8"),
        (
            "nested 100000 deep",
            [vec![b'['; 100_000], vec![b']'; 100_000]].concat(),
            "invalid JSON",
        ),
    ]
}

/// Replaces the string value "X" by raw JSON text `raw`.
fn marker(bytes: Vec<u8>, raw: &str) -> Vec<u8> {
    String::from_utf8(bytes)
        .unwrap()
        .replacen("\"X\"", raw, 1)
        .into_bytes()
}

fn assert_logged(log: &[LogLine], case: &str, reason: &str) {
    assert!(
        log.iter().any(|l| l.status == fmi2Error
            && l.category == "logStatusError"
            && l.message.contains(reason)),
        "{case}: expected an error log containing {reason:?}, got {log:?}"
    );
}

#[test]
fn hostile_shipped_tables_make_instantiate_return_null_with_the_reason() {
    let start = Instant::now();
    let all = cases();
    for (i, (case, bytes, reason)) in all.iter().enumerate() {
        let dir = scratch_dir(&format!("hostile-shipped-{i}"));
        std::fs::write(dir.join("rack_table.json"), bytes).unwrap();
        let uri = file_uri(&dir);
        match instantiate(Options {
            resources: Some(&uri),
            ..Default::default()
        }) {
            Ok(_) => panic!("{case}: instantiate accepted the table"),
            Err(log) => assert_logged(&log, case, reason),
        }
    }
    report(
        start,
        &format!(
            "{} hostile shipped tables refused at instantiate",
            all.len()
        ),
    );
}

#[test]
fn hostile_rack_table_files_fail_exit_initialization_and_the_instance_recovers() {
    let start = Instant::now();
    let dir = scratch_dir("hostile-user");
    let mut files: Vec<(String, String, &str)> = cases()
        .into_iter()
        .enumerate()
        .map(|(i, (case, bytes, reason))| {
            let p = dir.join(format!("case{i}.json"));
            std::fs::write(&p, bytes).unwrap();
            (case.to_string(), p.display().to_string(), reason)
        })
        .collect();
    files.push((
        "nonexistent".into(),
        dir.join("missing.json").display().to_string(),
        "cannot open",
    ));
    files.push((
        "a directory".into(),
        dir.display().to_string(),
        "rack table",
    ));
    // An endless stream: capped at 16 MiB + 1 byte, then refused.
    files.push(("/dev/zero".into(), "/dev/zero".into(), "exceeds"));
    files.push((
        "remote URI".into(),
        "file://otherhost/t.json".into(),
        "remote host",
    ));
    for (case, path, reason) in &files {
        let f = new_fmu();
        unsafe {
            assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
            assert_eq!(f.set_string("rackTableFile", path), fmi2OK);
            assert_eq!(
                fmi2ExitInitializationMode(f.c),
                fmi2Error,
                "{case}: accepted"
            );
            assert_logged(&f.messages(), case, reason);
            // Still in initialization mode: the host corrects the value and goes on.
            assert_eq!(f.set_string("rackTableFile", ""), fmi2OK);
            assert_eq!(
                fmi2ExitInitializationMode(f.c),
                fmi2OK,
                "{case}: {}",
                f.last_message()
            );
            assert_eq!(f.do_step(0.0, 0.01), fmi2OK);
        }
        drop(f); // fmi2FreeInstance
    }
    report(
        start,
        &format!(
            "{} hostile rackTableFile values refused at exitInitializationMode",
            files.len()
        ),
    );
}

#[test]
fn a_100_mb_table_is_refused_unread() {
    let dir = scratch_dir("hostile-100mb");
    let path = dir.join("rack_table.json");
    // Real content, not a sparse file: a JSON array of 100 MB of numbers.
    {
        let mut w = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        w.write_all(b"{\"format\":\"road-adhesion-rack-table\",\"version\":2,\"mu\":[")
            .unwrap();
        let chunk = "0.123456789,".repeat(8192);
        while w.get_ref().metadata().unwrap().len() < 100_000_000 {
            w.write_all(chunk.as_bytes()).unwrap();
        }
        w.write_all(b"1]}").unwrap();
    }
    let start = Instant::now();
    let before = rss_kib();
    let uri = file_uri(&dir);
    let log = instantiate(Options {
        resources: Some(&uri),
        ..Default::default()
    })
    .err()
    .expect("100 MB table accepted");
    assert_logged(
        &log,
        "100 MB shipped table",
        "exceeds the 16777216-byte limit",
    );
    let f = new_fmu();
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(
            f.set_string("rackTableFile", &path.display().to_string()),
            fmi2OK
        );
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2Error);
    }
    assert_logged(
        &f.messages(),
        "100 MB rackTableFile",
        "exceeds the 16777216-byte limit",
    );
    let grown = rss_kib().saturating_sub(before);
    // Refused from its size, before reading: far less than the file, and less than the
    // 16 MiB read cap (16384 KiB) that bounds even a file that lies about its size.
    assert!(
        grown < 16_384,
        "RSS grew by {grown} KiB while refusing a 100 MB table"
    );
    let elapsed = start.elapsed();
    assert!(
        elapsed.as_secs_f64() < 5.0,
        "refusing took {elapsed:?}: was the file read?"
    );
    report(
        start,
        &format!("100 MB table refused twice, RSS +{grown} KiB"),
    );
    let _ = std::fs::remove_file(&path);
}

/// The shipped tire of the paper's car (not in the test resources folder: tireFile names it).
fn shipped_tire() -> String {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("resources/paper_car.tir")
        .display()
        .to_string()
}

/// Hostile `.tir` files as `tireFile` with `tireModel = 1`: fmi2ExitInitializationMode
/// returns fmi2Error with the specific reason, the instance stays in initialization mode,
/// takes the good file, steps, and its state round-trips.
#[test]
fn hostile_tire_files_fail_exit_initialization_and_the_instance_recovers() {
    let start = Instant::now();
    let good = std::fs::read_to_string(shipped_tire()).unwrap();
    let set = |key: &str, value: &str| -> Vec<u8> {
        good.lines()
            .map(|l| match l.split('=').next() {
                Some(k) if k.trim() == key => format!("{key} = {value}"),
                _ => l.to_string(),
            })
            .collect::<Vec<_>>()
            .join("\n")
            .into_bytes()
    };
    let drop_key = |key: &str| -> Vec<u8> {
        good.lines()
            .filter(|l| l.split('=').next().map(str::trim) != Some(key))
            .collect::<Vec<_>>()
            .join("\n")
            .into_bytes()
    };
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "empty file",
            vec![],
            "missing key FITTYP in section [MODEL]",
        ),
        (
            "truncated in the middle",
            good.as_bytes()[..good.len() / 2].to_vec(),
            "missing key",
        ),
        (
            "missing PKY1",
            drop_key("PKY1"),
            "missing key PKY1 in section [LATERAL_COEFFICIENTS]",
        ),
        (
            "missing FNOMIN",
            drop_key("FNOMIN"),
            "missing key FNOMIN in section [VERTICAL]",
        ),
        (
            "non-numeric PCY1",
            set("PCY1", "1.4.1"),
            "PCY1 = \"1.4.1\" is not a finite number",
        ),
        (
            "NaN PDY1",
            set("PDY1", "NaN"),
            "PDY1 = \"NaN\" is not a finite number",
        ),
        (
            "overflowing PKX1",
            set("PKX1", "1e999"),
            "PKX1 = \"1e999\" is not a finite number",
        ),
        (
            "FNOMIN of 5 N",
            set("FNOMIN", "5"),
            "FNOMIN = 5 outside [100, 100000]",
        ),
        (
            "negative FNOMIN",
            set("FNOMIN", "-4329"),
            "FNOMIN = -4329 outside",
        ),
        (
            "cornering stiffness 100x",
            set("PKY1", "-2824.54"),
            "cornering stiffness at FNOMIN",
        ),
        (
            "zero slip stiffness",
            set("PKX1", "0"),
            "PKX1*FNOMIN (longitudinal stiffness)",
        ),
        (
            "unknown FITTYP",
            set("FITTYP", "7"),
            "FITTYP = 7 is not a supported",
        ),
        ("shape factor 5", set("PCY1", "5"), "PCY1*LCY = 5 outside"),
        ("zero friction", set("PDY1", "0"), "friction PDY1 at FNOMIN"),
        (
            "unclosed section header",
            good.replace("[VERTICAL]", "[VERTICAL").into_bytes(),
            "not a readable .tir file",
        ),
        ("not UTF-8", vec![0xff, 0xfe, 0x00, 0x5b], "not UTF-8"),
        (
            "2 MiB of comments",
            vec![b'$'; 2 << 20],
            "exceeds the 1048576-byte limit",
        ),
    ];
    let dir = scratch_dir("hostile-tire");
    let mut files: Vec<(String, String, &str)> = cases
        .into_iter()
        .enumerate()
        .map(|(i, (case, bytes, reason))| {
            let p = dir.join(format!("case{i}.tir"));
            std::fs::write(&p, bytes).unwrap();
            (case.to_string(), p.display().to_string(), reason)
        })
        .collect();
    files.push((
        "nonexistent".into(),
        dir.join("missing.tir").display().to_string(),
        "cannot open",
    ));
    files.push(("a directory".into(), dir.display().to_string(), "tire file"));
    files.push(("/dev/zero".into(), "/dev/zero".into(), "exceeds"));
    // Empty: resources/paper_car.tir, which the test resources folder does not have.
    files.push((
        "empty setting, no shipped file".into(),
        String::new(),
        "paper_car.tir: cannot open",
    ));
    for (case, path, reason) in &files {
        let f = new_fmu();
        unsafe {
            assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
            assert_eq!(f.set_integer("tireModel", 1), fmi2OK);
            assert_eq!(f.set_string("tireFile", path), fmi2OK);
            assert_eq!(
                fmi2ExitInitializationMode(f.c),
                fmi2Error,
                "{case}: accepted"
            );
            assert_logged(&f.messages(), case, reason);
            assert_eq!(f.set_string("tireFile", &shipped_tire()), fmi2OK);
            assert_eq!(
                fmi2ExitInitializationMode(f.c),
                fmi2OK,
                "{case}: {}",
                f.last_message()
            );
            assert_eq!(f.string("tireFile"), shipped_tire());
            assert_eq!(f.do_step(0.0, 0.01), fmi2OK);
            let state = f.serialize();
            assert_eq!(f.do_step(0.01, 0.01), fmi2OK);
            assert_eq!(f.restore(&state), fmi2OK, "{case}: {}", f.last_message());
        }
        drop(f);
    }
    report(
        start,
        &format!(
            "{} hostile tireFile values refused at exitInitializationMode",
            files.len()
        ),
    );
}
