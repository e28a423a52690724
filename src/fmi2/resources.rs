//! Finding the FMU's `resources/` folder and loading rack-force tables from it.
//!
//! Deviation (README, "Method and deviations"): the paper's tables F_μ(δ; v) are data files here,
//! not built in, so that another vehicle can be calibrated without a rebuild.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::estimator::RackTable;

/// The shipped table, inside `resources/`.
pub const TABLE_FILE: &str = "rack_table.json";
/// Tables above this size are refused before reading (the largest legal table, 64
/// speeds x 16 curves x 4096 angles, is about 4 M numbers; 16 MiB of JSON covers it).
pub const MAX_TABLE_BYTES: u64 = 16 * 1024 * 1024;

/// Decodes `%XX` escapes (RFC 3986); anything else malformed is an error.
fn percent_decode(s: &str) -> Result<String, String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = s
                .get(i + 1..i + 3)
                .ok_or_else(|| format!("truncated percent escape in \"{s}\""))?;
            let b = u8::from_str_radix(hex, 16)
                .map_err(|_| format!("bad percent escape %{hex} in \"{s}\""))?;
            out.push(b);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| format!("\"{s}\" does not decode to UTF-8"))
}

/// A `file:` URI (`file:/p`, `file:///p`, `file://localhost/p`, percent-encoded) or an
/// absolute path, as some hosts pass one (taken literally), to a local path.
pub fn uri_to_path(uri: &str) -> Result<PathBuf, String> {
    let Some(rest) = uri.strip_prefix("file:") else {
        if uri.contains("://") {
            return Err(format!("URI \"{uri}\" is not a file: URI"));
        }
        if !uri.starts_with('/') {
            return Err(format!("\"{uri}\" is not an absolute path"));
        }
        return Ok(PathBuf::from(uri));
    };
    let path = match rest.strip_prefix("//") {
        Some(after) => {
            let (host, path) = after.split_at(after.find('/').unwrap_or(after.len()));
            if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
                return Err(format!("URI \"{uri}\" names remote host \"{host}\""));
            }
            path
        }
        None => rest,
    };
    if !path.starts_with('/') {
        return Err(format!("URI \"{uri}\" has no absolute path"));
    }
    Ok(PathBuf::from(percent_decode(path)?))
}

/// `<dir of this shared library>/../../resources`, the FMU layout's fallback
/// (checklist 15).
pub fn resources_beside_library() -> Option<PathBuf> {
    let mut info: libc::Dl_info = unsafe { std::mem::zeroed() };
    let addr = resources_beside_library as *const libc::c_void;
    // SAFETY: dladdr only reads the address and fills `info`.
    if unsafe { libc::dladdr(addr, &mut info) } == 0 || info.dli_fname.is_null() {
        return None;
    }
    // SAFETY: dladdr returned a NUL-terminated path owned by the loader.
    let lib = unsafe { std::ffi::CStr::from_ptr(info.dli_fname) }
        .to_str()
        .ok()?;
    let lib = std::fs::canonicalize(lib).ok()?;
    Some(lib.parent()?.parent()?.parent()?.join("resources"))
}

/// The resources folder: the host's `fmuResourceLocation` if it parses and holds the
/// table, else the folder beside the library. Fallbacks are reported through `warn`.
pub fn resolve_resources_dir(
    location: Option<&str>,
    warn: &mut dyn FnMut(String),
) -> Result<PathBuf, String> {
    let mut candidates = Vec::new();
    match location.filter(|l| !l.is_empty()) {
        None => {
            warn("no fmuResourceLocation given; using the folder beside the library".to_string())
        }
        Some(l) => match uri_to_path(l) {
            Ok(p) => candidates.push(p),
            Err(e) => warn(format!(
                "fmuResourceLocation ignored: {e}; using the folder beside the library"
            )),
        },
    }
    candidates.extend(resources_beside_library());
    if let Some(dir) = candidates.iter().find(|d| d.join(TABLE_FILE).is_file()) {
        return Ok(dir.clone());
    }
    let tried: Vec<String> = candidates.iter().map(|d| d.display().to_string()).collect();
    Err(format!(
        "no {TABLE_FILE} found in the resources folder (tried: {})",
        tried.join(", ")
    ))
}

/// Where `rackTableFile` points: a `file:` URI, an absolute path, or a path relative to
/// the resources folder (so alternative tables can ship inside the FMU).
pub fn table_path(resources: &Path, setting: &str) -> Result<PathBuf, String> {
    if setting.is_empty() {
        Ok(resources.join(TABLE_FILE))
    } else if setting.starts_with("file:") || setting.starts_with('/') {
        uri_to_path(setting)
    } else {
        Ok(resources.join(setting))
    }
}

/// A parsed table with where it came from and the SHA-256 of its bytes (the FMU state
/// records the digest so that a restore refuses a table that changed).
#[derive(Clone)]
pub struct LoadedTable {
    pub path: PathBuf,
    pub digest: [u8; 32],
    pub table: RackTable,
}

pub fn load_table(path: &Path) -> Result<LoadedTable, String> {
    let what = || format!("rack table {}", path.display());
    let file = File::open(path).map_err(|e| format!("{}: cannot open: {e}", what()))?;
    let len = file
        .metadata()
        .map_err(|e| format!("{}: {e}", what()))?
        .len();
    if len > MAX_TABLE_BYTES {
        return Err(format!(
            "{}: {len} bytes exceeds the {MAX_TABLE_BYTES}-byte limit",
            what()
        ));
    }
    let mut bytes = Vec::with_capacity(len as usize);
    // The limit holds even if the file grows between the size check and the read.
    file.take(MAX_TABLE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("{}: cannot read: {e}", what()))?;
    if bytes.len() as u64 > MAX_TABLE_BYTES {
        return Err(format!(
            "{}: exceeds the {MAX_TABLE_BYTES}-byte limit",
            what()
        ));
    }
    let text = std::str::from_utf8(&bytes).map_err(|_| format!("{}: not UTF-8", what()))?;
    let table = RackTable::from_json_str(text).map_err(|e| format!("{}: {e}", what()))?;
    Ok(LoadedTable {
        path: path.to_path_buf(),
        digest: Sha256::digest(&bytes).into(),
        table,
    })
}
