//! Reading `.tir` tire property files (MF-Tyre / PAC2002 style, as CarSim, CarMaker, Adams
//! and Simulink's Vehicle Dynamics Blockset write them).
//!
//! The INI-like layer (`[SECTION]` headers, `KEY = value` lines, `$` and `!` comments, also
//! after a value) is the `configparser` crate; keys and section names are case-insensitive,
//! and a repeated key keeps its last value. This module adds what a tire file needs on top:
//! numbers looked up per section, each defect with its own [`TirError`], and no panic on
//! any input.

use std::collections::HashMap;
use std::fmt;

use configparser::ini::Ini;

/// Files above this size are refused before parsing (a complete MF 6.2 file with comments
/// is about 30 kB).
pub const MAX_TIR_BYTES: usize = 1024 * 1024;

/// Why a `.tir` file was refused. Each defect has its own variant so that a host's log says
/// exactly what to fix.
#[derive(Clone, Debug, PartialEq)]
pub enum TirError {
    /// The INI layer refused the text (e.g. a `[` without `]`, a line `= value`).
    Syntax(String),
    /// More than [`MAX_TIR_BYTES`].
    TooLarge(usize),
    /// A key the model needs is absent from its section.
    MissingKey { section: String, key: String },
    /// A key is present but its value is not a finite number.
    NotANumber {
        section: String,
        key: String,
        value: String,
    },
    /// A number (or a quantity derived from the file, named in `what`) outside its range.
    OutOfRange {
        what: String,
        value: f64,
        min: f64,
        max: f64,
    },
    /// `FITTYP` names a Magic Formula version this reader does not evaluate.
    UnknownFittyp(f64),
}

impl fmt::Display for TirError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TirError::Syntax(e) => write!(f, "not a readable .tir file: {e}"),
            TirError::TooLarge(n) => {
                write!(f, "{n} bytes exceeds the {MAX_TIR_BYTES}-byte limit")
            }
            TirError::MissingKey { section, key } => {
                write!(f, "missing key {key} in section [{section}]")
            }
            TirError::NotANumber {
                section,
                key,
                value,
            } => write!(f, "[{section}] {key} = \"{value}\" is not a finite number"),
            TirError::OutOfRange {
                what,
                value,
                min,
                max,
            } => write!(f, "{what} = {value} outside [{min}, {max}]"),
            TirError::UnknownFittyp(v) => write!(
                f,
                "FITTYP = {v} is not a supported Magic Formula version (6 or 21: MF 5.2 / \
                 PAC2002; 61, 62: MF 6.1, 6.2)"
            ),
        }
    }
}

impl std::error::Error for TirError {}

/// A parsed `.tir` file: the value text of every key, per section (names lower-cased).
#[derive(Clone, Debug)]
pub struct TirFile {
    sections: HashMap<String, HashMap<String, Option<String>>>,
}

impl TirFile {
    pub fn parse(text: &str) -> Result<TirFile, TirError> {
        if text.len() > MAX_TIR_BYTES {
            return Err(TirError::TooLarge(text.len()));
        }
        let mut ini = Ini::new();
        ini.set_comment_symbols(&['$', '!']);
        ini.set_inline_comment_symbols(Some(&['$', '!']));
        let sections = ini.read(text.to_string()).map_err(TirError::Syntax)?;
        Ok(TirFile { sections })
    }

    /// The raw value text of `key` in `section`, quotes removed; `None` if absent.
    pub fn text(&self, section: &str, key: &str) -> Option<&str> {
        let value = self
            .sections
            .get(&section.to_ascii_lowercase())?
            .get(&key.to_ascii_lowercase())?;
        Some(
            value
                .as_deref()
                .unwrap_or("")
                .trim()
                .trim_matches('\'')
                .trim_matches('"'),
        )
    }

    /// `key` in `section` as a finite number; `None` if absent.
    pub fn optional(&self, section: &str, key: &str) -> Result<Option<f64>, TirError> {
        let Some(text) = self.text(section, key) else {
            return Ok(None);
        };
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            _ => Err(TirError::NotANumber {
                section: section.to_string(),
                key: key.to_string(),
                value: text.chars().take(40).collect(),
            }),
        }
    }

    /// `key` in `section` as a finite number, which must be present.
    pub fn required(&self, section: &str, key: &str) -> Result<f64, TirError> {
        self.optional(section, key)?
            .ok_or_else(|| TirError::MissingKey {
                section: section.to_string(),
                key: key.to_string(),
            })
    }

    /// `key` in `section`, or `default` when the file does not give it.
    pub fn or(&self, section: &str, key: &str, default: f64) -> Result<f64, TirError> {
        Ok(self.optional(section, key)?.unwrap_or(default))
    }
}

/// `value` inside [min, max], else [`TirError::OutOfRange`] naming `what`.
pub fn in_range(what: &str, value: f64, min: f64, max: f64) -> Result<f64, TirError> {
    if (min..=max).contains(&value) {
        Ok(value)
    } else {
        Err(TirError::OutOfRange {
            what: what.to_string(),
            value,
            min,
            max,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "\
[MDI_HEADER]
FILE_TYPE                ='tir'
FILE_VERSION             =3.0
$---------------------------------------------------------------model
[MODEL]
! a bang comment
FITTYP                   = 6                  $Magic Formula Version number
TYRESIDE                 = 'LEFT'
[vertical]
fnomin = 4.33e3 $ lower-case keys and sections are the same keys
[LATERAL_COEFFICIENTS]
PCY1                     = 1.4$no space before the comment
PDY1 = abc
PEY1 = NaN
[SHAPE]
{radial width}
 1.0    0.0
";

    #[test]
    fn reads_sections_keys_numbers_and_comments() {
        let f = TirFile::parse(TEXT).unwrap();
        assert_eq!(f.required("MODEL", "FITTYP").unwrap(), 6.0);
        assert_eq!(f.text("model", "tyreside"), Some("LEFT"));
        assert_eq!(f.required("VERTICAL", "FNOMIN").unwrap(), 4330.0);
        assert_eq!(f.required("LATERAL_COEFFICIENTS", "PCY1").unwrap(), 1.4);
        assert_eq!(f.or("LATERAL_COEFFICIENTS", "PEY2", -0.5).unwrap(), -0.5);
    }

    #[test]
    fn each_defect_has_its_own_error() {
        let f = TirFile::parse(TEXT).unwrap();
        assert!(matches!(
            f.required("LATERAL_COEFFICIENTS", "PKY1"),
            Err(TirError::MissingKey { .. })
        ));
        // A key in another section is not the key.
        assert!(matches!(
            f.required("LONGITUDINAL_COEFFICIENTS", "PCY1"),
            Err(TirError::MissingKey { .. })
        ));
        for key in ["PDY1", "PEY1"] {
            let e = f.required("LATERAL_COEFFICIENTS", key).unwrap_err();
            assert!(matches!(e, TirError::NotANumber { .. }), "{key}: {e}");
        }
        assert!(matches!(
            TirFile::parse("[MODEL\nFITTYP = 6"),
            Err(TirError::Syntax(_))
        ));
        assert!(matches!(
            TirFile::parse("[MODEL]\n = 6"),
            Err(TirError::Syntax(_))
        ));
        let big = " ".repeat(MAX_TIR_BYTES + 1);
        assert!(matches!(TirFile::parse(&big), Err(TirError::TooLarge(_))));
        assert!(in_range("FNOMIN", 50.0, 100.0, 1e5).is_err());
        assert_eq!(in_range("FNOMIN", 4000.0, 100.0, 1e5), Ok(4000.0));
    }

    #[test]
    fn hostile_text_never_panics() {
        // Binary noise, lone brackets, NUL, CR line ends, unicode: an error or a file, never a panic.
        let cases: [&str; 7] = [
            "\0\0\0",
            "]]]][[[",
            "[A]\r\nK = 1\r\n",
            "[Ä]\nΩ = ∞",
            "=",
            "[]\n[]\nx",
            "[S]\nK = 1e999",
        ];
        for c in cases {
            if let Ok(f) = TirFile::parse(c) {
                let _ = f.optional("S", "K");
                let _ = f.optional("A", "K");
            }
        }
        let f = TirFile::parse("[S]\nK = 1e999").unwrap();
        assert!(matches!(
            f.required("S", "K"),
            Err(TirError::NotANumber { .. })
        ));
        let f = TirFile::parse("[A]\r\nK = 1\r\n").unwrap();
        assert_eq!(f.required("A", "K").unwrap(), 1.0);
    }
}
