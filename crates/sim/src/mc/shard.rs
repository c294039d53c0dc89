//! Sharded campaigns: `nadir mc --shard K/N` and `nadir merge`.
//!
//! A campaign of R runs split into N shards: shard K (0-based, as Slurm's
//! `SLURM_ARRAY_TASK_ID` and Kubernetes' `JOB_COMPLETION_INDEX` count) runs
//! the contiguous indices `⌊K·R/N⌋ .. ⌊(K+1)·R/N⌋` with the same seeds the
//! unsharded campaign gives them (`seed_base + i`), and writes only their
//! durable records (`mc_records.jsonl`, [`super::campaign`]): a shard that
//! dies keeps every finished run and continues with `--resume`, like any
//! campaign.
//!
//! `nadir merge DIR... --out DIR` reads the journals, checks that they
//! belong to one campaign (format, nadir version, scenario hash, seed base,
//! runs, twin: the journal header), takes every run once, and aggregates
//! them exactly as the unsharded campaign does ([`super::run_campaign`]'s
//! own aggregation, in index order), so `mc_summary.json` and
//! `mc_runs.csv` equal the unsharded campaign's apart from the timing
//! fields (test `crates/sim/tests/mc.rs::sharded_campaign_merges_to_the_unsharded_summary`).
//! A run recorded twice (a shard rerun into a second folder) is kept once
//! when both records agree apart from their wall time, and named; two
//! records of one run that differ, runs that no folder holds, and records
//! of another campaign are errors that name the runs and the folders. The
//! scenario is rebuilt from the effective TOML in the journal header, and
//! its hash must match.

use super::campaign::{self, CampaignKey, RunRecord, RECORDS_FILE};
use super::{
    aggregate, collect_runs, open_campaign, opt_err, run_records, seeds_of, write_outputs, McError,
    McOptions, McReport, McSummary, RUNS_FILE, SUMMARY_FILE,
};
use crate::metrics::summary::ScenarioInfo;
use crate::outputs::outdir::{OpenOptions, OutputDir};
use crate::run::{ground, RunError};
use crate::scenario::{self, Scenario};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Shard `index` of `count` (`K/N`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// K, 0-based.
    pub index: usize,
    /// N.
    pub count: usize,
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// Parse `--shard K/N` for a campaign of `runs` runs: N in 1 ..= runs,
    /// K in 0 ..= N − 1.
    pub fn parse(text: &str, runs: usize) -> Result<Shard, McError> {
        let t = text.trim();
        let allowed = || {
            format!(
                "K/N with N in 1 ..= {runs} (--runs) and K in 0 ..= N-1 (array indices count \
                 from 0, as Slurm's and Kubernetes')"
            )
        };
        let (k, n) = t
            .split_once('/')
            .ok_or_else(|| opt_err("--shard", t, allowed()))?;
        let int = |s: &str| s.trim().parse::<usize>().ok();
        match (int(k), int(n)) {
            (Some(index), Some(count)) if count >= 1 && count <= runs && index < count => {
                Ok(Shard { index, count })
            }
            _ => Err(opt_err("--shard", t, allowed())),
        }
    }

    /// The run indices of this shard in a campaign of `runs` runs.
    pub fn range(&self, runs: usize) -> Range<usize> {
        let at = |k: usize| k * runs / self.count;
        at(self.index)..at(self.index + 1)
    }
}

/// What a shard did.
#[derive(Debug)]
pub struct ShardReport {
    /// The shard.
    pub shard: Shard,
    /// Its run indices.
    pub runs: Range<usize>,
    /// Runs taken from its records (`--resume`).
    pub resumed_runs: usize,
    /// The final output directory.
    pub out_dir: PathBuf,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// Worker threads used.
    pub jobs: usize,
    /// What the output folder's checks cleaned up or noticed.
    pub notes: Vec<String>,
}

/// Run `opts.shard`'s runs and journal their records into `opts.out_dir`
/// (nothing else is written: the summary is `nadir merge`'s).
pub fn run_shard_and_write(
    scn: &Scenario,
    opts: &McOptions,
    progress: &(dyn Fn(usize) + Sync),
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<ShardReport, McError> {
    let t0 = Instant::now();
    let shard = opts
        .shard
        .ok_or_else(|| opt_err("--shard", "none", "K/N".into()))?;
    let runs = shard.range(opts.runs);
    let mut c = open_campaign(scn, opts, &[RECORDS_FILE])?;
    let resumed_runs = c.done.len();
    let (records, jobs) = c.with_io(progress, stop, |io| {
        run_records(scn, opts, runs.clone(), io)
    })?;
    let seeds = seeds_of(opts);
    if let Some(i) = runs.clone().find(|i| !records.contains_key(i)) {
        return Err(McError::Run {
            run: i,
            seed: seeds[i],
            source: RunError::Panicked("its worker thread"),
        });
    }
    drop(c.journal);
    let (out_dir, notes) = c.dir.commit()?;
    Ok(ShardReport {
        shard,
        runs,
        resumed_runs,
        out_dir,
        wall_time_s: t0.elapsed().as_secs_f64(),
        jobs,
        notes,
    })
}

/// Options of `nadir merge`.
#[derive(Clone, Debug)]
pub struct MergeOptions {
    /// The shards' output folders.
    pub dirs: Vec<PathBuf>,
    /// Where `mc_summary.json` and `mc_runs.csv` go.
    pub out_dir: PathBuf,
    /// Write into a folder holding files nadir did not write.
    pub force: bool,
}

fn merge_err(message: String) -> McError {
    McError::Merge(message)
}

/// One folder's journal.
struct Source {
    dir: String,
    key: CampaignKey,
    records: BTreeMap<usize, RunRecord>,
}

fn read_source(dir: &Path) -> Result<(Source, Vec<usize>), McError> {
    let name = dir.display().to_string();
    let path = dir.join(RECORDS_FILE);
    if !path.is_file() {
        return Err(merge_err(format!(
            "`{name}` holds no campaign records ({RECORDS_FILE}): not the folder of a `nadir mc` \
             campaign or shard"
        )));
    }
    let j = campaign::read(&path)?;
    let key = j
        .key
        .ok_or_else(|| merge_err(format!("`{}` has no campaign header", path.display())))?;
    let src = Source {
        dir: name,
        key,
        records: j.records,
    };
    Ok((src, j.duplicates))
}

/// The campaign of `key`, whatever shard it is.
fn identity(key: &CampaignKey) -> CampaignKey {
    key.clone().with_shard(None)
}

/// A record as JSON without its wall time: two runs of one seed agree in
/// everything else, bit for bit.
fn result_bytes(r: &RunRecord) -> Vec<u8> {
    let mut r = r.clone();
    r.wall_time_s = campaign::Num(0.0);
    campaign::record_line(&r)
}

/// "3, 7..=9" for sorted indices (the first 20 ranges).
fn ranges(idx: &[usize]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && idx[j + 1] == idx[j] + 1 {
            j += 1;
        }
        out.push(if i == j {
            idx[i].to_string()
        } else {
            format!("{}..={}", idx[i], idx[j])
        });
        i = j + 1;
    }
    let n = out.len();
    if n > 20 {
        out.truncate(20);
        out.push(format!("… ({n} ranges)"));
    }
    out.join(", ")
}

/// Every run once, from every source: agreeing duplicates are noted,
/// disagreeing ones refused.
fn union(
    sources: &[Source],
    notes: &mut Vec<String>,
) -> Result<BTreeMap<usize, RunRecord>, McError> {
    let mut all: BTreeMap<usize, (RunRecord, &str)> = BTreeMap::new();
    let mut twice: Vec<usize> = Vec::new();
    for s in sources {
        for (i, r) in &s.records {
            match all.get(i) {
                None => {
                    all.insert(*i, (r.clone(), &s.dir));
                }
                Some((prev, dir)) if result_bytes(prev) == result_bytes(r) => {
                    let _ = dir;
                    twice.push(*i);
                }
                Some((_, dir)) => {
                    return Err(merge_err(format!(
                        "run {i} is recorded in `{dir}` and in `{}` with different results: \
                         merge only one of them (a shard rerun by another nadir build, or \
                         records edited by hand)",
                        s.dir
                    )))
                }
            }
        }
    }
    if !twice.is_empty() {
        twice.sort_unstable();
        twice.dedup();
        notes.push(format!(
            "runs {} are recorded in more than one folder with identical results: each kept once",
            ranges(&twice)
        ));
    }
    Ok(all.into_iter().map(|(i, (r, _))| (i, r)).collect())
}

/// Refuse runs beyond the campaign, seeds that are not `seed_base + i`, and
/// missing runs (named, with the shards they belong to when the folders
/// agree on a shard count).
fn check_complete(
    records: &BTreeMap<usize, RunRecord>,
    key: &CampaignKey,
    sources: &[Source],
) -> Result<(), McError> {
    if let Some((i, r)) = records
        .iter()
        .find(|(i, r)| **i >= key.runs || r.seed != key.seed_base + **i as u64)
    {
        return Err(merge_err(format!(
            "run {i} (seed {}) does not belong to a campaign of {} runs from seed {}",
            r.seed, key.runs, key.seed_base
        )));
    }
    let missing: Vec<usize> = (0..key.runs).filter(|i| !records.contains_key(i)).collect();
    if missing.is_empty() {
        return Ok(());
    }
    let counts: Vec<usize> = sources
        .iter()
        .filter_map(|s| s.key.shard.map(|h| h.count))
        .collect();
    let of_shards = match counts.first() {
        Some(&n) if counts.iter().all(|&c| c == n) => {
            let mut shards: Vec<String> = (0..n)
                .map(|index| Shard { index, count: n })
                .filter(|s| missing.iter().any(|i| s.range(key.runs).contains(i)))
                .map(|s| s.to_string())
                .collect();
            shards.dedup();
            format!(
                " (of shard {}: run it, or continue it with `nadir mc … --shard K/N --resume` in \
                 its folder)",
                shards.join(", ")
            )
        }
        _ => String::new(),
    };
    Err(merge_err(format!(
        "{} of the campaign's {} runs are missing from the folders given: runs {}{of_shards}",
        missing.len(),
        key.runs,
        ranges(&missing)
    )))
}

/// The campaign's scenario, rebuilt from the journal header's effective
/// TOML, its hash checked.
fn rebuild_scenario(key: &CampaignKey, dir: &str) -> Result<Scenario, McError> {
    let (Some(toml), Some(source)) = (&key.scenario_toml, &key.scenario_source) else {
        return Err(merge_err(format!(
            "the records in `{dir}` carry no scenario text (written by an older nadir): rerun \
             the campaign"
        )));
    };
    let bad = |e: String| merge_err(format!("the scenario of the records in `{dir}`: {e}"));
    let table =
        scenario::parse_toml(toml, "the records' scenario").map_err(|e| bad(e.to_string()))?;
    let scn = scenario::from_table(table, source)
        .and_then(|s| ground::prepare(&s))
        .map_err(|e| bad(e.to_string()))?;
    let info = ScenarioInfo::of(&scn);
    if info.fnv1a64 != key.scenario_fnv1a64 {
        return Err(bad(format!(
            "it rebuilds to FNV-1a {} instead of the recorded {}",
            info.fnv1a64, key.scenario_fnv1a64
        )));
    }
    Ok(scn)
}

/// Refuse an output folder that is one of the inputs (its journal would
/// lose its place in the folder's manifest).
fn check_out_not_input(opts: &MergeOptions) -> Result<(), McError> {
    let out = std::fs::canonicalize(&opts.out_dir).ok();
    for d in &opts.dirs {
        if out.is_some() && std::fs::canonicalize(d).ok() == out {
            return Err(opt_err(
                "--out",
                opts.out_dir.display(),
                "a folder that is not one of the folders merged".into(),
            ));
        }
    }
    Ok(())
}

/// Read the shards' journals, check them, aggregate in index order and
/// write `mc_summary.json` and `mc_runs.csv` into `opts.out_dir`.
pub fn merge_and_write(opts: &MergeOptions) -> Result<McReport, McError> {
    let t0 = Instant::now();
    if opts.dirs.is_empty() {
        return Err(merge_err(
            "no folders given: name the shards' output folders".into(),
        ));
    }
    super::check_out_dir(&opts.out_dir)?;
    check_out_not_input(opts)?;
    let mut notes = Vec::new();
    let mut sources = Vec::with_capacity(opts.dirs.len());
    for d in &opts.dirs {
        let (s, dup) = read_source(d)?;
        if !dup.is_empty() {
            notes.push(format!(
                "`{}` records runs {} twice: the first record of each is used",
                s.dir,
                ranges(&dup)
            ));
        }
        sources.push(s);
    }
    let key = identity(&sources[0].key);
    for s in &sources[1..] {
        if let Some(d) = key.difference(&identity(&s.key)) {
            return Err(merge_err(format!(
                "`{}` is not of the same campaign as `{}`: {d}",
                s.dir, sources[0].dir
            )));
        }
    }
    let records = union(&sources, &mut notes)?;
    check_complete(&records, &key, &sources)?;
    let scn = rebuild_scenario(&key, &sources[0].dir)?;
    let summary = aggregate_records(&scn, &key, &records, t0)?;
    let dir = OutputDir::open(
        &opts.out_dir,
        OpenOptions {
            force: opts.force,
            command: "merge",
            will_write: &[SUMMARY_FILE, RUNS_FILE],
        },
    )
    .map_err(McError::Folder)?;
    write_outputs(&summary, &dir)?;
    let (out_dir, more) = dir.commit()?;
    notes.extend(more);
    Ok(McReport {
        summary,
        out_dir,
        resumed_runs: 0,
        notes,
    })
}

/// The campaign's summary from its records, as [`super::run_campaign`] makes it;
/// `timing` describes the merge (one thread, its wall time).
fn aggregate_records(
    scn: &Scenario,
    key: &CampaignKey,
    records: &BTreeMap<usize, RunRecord>,
    t0: Instant,
) -> Result<McSummary, McError> {
    let mut o = McOptions::new(key.runs, key.seed_base, PathBuf::new());
    o.compare_no_compensation = key.compare_no_compensation;
    let seeds = seeds_of(&o);
    let (runs, texts) = collect_runs(records, &seeds)?;
    let wall = t0.elapsed().as_secs_f64();
    Ok(aggregate(scn, &o, seeds, runs, texts, 1, wall))
}
