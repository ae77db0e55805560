//! Checks that a run on the ranks of an `mpirun` ends bitwise as in one process: the whole
//! run driver over MPI (`meniscus::run::run_on` with `comm::Mpi`), for a short 2D drop, the
//! Poiseuille channel with its automatic time step and a short fracture invasion, and a run
//! stopped on one rank count and resumed on another.
//!
//! ```text
//! cargo build --features mpi -p meniscus --examples
//! mpi=target/debug/examples/mpi_ranks_check
//! mpirun --allow-run-as-root --oversubscribe -np 4 $mpi run drop DIR        # compare with one process
//! mpirun --allow-run-as-root --oversubscribe -np 4 $mpi stop drop DIR 40    # stop at step 40
//! mpirun --allow-run-as-root --oversubscribe -np 2 $mpi resume drop DIR     # resume on 2, compare
//! ```
//!
//! Rank 0 runs the same case in one process (into `DIR/single`, once) and compares the final
//! checkpoints particle by particle (position, velocity, acceleration bits). Exits 0 when they
//! are equal; a difference or an error ends every rank with a nonzero exit and its message.

use meniscus::comm::{Comm, Mpi, Single};
use meniscus::run::checkpoint::Checkpoint;
use meniscus::run::progress::ProgressMode;
use meniscus::run::{run_on, RunOptions, Start};
use meniscus::scenario::{builtin, with_overrides, ScenarioFile};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;

static NO_STOP: AtomicBool = AtomicBool::new(false);

/// A case: a built-in scenario, shortened.
fn case(name: &str) -> Result<String, String> {
    let (scenario, sets): (&str, &[&str]) = match name {
        "drop" => (
            "drop-2d",
            &[
                "time.end_time=2.0",
                "output.snapshot_every=50",
                "output.checkpoint_every=50",
            ],
        ),
        "poiseuille" => (
            "poiseuille",
            &[
                "time.end_time=1.5",
                "output.snapshot_every=50",
                "output.checkpoint_every=50",
            ],
        ),
        "invasion" => (
            "quickstart",
            &[
                "phases.relax.steps=20",
                "phases.invade.steps=120",
                "phases.invade.observers.pictures.steps=[60, 120]",
                "phases.invade.observers.snapshots.steps=[60, 120]",
                "invasion.checkpoint_every=20",
                // Decomposed runs keep no pair lists: the one-process reference searches the
                // cells at every step too.
                "invasion.skin=0",
            ],
        ),
        other => {
            return Err(format!(
                "unknown case `{other}`: drop, poiseuille or invasion"
            ))
        }
    };
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    with_overrides(builtin::text(scenario).ok_or("no such built-in")?, &sets)
        .map_err(|e| e.to_string())
}

fn start(text: &str) -> Result<Start, String> {
    let s = ScenarioFile::from_toml(text).map_err(|e| e.to_string())?;
    Start::fresh(s).map_err(|e| e.to_string())
}

fn opts(dir: &Path, stop_at: Option<(usize, u64)>) -> RunOptions<'static> {
    RunOptions {
        out_dir: dir.to_path_buf(),
        threads: 1,
        progress: ProgressMode::Quiet,
        stop: &NO_STOP,
        stop_at,
        force: true,
    }
}

/// The final checkpoint's particles by id.
fn state(dir: &Path) -> Result<BTreeMap<u32, Vec<u64>>, String> {
    let ck = Checkpoint::read(&dir.join("checkpoint.bin")).map_err(|e| e.to_string())?;
    let s = ck.state;
    let acc = s.acc.ok_or("the final checkpoint has no accelerations")?;
    Ok((0..s.pos.len())
        .map(|i| {
            let bits = [s.pos[i], s.vel[i], acc[i]]
                .iter()
                .flat_map(|v| v.to_array())
                .map(f64::to_bits)
                .collect();
            (s.id[i], bits)
        })
        .collect())
}

/// Rank 0: the single-process run of `text` (once) against the ranks' `dir`.
fn compare(text: &str, base: &Path, dir: &Path) -> Result<String, String> {
    let single = base.join("single");
    if !single.join("checkpoint.bin").is_file() {
        run_on(start(text)?, &opts(&single, None), &mut Single::new())
            .map_err(|e| format!("the single-process run: {e}"))?;
    }
    let (a, b) = (state(&single)?, state(dir)?);
    if a.len() != b.len() {
        return Err(format!(
            "{} particles in one process, {} on ranks",
            a.len(),
            b.len()
        ));
    }
    let differing = a.iter().filter(|(id, v)| b.get(id) != Some(v)).count();
    if differing > 0 {
        return Err(format!(
            "{differing} of {} particles differ from one process",
            a.len()
        ));
    }
    Ok(format!(
        "{} particles bitwise equal to one process",
        a.len()
    ))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut comm = match Mpi::init() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("mpi_ranks_check: {e}");
            return ExitCode::FAILURE;
        }
    };
    match check(&args, &mut comm) {
        Ok(msg) => {
            if comm.rank() == 0 {
                println!("mpi_ranks_check {}: {msg}", args.join(" "));
            }
            comm.finalize();
            ExitCode::SUCCESS
        }
        Err(m) => {
            let m = format!("mpi_ranks_check {}: {m}", args.join(" "));
            comm.abort(&m);
            ExitCode::FAILURE
        }
    }
}

fn check(args: &[String], comm: &mut Mpi) -> Result<String, String> {
    let (what, name, base) = match args {
        [w, n, d, ..] => (w.as_str(), n.as_str(), PathBuf::from(d)),
        _ => return Err("usage: run|stop|resume CASE DIR [STEP]".into()),
    };
    let text = case(name)?;
    let ranks = comm.size();
    let result = match what {
        "run" => {
            let dir = base.join(format!("ranks{ranks}"));
            run_on(start(&text)?, &opts(&dir, None), comm).map_err(|e| e.to_string())?;
            dir
        }
        "stop" => {
            let step: u64 = args
                .get(3)
                .and_then(|s| s.parse().ok())
                .ok_or("stop needs the step to stop at")?;
            let dir = base.join("restart");
            // The last phase (invasion: 1, particles: the run phase 1).
            let r = run_on(start(&text)?, &opts(&dir, Some((1, step))), comm)
                .map_err(|e| e.to_string())?;
            if !r.interrupted {
                return Err(format!("the run ended before step {step}"));
            }
            return Ok(format!("stopped at step {} on {ranks} ranks", r.steps));
        }
        "resume" => {
            let dir = base.join("restart");
            run_on(
                Start::Resume(dir.join("checkpoint.bin")),
                &opts(&dir, None),
                comm,
            )
            .map_err(|e| e.to_string())?;
            dir
        }
        other => return Err(format!("unknown action `{other}`: run, stop or resume")),
    };
    // Rank 0 compares; the others wait for its verdict.
    let mut verdict = Vec::new();
    if comm.rank() == 0 {
        verdict = match compare(&text, &base, &result) {
            Ok(m) => format!("ok{m}"),
            Err(m) => format!("no{m}"),
        }
        .into_bytes();
    }
    comm.broadcast(0, &mut verdict).map_err(|e| e.to_string())?;
    let verdict = String::from_utf8_lossy(&verdict).into_owned();
    match verdict.strip_prefix("ok") {
        Some(m) => Ok(format!("{m} on {ranks} ranks")),
        None => Err(verdict[2..].to_string()),
    }
}
