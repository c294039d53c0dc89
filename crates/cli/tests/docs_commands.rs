//! Every `nadir` command shown in the README and in `docs/` runs and
//! succeeds. Commands are the lines of fenced `sh` blocks that start with
//! `nadir`, `target/release/nadir` or `cargo run --release --`; the other
//! lines of those blocks (cargo builds, tests and benchmarks, scripts that
//! need a peer tool such as Basilisk) are not run here. Each command is
//! shortened to 0.3 orbit (`--set duration.orbits=0.3`, replacing a
//! `duration.orbits` it sets) and a Monte Carlo or a budget to 2 runs, and runs in a
//! fresh folder beside a link to the repository's `scenarios/`, with any
//! `--out` made relative to that folder.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The documents whose commands are checked.
fn documents() -> Vec<PathBuf> {
    let mut v = vec![repo().join("README.md"), repo().join("ARCHITECTURE.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(repo().join("docs"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    v.extend(docs);
    v
}

/// The nadir commands of the `sh` blocks of `text`, as argument lists
/// (without the program).
fn commands(text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut in_sh = false;
    for line in text.lines() {
        let t = line.trim();
        if t.starts_with("```") {
            in_sh = !in_sh && (t == "```sh" || t == "```bash" || t == "```shell");
            continue;
        }
        if !in_sh {
            continue;
        }
        let cmd = t.split(" #").next().unwrap_or("").trim();
        for prefix in ["nadir ", "target/release/nadir ", "cargo run --release -- "] {
            if let Some(rest) = cmd.strip_prefix(prefix) {
                out.push(split_args(rest));
            }
        }
    }
    out
}

/// Whitespace-separated words, with '…' and "…" quoting.
fn split_args(s: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quote: Option<char> = None;
    let mut any = false;
    for c in s.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) => cur.push(c),
            (None, '\'' | '"') => {
                quote = Some(c);
                any = true;
            }
            (None, c) if c.is_whitespace() => {
                if any || !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
                any = false;
            }
            (None, c) => cur.push(c),
        }
    }
    if any || !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Runs of a shortened campaign: 2, or N for `--shard K/N` (a shard needs N ≤ runs).
fn short_runs(args: &[String]) -> usize {
    let n = args
        .iter()
        .skip_while(|a| *a != "--shard")
        .nth(1)
        .and_then(|s| s.split_once('/'))
        .and_then(|(_, n)| n.parse::<usize>().ok());
    n.unwrap_or(2).max(2)
}

/// `nadir merge DIR...` needs its shards: run shard k of N into the k-th folder.
fn make_shards(args: &[String], dir: &Path) {
    let inputs: Vec<&String> = args[1..]
        .iter()
        .take_while(|a| !a.starts_with("--"))
        .collect();
    for (k, d) in inputs.iter().enumerate() {
        let shard = format!("{k}/{}", inputs.len());
        let runs = inputs.len().max(2).to_string();
        let o = Command::new(env!("CARGO_BIN_EXE_nadir"))
            .current_dir(dir)
            .args(["mc", "--runs", &runs, "--shard", &shard, "--out", d])
            .args(["--set", "duration.orbits=0.3"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
}

/// The command shortened for a test, with its outputs kept in its folder.
fn shortened(args: &[String]) -> Vec<String> {
    let sub = args.first().map(String::as_str).unwrap_or("");
    let mut out = Vec::new();
    let mut it = args.iter().peekable();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--set" if it.peek().is_some_and(|v| v.starts_with("duration.orbits=")) => {
                it.next();
            }
            "--runs" if sub == "mc" || sub == "budget" => {
                it.next();
                out.extend(["--runs".into(), short_runs(args).to_string()]);
            }
            "--out" => {
                let dir = it.next().cloned().unwrap_or_default();
                let name = Path::new(&dir)
                    .file_name()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "out".into());
                out.extend(["--out".into(), name]);
            }
            _ => out.push(a.clone()),
        }
    }
    if sub == "run" || sub == "mc" || sub == "budget" {
        out.extend(["--set".into(), "duration.orbits=0.3".into()]);
    }
    if (sub == "mc" || sub == "budget") && !args.iter().any(|a| a == "--runs") {
        out.extend(["--runs".into(), "2".into()]);
    }
    out
}

#[test]
fn every_command_in_the_readme_and_docs_succeeds() {
    let scratch = std::env::temp_dir().join(format!("nadir-docs-cmds-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);
    let mut n = 0;
    for doc in documents() {
        let text = std::fs::read_to_string(&doc).unwrap();
        for (k, args) in commands(&text).into_iter().enumerate() {
            let dir = scratch.join(format!(
                "{}-{k}",
                doc.file_stem().unwrap().to_string_lossy()
            ));
            std::fs::create_dir_all(&dir).unwrap();
            std::os::unix::fs::symlink(repo().join("scenarios"), dir.join("scenarios")).unwrap();
            let run = shortened(&args);
            if run.first().is_some_and(|s| s == "merge") {
                make_shards(&run, &dir);
            }
            let o = Command::new(env!("CARGO_BIN_EXE_nadir"))
                .current_dir(&dir)
                .args(&run)
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "{}: `nadir {}` (run as `nadir {}`) failed: {}",
                doc.display(),
                args.join(" "),
                run.join(" "),
                String::from_utf8_lossy(&o.stderr)
            );
            n += 1;
        }
    }
    eprintln!("{n} documented commands ran");
    assert!(
        n >= 7,
        "the README shows at least its seven examples ({n} found)"
    );
    let _ = std::fs::remove_dir_all(&scratch);
}

#[test]
fn the_command_extractor_reads_sh_blocks_only() {
    let text =
        "```sh\nnadir run --set a=1   # comment\ncargo build\n```\n```text\nnadir run x\n```\n";
    assert_eq!(commands(text), vec![vec!["run", "--set", "a=1"]]);
    assert_eq!(
        shortened(&split_args(
            "mc --runs 20 --out /tmp/x --set duration.orbits=5"
        )),
        [
            "mc",
            "--runs",
            "2",
            "--out",
            "x",
            "--set",
            "duration.orbits=0.3"
        ]
    );
}
