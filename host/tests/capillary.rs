//! The capillary pressure experiment between plates (`pc-slit`), shortened: the `capillary`
//! observer's windows (a row every `window` steps, the mean of its samples, and one at each
//! phase's end), and a run stopped in the middle of a window resumes to the same rows, bit
//! for bit (the window's running sums are in the checkpoint, by name). And `meniscus
//! retention`: the stages, branches and fits of a Pc(S) curve read from such tables.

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
    // Each slice's capillary pressure is hydrostatic: up the column it grows by -ρ g per
    // unit length (0.057 at g = -0.0015), or the window has no line (NaN in every bin).
    let (x, pc) = (
        column(&profile, "x"),
        column(&profile, "capillary_pressure"),
    );
    let gs = column(&csv, "g");
    for (w, g) in gs.iter().enumerate() {
        let (xs, pcs) = (&x[7 * w..7 * w + 7], &pc[7 * w..7 * w + 7]);
        if pcs.iter().all(|v| v.is_nan()) {
            continue;
        }
        for b in 1..7 {
            let want = -38.0 * g * (xs[b] - xs[b - 1]);
            assert!((pcs[b] - pcs[b - 1] - want).abs() < 1e-5, "{profile}");
        }
    }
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

/// A Pc(S) curve of van Genuchten's form with `alpha`, `n` and `sr`.
fn vg(pc: f64, alpha: f64, n: f64, sr: f64) -> f64 {
    sr + (1.0 - sr) * (1.0 + (alpha * pc).powf(n)).powf(-(1.0 - 1.0 / n))
}

/// Writes the `capillary` tables of three stages (g = -0.002, -0.003, -0.002; windows at
/// rest whose slices follow the given curves, the last stage still moving) and runs
/// `meniscus retention` on them.
#[test]
fn retention_reads_the_branches_and_fits_them() {
    let d = common::temp_dir("retention");
    let mut csv = String::from(meniscus::observe::capillary::HEADER);
    let mut profile = String::from(meniscus::observe::capillary::PROFILE_HEADER);
    csv.push('\n');
    profile.push('\n');
    // (g, the step of each window, its saturation, the curve's alpha).
    let stages: [(f64, [u64; 2], [f64; 2], f64); 3] = [
        (-0.002, [2000, 4000], [0.600, 0.605], 2.0),
        (-0.003, [6000, 8000], [0.500, 0.502], 1.2),
        (-0.002, [10000, 12000], [0.520, 0.560], 2.0),
    ];
    for (g, steps, sats, alpha) in stages {
        for (step, sat) in steps.iter().zip(sats) {
            csv.push_str(&format!(
                "{step},0,{g},200,{sat},NaN,NaN,0,NaN,NaN,NaN,NaN\n"
            ));
            for b in 0..40 {
                let x = 1.25 + 0.5 * b as f64;
                let pc = 0.05 * b as f64;
                let fill = vg(pc, alpha, 3.0, 0.1);
                profile.push_str(&format!("{step},{x},{fill},0,0,0,0,{pc}\n"));
            }
        }
    }
    std::fs::write(d.join("capillary.csv"), csv).unwrap();
    std::fs::write(d.join("capillary_profile.csv"), profile).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_meniscus"))
        .args(["retention", d.to_str().unwrap()])
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{said}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(said.contains("stage 0: g = -0.002, imbibition"), "{said}");
    assert!(said.contains("stage 1: g = -0.003, drainage"), "{said}");
    assert!(said.contains("not settled: left out"), "{said}");
    // The points: every stage's last window, less the bins whose centres lie within the
    // margin (1.0) of the lowest and highest centres: two of 0.5 at either end.
    let points = read(&d, "retention.csv");
    assert_eq!(column(&points, "stage").len(), 3 * 36, "{points}");
    let drainage = column(&points, "drainage");
    assert_eq!(drainage.iter().filter(|&&v| v == 1.0).count(), 36);
    // The fits recover each branch's curve (the unsettled third stage is left out of the
    // imbibition branch, or its points would be counted twice).
    let fits = read(&d, "retention_fit.csv");
    assert_eq!(column(&fits, "drainage"), vec![0.0, 1.0], "{fits}");
    assert_eq!(column(&fits, "points"), vec![36.0, 36.0], "{fits}");
    let alpha = column(&fits, "vg_alpha");
    assert!(
        (alpha[0] - 2.0).abs() < 1e-3 && (alpha[1] - 1.2).abs() < 1e-3,
        "{fits}"
    );
    let n = column(&fits, "vg_n");
    assert!(n.iter().all(|n| (n - 3.0).abs() < 1e-3), "{fits}");
    // A lower alpha is a higher entry pressure: Brooks-Corey's for the drainage branch lies
    // above the imbibition branch's.
    let entry = column(&fits, "bc_entry");
    assert!(entry[1] > entry[0], "{fits}");
    // A folder without the tables gives an error that names the file.
    let empty = common::temp_dir("retention-empty");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_meniscus"))
        .args(["retention", empty.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("capillary.csv"));
    let _ = std::fs::remove_dir_all(&d);
    let _ = std::fs::remove_dir_all(&empty);
}

/// `until`: a phase ends at the first check where the saturation changed by less than the
/// limit (a limit of 1 is met at the second check), its observers' rows and end where it
/// settled; a limit never met runs the phase's steps; a run stopped between checks resumes
/// to the same end, bit for bit (the last check's saturation is in the checkpoint).
#[test]
fn a_phase_ends_where_its_saturation_settles() {
    let settle = |limit: &str| {
        let sets: Vec<String> = [
            "phases.relax.steps=40",
            "phases.imbibe.steps=250",
            "phases.imbibe.observers.capillary.window=50",
            "phases.drain.steps=50",
            "phases.drain.observers.capillary.window=50",
            "phases.reimbibe.steps=50",
            "phases.reimbibe.observers.capillary.window=50",
            "invasion.checkpoint_every=30",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([format!(
            "phases.imbibe.until={{ every = 60, saturation_change = {limit} }}"
        )])
        .collect();
        with_overrides(builtin::text("pc-slit").unwrap(), &sets).unwrap()
    };
    let early = settle("1.0");
    let d = common::temp_dir("until-early");
    let r = run(start(&early), &opts(&d, None)).unwrap();
    assert!(!r.interrupted, "{r:?}");
    // Checks at 60 and 120: settled at 120, so the imbibition's last row is at 120 and the
    // drainage runs 50 steps from there.
    let csv = read(&d, "capillary.csv");
    assert_eq!(
        column(&csv, "step"),
        vec![50.0, 100.0, 120.0, 170.0, 220.0],
        "{csv}"
    );
    // The clock starts again where the fracture is imposed.
    assert_eq!(r.steps, 120 + 50 + 50, "{r:?}");
    // Never met: the phase runs its 250 steps.
    let d2 = common::temp_dir("until-never");
    let r = run(start(&settle("1e-12")), &opts(&d2, None)).unwrap();
    assert_eq!(r.steps, 250 + 50 + 50, "{r:?}");
    // Stopped at step 100 of the imbibition, after the first check: the same end.
    let d3 = common::temp_dir("until-stop");
    let r = run(start(&early), &opts(&d3, Some((1, 100)))).unwrap();
    assert!(r.interrupted, "{r:?}");
    let r = run(Start::Resume(d3.join("checkpoint.bin")), &opts(&d3, None)).unwrap();
    assert_eq!(r.steps, 120 + 50 + 50, "{r:?}");
    assert_eq!(read(&d3, "capillary.csv"), csv);
    assert_eq!(
        read(&d3, "capillary_profile.csv"),
        read(&d, "capillary_profile.csv")
    );
    // Keys checked by name.
    for (set, key) in [
        (
            "{ every = 0, saturation_change = 0.01 }",
            "phases[1].until.every",
        ),
        (
            "{ every = 300, saturation_change = 0.01 }",
            "phases[1].until.every",
        ),
        (
            "{ every = 60, saturation_change = -1.0 }",
            "phases[1].until.saturation_change",
        ),
    ] {
        let text = builtin::text("pc-slit").unwrap();
        let e = with_overrides(
            text,
            &[
                "phases.imbibe.steps=250".to_string(),
                format!("phases.imbibe.until={set}"),
            ],
        )
        .and_then(|t| ScenarioFile::from_toml(&t))
        .and_then(|s| s.check())
        .unwrap_err()
        .to_string();
        assert!(e.contains(key), "{set}: {e}");
    }
    let text = builtin::text("pc-slit").unwrap();
    let e = with_overrides(
        text,
        &["phases.relax.until={ every = 10, saturation_change = 0.01 }".to_string()],
    )
    .and_then(|t| ScenarioFile::from_toml(&t))
    .and_then(|s| s.check())
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("phases[0].until") && e.contains("imposes"),
        "{e}"
    );
    for d in [d, d2, d3] {
        let _ = std::fs::remove_dir_all(&d);
    }
}
