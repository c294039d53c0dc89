//! From text to a typed file: TOML parsing, the deep merge over the
//! embedded paper scenario, `--set KEY=VALUE` overrides (each key once, one
//! value each) and typing with `serde_path_to_error`, so errors name the
//! dotted key path; and the size-limited read of a scenario file.

use super::error::ScenarioError;
use super::file::ScenarioFile;
use std::path::Path;

/// Parse TOML text into a table; a syntax error names the source and the
/// line/column.
pub fn parse_toml(text: &str, source_name: &str) -> Result<toml::Table, ScenarioError> {
    text.parse::<toml::Table>()
        .map_err(|e| ScenarioError::Syntax {
            source_name: source_name.to_string(),
            message: e.to_string().trim_end().replace('\n', " | "),
        })
}

/// Deep-merge `over` into `base` (tables merge key by key; any other value replaces).
pub fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Apply one `--set KEY=VALUE` override. `KEY` is a dotted path, with `[i]`
/// for one element of an existing array (`gyro.fixed_drift_deg_h[1]=4`);
/// `VALUE` is parsed as a TOML value, falling back to a plain string.
pub fn apply_override(root: &mut toml::Table, arg: &str) -> Result<(), ScenarioError> {
    let oerr = |m: &str| ScenarioError::Override {
        arg: arg.to_string(),
        message: m.to_string(),
    };
    if arg.contains(['\n', '\r']) {
        return Err(oerr(
            "the value contains a line break; give one KEY=VALUE per --set",
        ));
    }
    let (key, raw) = arg
        .split_once('=')
        .ok_or_else(|| oerr("expected KEY=VALUE, e.g. gyro.period_ms=32.768"))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
        return Err(oerr(
            "the key must be a dotted path like control.orbit_rate_compensation",
        ));
    }
    let raw = raw.trim();
    let value = match format!("v = {raw}").parse::<toml::Table>() {
        Ok(mut t) if t.len() == 1 => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(raw.to_string())),
        Ok(_) => return Err(oerr("the value must be a single TOML value")),
        Err(_) if looks_like_integer(raw) => {
            return Err(ScenarioError::Range {
                key: key.to_string(),
                value: raw.to_string(),
                allowed: "an integer in -9223372036854775808 ..= 9223372036854775807 \
                          (TOML integers are 64-bit)"
                    .into(),
            })
        }
        Err(_) => toml::Value::String(raw.to_string()),
    };
    let (parts, index) = super::dispersions::parse_key(key).map_err(|m| oerr(&m))?;
    super::dispersions::set_path(root, &parts, index, value).map_err(|m| oerr(&m))
}

/// Digits with an optional sign (and `_` separators), as TOML writes integers.
fn looks_like_integer(raw: &str) -> bool {
    let digits = raw.strip_prefix(['+', '-']).unwrap_or(raw);
    !digits.is_empty()
        && digits.chars().all(|c| c.is_ascii_digit() || c == '_')
        && digits.chars().next().is_some_and(|c| c.is_ascii_digit())
}

/// Error unless every `--set` key is given once.
pub(crate) fn check_override_keys(overrides: &[String]) -> Result<(), ScenarioError> {
    let mut seen: std::collections::BTreeMap<String, &str> = Default::default();
    for o in overrides {
        let Some((key, _)) = o.split_once('=') else {
            continue; // apply_override names the malformed one
        };
        let key: Vec<&str> = key.split('.').map(str::trim).collect();
        let key = key.join(".");
        if let Some(first) = seen.insert(key.clone(), o) {
            return Err(ScenarioError::Override {
                arg: o.to_string(),
                message: format!(
                    "the key `{}` is already set by --set `{}`; give each key once",
                    key, first
                ),
            });
        }
    }
    Ok(())
}

/// Type a merged table into a [`ScenarioFile`]; errors carry the key path.
pub fn type_table(table: toml::Table) -> Result<ScenarioFile, ScenarioError> {
    let value = toml::Value::Table(table);
    serde_path_to_error::deserialize::<_, ScenarioFile>(value).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner().to_string();
        let inner = inner.trim_end().replace('\n', " | ");
        let key = if path == "." { String::new() } else { path };
        ScenarioError::Type {
            key,
            message: inner,
        }
    })
}

/// Largest scenario file read, bytes (the paper's is 12 kB).
pub const MAX_SCENARIO_BYTES: u64 = 10 * 1024 * 1024;

/// Read a scenario file of at most [`MAX_SCENARIO_BYTES`], refusing a
/// larger one before parsing. Only a regular file is read: a FIFO, a device
/// (`/dev/zero`, a terminal) or a folder is refused at once, without blocking.
/// Opens `p` for reading only if it is a regular file. The open does not
/// block (a FIFO without a writer would wait for ever, and a signal would not
/// end the wait), and the kind is checked on the opened handle.
fn open_regular(p: &Path) -> Result<std::fs::File, String> {
    use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(p)
        .map_err(|e| e.to_string())?;
    let kind = file.metadata().map_err(|e| e.to_string())?.file_type();
    if kind.is_file() {
        return Ok(file);
    }
    let what = if kind.is_dir() {
        "a folder"
    } else if kind.is_fifo() {
        "a FIFO (named pipe)"
    } else if kind.is_char_device() || kind.is_block_device() {
        "a device"
    } else {
        "not a regular file"
    };
    Err(format!("{what}; a scenario must be a regular TOML file"))
}

/// Read a scenario file, refusing one over [`MAX_SCENARIO_BYTES`] or not a regular file.
pub fn read_limited(p: &Path) -> Result<String, ScenarioError> {
    use std::io::Read;
    let io = |message: String| ScenarioError::Io {
        path: p.display().to_string(),
        message,
    };
    let file = open_regular(p).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(MAX_SCENARIO_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| io(e.to_string()))?;
    if bytes.len() as u64 > MAX_SCENARIO_BYTES {
        return Err(io(format!(
            "larger than {} MB, the limit for a scenario file (refused before parsing)",
            MAX_SCENARIO_BYTES >> 20
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        io(format!(
            "not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ))
    })
}
