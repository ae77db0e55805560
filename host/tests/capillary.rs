//! The capillary pressure experiment between plates (`pc-slit`), shortened: the `capillary`
//! observer's windows (a row every `window` steps, the mean of its samples, and one at each
//! phase's end), and a run stopped in the middle of a window resumes to the same rows, bit
//! for bit (the window's running sums are in the checkpoint, by name).

mod common;

use meniscus::run::progress::ProgressMode;
use meniscus::run::{run, RunOptions, Start};
use meniscus::scenario::{builtin, with_overrides, ScenarioFile};
use std::path::Path;
use std::sync::atomic::AtomicBool;

static NO_STOP: AtomicBool = AtomicBool::new(false);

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

/// 40 relaxation steps, 250 of imbibition (windows of 100), 100 of drainage and 100 of
/// imbibition again (windows of 50), a checkpoint every 30 steps.
fn short() -> String {
    let sets: Vec<String> = [
        "phases.relax.steps=40",
        "phases.imbibe.steps=250",
        "phases.imbibe.observers.capillary.window=100",
        "phases.drain.steps=100",
        "phases.drain.observers.capillary.window=50",
        "phases.reimbibe.steps=100",
        "phases.reimbibe.observers.capillary.window=50",
        "invasion.checkpoint_every=30",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    with_overrides(builtin::text("pc-slit").unwrap(), &sets).unwrap()
}

fn start(text: &str) -> Start {
    Start::fresh(ScenarioFile::from_toml(text).unwrap()).unwrap()
}

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn column(csv: &str, name: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let k = lines
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn capillary_windows_average_their_samples_and_resume_bitwise() {
    let text = short();
    let one = common::temp_dir("capillary-whole");
    let r = run(start(&text), &opts(&one, None)).unwrap();
    assert!(!r.interrupted, "{r:?}");
    let csv = read(&one, "capillary.csv");
    // Windows end at 100 and 200 of the imbibition and at its end (250), then every 50 of
    // the next two phases; the phases continue one clock.
    assert_eq!(
        column(&csv, "step"),
        vec![100.0, 200.0, 250.0, 300.0, 350.0, 400.0, 450.0],
        "{csv}"
    );
    // A sample every 10 steps: the first window holds step 0 too.
    assert_eq!(
        column(&csv, "samples"),
        vec![11.0, 10.0, 5.0, 5.0, 5.0, 5.0, 5.0],
        "{csv}"
    );
    // Gravity is each phase's own.
    assert_eq!(
        column(&csv, "g"),
        vec![-0.0015, -0.0015, -0.0015, -0.002, -0.002, -0.0015, -0.0015],
        "{csv}"
    );
    // The liquid enters from the reservoir: the saturation rises while imbibing.
    let s = column(&csv, "saturation");
    assert!(s[0] > 0.0 && s[2] > s[0], "{csv}");
    // One profile row per bin and window, every pressure finite.
    let profile = read(&one, "capillary_profile.csv");
    let p = column(&profile, "pressure");
    assert_eq!(p.len() % 7, 0, "{profile}");
    assert!(p.iter().all(|v| v.is_finite()), "{profile}");
    // Stopped in the middle of a window (imbibition step 130, drainage step 20): the same
    // rows.
    for (phase, at) in [(1usize, 130u64), (2, 270)] {
        let d = common::temp_dir(&format!("capillary-stop-{phase}"));
        let r = run(start(&text), &opts(&d, Some((phase, at)))).unwrap();
        assert!(r.interrupted && r.steps == at, "{r:?}");
        let r = run(Start::Resume(d.join("checkpoint.bin")), &opts(&d, None)).unwrap();
        assert!(!r.interrupted, "{r:?}");
        assert_eq!(read(&d, "capillary.csv"), csv, "stopped in phase {phase}");
        assert_eq!(
            read(&d, "capillary_profile.csv"),
            profile,
            "stopped in phase {phase}"
        );
    }
}
