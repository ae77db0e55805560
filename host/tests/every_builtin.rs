//! Every built-in scenario through the one run driver: each, cut down to a few steps per
//! phase (and, for the invasions, to a small slab between plates), runs to its end, and the
//! same run stopped in the middle of its last phase and resumed from that checkpoint writes
//! the same files, bit for bit. The operators' and observers' state goes through the
//! checkpoint by name on the way.

mod common;

use meniscus::run::checkpoint::Checkpoint;
use meniscus::run::progress::ProgressMode;
use meniscus::run::{run, RunOptions, Start};
use meniscus::scenario::{builtin, with_overrides, ScenarioFile};
use std::path::Path;
use std::sync::atomic::AtomicBool;

static NO_STOP: AtomicBool = AtomicBool::new(false);

/// Steps of each phase of a cut-down invasion, and of a particle run.
const STEPS: u64 = 20;

fn opts(dir: &Path, stop_at: Option<(usize, u64)>) -> RunOptions<'static> {
    RunOptions {
        out_dir: dir.to_path_buf(),
        threads: 2,
        progress: ProgressMode::Quiet,
        stop: &NO_STOP,
        stop_at,
        force: false,
    }
}

/// The built-in `name` cut down, and the index of its last phase.
fn cut_down(name: &str) -> (String, usize) {
    let text = builtin::text(name).unwrap();
    match ScenarioFile::from_toml(text).unwrap_or_else(|e| panic!("{name}: {e}")) {
        ScenarioFile::Invasion(s) => {
            let listed = s.phases();
            let phases = listed.len();
            let mut sets: Vec<String> = [
                "invasion.fracture.lx=6.0",
                "invasion.fracture.ly=3.0",
                "invasion.fracture.aperture=[3.0, 3.0]",
                "invasion.fracture.thickness=6.0",
                "invasion.relax_block=3.0",
                "invasion.skin=0.19",
                "invasion.checkpoint_every=5",
            ]
            .iter()
            .map(|s| s.to_string())
            .collect();
            for (k, p) in listed.iter().enumerate() {
                sets.push(format!("phases[{k}].steps={STEPS}"));
                if p.until.is_some() {
                    // Checked twice in the phase; it settles or not, the same either way.
                    sets.push(format!("phases[{k}].until.every={}", STEPS / 2));
                }
            }
            let text = with_overrides(text, &sets).unwrap_or_else(|e| panic!("{name}: {e}"));
            (text, phases - 1)
        }
        ScenarioFile::Particles(s) => {
            let relaxed = s.relax.is_some();
            // `steps` in place of `end_time`: one or the other.
            let mut text = text
                .lines()
                .map(|l| {
                    if l.trim_start().starts_with("end_time") {
                        format!("steps = {STEPS}")
                    } else {
                        l.to_string()
                    }
                })
                .collect::<Vec<_>>()
                .join("\n");
            let mut sets = vec!["output.checkpoint_every=5".to_string()];
            if relaxed {
                sets.push("relax.steps=6".to_string());
            }
            text = with_overrides(&text, &sets).unwrap_or_else(|e| panic!("{name}: {e}"));
            (text, 1)
        }
    }
}

/// The files two runs must agree on, bit for bit: every CSV, VTU and PVD, in the folder and
/// in `snapshots/`.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files = Vec::new();
    for sub in ["", "snapshots/"] {
        let Ok(d) = std::fs::read_dir(dir.join(sub)) else {
            continue;
        };
        for e in d {
            let n = format!("{sub}{}", e.unwrap().file_name().to_string_lossy());
            if [".csv", ".vtu", ".pvd", ".pvtu"]
                .iter()
                .any(|x| n.ends_with(x))
            {
                files.push((n.clone(), std::fs::read(dir.join(&n)).unwrap()));
            }
        }
    }
    files.sort();
    files
}

#[test]
fn every_built_in_runs_and_resumes_bitwise_mid_phase() {
    let root = common::temp_dir("every-builtin");
    let mut checked = 0;
    for name in builtin::names() {
        let (text, last) = cut_down(name);
        let start = || Start::fresh(ScenarioFile::from_toml(&text).unwrap()).unwrap();
        let whole = root.join(format!("{name}-whole"));
        let a = run(start(), &opts(&whole, None)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!a.interrupted, "{name}: {a:?}");
        // The middle of the last phase, which ran its STEPS to the end of the run (the clock
        // may start again at zero where a phase's leaving says so).
        let stop_at = (last, a.steps - STEPS / 2 + 1);
        let dir = root.join(format!("{name}-stopped"));
        let r = run(start(), &opts(&dir, Some(stop_at))).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(r.interrupted, "{name}: not stopped at {stop_at:?}: {r:?}");
        assert_eq!(
            (r.phase.as_str(), r.steps),
            (a.phase.as_str(), stop_at.1),
            "{name}: stopped at {r:?}"
        );
        let b = run(Start::Resume(dir.join("checkpoint.bin")), &opts(&dir, None))
            .unwrap_or_else(|e| panic!("{name}: resume: {e}"));
        assert!(!b.interrupted, "{name}: {b:?}");
        assert_eq!(
            (a.phase.as_str(), a.steps),
            (b.phase.as_str(), b.steps),
            "{name}"
        );
        assert_eq!(
            a.kinetic_energy.to_bits(),
            b.kinetic_energy.to_bits(),
            "{name}: {} against {}",
            a.kinetic_energy,
            b.kinetic_energy
        );
        let (ca, cb) = (
            Checkpoint::read(&a.checkpoint).unwrap(),
            Checkpoint::read(&b.checkpoint).unwrap(),
        );
        assert!(ca.state == cb.state, "{name}: the final states differ");
        assert!(
            ca.protocol == cb.protocol,
            "{name}: the protocol states differ"
        );
        let (x, y) = (outputs(&whole), outputs(&dir));
        let names = |v: &[(String, Vec<u8>)]| v.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
        assert_eq!(names(&x), names(&y), "{name}: different files");
        assert!(
            x.iter().any(|(n, _)| n == "diagnostics.csv"),
            "{name}: no diagnostics.csv"
        );
        for ((n, p), (_, q)) in x.iter().zip(&y) {
            assert!(p == q, "{name}: {n} differs after the resume");
        }
        checked += 1;
    }
    assert_eq!(checked, builtin::names().count());
    let _ = std::fs::remove_dir_all(&root);
}
