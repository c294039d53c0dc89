//! Output folders that never lose a user's file.
//!
//! Every command that writes results (`nadir run`, `nadir mc`) writes them
//! through an [`OutputDir`]. Its rules:
//!
//! * **A manifest of what nadir wrote.** `nadir-manifest.json` in the
//!   folder lists every file nadir put there (relative path, size and
//!   modification time) and every subfolder it created. nadir replaces or
//!   removes only files listed there whose size and time still match (a
//!   file the user changed afterwards counts as the user's), and removes a
//!   subfolder only when it created it and it is empty.
//! * **A folder holding anything else is refused** ([`OutputError::Foreign`]),
//!   naming what it found, unless `force` is set. Even with `force`,
//!   nadir never deletes or overwrites a file that is not in its manifest:
//!   writing to such a name is an error before anything is run.
//! * **Atomic per file.** Each file is written to a temporary name in its
//!   own folder (`.nadir-tmp-<pid>-<n>-<name>`) and renamed into place at
//!   [`OutputDir::commit`], after every file is complete. A run that fails
//!   or is cancelled before that leaves the previous results untouched and
//!   removes its temporary files.
//! * **The manifest is written last.** At commit the manifest is first
//!   rewritten with `"complete": false` and the new names, then the files
//!   are renamed into place, stale files of the previous run (listed, not
//!   rewritten) are removed, and the manifest is written with
//!   `"complete": true`. A folder whose manifest says `false` was
//!   interrupted and is visibly incomplete; its listed files are still
//!   known to be nadir's.
//! * **Journals** ([`OutputDir::journal`]) are the exception to staging: a
//!   file of durable records appended while the command runs (the Monte
//!   Carlo's per-run records). The manifest lists it (`complete: false`)
//!   before its first byte is written, so an interrupted campaign's records
//!   stay nadir's and can be resumed.
//! * **A lock**: an exclusive OS file lock (`flock`) on `.nadir.lock`,
//!   whose text is the holder's process id, refuses a second writer
//!   ([`OutputError::Locked`]). The OS releases it when the process ends,
//!   however it ends, so no lock is ever stale; the file itself stays in
//!   the folder. Temporary files left by a killed process are removed when
//!   the folder is next opened (they are nadir's by name) and reported in
//!   [`OutputDir::notes`].
//! * **Nothing half-made on failure.** Folders created by [`OutputDir::open`]
//!   (the output folder and any missing parents) are removed again if the
//!   command ends without committing and they are empty.
//!
//! Signals are not handled here: the command-line program turns SIGINT and
//! SIGTERM into a cancelled run, whose `OutputDir` is then dropped (which
//! cleans up as above). An embedding program keeps its own handlers.
//!
//! Verified by `crates/sim/tests/outdir.rs` and the CLI tests in
//! `crates/cli/tests/cli.rs`.

use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::io::{self, BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// The manifest's file name.
pub const MANIFEST_FILE: &str = "nadir-manifest.json";
/// The lock's file name.
pub const LOCK_FILE: &str = ".nadir.lock";
/// Prefix of temporary files.
pub const TMP_PREFIX: &str = ".nadir-tmp-";
const MANIFEST_FORMAT: &str = "nadir-manifest/1";
/// Names listed in a [`OutputError::Foreign`] message before "and N more".
const LIST_MAX: usize = 6;

/// Output-folder errors. Each names the folder or file and says what to do.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The folder holds files nadir did not write.
    #[error(
        "output directory `{dir}` holds files nadir did not write ({found}); refusing to write \
         there: choose another --out, or pass --force to write beside them (nadir never deletes \
         or overwrites a file it did not write)"
    )]
    Foreign {
        /// The folder.
        dir: String,
        /// What was found, e.g. "thesis.tex, figs/ and 3 more".
        found: String,
    },
    /// A file nadir must write exists and is not nadir's (even with `force`).
    #[error(
        "cannot write `{path}`: a file of that name exists and nadir did not write it (or it was \
         changed since); move it away or choose another --out"
    )]
    WouldOverwrite {
        /// The file.
        path: String,
    },
    /// Another nadir process is writing into the folder.
    #[error(
        "output directory `{dir}` is in use by another nadir process (pid {pid}, lock file \
         `{lock}`); wait for it to finish or choose another --out"
    )]
    Locked {
        /// The folder.
        dir: String,
        /// The process holding the lock.
        pid: String,
        /// The lock file.
        lock: String,
    },
    /// The path exists and is not a folder.
    #[error("--out `{0}` exists and is not a directory")]
    NotADirectory(String),
    /// Filesystem error.
    #[error("cannot write `{path}`: {message}")]
    Io {
        /// Path.
        path: String,
        /// OS message.
        message: String,
    },
    /// `--out ""`.
    #[error("--out must name a directory")]
    EmptyPath,
}

fn io_err(p: &Path, e: io::Error) -> OutputError {
    OutputError::Io {
        path: p.display().to_string(),
        message: e.to_string(),
    }
}

/// Size and modification time of a file nadir wrote.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Stamp {
    /// Size, bytes.
    pub bytes: u64,
    /// Modification time, ns since the Unix epoch.
    pub modified_ns: u64,
}

impl Stamp {
    fn of(p: &Path) -> Option<Stamp> {
        let m = fs::symlink_metadata(p).ok()?;
        if !m.is_file() {
            return None;
        }
        let modified_ns = m
            .modified()
            .ok()?
            .duration_since(std::time::UNIX_EPOCH)
            .ok()?
            .as_nanos() as u64;
        Some(Stamp {
            bytes: m.len(),
            modified_ns,
        })
    }
}

/// `nadir-manifest.json`.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Manifest {
    /// `nadir-manifest/1`.
    pub format: String,
    /// The nadir version that wrote it.
    pub written_by: String,
    /// The command (`run`, `mc`).
    pub command: String,
    /// `false` while a command is writing (or was interrupted doing so).
    pub complete: bool,
    /// Every file nadir wrote, relative path → stamp (`None` while the
    /// manifest is incomplete: trusted by name).
    pub files: BTreeMap<String, Option<Stamp>>,
    /// Subfolders nadir created.
    pub dirs: BTreeSet<String>,
    /// Journals ([`OutputDir::journal`]): relative path → the text their
    /// first line begins with (how a journal, whose size and time change as
    /// it grows, is known to be nadir's).
    #[serde(default)]
    pub journals: BTreeMap<String, String>,
}

/// What is at `nadir-manifest.json`.
#[derive(Clone, Debug)]
enum Found {
    /// Nothing.
    Absent,
    /// A manifest nadir wrote.
    Ours(Manifest),
    /// Something else: not a regular file, too large, not a manifest, or
    /// one that lists a path outside the folder. It is the user's.
    Foreign,
}

/// The largest manifest read, bytes.
const MANIFEST_MAX_BYTES: u64 = 16 << 20;

impl Manifest {
    fn read(root: &Path) -> Found {
        let p = root.join(MANIFEST_FILE);
        let Ok(meta) = fs::symlink_metadata(&p) else {
            return Found::Absent;
        };
        if !meta.is_file() || meta.len() > MANIFEST_MAX_BYTES {
            return Found::Foreign;
        }
        let parsed = fs::read_to_string(&p)
            .ok()
            .and_then(|text| serde_json::from_str::<Manifest>(&text).ok());
        match parsed {
            Some(m) if m.format == MANIFEST_FORMAT && m.paths_inside() => Found::Ours(m),
            _ => Found::Foreign,
        }
    }

    /// Every path it lists is inside the folder: relative, with no `..`,
    /// `.` or empty component.
    fn paths_inside(&self) -> bool {
        let inside = |rel: &String| {
            !rel.is_empty()
                && !rel.starts_with('/')
                && rel
                    .split('/')
                    .all(|c| !c.is_empty() && c != "." && c != "..")
        };
        self.files.keys().all(inside)
            && self.dirs.iter().all(inside)
            && self.journals.keys().all(inside)
    }

    /// Whether `rel` is nadir's: a regular file (never a link) that is
    /// listed, and unchanged since if its size and time were recorded; a
    /// journal when it begins as nadir's journals do; a file listed without
    /// a stamp (a commit interrupted while renaming) only when the manifest
    /// says it is incomplete.
    fn owns(&self, root: &Path, rel: &str) -> bool {
        let p = root.join(rel);
        match self.files.get(rel) {
            None => false,
            Some(Some(s)) => Stamp::of(&p) == Some(*s),
            Some(None) => match self.journals.get(rel) {
                Some(magic) => begins_with(&p, magic.as_bytes()),
                None => !self.complete && fs::symlink_metadata(&p).is_ok_and(|m| m.is_file()),
            },
        }
    }
}

/// Whether the regular file at `p` begins with `magic` (an empty file
/// counts: a journal whose first line was never written).
fn begins_with(p: &Path, magic: &[u8]) -> bool {
    use std::io::Read;
    if !fs::symlink_metadata(p).is_ok_and(|m| m.is_file()) {
        return false;
    }
    let Ok(f) = fs::File::open(p) else {
        return false;
    };
    let mut head = Vec::with_capacity(magic.len());
    if f.take(magic.len() as u64).read_to_end(&mut head).is_err() {
        return false;
    }
    head.is_empty() || head == magic
}

/// Options of [`OutputDir::open`].
#[derive(Clone, Copy, Debug)]
pub struct OpenOptions<'a> {
    /// Write even though the folder holds files nadir did not write.
    pub force: bool,
    /// The command, recorded in the manifest (`run`, `mc`).
    pub command: &'static str,
    /// Every file the command will write (relative paths): checked up
    /// front, so that a name taken by a file that is not nadir's fails
    /// before anything is run.
    pub will_write: &'a [&'a str],
}

#[derive(Debug, Default)]
struct State {
    /// rel → temporary path, for staged files (complete or not).
    staged: BTreeMap<String, PathBuf>,
    /// Staged files whose writing finished.
    finished: BTreeSet<String>,
    /// Journals opened (written in place), with the text they begin with.
    journals: BTreeMap<String, String>,
    /// Subfolders created by this command.
    dirs_created: BTreeSet<String>,
    /// Whether this command has written the manifest (a journal did).
    manifest_written: bool,
}

/// An output folder being written (see the module doc).
#[derive(Debug)]
pub struct OutputDir {
    root: PathBuf,
    /// Folders created by `open` (deepest first), removed if empty on failure.
    created: Vec<PathBuf>,
    previous: Option<Manifest>,
    /// `nadir-manifest.json` exists and is not a manifest of nadir's.
    manifest_foreign: bool,
    command: &'static str,
    notes: Vec<String>,
    state: Mutex<State>,
    committed: bool,
    /// The folder's lock, held while this value lives ([`acquire_lock`]).
    lock: Option<fs::File>,
    /// Whether this command created the lock file (removed again if the
    /// command leaves nothing in the folder).
    created_lock_file: bool,
}

static TMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Buffer of a staged file's writer, bytes.
const STAGED_BUF: usize = 64 << 10;

impl OutputDir {
    /// Create the folder if needed, take its lock, clean stale temporary
    /// files and check that everything in it is nadir's (or `force`).
    pub fn open(root: &Path, opts: OpenOptions<'_>) -> Result<OutputDir, OutputError> {
        if root.as_os_str().is_empty() {
            return Err(OutputError::EmptyPath);
        }
        let created = create_folders(root)?;
        let mut dir = OutputDir {
            root: root.to_path_buf(),
            created,
            previous: None,
            manifest_foreign: false,
            command: opts.command,
            notes: Vec::new(),
            state: Mutex::new(State::default()),
            committed: false,
            lock: None,
            created_lock_file: false,
        };
        // From here on, Drop removes what was created if anything fails.
        let (lock, created_lock_file) = acquire_lock(root)?;
        dir.lock = Some(lock);
        dir.created_lock_file = created_lock_file;
        match Manifest::read(root) {
            Found::Absent => {}
            Found::Ours(m) => dir.previous = Some(m),
            Found::Foreign => dir.manifest_foreign = true,
        }
        if dir.manifest_foreign {
            // Never written over, even with --force.
            return Err(OutputError::WouldOverwrite {
                path: root.join(MANIFEST_FILE).display().to_string(),
            });
        }
        dir.check_contents(opts.force)?;
        for rel in opts.will_write {
            dir.check_writable(rel)?;
        }
        dir.clean_stale_temporaries();
        Ok(dir)
    }

    /// The folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// What `open` cleaned up or noticed (stale temporary files).
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// The manifest found when the folder was opened, if any.
    pub fn previous(&self) -> Option<&Manifest> {
        self.previous.as_ref()
    }

    /// Whether `rel` exists and is nadir's (listed in the previous manifest).
    pub fn owns(&self, rel: &str) -> bool {
        self.previous
            .as_ref()
            .is_some_and(|m| m.owns(&self.root, rel))
    }

    /// Error unless `rel` may be written: absent, or nadir's.
    pub fn check_writable(&self, rel: &str) -> Result<(), OutputError> {
        let p = self.root.join(rel);
        if fs::symlink_metadata(&p).is_err() || self.owns(rel) {
            Ok(())
        } else {
            Err(OutputError::WouldOverwrite {
                path: p.display().to_string(),
            })
        }
    }

    /// Write a whole file (staged; in place at [`OutputDir::commit`]).
    pub fn write(&self, rel: &str, bytes: &[u8]) -> Result<(), OutputError> {
        self.write_with(rel, |w| w.write_all(bytes))
    }

    /// Write a file through a buffered writer (staged).
    pub fn write_with(
        &self,
        rel: &str,
        f: impl FnOnce(&mut BufWriter<fs::File>) -> io::Result<()>,
    ) -> Result<(), OutputError> {
        let mut file = self.create(rel)?;
        f(file.writer()).map_err(|e| io_err(&self.root.join(rel), e))?;
        file.finish()
    }

    /// Stage a file that the caller writes itself at the returned temporary
    /// path (which keeps the file's extension), for example a stream written
    /// during a run; [`OutputDir::finish_staged`] marks it complete.
    pub fn stage(&self, rel: &str) -> Result<PathBuf, OutputError> {
        Ok(self.stage_file(rel)?.0)
    }

    /// Mark a file staged with [`OutputDir::stage`] as completely written.
    pub fn finish_staged(&self, rel: &str) {
        let mut st = self.lock_state();
        if st.staged.contains_key(rel) {
            st.finished.insert(rel.to_string());
        }
    }

    /// Stage a file that `f` writes itself, given its temporary path (which
    /// keeps the file's extension, for writers that go by it). Returns that
    /// path, valid until [`OutputDir::commit`].
    pub fn write_path<E: std::fmt::Display>(
        &self,
        rel: &str,
        f: impl FnOnce(&Path) -> Result<(), E>,
    ) -> Result<PathBuf, OutputError> {
        let tmp = self.stage(rel)?;
        f(&tmp).map_err(|e| OutputError::Io {
            path: self.root.join(rel).display().to_string(),
            message: e.to_string(),
        })?;
        self.finish_staged(rel);
        Ok(tmp)
    }

    /// Open a staged file for writing; [`StagedFile::finish`] marks it
    /// complete (a file not finished fails the commit).
    pub fn create(&self, rel: &str) -> Result<StagedFile<'_>, OutputError> {
        let (path, file) = self.stage_file(rel)?;
        Ok(StagedFile {
            dir: self,
            rel: rel.to_string(),
            path,
            w: BufWriter::with_capacity(STAGED_BUF, file),
        })
    }

    /// Create the temporary file of `rel` and register it as staged.
    fn stage_file(&self, rel: &str) -> Result<(PathBuf, fs::File), OutputError> {
        self.check_writable(rel)?;
        let target = self.root.join(rel);
        self.ensure_parent(rel)?;
        let tmp = tmp_path(&target);
        let file = fs::File::create(&tmp).map_err(|e| io_err(&tmp, e))?;
        let mut st = self.lock_state();
        if let Some(old) = st.staged.insert(rel.to_string(), tmp.clone()) {
            let _ = fs::remove_file(old);
        }
        st.finished.remove(rel);
        Ok((tmp, file))
    }

    /// Open a journal: a file written in place, appended to durably
    /// ([`Journal::append`]), listed in the manifest before its first byte.
    /// `truncate` starts it empty; otherwise it is opened for appending
    /// (resuming), after cutting a partial last line.
    pub fn journal(&self, rel: &str, truncate: bool, magic: &str) -> Result<Journal, OutputError> {
        self.check_writable(rel)?;
        self.ensure_parent(rel)?;
        {
            let mut st = self.lock_state();
            st.journals.insert(rel.to_string(), magic.to_string());
            st.manifest_written = true;
        }
        self.write_manifest(false, &self.in_progress_files())?;
        let p = self.root.join(rel);
        let mut o = fs::OpenOptions::new();
        o.create(true).append(true);
        if truncate {
            fs::File::create(&p).map_err(|e| io_err(&p, e))?;
        } else {
            cut_partial_line(&p).map_err(|e| io_err(&p, e))?;
        }
        let file = o.open(&p).map_err(|e| io_err(&p, e))?;
        Ok(Journal { file, path: p })
    }

    /// Put every staged file in place, remove the previous run's files
    /// that were not rewritten, write the final manifest, release the lock.
    /// Returns the folder and every note (see [`OutputDir::notes`], plus
    /// changed files left in place).
    pub fn commit(mut self) -> Result<(PathBuf, Vec<String>), OutputError> {
        let (staged, journals) = {
            let st = self.lock_state();
            if let Some(rel) = st.staged.keys().find(|r| !st.finished.contains(*r)) {
                return Err(OutputError::Io {
                    path: self.root.join(rel).display().to_string(),
                    message: "not completely written".into(),
                });
            }
            (
                st.staged.clone(),
                st.journals.keys().cloned().collect::<BTreeSet<_>>(),
            )
        };
        self.write_manifest(false, &self.in_progress_files())?;
        for (rel, tmp) in &staged {
            let target = self.root.join(rel);
            fs::rename(tmp, &target).map_err(|e| io_err(&target, e))?;
        }
        self.lock_state().staged.clear();
        let new: BTreeSet<&String> = staged.keys().chain(journals.iter()).collect();
        self.remove_stale_files(&new);
        let mut files = BTreeMap::new();
        for rel in new {
            files.insert(rel.clone(), Stamp::of(&self.root.join(rel)));
        }
        self.write_manifest(true, &files)?;
        self.committed = true;
        self.release();
        Ok((self.root.clone(), std::mem::take(&mut self.notes)))
    }

    /// Release the lock (closing the file releases it).
    fn release(&mut self) {
        self.lock = None;
    }

    fn lock_state(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The manifest's files while writing: the previous ones, plus every
    /// staged file and journal, trusted by name.
    fn in_progress_files(&self) -> BTreeMap<String, Option<Stamp>> {
        let mut files = self
            .previous
            .as_ref()
            .map(|m| m.files.clone())
            .unwrap_or_default();
        let st = self.lock_state();
        for rel in st.staged.keys().chain(st.journals.keys()) {
            files.insert(rel.clone(), None);
        }
        files
    }

    fn write_manifest(
        &self,
        complete: bool,
        files: &BTreeMap<String, Option<Stamp>>,
    ) -> Result<(), OutputError> {
        let mut dirs: BTreeSet<String> = self.lock_state().dirs_created.clone();
        if let Some(m) = &self.previous {
            dirs.extend(m.dirs.iter().cloned());
        }
        // Only folders that still exist and hold one of the files.
        dirs.retain(|d| {
            self.root.join(d).is_dir() && files.keys().any(|f| f.starts_with(&format!("{d}/")))
        });
        // Journals listed: the previous ones still listed, and this command's.
        let mut journals: BTreeMap<String, String> = self
            .previous
            .as_ref()
            .map(|m| m.journals.clone())
            .unwrap_or_default();
        journals.extend(self.lock_state().journals.clone());
        journals.retain(|rel, _| files.contains_key(rel));
        let m = Manifest {
            format: MANIFEST_FORMAT.into(),
            written_by: concat!("nadir ", env!("CARGO_PKG_VERSION")).into(),
            command: self.command.into(),
            complete,
            files: files.clone(),
            dirs,
            journals,
        };
        let text = serde_json::to_string_pretty(&m).unwrap_or_default();
        let target = self.root.join(MANIFEST_FILE);
        let tmp = tmp_path(&target);
        fs::write(&tmp, text.as_bytes())
            .and_then(|_| fs::rename(&tmp, &target))
            .map_err(|e| {
                let _ = fs::remove_file(&tmp);
                io_err(&target, e)
            })
    }

    /// Remove the previous run's files that this one did not rewrite (if
    /// unchanged since), and its folders left empty.
    fn remove_stale_files(&mut self, new: &BTreeSet<&String>) {
        let Some(prev) = self.previous.clone() else {
            return;
        };
        for rel in prev.files.keys().filter(|r| !new.contains(r)) {
            let p = self.root.join(rel);
            if fs::symlink_metadata(&p).is_err() {
                continue;
            }
            if prev.owns(&self.root, rel) {
                let _ = fs::remove_file(&p);
            } else {
                self.notes.push(format!(
                    "left `{}` in place: it was changed since nadir wrote it",
                    p.display()
                ));
            }
        }
        for d in prev.dirs.iter().rev() {
            let _ = fs::remove_dir(self.root.join(d)); // only if empty
        }
    }

    /// Create the parent folders of `rel` inside the root, recording those created.
    fn ensure_parent(&self, rel: &str) -> Result<(), OutputError> {
        let Some((parent, _)) = rel.rsplit_once('/') else {
            return Ok(());
        };
        // Every folder on the way must be a real folder: nadir never writes
        // through a symbolic link inside the output folder.
        let mut p = self.root.clone();
        for c in parent.split('/') {
            p.push(c);
            match fs::symlink_metadata(&p) {
                Ok(m) if m.is_dir() => {}
                Ok(_) => {
                    return Err(OutputError::WouldOverwrite {
                        path: p.display().to_string(),
                    })
                }
                Err(_) => break,
            }
        }
        let p = self.root.join(parent);
        if p.is_dir() {
            return Ok(());
        }
        fs::create_dir_all(&p).map_err(|e| io_err(&p, e))?;
        self.lock_state().dirs_created.insert(parent.to_string());
        Ok(())
    }

    /// Remove temporary files of earlier, killed commands (top level and
    /// nadir's subfolders; the lock is held, so none is in use).
    fn clean_stale_temporaries(&mut self) {
        let mut folders = vec![String::new()];
        if let Some(m) = &self.previous {
            folders.extend(m.dirs.iter().cloned());
        }
        for f in folders {
            let Ok(rd) = fs::read_dir(self.root.join(&f)) else {
                continue;
            };
            for e in rd.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                let tmp = is_tmp_name(&name) && e.file_type().is_ok_and(|t| t.is_file());
                if tmp && fs::remove_file(e.path()).is_ok() {
                    self.notes.push(format!(
                        "removed `{}`, a temporary file left by an interrupted nadir run",
                        e.path().display()
                    ));
                }
            }
        }
    }

    /// Error unless every entry of the folder is nadir's (or `force`).
    fn check_contents(&self, force: bool) -> Result<(), OutputError> {
        if force {
            return Ok(());
        }
        let mut foreign = Vec::new();
        self.foreign_entries("", &mut foreign);
        if foreign.is_empty() {
            return Ok(());
        }
        let n = foreign.len();
        let mut found = foreign
            .iter()
            .take(LIST_MAX)
            .cloned()
            .collect::<Vec<_>>()
            .join(", ");
        if n > LIST_MAX {
            found.push_str(&format!(" and {} more", n - LIST_MAX));
        }
        Err(OutputError::Foreign {
            dir: self.root.display().to_string(),
            found,
        })
    }

    /// The entries under `rel_dir` that are not nadir's (folders as `name/`).
    fn foreign_entries(&self, rel_dir: &str, out: &mut Vec<String>) {
        let Ok(rd) = fs::read_dir(self.root.join(rel_dir)) else {
            return;
        };
        let mut names: Vec<(String, bool)> = rd
            .flatten()
            .map(|e| {
                let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
                (e.file_name().to_string_lossy().into_owned(), is_dir)
            })
            .collect();
        names.sort();
        for (name, is_dir) in names {
            let rel = if rel_dir.is_empty() {
                name.clone()
            } else {
                format!("{rel_dir}/{name}")
            };
            // The manifest (checked when read), the lock (checked when
            // taken) and nadir's own temporary files (removed once the
            // folder is known to be writable).
            let own_tmp = is_tmp_name(&name) && !is_dir;
            if own_tmp || (rel_dir.is_empty() && (name == MANIFEST_FILE || name == LOCK_FILE)) {
                continue;
            }
            let ours_dir = self
                .previous
                .as_ref()
                .is_some_and(|m| m.dirs.contains(&rel));
            if is_dir && ours_dir {
                self.foreign_entries(&rel, out);
            } else if is_dir || !self.owns(&rel) {
                out.push(if is_dir { format!("{rel}/") } else { rel });
            }
        }
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        let (staged, manifest_written, dirs_created) = {
            let st = self.lock_state();
            (
                st.staged.values().cloned().collect::<Vec<_>>(),
                st.manifest_written,
                st.dirs_created.clone(),
            )
        };
        for tmp in staged {
            let _ = fs::remove_file(tmp);
        }
        for d in dirs_created.iter().rev() {
            let _ = fs::remove_dir(self.root.join(d));
        }
        if !manifest_written && self.created_lock_file && self.lock.is_some() {
            // Nothing of this command stays, its lock file included (a
            // process that opened it meanwhile sees it gone and retries).
            let _ = fs::remove_file(self.root.join(LOCK_FILE));
        }
        self.release();
        if !manifest_written {
            for d in &self.created {
                let _ = fs::remove_dir(d); // only if empty
            }
        }
    }
}

/// A staged file being written ([`OutputDir::create`]).
#[derive(Debug)]
pub struct StagedFile<'a> {
    dir: &'a OutputDir,
    rel: String,
    path: PathBuf,
    w: BufWriter<fs::File>,
}

impl StagedFile<'_> {
    /// The buffered writer.
    pub fn writer(&mut self) -> &mut BufWriter<fs::File> {
        &mut self.w
    }

    /// Flush and mark complete.
    pub fn finish(mut self) -> Result<(), OutputError> {
        self.w
            .flush()
            .map_err(|e| io_err(&self.dir.root.join(&self.rel), e))?;
        self.dir.lock_state().finished.insert(self.rel.clone());
        Ok(())
    }

    /// The temporary path (for diagnostics).
    pub fn temporary_path(&self) -> &Path {
        &self.path
    }
}

impl Write for StagedFile<'_> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.w.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.w.flush()
    }
}

/// A file of durable records ([`OutputDir::journal`]).
#[derive(Debug)]
pub struct Journal {
    file: fs::File,
    path: PathBuf,
}

impl Journal {
    /// Append one record (a line, without its newline) and flush it to
    /// the disk (`sync_data`) before returning.
    pub fn append(&mut self, line: &[u8]) -> Result<(), OutputError> {
        let mut buf = Vec::with_capacity(line.len() + 1);
        buf.extend_from_slice(line);
        buf.push(b'\n');
        self.file
            .write_all(&buf)
            .and_then(|_| self.file.sync_data())
            .map_err(|e| io_err(&self.path, e))
    }
}

/// Cut a partial last line (a record whose write was interrupted).
fn cut_partial_line(p: &Path) -> io::Result<()> {
    let Ok(bytes) = fs::read(p) else {
        return Ok(()); // absent: nothing to cut
    };
    if bytes.is_empty() || bytes.ends_with(b"\n") {
        return Ok(());
    }
    let keep = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    fs::OpenOptions::new()
        .write(true)
        .open(p)?
        .set_len(keep as u64)
}

/// Whether `name` is one of nadir's temporary names,
/// `.nadir-tmp-<pid>-<n>-<file>` (digits for pid and n).
fn is_tmp_name(name: &str) -> bool {
    let Some(rest) = name.strip_prefix(TMP_PREFIX) else {
        return false;
    };
    let mut parts = rest.splitn(3, '-');
    let digits =
        |s: Option<&str>| s.is_some_and(|s| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()));
    digits(parts.next()) && digits(parts.next()) && parts.next().is_some_and(|f| !f.is_empty())
}

/// A temporary name beside `target`.
fn tmp_path(target: &Path) -> PathBuf {
    let n = TMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = target
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    target.with_file_name(format!("{TMP_PREFIX}{}-{n}-{name}", std::process::id()))
}

/// Create `root` and its missing ancestors; returns those created, deepest first.
fn create_folders(root: &Path) -> Result<Vec<PathBuf>, OutputError> {
    match fs::metadata(root) {
        Ok(m) if m.is_dir() => return Ok(Vec::new()),
        Ok(_) => return Err(OutputError::NotADirectory(root.display().to_string())),
        Err(_) => {}
    }
    let mut missing = Vec::new();
    let mut p = Some(root);
    while let Some(q) = p {
        if q.as_os_str().is_empty() || fs::symlink_metadata(q).is_ok() {
            break;
        }
        missing.push(q.to_path_buf());
        p = q.parent();
    }
    fs::create_dir_all(root).map_err(|e| io_err(root, e))?;
    Ok(missing)
}

/// Take the folder's lock: an exclusive OS file lock (`flock`) on
/// `.nadir.lock`, which the OS releases when the process ends however it
/// ends, so a killed run never leaves a stale lock. The file holds the
/// holder's process id, for the message a second writer gets. It stays in
/// the folder (deleting it could let a second process lock a file no
/// longer in the folder).
fn acquire_lock(root: &Path) -> Result<(fs::File, bool), OutputError> {
    use std::os::unix::fs::OpenOptionsExt;
    let lock = root.join(LOCK_FILE);
    let not_ours = || OutputError::WouldOverwrite {
        path: lock.display().to_string(),
    };
    loop {
        let existed = match fs::symlink_metadata(&lock) {
            Ok(m) if m.is_file() => true,
            Ok(_) => return Err(not_ours()), // a link, a pipe, a folder: the user's
            Err(_) => false,
        };
        // Never through a link, never blocking on a pipe put there meanwhile.
        let mut f = fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
            .open(&lock)
            .map_err(|e| io_err(&lock, e))?;
        match f.try_lock() {
            Ok(()) => {}
            Err(fs::TryLockError::WouldBlock) => {
                return Err(OutputError::Locked {
                    dir: root.display().to_string(),
                    pid: read_pid(&mut f).unwrap_or_else(|| "unknown".into()),
                    lock: lock.display().to_string(),
                });
            }
            Err(fs::TryLockError::Error(e)) => return Err(io_err(&lock, e)),
        }
        // Locked — but the file may have been removed (by a run that made
        // and then gave up this folder) between our open and our lock: then
        // the lock is on a file no longer in the folder, and we start again.
        if !same_file(&f, &lock) {
            continue;
        }
        // A lock file holds a process id and nothing else; any other text
        // means the file is the user's, and is left as it is.
        if existed && read_pid(&mut f).is_none() && f.metadata().is_ok_and(|m| m.len() > 0) {
            return Err(not_ours());
        }
        f.set_len(0)
            .and_then(|_| f.seek(io::SeekFrom::Start(0)))
            .and_then(|_| writeln!(f, "{}", std::process::id()))
            .and_then(|_| f.flush())
            .map_err(|e| io_err(&lock, e))?;
        return Ok((f, !existed));
    }
}

/// The process id a lock file holds (its first 24 bytes, digits and
/// whitespace only), if that is what it holds.
fn read_pid(f: &mut fs::File) -> Option<String> {
    use std::io::Read;
    let mut buf = [0u8; 24];
    f.seek(io::SeekFrom::Start(0)).ok()?;
    let n = f.read(&mut buf).ok()?;
    let text = std::str::from_utf8(&buf[..n]).ok()?.trim();
    (!text.is_empty() && n < buf.len() && text.bytes().all(|b| b.is_ascii_digit()))
        .then(|| text.to_string())
}

/// Whether the open file `f` is the file at `path` (same device and inode).
fn same_file(f: &fs::File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (f.metadata(), fs::symlink_metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}
