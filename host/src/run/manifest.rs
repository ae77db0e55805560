//! The manifest of an output folder, `manifest.toml`: which run the folder holds (its id,
//! scenario name and the hash of its scenario text), the meniscus version and the start
//! time. It keeps two runs from splicing their files into one folder:
//!
//! * a fresh run refuses a folder that holds files, unless `--force` is given and the folder
//!   is a meniscus output folder (then it is cleared first);
//! * a resumed run refuses a folder whose manifest names another run; into an empty or new
//!   folder it writes its own manifest and continues there.

use crate::error::HostError;
use std::path::{Path, PathBuf};

/// The file name.
pub const FILE: &str = "manifest.toml";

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

fn is_empty(dir: &Path) -> Result<bool, HostError> {
    match std::fs::read_dir(dir) {
        Ok(mut entries) => Ok(entries.next().is_none()),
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
        if !force {
            return Err(folder_err(
                dir,
                format!(
                    "it already holds {}: give another --out, continue that run with \
                     `meniscus run --resume {}`, or add --force to clear the folder first",
                    describe(&m),
                    dir.join("checkpoint.bin").display()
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
        std::fs::remove_dir_all(dir).map_err(io_err(dir))?;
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
/// gets the run's manifest). A folder of another run is refused.
pub fn open_for_resume(dir: &Path, run_id: &str, scenario: &str) -> Result<(), HostError> {
    let m = read(dir)?;
    match &m {
        Some(m) if m.run_id == run_id => return Ok(()),
        None if is_empty(dir)? => {
            let name = crate::scenario::ScenarioFile::from_toml(scenario)
                .map(|s| s.name().to_string())
                .unwrap_or_default();
            return write(dir, &new_manifest(run_id.to_string(), &name, scenario));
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

/// `dir`, or the first of `dir-2`, `dir-3`, ... that is missing or empty: where a fresh run
/// with a default output folder goes (`meniscus run` and the Python package's
/// `meniscus.run`), so that two runs never share one.
pub fn first_free(dir: &Path) -> PathBuf {
    let free = |d: &Path| std::fs::read_dir(d).map_or(true, |mut e| e.next().is_none());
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
