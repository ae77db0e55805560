//! Running a scenario through the run driver on in-process ranks (`comm::Local`), shared by
//! the decomposed-run tests.

use meniscus::comm::Local;
use meniscus::error::HostError;
use meniscus::run::progress::ProgressMode;
use meniscus::run::{run_on, RunOptions, RunReport, Start};
use meniscus::scenario::ScenarioFile;
use std::path::Path;
use std::sync::atomic::AtomicBool;

static NO_STOP: AtomicBool = AtomicBool::new(false);

/// A fresh start of the scenario `text`.
pub fn start(text: &str) -> Start {
    Start::fresh(ScenarioFile::from_toml(text).unwrap()).unwrap()
}

/// One thread, quiet, into `dir`, stopped as asked by `stop_at`.
pub fn opts(dir: &Path, stop_at: Option<(usize, u64)>) -> RunOptions<'static> {
    RunOptions {
        out_dir: dir.to_path_buf(),
        threads: 1,
        progress: ProgressMode::Quiet,
        stop: &NO_STOP,
        stop_at,
        force: false,
    }
}

/// Runs on `ranks` in-process ranks; every rank's result.
pub fn on_ranks(
    ranks: usize,
    dir: &Path,
    what: impl Fn() -> Start + Sync,
    stop_at: Option<(usize, u64)>,
) -> Vec<Result<RunReport, HostError>> {
    Local::run(ranks, |comm| run_on(what(), &opts(dir, stop_at), comm))
}
