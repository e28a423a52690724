//! Links the cdylib with a version script so that it exports the fmi2* functions and
//! nothing else; the Rust runtime's own symbols stay local, so two FMUs built with different
//! Rust versions can share one host process.

use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let script = out.join("fmi2_exports.map");
    std::fs::write(&script, "{\n  global: fmi2*;\n  local: *;\n};\n").expect("OUT_DIR is writable");
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!(
            "cargo:rustc-cdylib-link-arg=-Wl,--version-script={}",
            script.display()
        );
    }
    println!("cargo:rerun-if-changed=build.rs");
}
