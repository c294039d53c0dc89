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
        let mut j = dir.journal("records.jsonl", true, "{\"a\"").unwrap();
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
    let mut j = dir.journal("records.jsonl", false, "{\"a\"").unwrap();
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

// The adversarial review's findings (a fresh-clone user trying to lose
// files), each now a test.

fn mkfifo(p: &Path) {
    let ok = std::process::Command::new("mkfifo")
        .arg(p)
        .status()
        .is_ok_and(|s| s.success());
    assert!(ok, "mkfifo {}", p.display());
}

#[test]
fn an_interrupted_journal_does_not_make_the_users_edits_nadirs() {
    // F1: a finished run, the user edits its report, a campaign starts
    // in the folder (--force) and is killed; resuming must not delete or
    // overwrite the edited file, and nadir must not count it as its own.
    let d = scratch("f1");
    let out = d.join("out");
    write_run(&out, false, true);
    std::fs::write(out.join("summary.json"), b"my own analysis").unwrap();
    let around = OpenOptions {
        will_write: &[],
        ..opts(true)
    };
    {
        let dir = OutputDir::open(&out, around).unwrap();
        let mut j = dir.journal("records.jsonl", true, "{\"a\"").unwrap();
        j.append(b"{\"a\": 1}").unwrap();
        // Killed here: the manifest says complete = false.
    }
    let e = OutputDir::open(&out, opts(false)).unwrap_err();
    assert!(e.to_string().contains("summary.json"), "{e}");
    // With --force it writes around it: never over it, never removes it.
    let dir = OutputDir::open(&out, around).unwrap();
    assert!(dir.write("summary.json", b"{}").is_err());
    let mut j = dir.journal("records.jsonl", false, "{\"a\"").unwrap();
    j.append(b"{\"a\": 2}").unwrap();
    drop(j);
    dir.commit().unwrap();
    assert_eq!(
        std::fs::read(out.join("summary.json")).unwrap(),
        b"my own analysis"
    );
    // F1b: a file of the user's at a name an interrupted manifest listed.
    let out = d.join("out2");
    write_run(&out, false, true);
    {
        let dir = OutputDir::open(&out, around).unwrap();
        dir.journal("records.jsonl", true, "{\"a\"").unwrap();
    }
    std::fs::write(out.join("figures/fig05.png"), b"my figure").unwrap();
    let e = OutputDir::open(&out, opts(false)).unwrap_err();
    assert!(e.to_string().contains("fig05.png"), "{e}");
    let dir = OutputDir::open(&out, opts(true)).unwrap();
    assert!(dir.write("figures/fig05.png", b"png").is_err());
    drop(dir);
    assert_eq!(
        std::fs::read(out.join("figures/fig05.png")).unwrap(),
        b"my figure"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_manifest_that_lists_paths_outside_the_folder_is_not_nadirs() {
    // F2: a hand-edited manifest naming ../ and absolute paths.
    let d = scratch("f2");
    let out = d.join("out");
    write_run(&out, false, false);
    let victim = d.join("victim");
    std::fs::create_dir_all(&victim).unwrap();
    std::fs::write(victim.join("outside.txt"), b"keep").unwrap();
    std::fs::write(victim.join("abs.txt"), b"keep").unwrap();
    let mp = out.join(MANIFEST_FILE);
    let mut m: serde_json::Value = serde_json::from_slice(&std::fs::read(&mp).unwrap()).unwrap();
    let files = m["files"].as_object_mut().unwrap();
    files.insert("../victim/outside.txt".into(), serde_json::Value::Null);
    files.insert(
        victim.join("abs.txt").display().to_string(),
        serde_json::Value::Null,
    );
    m["complete"] = false.into();
    std::fs::write(&mp, serde_json::to_vec(&m).unwrap()).unwrap();
    for force in [false, true] {
        let e = OutputDir::open(&out, opts(force)).unwrap_err();
        assert!(e.to_string().contains(MANIFEST_FILE), "{e}");
    }
    assert_eq!(std::fs::read(victim.join("outside.txt")).unwrap(), b"keep");
    assert_eq!(std::fs::read(victim.join("abs.txt")).unwrap(), b"keep");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn pipes_links_and_folders_at_nadirs_names_are_refused_at_once() {
    // F3, F4, F5b: a FIFO or a folder at the manifest's name, a link or a
    // FIFO at the lock's: refused promptly, nothing blocks, nothing changes.
    let d = scratch("f3");
    let t0 = std::time::Instant::now();
    let a = d.join("a");
    std::fs::create_dir_all(&a).unwrap();
    mkfifo(&a.join(MANIFEST_FILE));
    assert!(OutputDir::open(&a, opts(true)).is_err());
    let b = d.join("b");
    std::fs::create_dir_all(b.join(MANIFEST_FILE)).unwrap();
    assert!(OutputDir::open(&b, opts(true)).is_err());
    let c = d.join("c");
    std::fs::create_dir_all(&c).unwrap();
    std::fs::write(d.join("mine.txt"), vec![b'x'; 200_000]).unwrap();
    std::os::unix::fs::symlink(d.join("mine.txt"), c.join(LOCK_FILE)).unwrap();
    let e = OutputDir::open(&c, opts(true)).unwrap_err();
    assert!(e.to_string().len() < 400, "short: {}", e.to_string().len());
    assert_eq!(std::fs::read(d.join("mine.txt")).unwrap().len(), 200_000);
    let f = d.join("f");
    std::fs::create_dir_all(&f).unwrap();
    mkfifo(&f.join(LOCK_FILE));
    assert!(OutputDir::open(&f, opts(true)).is_err());
    assert!(
        t0.elapsed() < std::time::Duration::from_secs(5),
        "nothing blocked"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_users_files_at_nadirs_names_are_never_replaced() {
    // F5: a nadir-manifest.json or .nadir.lock of the user's own.
    let d = scratch("f5");
    let a = d.join("a");
    std::fs::create_dir_all(&a).unwrap();
    std::fs::write(a.join(MANIFEST_FILE), b"{\"my\": \"notes\"}").unwrap();
    assert!(OutputDir::open(&a, opts(true)).is_err());
    assert_eq!(
        std::fs::read(a.join(MANIFEST_FILE)).unwrap(),
        b"{\"my\": \"notes\"}"
    );
    let b = d.join("b");
    std::fs::create_dir_all(&b).unwrap();
    std::fs::write(b.join(LOCK_FILE), b"do not delete me").unwrap();
    assert!(OutputDir::open(&b, opts(true)).is_err());
    assert_eq!(
        std::fs::read(b.join(LOCK_FILE)).unwrap(),
        b"do not delete me"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn only_nadirs_own_temporary_names_are_cleaned_and_only_when_writable() {
    // F6: a refused folder keeps everything; a user's file that merely
    // starts like nadir's temporaries is the user's.
    let d = scratch("f6");
    let a = d.join("a");
    std::fs::create_dir_all(&a).unwrap();
    std::fs::write(a.join(".nadir-tmp-draft.txt"), b"mine").unwrap();
    std::fs::write(a.join(".nadir-tmp-77-0-summary.json"), b"nadir's").unwrap();
    std::fs::write(a.join("thesis.tex"), b"mine").unwrap();
    let before = tree(&a);
    assert!(OutputDir::open(&a, opts(false)).is_err());
    assert_eq!(tree(&a), before);
    // With --force: nadir's temporary goes, the look-alike stays.
    write_run(&a, true, false);
    assert!(a.join(".nadir-tmp-draft.txt").is_file());
    assert!(!a.join(".nadir-tmp-77-0-summary.json").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn nadir_never_writes_through_a_link_inside_the_folder() {
    // A `figures` link to a folder of the user's.
    let d = scratch("link");
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::create_dir_all(d.join("mine")).unwrap();
    std::os::unix::fs::symlink(d.join("mine"), out.join("figures")).unwrap();
    let dir = OutputDir::open(&out, opts(true)).unwrap();
    assert!(dir.write("figures/fig05.png", b"png").is_err());
    drop(dir);
    assert_eq!(std::fs::read_dir(d.join("mine")).unwrap().count(), 0);
    let _ = std::fs::remove_dir_all(&d);
}
