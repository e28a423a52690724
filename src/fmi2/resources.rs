//! Finding the FMU's `resources/` folder and loading rack-force tables and `.tir` tire
//! files from it.
//!
//! Deviation: the paper's tables F_μ(δ; v) are data files here, not built in, so that another
//! vehicle can be calibrated without a rebuild (docs/method.md#tables-as-data).

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::estimator::tire::magic_formula::MagicFormula;
use crate::estimator::tire::tir::MAX_TIR_BYTES;
use crate::estimator::RackTable;

/// The shipped table, inside `resources/`.
pub const TABLE_FILE: &str = "rack_table.json";
/// The shipped tire of the paper's car, inside `resources/` (read when `tireModel = 1`).
pub const TIRE_FILE: &str = "paper_car.tir";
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

/// How a platform spells an absolute path: `/…` on Unix; `C:\…`, `C:/…` or UNC
/// `\\server\share\…` on Windows. A parameter rather than `cfg`, so that both are
/// tested on every platform.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathStyle {
    Unix,
    Windows,
}

impl PathStyle {
    /// The style of the platform this library is built for.
    pub const NATIVE: PathStyle = if cfg!(windows) {
        PathStyle::Windows
    } else {
        PathStyle::Unix
    };

    pub fn is_absolute(self, path: &str) -> bool {
        match self {
            PathStyle::Unix => path.starts_with('/'),
            PathStyle::Windows => {
                drive_of(path, false).is_some_and(|rest| rest.starts_with(SEPARATORS))
                    || is_unc(path)
            }
        }
    }
}

const SEPARATORS: [char; 2] = ['/', '\\'];

/// What follows a drive letter `C:` (or, in a URI, the legacy form `C|`), if `path`
/// starts with one.
fn drive_of(path: &str, in_uri: bool) -> Option<&str> {
    let b = path.as_bytes();
    let colon = b
        .get(1)
        .is_some_and(|&c| c == b':' || (in_uri && c == b'|'));
    (b.first().is_some_and(u8::is_ascii_alphabetic) && colon).then(|| &path[2..])
}

/// `\\server\share…` or `//server/share…`: two separators, then a host name.
fn is_unc(path: &str) -> bool {
    let mut chars = path.chars();
    chars.by_ref().take(2).all(|c| SEPARATORS.contains(&c))
        && chars.next().is_some_and(|c| !SEPARATORS.contains(&c))
}

/// A `file:` URI (`file:/p`, `file:///p`, `file://localhost/p`, percent-encoded) or an
/// absolute path, as some hosts pass one (taken literally), to a local path.
pub fn uri_to_path(uri: &str) -> Result<PathBuf, String> {
    local_path(uri, PathStyle::NATIVE).map(PathBuf::from)
}

/// [`uri_to_path`] under a given style. On Windows `file:///C:/dir` is `C:/dir`, and
/// `file://server/share/dir` is the UNC path `//server/share/dir`.
pub fn local_path(uri: &str, style: PathStyle) -> Result<String, String> {
    let Some(rest) = uri.strip_prefix("file:") else {
        if uri.contains("://") {
            return Err(format!("URI \"{uri}\" is not a file: URI"));
        }
        if !style.is_absolute(uri) {
            return Err(format!("\"{uri}\" is not an absolute path"));
        }
        return Ok(uri.to_string());
    };
    let (host, path) = match rest.strip_prefix("//") {
        Some(after) => after.split_at(after.find('/').unwrap_or(after.len())),
        None => ("", rest),
    };
    let path = percent_decode(path)?;
    let local = host.is_empty() || host.eq_ignore_ascii_case("localhost");
    match style {
        PathStyle::Unix if !local => Err(format!("URI \"{uri}\" names remote host \"{host}\"")),
        PathStyle::Unix if !path.starts_with('/') => {
            Err(format!("URI \"{uri}\" has no absolute path"))
        }
        PathStyle::Unix => Ok(path),
        PathStyle::Windows if !local => {
            if path.len() < 2 {
                return Err(format!("URI \"{uri}\" names host \"{host}\" but no share"));
            }
            Ok(format!("//{}{path}", percent_decode(host)?))
        }
        PathStyle::Windows => {
            let unslashed = path.strip_prefix('/').unwrap_or(&path);
            match drive_of(unslashed, true) {
                Some(tail) if tail.is_empty() || tail.starts_with(SEPARATORS) => {
                    let tail = if tail.is_empty() { "/" } else { tail };
                    Ok(format!("{}:{tail}", &unslashed[..1]))
                }
                _ if is_unc(&path) => Ok(path),
                _ => Err(format!("URI \"{uri}\" has no drive letter or UNC path")),
            }
        }
    }
}

/// The path of this shared library, asked of the dynamic loader.
#[cfg(unix)]
fn library_path() -> Option<PathBuf> {
    let mut info: libc::Dl_info = unsafe { std::mem::zeroed() };
    let addr = library_path as *const libc::c_void;
    // SAFETY: dladdr only reads the address and fills `info`.
    if unsafe { libc::dladdr(addr, &mut info) } == 0 || info.dli_fname.is_null() {
        return None;
    }
    // SAFETY: dladdr returned a NUL-terminated path owned by the loader.
    let lib = unsafe { std::ffi::CStr::from_ptr(info.dli_fname) }
        .to_str()
        .ok()?;
    std::fs::canonicalize(lib).ok()
}

/// The path of this DLL: the module that contains this function's address.
#[cfg(windows)]
fn library_path() -> Option<PathBuf> {
    use std::ffi::{c_void, OsString};
    use std::os::windows::ffi::OsStringExt;

    type Hmodule = *mut c_void;
    const FROM_ADDRESS: u32 = 0x4;
    const UNCHANGED_REFCOUNT: u32 = 0x2;
    // Longest path GetModuleFileNameW can return, in UTF-16 units.
    const MAX_UNITS: usize = 32_768;
    #[link(name = "kernel32")]
    extern "system" {
        fn GetModuleHandleExW(flags: u32, name: *const u16, module: *mut Hmodule) -> i32;
        fn GetModuleFileNameW(module: Hmodule, file_name: *mut u16, size: u32) -> u32;
    }
    let mut module: Hmodule = std::ptr::null_mut();
    let addr = library_path as *const u16;
    // SAFETY: with FROM_ADDRESS the name is an address inside this module, and
    // UNCHANGED_REFCOUNT takes no reference that would need releasing.
    if unsafe { GetModuleHandleExW(FROM_ADDRESS | UNCHANGED_REFCOUNT, addr, &mut module) } == 0 {
        return None;
    }
    let mut buf = vec![0u16; 512];
    loop {
        // SAFETY: the call writes at most `buf.len()` units into `buf`.
        let n = unsafe { GetModuleFileNameW(module, buf.as_mut_ptr(), buf.len() as u32) } as usize;
        match n {
            0 => return None,
            // n == len means the path was truncated: retry with a larger buffer.
            n if n < buf.len() => return Some(PathBuf::from(OsString::from_wide(&buf[..n]))),
            _ if buf.len() >= MAX_UNITS => return None,
            _ => buf.resize((buf.len() * 4).min(MAX_UNITS), 0),
        }
    }
}

#[cfg(not(any(unix, windows)))]
fn library_path() -> Option<PathBuf> {
    None
}

/// `<dir of this shared library>/../../resources`, where the FMU layout puts the
/// resources beside `binaries/<platform>/`.
pub fn resources_beside_library() -> Option<PathBuf> {
    let lib = library_path()?;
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

/// Where `rackTableFile` (or `tireFile`) points: a `file:` URI, an absolute path, or a path
/// relative to the resources folder (so alternative files can ship inside the FMU); empty
/// selects `default` there.
pub fn file_path(resources: &Path, setting: &str, default: &str) -> Result<PathBuf, String> {
    if setting.is_empty() {
        return Ok(resources.join(default));
    }
    Ok(match absolute_file_path(setting, PathStyle::NATIVE)? {
        Some(path) => PathBuf::from(path),
        None => resources.join(setting),
    })
}

/// A file setting (`rackTableFile`, `tireFile`) that names a file outside the resources
/// folder, as a local path; `None` for a relative setting.
pub fn absolute_file_path(setting: &str, style: PathStyle) -> Result<Option<String>, String> {
    if setting.starts_with("file:") || style.is_absolute(setting) {
        return local_path(setting, style).map(Some);
    }
    // `C:table.json` is relative to drive C's current folder, which a host does not control.
    if style == PathStyle::Windows && drive_of(setting, false).is_some() {
        return Err(format!(
            "\"{setting}\" is relative to a drive's current folder; give C:\\... or a path inside resources"
        ));
    }
    Ok(None)
}

/// A parsed table with where it came from and the SHA-256 of its bytes (the FMU state
/// records the digest so that a restore refuses a table that changed).
#[derive(Clone)]
pub struct LoadedTable {
    pub path: PathBuf,
    pub digest: [u8; 32],
    pub table: RackTable,
}

/// The text of a file of at most `limit` bytes, refused before reading when larger, and the
/// SHA-256 of its bytes; errors start with `what`.
fn read_text(path: &Path, limit: u64, what: &str) -> Result<(String, [u8; 32]), String> {
    let file = File::open(path).map_err(|e| format!("{what}: cannot open: {e}"))?;
    let len = file.metadata().map_err(|e| format!("{what}: {e}"))?.len();
    if len > limit {
        return Err(format!(
            "{what}: {len} bytes exceeds the {limit}-byte limit"
        ));
    }
    let mut bytes = Vec::with_capacity(len as usize);
    // The limit holds even if the file grows between the size check and the read.
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("{what}: cannot read: {e}"))?;
    if bytes.len() as u64 > limit {
        return Err(format!("{what}: exceeds the {limit}-byte limit"));
    }
    let digest = Sha256::digest(&bytes).into();
    let text = String::from_utf8(bytes).map_err(|_| format!("{what}: not UTF-8"))?;
    Ok((text, digest))
}

pub fn load_table(path: &Path) -> Result<LoadedTable, String> {
    let what = format!("rack table {}", path.display());
    let (text, digest) = read_text(path, MAX_TABLE_BYTES, &what)?;
    let table = RackTable::from_json_str(&text).map_err(|e| format!("{what}: {e}"))?;
    Ok(LoadedTable {
        path: path.to_path_buf(),
        digest,
        table,
    })
}

/// A parsed `.tir` file with where it came from and the SHA-256 of its bytes (the FMU
/// state records the digest, as for the table).
#[derive(Clone, Debug)]
pub struct LoadedTire {
    pub path: PathBuf,
    pub digest: [u8; 32],
    pub model: MagicFormula,
}

pub fn load_tire(path: &Path) -> Result<LoadedTire, String> {
    let what = format!("tire file {}", path.display());
    let (text, digest) = read_text(path, MAX_TIR_BYTES as u64, &what)?;
    let model = MagicFormula::from_tir_text(&text).map_err(|e| format!("{what}: {e}"))?;
    Ok(LoadedTire {
        path: path.to_path_buf(),
        digest,
        model,
    })
}

#[cfg(test)]
mod tests {
    use super::PathStyle::{Unix, Windows};
    use super::*;

    fn assert_parses(style: PathStyle, cases: &[(&str, &str)]) {
        for (uri, want) in cases {
            assert_eq!(local_path(uri, style).as_deref(), Ok(*want), "{uri}");
        }
    }

    fn assert_refused(style: PathStyle, cases: &[(&str, &str)]) {
        for (uri, reason) in cases {
            let e = local_path(uri, style).unwrap_err();
            assert!(e.contains(reason), "{uri}: {e}");
        }
    }

    #[test]
    fn windows_file_uris_become_drive_or_unc_paths() {
        assert_parses(
            Windows,
            &[
                ("file:///C:/dir", "C:/dir"),
                ("file:/C:/dir", "C:/dir"),
                ("file://localhost/C:/dir/", "C:/dir/"),
                ("file:///c:/Program%20Files/x%25y", "c:/Program Files/x%y"),
                ("file:///C|/dir", "C:/dir"),
                ("file:///C:", "C:/"),
                ("file:///Z:\\tmp\\r", "Z:\\tmp\\r"),
                ("file://server/share/dir", "//server/share/dir"),
                ("file:////server/share/dir", "//server/share/dir"),
                ("C:\\fmu\\resources", "C:\\fmu\\resources"),
                ("C:/fmu/resources", "C:/fmu/resources"),
                (
                    "\\\\server\\share\\resources",
                    "\\\\server\\share\\resources",
                ),
            ],
        );
    }

    #[test]
    fn windows_refuses_uris_without_drive_or_share() {
        assert_refused(
            Windows,
            &[
                ("file:///dir", "no drive letter"),
                ("file:///C:dir", "no drive letter"),
                ("file://server", "no share"),
                ("C:relative", "not an absolute path"),
                ("\\dir", "not an absolute path"),
                ("/dir", "not an absolute path"),
                ("http://example.com/r", "not a file: URI"),
                ("file:///C:/%zz", "bad percent escape"),
            ],
        );
    }

    #[test]
    fn unix_file_uris_keep_their_rules() {
        assert_parses(
            Unix,
            &[
                ("file:/tmp/r", "/tmp/r"),
                ("file:///tmp/a%20b", "/tmp/a b"),
                ("file://localhost/tmp/r", "/tmp/r"),
                ("/tmp/r", "/tmp/r"),
            ],
        );
        assert_refused(
            Unix,
            &[
                ("file:C:/dir", "no absolute path"),
                ("file://server/share", "remote host"),
                ("C:\\dir", "not an absolute path"),
            ],
        );
    }

    #[test]
    fn file_settings_split_into_absolute_and_relative() {
        for setting in [
            "C:\\t\\table.json",
            "C:/t/table.json",
            "\\\\srv\\share\\t.json",
            "file:///C:/t.json",
        ] {
            assert!(
                matches!(absolute_file_path(setting, Windows), Ok(Some(_))),
                "{setting}"
            );
        }
        for setting in ["rack_table_force.json", "sub\\t.json", "sub/t.json"] {
            assert_eq!(absolute_file_path(setting, Windows), Ok(None), "{setting}");
        }
        let e = absolute_file_path("C:t.json", Windows).unwrap_err();
        assert!(e.contains("current folder"), "{e}");
        assert_eq!(absolute_file_path("C:\\t.json", Unix), Ok(None));
        assert_eq!(
            absolute_file_path("/t/table.json", Unix),
            Ok(Some("/t/table.json".to_string()))
        );
    }
}
