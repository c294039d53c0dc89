//! Scenario errors and the checks that raise them: one error type, one
//! helper that shows every field short ([`clip`]), and the range checks
//! every section uses ([`check`], [`check_pos`], [`check_arr`]), so each
//! key is checked in one place, against one range, and named as written.

use nadir_truth::sensors::gyro::SensorConfigError;

/// Errors raised while reading, overriding, typing or validating a scenario.
///
/// The fields hold the full text; the message (`Display`) shows each through [`clip`], so a
/// long value in the input (a 10 000-character string, key or `--set` argument) cannot make
/// the message long: at most [`CLIP_FIELD_CHARS`] characters per field.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario file `{}`: {}", clip(.path), clip(.message))]
    Io {
        /// File path.
        path: String,
        /// OS error text.
        message: String,
    },
    /// The text is not valid TOML.
    #[error("scenario `{}` is not valid TOML: {}", clip(.source_name), clip(.message))]
    Syntax {
        /// File name (or `--set`).
        source_name: String,
        /// Parser message with line and column.
        message: String,
    },
    /// A key is unknown or its value has the wrong type.
    #[error("scenario key `{}`: {}", clip(.key), clip(.message))]
    Type {
        /// Dotted key path.
        key: String,
        /// What was wrong.
        message: String,
    },
    /// A value is outside its allowed range.
    #[error(
        "scenario key `{}` = {} is out of range (allowed: {})",
        clip(.key),
        clip(.value),
        clip(.allowed)
    )]
    Range {
        /// Dotted key path.
        key: String,
        /// The rejected value as written.
        value: String,
        /// The allowed range in words.
        allowed: String,
    },
    /// A `--set` argument is malformed.
    #[error("--set `{}`: {}", clip(.arg), clip(.message))]
    Override {
        /// The argument as given.
        arg: String,
        /// What was wrong.
        message: String,
    },
    /// A key error, with the scenario file that set the key (when several were merged).
    #[error("{inner} (set in `{}`)", clip(.file))]
    InFile {
        /// The file that set the key last.
        file: String,
        /// The error.
        inner: Box<ScenarioError>,
    },
}

/// Longest quoted value (between backticks or double quotes) or unquoted word (run without
/// whitespace) that [`clip`] shows, in characters.
pub const CLIP_QUOTED_CHARS: usize = 80;

/// Longest field of a [`ScenarioError`] message, in characters (see [`clip`]).
pub const CLIP_FIELD_CHARS: usize = 1000;

/// A field of an error message as shown: every quoted value (between backticks or double
/// quotes; an unclosed quote runs to the end) and every unquoted word longer than
/// [`CLIP_QUOTED_CHARS`] characters is cut there, with an ellipsis (`…`); then the whole is
/// cut at [`CLIP_FIELD_CHARS`] characters likewise; control characters are escaped (`\n`),
/// so a message is one line. Short text is unchanged. The one helper every
/// [`ScenarioError`] variant's message goes through.
pub fn clip(s: &str) -> std::borrow::Cow<'_, str> {
    let long_run = |s: &str| {
        let (mut quote, mut run) = (None, 0usize);
        for c in s.chars() {
            match quote {
                Some(q) if c == q => (quote, run) = (None, 0),
                None if c == '`' || c == '"' => (quote, run) = (Some(c), 0),
                None if c.is_whitespace() => run = 0,
                _ => run += 1,
            }
            if run > CLIP_QUOTED_CHARS {
                return true;
            }
        }
        false
    };
    if s.chars().count() <= CLIP_FIELD_CHARS && !long_run(s) && !s.chars().any(char::is_control) {
        return std::borrow::Cow::Borrowed(s);
    }
    let mut out = String::new();
    let (mut quote, mut run, mut n) = (None, 0usize, 0usize);
    for c in s.chars() {
        let keep = match quote {
            Some(q) if c == q => {
                (quote, run) = (None, 0);
                true
            }
            None if c == '`' || c == '"' => {
                (quote, run) = (Some(c), 0);
                true
            }
            None if c.is_whitespace() => {
                run = 0;
                true
            }
            _ => {
                run += 1;
                if run == CLIP_QUOTED_CHARS + 1 {
                    out.push('…');
                    n += 1;
                }
                run <= CLIP_QUOTED_CHARS
            }
        };
        if keep {
            if n + 1 >= CLIP_FIELD_CHARS {
                out.push('…');
                break;
            }
            if c.is_control() {
                out.extend(c.escape_default()); // one line: `\n`, not a line break
            } else {
                out.push(c);
            }
            n += 1;
        }
    }
    std::borrow::Cow::Owned(out)
}

impl ScenarioError {
    /// The dotted key path the error is about, when there is one.
    pub fn key(&self) -> Option<&str> {
        match self {
            ScenarioError::Type { key, .. } | ScenarioError::Range { key, .. } => Some(key),
            ScenarioError::InFile { inner, .. } => inner.key(),
            _ => None,
        }
    }
}

pub(crate) fn range_err(key: &str, value: impl std::fmt::Display, allowed: &str) -> ScenarioError {
    ScenarioError::Range {
        key: key.to_string(),
        value: short_value(&value.to_string()),
        allowed: allowed.to_string(),
    }
}

/// An upper limit in [`short_limit`]'s digits, rounded down so that the
/// number shown is itself allowed (30.517578 Hz reads 30.51, not 30.52).
pub fn short_upper_limit(v: f64) -> String {
    if !v.is_finite() || v <= 0.0 || !(1e-4..1e15).contains(&v) {
        return short_limit(v);
    }
    let scale = 10f64.powi(limit_decimals(v) as i32);
    let down = (v * scale).floor() / scale;
    short_number(if down > v { v } else { down })
}

/// A number as a user would write it: shortest round-trip decimal, in
/// scientific notation outside 1e-4 ≤ |v| < 1e15 (`1e308`, not 309
/// digits; `4e-10`; but `40000`).
pub fn short_number(v: f64) -> String {
    if v.is_finite() && v != 0.0 && !(1e-4..1e15).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The decimals that leave a limit 4 significant digits (none above 1000).
fn limit_decimals(v: f64) -> usize {
    (3 - v.abs().log10().floor() as i32).max(0) as usize
}

/// A limit for a message: at most 4 significant digits (`30.52`, `1.644e-4`).
pub fn short_limit(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    let digits = limit_decimals(v);
    let rounded: f64 = format!("{v:.digits$}").parse().unwrap_or(v);
    if (1e-4..1e15).contains(&v.abs()) {
        short_number(rounded)
    } else {
        format!("{v:.3e}")
            .replace(".000e", "e")
            .replace("00e", "e")
            .replace("0e", "e")
    }
}

/// A value for a message: numbers short ([`short_number`]), text clipped.
fn short_value(text: &str) -> String {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => short_number(v),
        _ => text.to_string(),
    }
}

/// `lo <= v <= hi` (and finite), else a range error.
pub(crate) fn check(key: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(range_err(
            key,
            v,
            &format!("{} ..= {}", short_limit(lo), short_limit(hi)),
        ))
    }
}

/// `lo < v <= hi` (and finite), else a range error.
pub(crate) fn check_pos(key: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() && v > lo && v <= hi {
        Ok(v)
    } else {
        Err(range_err(
            key,
            v,
            &format!("> {} and <= {}", short_limit(lo), short_limit(hi)),
        ))
    }
}

pub(crate) fn check_arr<const N: usize>(
    key: &str,
    v: &[f64; N],
    lo: f64,
    hi: f64,
) -> Result<[f64; N], ScenarioError> {
    for (i, x) in v.iter().enumerate() {
        check(&format!("{key}[{i}]"), *x, lo, hi)?;
    }
    Ok(*v)
}

/// A sensor model's own validation error, as a scenario range error.
pub(crate) fn sensor_err(e: SensorConfigError) -> ScenarioError {
    range_err(e.field, e.value, e.allowed)
}
