//! Replays the fuzz targets' committed inputs on the stable toolchain (no libFuzzer, no
//! nightly): every file of `fuzz/seeds/<target>/`, `fuzz/corpus/<target>/` and
//! `fuzz/regressions/<target>/` (and, for `scenario`, the repository's `scenarios/*.toml`)
//! through the same function the fuzz target calls (`nadir_sim::fuzzing`). A regression file
//! is an input that once broke an invariant (docs/fuzzing.md lists each).

use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The files of `dir` (none if it does not exist), sorted.
fn files(dir: &Path) -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<PathBuf> = rd
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.is_file())
        .collect();
    v.sort();
    v
}

/// Runs `f` on every input of `target`; returns (seeds + corpus, regressions) counts.
fn replay(target: &str, extra: &[PathBuf], f: fn(&[u8])) -> (usize, usize) {
    let fuzz = repo().join("fuzz");
    let mut inputs: Vec<PathBuf> = extra.to_vec();
    inputs.extend(files(&fuzz.join("seeds").join(target)));
    inputs.extend(files(&fuzz.join("corpus").join(target)));
    let regressions = files(&fuzz.join("regressions").join(target));
    for p in inputs.iter().chain(&regressions) {
        let data = std::fs::read(p).expect("read fuzz input");
        let r = std::panic::catch_unwind(|| f(&data));
        assert!(r.is_ok(), "fuzz target `{target}` fails on {}", p.display());
    }
    (inputs.len(), regressions.len())
}

#[test]
fn scenario_corpus_and_regressions_replay() {
    let scenarios: Vec<PathBuf> = files(&repo().join("scenarios"))
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    assert!(
        scenarios.len() >= 5,
        "scenarios/*.toml: {}",
        scenarios.len()
    );
    let (n, _) = replay("scenario", &scenarios, nadir_sim::fuzzing::scenario);
    assert!(n > scenarios.len(), "no scenario seeds or corpus replayed");
}

#[test]
fn fsw_bus_corpus_and_regressions_replay() {
    let (n, _) = replay("fsw_bus", &[], nadir_sim::fuzzing::fsw_bus);
    assert!(n > 0, "no fsw_bus seeds or corpus replayed");
}

/// Error messages stay short whatever the input: a 10 000-character value in each kind of
/// error (syntax, type, range, override) is cut with an ellipsis (`ScenarioError`'s `clip`).
#[test]
fn scenario_error_messages_are_bounded() {
    let long = "x".repeat(10_000);
    let cases = [
        (format!("seed = {long}"), vec![]),
        (format!("[epoch]\nutc = \"{long}\""), vec![]),
        (format!("[epoch]\nutc = \"{}\"", "ab ".repeat(3000)), vec![]),
        (format!("[orbit]\nforce_model = \"{long}\""), vec![]),
        (format!("{long} = 1"), vec![]),
        (String::new(), vec![long.clone()]),
        (String::new(), vec![format!("{long}=1")]),
        (String::new(), vec![format!("seed={long}")]),
        (String::new(), vec![format!("seed=\"{long}")]),
    ];
    for (text, sets) in cases {
        let e =
            nadir_sim::scenario::build(Some((&text, "long.toml")), &sets).expect_err("an error");
        let msg = e.to_string();
        assert!(
            msg.chars().count() <= 1000 && (msg.contains("xxxxxxxxxx…") || msg.contains("ab ab…")),
            "{msg}"
        );
    }
}
