//! Output folders never lose a user's file (crates/sim/src/outputs/outdir.rs).
//! Oracle: the file system before and after — every file nadir did not
//! write is still there, byte for byte.

use nadir_sim::outputs::outdir::{OpenOptions, OutputDir, OutputError, LOCK_FILE, MANIFEST_FILE};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nadir-outdir-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn opts(force: bool) -> OpenOptions<'static> {
    OpenOptions {
        force,
        command: "run",
        will_write: &["summary.json", "timeseries.csv"],
    }
}

/// Every file under `d` (relative path → bytes).
fn tree(d: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![d.to_path_buf()];
    while let Some(p) = stack.pop() {
        for e in std::fs::read_dir(&p).unwrap().flatten() {
            if e.file_type().unwrap().is_dir() {
                stack.push(e.path());
            } else {
                let rel = e.path().strip_prefix(d).unwrap().display().to_string();
                out.insert(rel, std::fs::read(e.path()).unwrap());
            }
        }
    }
    out
}

/// A complete nadir run's worth of files into `d`.
fn write_run(d: &Path, force: bool, figures: bool) -> Vec<String> {
    let dir = OutputDir::open(d, opts(force)).unwrap();
    dir.write("summary.json", b"{}").unwrap();
    dir.write_with("timeseries.csv", |w| {
        std::io::Write::write_all(w, b"t_s\n0\n")
    })
    .unwrap();
    if figures {
        dir.write("figures/fig05.png", b"png").unwrap();
    }
    dir.commit().unwrap().1
}

fn user_project(d: &Path) {
    std::fs::create_dir_all(d.join("src")).unwrap();
    std::fs::write(d.join("summary.json"), b"my own summary").unwrap();
    std::fs::write(d.join("src/main.py"), b"print(1)").unwrap();
    std::fs::write(d.join("analysis.ipynb"), b"{}").unwrap();
}

#[test]
fn a_folder_of_the_users_is_refused_and_untouched() {
    // The reproduction: a project folder holding a summary.json.
    let d = scratch("project");
    user_project(&d);
    let before = tree(&d);
    let e = OutputDir::open(&d, opts(false)).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, OutputError::Foreign { .. }), "{msg}");
    for name in ["analysis.ipynb", "src/", "summary.json"] {
        assert!(msg.contains(name), "{msg}");
    }
    assert!(msg.contains("--force"), "{msg}");
    assert_eq!(tree(&d), before);
    // With --force, a name taken by the user's file is still refused.
    let e = OutputDir::open(&d, opts(true)).unwrap_err();
    assert!(matches!(e, OutputError::WouldOverwrite { .. }), "{e}");
    assert_eq!(tree(&d), before);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn force_writes_beside_the_users_files_and_never_removes_them() {
    let d = scratch("force");
    std::fs::write(d.join("thesis.tex"), b"\\documentclass").unwrap();
    std::fs::create_dir_all(d.join("figs")).unwrap();
    std::fs::write(d.join("figs/a.pdf"), b"%PDF").unwrap();
    assert!(OutputDir::open(&d, opts(false)).is_err());
    write_run(&d, true, true);
    // A second run without figures removes nadir's old figure, not the user's.
    write_run(&d, true, false);
    let t = tree(&d);
    assert_eq!(t["thesis.tex"], b"\\documentclass");
    assert_eq!(t["figs/a.pdf"], b"%PDF");
    assert!(t.contains_key("summary.json") && t.contains_key(MANIFEST_FILE));
    assert!(
        !d.join("figures").exists(),
        "nadir's emptied folder removed"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_nadir_folder_is_replaced_file_by_file() {
    let d = scratch("replace");
    let out = d.join("out");
    write_run(&out, false, true);
    assert!(out.join("figures/fig05.png").is_file());
    // Rerun: replaced; the files not rewritten (the figure) are nadir's and go.
    write_run(&out, false, false);
    let t = tree(&out);
    let names: Vec<&str> = t.keys().map(String::as_str).collect();
    assert_eq!(
        names,
        [LOCK_FILE, MANIFEST_FILE, "summary.json", "timeseries.csv"]
    );
    let m: serde_json::Value = serde_json::from_slice(&t[MANIFEST_FILE]).unwrap();
    assert_eq!(m["complete"], true);
    assert_eq!(m["files"].as_object().unwrap().len(), 2);
    // A file the user changed afterwards is theirs: refused, then kept with --force.
    std::fs::write(out.join("summary.json"), b"edited by hand").unwrap();
    let e = OutputDir::open(&out, opts(false)).unwrap_err();
    assert!(e.to_string().contains("summary.json"), "{e}");
    assert!(OutputDir::open(&out, opts(true)).is_err());
    assert_eq!(
        std::fs::read(out.join("summary.json")).unwrap(),
        b"edited by hand"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_failed_write_keeps_the_previous_results_and_leaves_no_temporaries() {
    let d = scratch("failed");
    let out = d.join("out");
    write_run(&out, false, true);
    let before = tree(&out);
    {
        let dir = OutputDir::open(&out, opts(false)).unwrap();
        dir.write("summary.json", b"{\"new\": 1}").unwrap();
        // The command fails here (dropped without commit).
    }
    assert_eq!(tree(&out), before);
    // A failed first run in a new nested folder leaves nothing behind.
    let nested = d.join("a/b/o");
    {
        let dir = OutputDir::open(&nested, opts(false)).unwrap();
        dir.write("figures/x.png", b"png").unwrap();
    }
    assert!(!d.join("a").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_second_writer_is_refused_and_a_dead_writers_lock_or_temporary_is_no_obstacle() {
    let d = scratch("lock");
    let out = d.join("out");
    let first = OutputDir::open(&out, opts(false)).unwrap();
    let e = OutputDir::open(&out, opts(false)).unwrap_err();
    assert!(matches!(e, OutputError::Locked { .. }), "{e}");
    assert!(e.to_string().contains("another nadir process"), "{e}");
    first.write("summary.json", b"{}").unwrap();
    first.commit().unwrap();
    // Released: the OS lock went with the value; the file stays.
    let f = std::fs::File::open(out.join(LOCK_FILE)).unwrap();
    f.try_lock().expect("released");
    drop(f);
    // A killed process's lock file (its OS lock died with it) and temporary file.
    std::fs::write(out.join(LOCK_FILE), "4294967295\n").unwrap();
    std::fs::write(out.join(".nadir-tmp-4294967295-0-summary.json"), b"half").unwrap();
    let notes = write_run(&out, false, false);
    let pid = std::fs::read_to_string(out.join(LOCK_FILE)).unwrap();
    assert_eq!(pid.trim(), std::process::id().to_string());
    assert!(
        notes.iter().any(|n| n.contains("temporary file")),
        "{notes:?}"
    );
    let names: Vec<String> = tree(&out).into_keys().collect();
    assert_eq!(
        names,
        [LOCK_FILE, MANIFEST_FILE, "summary.json", "timeseries.csv"]
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_journal_marks_the_folder_incomplete_until_commit() {
    let d = scratch("journal");
    let out = d.join("out");
    {
        let dir = OutputDir::open(&out, opts(false)).unwrap();
        let mut j = dir.journal("records.jsonl", true).unwrap();
        j.append(b"{\"a\": 1}").unwrap();
        // Killed here.
    }
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join(MANIFEST_FILE)).unwrap()).unwrap();
    assert_eq!(m["complete"], false);
    assert!(m["files"]["records.jsonl"].is_null());
    // The journal is nadir's: the folder opens without --force and the
    // record is there to resume.
    let dir = OutputDir::open(&out, opts(false)).unwrap();
    assert!(dir.owns("records.jsonl"));
    let mut j = dir.journal("records.jsonl", false).unwrap();
    j.append(b"{\"a\": 2}").unwrap();
    drop(j);
    dir.commit().unwrap();
    assert_eq!(
        std::fs::read_to_string(out.join("records.jsonl")).unwrap(),
        "{\"a\": 1}\n{\"a\": 2}\n"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_current_folder_is_refused_when_it_holds_anything_else() {
    // `--out .` used to empty the current folder.
    let d = scratch("dot");
    user_project(&d);
    let before = tree(&d);
    let cwd = std::env::current_dir().unwrap();
    let e = OutputDir::open(&d.join("."), opts(false)).unwrap_err();
    assert!(matches!(e, OutputError::Foreign { .. }), "{e}");
    assert_eq!(tree(&d), before);
    assert_eq!(std::env::current_dir().unwrap(), cwd);
    // An empty folder given as `x/.` is written into.
    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    write_run(&empty.join("."), false, false);
    assert!(empty.join("summary.json").is_file());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_file_given_as_the_folder_is_refused() {
    let d = scratch("file");
    std::fs::write(d.join("f"), b"x").unwrap();
    let e = OutputDir::open(&d.join("f"), opts(false)).unwrap_err();
    assert!(matches!(e, OutputError::NotADirectory(_)), "{e}");
    assert_eq!(std::fs::read(d.join("f")).unwrap(), b"x");
    let _ = std::fs::remove_dir_all(&d);
}
