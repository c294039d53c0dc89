//! The Monte Carlo's durable per-run records: `mc_records.jsonl`.
//!
//! A campaign's journal is one JSON object per line:
//! * line 1, the header: `{"campaign": {...}}`: the format, the nadir
//!   version, the scenario's FNV-1a 64 hash (of its effective TOML), the
//!   seed of run 0, the number of runs and whether the no-compensation
//!   twin runs;
//! * then one line per finished run, in the order they finished:
//!   `{"run": {...}}`: its index, seed, p99.73 metrics, NEES/NIS means and
//!   counts and claim verdicts; run 0's record also carries the claims
//!   table's texts.
//!
//! Each record is appended and flushed to disk (`sync_data`) as its run
//! finishes ([`crate::outputs::outdir::Journal`]), so a campaign killed at any point
//! keeps every finished run; a partial last line (a kill during a write)
//! is ignored when read and cut when the journal is reopened.
//!
//! Numbers survive the round trip bit for bit: finite values are written
//! as shortest round-trip decimals and parsed exactly (serde_json's
//! `float_roundtrip`), NaN and infinities as the strings `"NaN"`, `"inf"`,
//! `"-inf"` ([`Num`]). So a summary aggregated from records read back
//! equals one aggregated from the runs in memory.
//!
//! Verified by `crates/sim/tests/mc.rs` (resume after an interruption gives
//! the uninterrupted `mc_summary.json`; header mismatches are refused).

use crate::mc::{McRun, RunClaim, Shard, P9973};
use crate::metrics::summary::ScenarioInfo;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::BTreeMap;
use std::path::Path;

/// The journal's file name.
pub const RECORDS_FILE: &str = "mc_records.jsonl";
/// How every journal begins (its header line's first bytes): how the output
/// folder knows a journal in it is nadir's.
pub const JOURNAL_MAGIC: &str = "{\"campaign\":{\"format\":\"nadir-mc-records/1\"";
const FORMAT: &str = "nadir-mc-records/1";

/// An f64 that keeps NaN and infinities through JSON.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl Serialize for Num {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let v = self.0;
        if v.is_finite() {
            s.serialize_f64(v)
        } else if v.is_nan() {
            s.serialize_str("NaN")
        } else if v > 0.0 {
            s.serialize_str("inf")
        } else {
            s.serialize_str("-inf")
        }
    }
}

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Num, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            F(f64),
            S(String),
        }
        match Raw::deserialize(d)? {
            Raw::F(v) => Ok(Num(v)),
            Raw::S(s) => match s.as_str() {
                "NaN" => Ok(Num(f64::NAN)),
                "inf" => Ok(Num(f64::INFINITY)),
                "-inf" => Ok(Num(f64::NEG_INFINITY)),
                _ => Err(serde::de::Error::custom(format!("not a number: {s:?}"))),
            },
        }
    }
}

/// What identifies a campaign: records of another campaign are never mixed in.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CampaignKey {
    /// `nadir-mc-records/1`.
    pub format: String,
    /// nadir version.
    pub nadir_version: String,
    /// FNV-1a 64 of the effective scenario TOML, hex.
    pub scenario_fnv1a64: String,
    /// Seed of run 0.
    pub seed_base: u64,
    /// Number of runs.
    pub runs: usize,
    /// Whether each run has its no-compensation twin.
    pub compare_no_compensation: bool,
    /// The shard whose runs this journal holds (`nadir mc --shard K/N`);
    /// none: the whole campaign.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    /// Where the scenario came from (its files), as `mc_summary.json` names it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario_source: Option<String>,
    /// The effective scenario TOML whose hash is `scenario_fnv1a64`: what
    /// `nadir merge` rebuilds the scenario from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario_toml: Option<String>,
}

impl CampaignKey {
    /// The key of a campaign of the scenario `info`.
    pub fn new(info: &ScenarioInfo, seed_base: u64, runs: usize, compare: bool) -> Self {
        CampaignKey {
            format: FORMAT.into(),
            nadir_version: env!("CARGO_PKG_VERSION").into(),
            scenario_fnv1a64: info.fnv1a64.clone(),
            seed_base,
            runs,
            compare_no_compensation: compare,
            shard: None,
            scenario_source: Some(info.source.clone()),
            scenario_toml: Some(info.toml.clone()),
        }
    }

    /// The same campaign, restricted to `shard`.
    pub fn with_shard(mut self, shard: Option<Shard>) -> Self {
        self.shard = shard;
        self
    }

    /// The first difference from `other`, in the words of the option to
    /// change ("--runs 20 (the records have 10)"), or `None` if equal.
    pub fn difference(&self, recorded: &CampaignKey) -> Option<String> {
        if self.format != recorded.format || self.nadir_version != recorded.nadir_version {
            return Some(format!(
                "the records were written by nadir {} ({}), this is nadir {}",
                recorded.nadir_version, recorded.format, self.nadir_version
            ));
        }
        if self.scenario_fnv1a64 != recorded.scenario_fnv1a64 {
            return Some(format!(
                "the scenario differs (FNV-1a {} here, {} in the records): pass the same \
                 scenario file and --set overrides",
                self.scenario_fnv1a64, recorded.scenario_fnv1a64
            ));
        }
        if self.seed_base != recorded.seed_base {
            return Some(format!(
                "--seed-base {} (the records have {})",
                self.seed_base, recorded.seed_base
            ));
        }
        if self.runs != recorded.runs {
            return Some(format!(
                "--runs {} (the records have {})",
                self.runs, recorded.runs
            ));
        }
        if self.compare_no_compensation != recorded.compare_no_compensation {
            return Some(format!(
                "--compare {} (the records have {})",
                if self.compare_no_compensation {
                    "given"
                } else {
                    "not given"
                },
                if recorded.compare_no_compensation {
                    "it"
                } else {
                    "none"
                }
            ));
        }
        if self.shard != recorded.shard {
            let name = |s: Option<Shard>| s.map_or("none".to_string(), |s| s.to_string());
            return Some(format!(
                "--shard {} (the records are of shard {})",
                name(self.shard),
                name(recorded.shard)
            ));
        }
        None
    }
}

/// (claim, paper value, unit, statistic) of each claims-table row.
pub type ClaimTexts = Vec<(String, String, String, String)>;

/// One finished run as recorded.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunRecord {
    /// Run index.
    pub run: usize,
    /// Its seed.
    pub seed: u64,
    /// Loop wall time (both runs with the twin), s.
    pub wall_time_s: Num,
    /// p99.73 of estimation error, residual drift, pointing error, drift
    /// rate (x, y, z each).
    pub p9973: [Num; 12],
    /// NEES mean, its count; ES NIS mean, count; DSS NIS mean, count.
    pub nees_mean: Num,
    /// NEES samples.
    pub nees_n: u64,
    /// ES NIS mean.
    pub es_nis_mean: Num,
    /// ES NIS samples.
    pub es_nis_n: u64,
    /// DSS NIS mean.
    pub dss_nis_mean: Num,
    /// DSS NIS samples.
    pub dss_nis_n: u64,
    /// FDIR alarms raised (absent in a journal written before it was recorded: 0).
    #[serde(default)]
    pub fdir_alarms: u32,
    /// (id, value, verdict) per claim.
    pub claims: Vec<(String, Num, String)>,
    /// The claims table's texts (run 0 only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub claim_texts: Option<ClaimTexts>,
    /// The values drawn for the scenario's dispersions, in key order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub draws: Vec<Num>,
}

fn verdict_static(v: &str) -> &'static str {
    match v {
        "pass" => "pass",
        "FAIL" => "FAIL",
        _ => "skipped",
    }
}

impl RunRecord {
    /// The record of a run.
    pub fn of(r: &McRun, texts: Option<&ClaimTexts>) -> RunRecord {
        let p9973 = r.p9973.flat().map(Num);
        RunRecord {
            run: r.run,
            seed: r.seed,
            wall_time_s: Num(r.wall_time_s),
            p9973,
            nees_mean: Num(r.nees_mean),
            nees_n: r.nees_n,
            es_nis_mean: Num(r.es_nis_mean),
            es_nis_n: r.es_nis_n,
            dss_nis_mean: Num(r.dss_nis_mean),
            dss_nis_n: r.dss_nis_n,
            fdir_alarms: r.fdir_alarms,
            claims: r
                .claims
                .iter()
                .map(|c| (c.id.clone(), Num(c.value), c.verdict.to_string()))
                .collect(),
            claim_texts: texts.cloned(),
            draws: r.draws.iter().copied().map(Num).collect(),
        }
    }

    /// Back to the run.
    pub fn to_run(&self) -> McRun {
        McRun {
            run: self.run,
            seed: self.seed,
            wall_time_s: self.wall_time_s.0,
            p9973: P9973::from_flat(self.p9973.map(|n| n.0)),
            nees_mean: self.nees_mean.0,
            nees_n: self.nees_n,
            es_nis_mean: self.es_nis_mean.0,
            es_nis_n: self.es_nis_n,
            dss_nis_mean: self.dss_nis_mean.0,
            dss_nis_n: self.dss_nis_n,
            fdir_alarms: self.fdir_alarms,
            claims: self
                .claims
                .iter()
                .map(|(id, v, verdict)| RunClaim {
                    id: id.clone(),
                    value: v.0,
                    verdict: verdict_static(verdict),
                })
                .collect(),
            draws: self.draws.iter().map(|n| n.0).collect(),
        }
    }
}

#[derive(Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Line {
    Campaign(CampaignKey),
    Run(Box<RunRecord>),
}

/// The header line.
pub fn header_line(key: &CampaignKey) -> Vec<u8> {
    serde_json::to_vec(&Line::Campaign(key.clone())).unwrap_or_default()
}

/// A record line.
pub fn record_line(r: &RunRecord) -> Vec<u8> {
    serde_json::to_vec(&Line::Run(Box::new(r.clone()))).unwrap_or_default()
}

/// The records could not be read: the file, the line (1-based, when one
/// is at fault) and what is wrong.
#[derive(Debug, thiserror::Error)]
#[error("cannot read the campaign records `{path}`{}: {message}", line.map_or(String::new(), |n| format!(" line {n}")))]
pub struct RecordsError {
    /// The journal.
    pub path: String,
    /// The line at fault.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

/// A journal read back.
#[derive(Debug, Default)]
pub struct Journal {
    /// Its header.
    pub key: Option<CampaignKey>,
    /// Records by run index (the first of duplicates).
    pub records: BTreeMap<usize, RunRecord>,
    /// Run indices recorded more than once.
    pub duplicates: Vec<usize>,
}

/// Read a journal; a partial last line is ignored, any other bad line is an
/// error naming the file and line.
pub fn read(path: &Path) -> Result<Journal, RecordsError> {
    let err = |line: Option<usize>, message: String| RecordsError {
        path: path.display().to_string(),
        line,
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| err(None, e.to_string()))?;
    let complete_lines = match text.rfind('\n') {
        Some(i) => &text[..=i],
        None => "",
    };
    let mut j = Journal::default();
    for (n, line) in complete_lines.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let parsed: Line = serde_json::from_str(line)
            .map_err(|e| err(Some(n + 1), format!("not a nadir record ({e})")))?;
        match parsed {
            Line::Campaign(k) if n == 0 => j.key = Some(k),
            Line::Campaign(_) => {
                return Err(err(Some(n + 1), "a second campaign header".into()));
            }
            Line::Run(r) => {
                let run = r.run;
                if let std::collections::btree_map::Entry::Vacant(e) = j.records.entry(run) {
                    e.insert(*r);
                } else {
                    j.duplicates.push(run);
                }
            }
        }
    }
    Ok(j)
}
