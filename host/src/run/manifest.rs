//! The manifest of an output folder, `manifest.toml`: which run the folder holds (its id,
//! scenario name and the hash of its scenario text), the meniscus version and the start
//! time. It keeps two runs from splicing their files into one folder:
//!
//! * a fresh run refuses a folder that holds files, unless `--force` is given and the folder
//!   is a meniscus output folder (then it is cleared first);
//! * a resumed run refuses a folder whose manifest names another run; into an empty or new
//!   folder it writes its own manifest and continues there;
//! * a live run holds the folder's lock ([`lock`], an advisory lock on `.meniscus.lock`
//!   that the operating system releases when the process ends, however it ends): a second
//!   run into the same folder, `--force` or `--resume` included, is refused while it holds.

use crate::error::HostError;
use std::path::{Path, PathBuf};

/// The file name.
pub const FILE: &str = "manifest.toml";

/// The lock file a live run holds (empty; only its lock matters).
pub const LOCK: &str = ".meniscus.lock";

/// The lock on an output folder, held until dropped (or the process ends).
#[derive(Debug)]
pub struct FolderLock {
    _file: std::fs::File,
    /// The lock file and the folder, if this lock created them (removed again by
    /// [`FolderLock::discard`]).
    created: (Option<PathBuf>, Option<PathBuf>),
}

impl FolderLock {
    /// Releases the lock of a run that was refused, removing the lock file and the folder
    /// if taking the lock created them: a refusal leaves a folder as it was.
    pub fn discard(self) {
        let (file, dir) = self.created.clone();
        drop(self);
        if let Some(f) = file {
            let _ = std::fs::remove_file(f);
        }
        if let Some(d) = dir {
            let _ = std::fs::remove_dir(d);
        }
    }
}

/// Takes `dir`'s run lock (creating the folder and its lock file if needed), or refuses if
/// another process holds it: a run is still writing there.
pub fn lock(dir: &Path) -> Result<FolderLock, HostError> {
    let new_dir = (!dir.exists()).then(|| dir.to_path_buf());
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let path = dir.join(LOCK);
    let new_file = (!path.exists()).then(|| path.clone());
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .read(true)
        .write(true)
        .open(&path)
        .map_err(io_err(&path))?;
    // A process forked by this one (to start another program) shares the lock until it
    // has started that program, a moment: a lock still held after a second is a run's.
    let mut tried = file.try_lock();
    for _ in 0..20 {
        if !matches!(tried, Err(std::fs::TryLockError::WouldBlock)) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
        tried = file.try_lock();
    }
    match tried {
        Ok(()) => Ok(FolderLock {
            _file: file,
            created: (new_file, new_dir),
        }),
        Err(std::fs::TryLockError::WouldBlock) => {
            let holder = read(dir)
                .ok()
                .flatten()
                .map(|m| format!(" ({})", describe(&Some(m))))
                .unwrap_or_default();
            Err(folder_err(
                dir,
                format!(
                    "another meniscus run is still writing into it{holder}: wait for it to end \
                     or stop it (Ctrl-C writes a checkpoint), or give another --out; --force \
                     does not clear a folder in use"
                ),
            ))
        }
        Err(std::fs::TryLockError::Error(e)) => Err(io_err(&path)(e)),
    }
}

/// What the manifest records.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The run's id (also in each of its checkpoints).
    pub run_id: String,
    /// The scenario's name.
    pub scenario: String,
    /// FNV-1a (64-bit) of the scenario's TOML, in hex.
    pub scenario_hash: String,
    /// The meniscus version that started the run.
    pub version: String,
    /// When the run started, seconds since the Unix epoch.
    pub started: u64,
}

/// `path` quoted for a POSIX shell where it needs it (spaces, quotes, `$`, ...), so that a
/// printed command can be pasted as it is.
pub fn shell_quote(path: &Path) -> String {
    let s = path.to_string_lossy();
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+,:@%=".contains(c));
    if plain {
        s.into_owned()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// The command that continues the run of checkpoint `path`.
pub fn resume_command(path: &Path) -> String {
    format!("meniscus run --resume {}", shell_quote(path))
}

/// FNV-1a, 64 bits, of `bytes`.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

fn folder_err(dir: &Path, message: String) -> HostError {
    HostError::Folder {
        dir: dir.to_path_buf(),
        message,
    }
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> HostError + '_ {
    move |source| HostError::Output {
        path: path.to_path_buf(),
        source,
    }
}

/// Reads `dir`'s manifest, if it has one.
pub fn read(dir: &Path) -> Result<Option<Manifest>, HostError> {
    let path = dir.join(FILE);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(io_err(&path)(e)),
    };
    toml::from_str(&text)
        .map(Some)
        .map_err(|e| folder_err(dir, format!("{FILE} is not a meniscus manifest: {e}")))
}

fn write(dir: &Path, m: &Manifest) -> Result<(), HostError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let path = dir.join(FILE);
    let text = toml::to_string(m).unwrap_or_default();
    crate::output::atomic::write(&path, |w| std::io::Write::write_all(w, text.as_bytes()))
        .map_err(io_err(&path))
}

/// Whether `dir` holds nothing but (at most) its lock file.
fn is_empty(dir: &Path) -> Result<bool, HostError> {
    match std::fs::read_dir(dir) {
        Ok(mut entries) => Ok(!entries.any(|e| e.map_or(true, |e| e.file_name() != LOCK))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(true),
        Err(e) => Err(io_err(dir)(e)),
    }
}

/// Whether `dir` looks like a meniscus output folder (a manifest, or the files of a run
/// written before manifests existed): only such a folder may be cleared by `--force`.
fn is_output_folder(dir: &Path) -> bool {
    [FILE, "checkpoint.bin", "diagnostics.csv", "invasion.csv"]
        .iter()
        .any(|f| dir.join(f).is_file())
}

fn describe(m: &Option<Manifest>) -> String {
    match m {
        Some(m) => format!(
            "run {} of scenario `{}` (meniscus {})",
            m.run_id, m.scenario, m.version
        ),
        None => "files of another run".to_string(),
    }
}

fn new_manifest(run_id: String, name: &str, scenario: &str) -> Manifest {
    Manifest {
        run_id,
        scenario: name.to_string(),
        scenario_hash: format!("{:016x}", fnv1a(scenario.as_bytes())),
        version: env!("CARGO_PKG_VERSION").to_string(),
        started: std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0),
    }
}

/// Removes everything in `dir` but its lock file (which this run holds).
fn clear(dir: &Path) -> Result<(), HostError> {
    for entry in std::fs::read_dir(dir).map_err(io_err(dir))? {
        let entry = entry.map_err(io_err(dir))?;
        if entry.file_name() == LOCK {
            continue;
        }
        let path = entry.path();
        let gone = if entry.file_type().map_err(io_err(&path))?.is_dir() {
            std::fs::remove_dir_all(&path)
        } else {
            std::fs::remove_file(&path)
        };
        gone.map_err(io_err(&path))?;
    }
    Ok(())
}

/// Prepares `dir` for a fresh run of scenario `name` (TOML `scenario`) and returns the new
/// run's id. A folder with files is refused, or cleared with `force` if it is a meniscus
/// output folder.
pub fn open_fresh(
    dir: &Path,
    name: &str,
    scenario: &str,
    force: bool,
) -> Result<String, HostError> {
    if !is_empty(dir)? {
        let m = read(dir).ok().flatten();
        if !is_output_folder(dir) {
            return Err(folder_err(
                dir,
                "it holds files that are not a meniscus run's (no manifest.toml, checkpoint.bin \
                 or diagnostics.csv): choose an empty or new folder with --out (--force will \
                 not clear it)"
                    .to_string(),
            ));
        }
        let checkpoint = dir.join("checkpoint.bin");
        if !force && !checkpoint.is_file() {
            return Err(folder_err(
                dir,
                format!(
                    "it already holds {}, which ended before writing a checkpoint (nothing to \
                     resume): give another --out, or add --force to clear the folder first",
                    describe(&m)
                ),
            ));
        }
        if !force {
            return Err(folder_err(
                dir,
                format!(
                    "it already holds {}: give another --out, continue that run with `{}`, or \
                     add --force to clear the folder first",
                    describe(&m),
                    resume_command(&checkpoint)
                ),
            ));
        }
        if !is_output_folder(dir) {
            return Err(folder_err(
                dir,
                "it holds files that are not a meniscus run's (no manifest.toml, checkpoint.bin \
                 or diagnostics.csv), so --force will not clear it: choose an empty folder"
                    .to_string(),
            ));
        }
        clear(dir)?;
    }
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let id = format!("{:x}-{:x}", nanos as u64, std::process::id());
    write(dir, &new_manifest(id.clone(), name, scenario))?;
    Ok(id)
}

/// Prepares `dir` for resuming run `run_id`: its own folder, or an empty or new one (which
/// gets the run's manifest). A folder of another run is refused. Returns whether the
/// folder was new to the run (empty or missing).
pub fn open_for_resume(dir: &Path, run_id: &str, scenario: &str) -> Result<bool, HostError> {
    let m = read(dir)?;
    match &m {
        Some(m) if m.run_id == run_id => {
            remove_stale_temporaries(dir);
            return Ok(false);
        }
        None if is_empty(dir)? => {
            let name = crate::scenario::ScenarioFile::from_toml(scenario)
                .map(|s| s.name().to_string())
                .unwrap_or_default();
            return write(dir, &new_manifest(run_id.to_string(), &name, scenario)).map(|()| true);
        }
        _ => {}
    }
    Err(folder_err(
        dir,
        format!(
            "it holds {}, not run {run_id} of the checkpoint: resume into the checkpoint's own \
             folder or an empty one (--out)",
            describe(&m)
        ),
    ))
}

/// Removes the `*.tmp` files a killed run's atomic writes left in `dir` and its
/// `pictures/` and `snapshots/` (best effort: they are never read).
fn remove_stale_temporaries(dir: &Path) {
    for sub in ["", "pictures", "snapshots"] {
        let Ok(entries) = std::fs::read_dir(dir.join(sub)) else {
            continue;
        };
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().ends_with(".tmp") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// `dir`, or the first of `dir-2`, `dir-3`, ... that is missing or empty: where a fresh run
/// with a default output folder goes (`meniscus run` and the Python package's
/// `meniscus.run`), so that two runs never share one.
pub fn first_free(dir: &Path) -> PathBuf {
    let free = |d: &Path| is_empty(d).unwrap_or(true);
    if free(dir) {
        return dir.to_path_buf();
    }
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    (2..)
        .map(|k| dir.with_file_name(format!("{name}-{k}")))
        .find(|d| free(d))
        .unwrap_or_else(|| dir.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> std::path::PathBuf {
        let d =
            std::env::temp_dir().join(format!("meniscus-manifest-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_used_folder_is_refused_and_force_clears_it() {
        let d = temp("fresh");
        let id = open_fresh(&d, "a", "name = 'a'", false).unwrap();
        std::fs::write(d.join("diagnostics.csv"), "x").unwrap();
        let e = open_fresh(&d, "a", "name = 'a'", false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("--force") && e.contains(&id), "{e}");
        let id2 = open_fresh(&d, "a", "name = 'a'", true).unwrap();
        assert_ne!(id, id2);
        assert!(!d.join("diagnostics.csv").exists());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn force_does_not_clear_a_foreign_folder() {
        let d = temp("foreign");
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("thesis.tex"), "x").unwrap();
        let e = open_fresh(&d, "a", "", true).unwrap_err().to_string();
        assert!(e.contains("not a meniscus"), "{e}");
        assert!(d.join("thesis.tex").exists());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn resuming_into_another_runs_folder_is_refused() {
        let d = temp("resume");
        let id = open_fresh(&d, "a", "name = 'a'", false).unwrap();
        open_for_resume(&d, &id, "name = 'a'").unwrap();
        let e = open_for_resume(&d, "other", "name = 'a'")
            .unwrap_err()
            .to_string();
        assert!(e.contains("not run other"), "{e}");
        let fresh = temp("resume-new");
        open_for_resume(&fresh, "other", "name = 'a'").unwrap();
        assert_eq!(read(&fresh).unwrap().unwrap().run_id, "other");
        std::fs::remove_dir_all(&d).unwrap();
        std::fs::remove_dir_all(&fresh).unwrap();
    }
}
