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
        w.write_all(b"{\"format\":\"road-adhesion-rack-table\",\"version\":1,\"mu\":[")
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
