//! The one run driver, as a user meets it: the fracture invasion stopped at any step (in its
//! relaxation, in the invasion, by SIGTERM, by `kill -9` between checkpoints) and resumed
//! ends bitwise equal to a run never stopped; a particle scenario stopped while relaxing
//! resumes bitwise too; a time step beyond Morris's limits is refused before anything runs;
//! output folders of another run are refused; a closed standard error costs no run.

mod common;

use meniscus::run::checkpoint::Checkpoint;
use meniscus::run::progress::ProgressMode;
use meniscus::run::{run, RunOptions, RunReport, Start};
use meniscus::scenario::builtin;
use meniscus::scenario::{with_overrides, ScenarioFile};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

static NO_STOP: AtomicBool = AtomicBool::new(false);

/// The quickstart, shortened: 40 relaxation steps, 400 invasion steps, a checkpoint every 50.
const SETS: &[&str] = &[
    "phases.relax.steps=40",
    "phases.invade.steps=400",
    "phases.invade.observers.pictures.steps=[0, 200, 400]",
    "phases.invade.observers.snapshots.steps=[0, 200, 400]",
    "invasion.checkpoint_every=50",
];

fn sets() -> Vec<String> {
    SETS.iter().map(|s| s.to_string()).collect()
}

fn short_quickstart() -> Start {
    let text = with_overrides(builtin::text("quickstart").unwrap(), &sets()).unwrap();
    Start::fresh(ScenarioFile::from_toml(&text).unwrap()).unwrap()
}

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

/// The files two runs must agree on, bit for bit.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let listed = |sub: &str| -> Vec<String> {
        std::fs::read_dir(dir.join(sub))
            .map(|d| {
                d.map(|e| format!("{sub}{}", e.unwrap().file_name().to_string_lossy()))
                    .collect()
            })
            .unwrap_or_default()
    };
    let mut names: Vec<String> = listed("")
        .into_iter()
        .chain(listed("snapshots/"))
        .filter(|n| n.ends_with(".vtu") || n.ends_with(".csv") || n.ends_with(".pvd"))
        .collect();
    names.sort();
    names
        .into_iter()
        .map(|n| {
            let b = std::fs::read(dir.join(&n)).unwrap();
            (n, b)
        })
        .collect()
}

fn assert_same(a: &Path, b: &Path, what: &str) {
    let (x, y) = (outputs(a), outputs(b));
    let names = |v: &[(String, Vec<u8>)]| v.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(names(&x), names(&y), "{what}: different files");
    for ((n, p), (_, q)) in x.iter().zip(&y) {
        assert!(p == q, "{what}: {n} differs");
    }
    for n in [
        "invasion.csv",
        "diagnostics.csv",
        "snapshots/quickstart_00000400.vtu",
    ] {
        assert!(x.iter().any(|(m, _)| m == n), "{what}: no {n}");
    }
}

fn resume(dir: &Path) -> RunReport {
    run(Start::Resume(dir.join("checkpoint.bin")), &opts(dir, None)).unwrap()
}

fn wait_for(what: &str, limit: Duration, mut ok: impl FnMut() -> bool) {
    let t = Instant::now();
    while !ok() {
        assert!(t.elapsed() < limit, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn last_record_step(dir: &Path) -> u64 {
    std::fs::read_to_string(dir.join("invasion.csv"))
        .unwrap_or_default()
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').next()?.parse().ok())
        .last()
        .unwrap_or(0)
}

#[test]
fn an_invasion_stopped_anywhere_resumes_bitwise() {
    let root = common::temp_dir("driver-invasion");
    let whole = root.join("whole");
    let r = run(short_quickstart(), &opts(&whole, None)).unwrap();
    assert!(
        !r.interrupted && r.phase == "invade" && r.steps == 400,
        "{r:?}"
    );
    eprintln!("{}", r.summary_line());
    // The quickstart keeps pair lists (skin 0.3): a resumed run rebuilds the list of the
    // checkpoint from its build positions.
    assert!(
        r.pair_lists.0 > 0.0 && r.pair_lists.1 > 10,
        "{:?}",
        r.pair_lists
    );

    // Stopped in the relaxation and in the invasion (off the checkpoint cadence), resumed.
    for (phase, step) in [(0, 17), (1, 123)] {
        let dir = root.join(format!("stop-{phase}-{step}"));
        let r = run(short_quickstart(), &opts(&dir, Some((phase, step)))).unwrap();
        assert!(r.interrupted && r.steps == step, "{r:?}");
        let ck = Checkpoint::read(&r.checkpoint).unwrap();
        assert_eq!((ck.phase as usize, ck.state.steps), (phase, step));
        assert!(
            ck.state.list_origin.is_some(),
            "the checkpoint at step {step} holds its list's build positions"
        );
        let r = resume(&dir);
        assert!(!r.interrupted && r.steps == 400, "{r:?}");
        assert_same(
            &whole,
            &dir,
            &format!("stopped at step {step} of phase {phase}"),
        );
    }

    let exe = env!("CARGO_BIN_EXE_meniscus");
    let spawn = |dir: &Path| {
        let mut c = Command::new(exe);
        c.args(["run", "quickstart", "--threads", "2", "--plain", "--out"])
            .arg(dir);
        for s in SETS {
            c.args(["--set", s]);
        }
        c.stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let limit = Duration::from_secs(120);

    // kill -9 between checkpoints: the records and snapshots written after the last
    // checkpoint are cut back and rewritten by the resumed run.
    let dir = root.join("kill9");
    let mut child = spawn(&dir);
    wait_for("the invasion past step 160", limit, || {
        last_record_step(&dir) >= 160
    });
    child.kill().unwrap();
    let _ = child.wait();
    let ck = Checkpoint::read(&dir.join("checkpoint.bin")).unwrap();
    assert!(ck.phase == 1 && ck.state.steps >= 150, "{}", ck.state.steps);
    let out = Command::new(exe)
        .args(["run", "--resume"])
        .arg(dir.join("checkpoint.bin"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_same(&whole, &dir, "killed with SIGKILL");

    // SIGTERM: a checkpoint, exit status 143 and the resume command.
    let dir = root.join("term");
    let child = spawn(&dir);
    wait_for("the invasion to start", limit, || {
        last_record_step(&dir) >= 20
    });
    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(143), "{stderr}");
    assert!(stderr.contains("meniscus run --resume"), "{stderr}");
    let r = resume(&dir);
    assert_eq!(r.steps, 400);
    assert_same(&whole, &dir, "stopped by SIGTERM");
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_particle_scenario_stopped_while_relaxing_resumes_bitwise() {
    let text = common::SMALL_3D.replacen(
        "[[kinds]]",
        "[relax]\nsteps = 6\ndamp_every = 2\n\n[[kinds]]",
        1,
    );
    let fresh = || {
        Start::Fresh(Box::new(
            meniscus::Scenario::from_toml(&text)
                .unwrap()
                .validate()
                .unwrap(),
        ))
    };
    let root = common::temp_dir("driver-relax");
    let whole = root.join("whole");
    let a = run(fresh(), &opts(&whole, None)).unwrap();
    let dir = root.join("stopped");
    let r = run(fresh(), &opts(&dir, Some((0, 3)))).unwrap();
    assert!(r.interrupted && r.phase == "relax" && r.steps == 3, "{r:?}");
    let b = resume(&dir);
    assert_eq!((a.steps, a.time), (b.steps, b.time));
    assert_eq!(a.kinetic_energy.to_bits(), b.kinetic_energy.to_bits());
    let (ca, cb) = (
        Checkpoint::read(&a.checkpoint).unwrap(),
        Checkpoint::read(&b.checkpoint).unwrap(),
    );
    assert_eq!(ca.state, cb.state);
    assert_eq!(
        std::fs::read(whole.join("diagnostics.csv")).unwrap(),
        std::fs::read(dir.join("diagnostics.csv")).unwrap()
    );
    let _ = std::fs::remove_dir_all(&root);
}

fn check(sets: &[&str]) -> (bool, String) {
    let mut c = Command::new(env!("CARGO_BIN_EXE_meniscus"));
    c.args(["check", "quickstart"]);
    for s in sets {
        c.args(["--set", s]);
    }
    let out = c.output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.success(), text)
}

#[test]
fn a_time_step_beyond_morris_limits_is_refused_with_the_limit() {
    let (ok, text) = check(&[]);
    assert!(ok, "{text}");
    for (set, limit) in [
        ("invasion.dt=2.0", "sound speed"),
        ("invasion.dt=0.5", "sound speed"),
        ("invasion.g=1e6", "gravity"),
    ] {
        let (ok, text) = check(&[set]);
        assert!(!ok, "{set}: {text}");
        assert!(
            text.contains("`invasion.dt`") && text.contains(limit) && text.contains("[14]-[15]"),
            "{set}: {text}"
        );
    }
    // `--set` errors name the key as the file spells it.
    let (ok, text) = check(&["invasion.bogus=1"]);
    assert!(!ok && text.contains("bogus"), "{text}");
    let (ok, text) = check(&["invasoin.g=1"]);
    assert!(!ok && text.contains("no `invasoin`"), "{text}");
    let (ok, text) = check(&["phases.invade.steps=many"]);
    assert!(!ok && text.contains("phases"), "{text}");
    let (ok, text) = check(&["phases.invde.steps=1"]);
    assert!(!ok && text.contains("no entry named `invde`"), "{text}");
}

fn cli_run(args: &[&str], out: &Path) -> (Option<i32>, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_meniscus"))
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn output_folders_of_another_run_are_refused() {
    let root = common::temp_dir("driver-folders");
    let dir = root.join("a");
    let tiny = [
        "run",
        "drop-2d",
        "--set",
        "time.end_time=0.5",
        "--threads",
        "1",
    ];
    let (code, err) = cli_run(&tiny, &dir);
    assert_eq!(code, Some(0), "{err}");
    assert!(dir.join("manifest.toml").is_file());
    // A fresh run into the used folder: refused, files untouched.
    let before = std::fs::read(dir.join("diagnostics.csv")).unwrap();
    let (code, err) = cli_run(&tiny, &dir);
    assert_ne!(code, Some(0));
    assert!(err.contains("--force"), "{err}");
    assert_eq!(before, std::fs::read(dir.join("diagnostics.csv")).unwrap());
    // --force clears it.
    let mut forced = tiny.to_vec();
    forced.push("--force");
    let (code, err) = cli_run(&forced, &dir);
    assert_eq!(code, Some(0), "{err}");
    // Resuming run `a` into the folder of another run `b`: refused.
    let other = root.join("b");
    let (code, err) = cli_run(&tiny, &other);
    assert_eq!(code, Some(0), "{err}");
    let ck: PathBuf = dir.join("checkpoint.bin");
    let (code, err) = cli_run(&["run", "--resume", ck.to_str().unwrap()], &other);
    assert_ne!(code, Some(0));
    assert!(err.contains("not run"), "{err}");
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_closed_standard_error_costs_no_run() {
    let root = common::temp_dir("driver-stderr");
    let dir = root.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_meniscus"))
        .args([
            "run",
            "drop-2d",
            "--set",
            "time.end_time=0.5",
            "--plain",
            "--out",
        ])
        .arg(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The reading end closes at once: every later write to stderr fails.
    drop(child.stderr.take());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0));
    assert!(dir.join("checkpoint.bin").is_file());
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn the_default_folder_of_a_second_run_moves_on() {
    let root = common::temp_dir("driver-default");
    for _ in 0..2 {
        let o = Command::new(env!("CARGO_BIN_EXE_meniscus"))
            .args([
                "run",
                "drop-2d",
                "--set",
                "time.end_time=0.5",
                "--threads",
                "1",
            ])
            .current_dir(&root)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let a = meniscus::run::manifest::read(&root.join("out/drop-2d"))
        .unwrap()
        .unwrap();
    let b = meniscus::run::manifest::read(&root.join("out/drop-2d-2"))
        .unwrap()
        .unwrap();
    assert_ne!(a.run_id, b.run_id);
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_drop_writes_its_shape_and_a_resumed_run_the_same_rows() {
    // drop-2d (a square of liquid rounding), 60 steps, shape.csv every 5, stopped at 23.
    let text = with_overrides(
        builtin::text("drop-2d").unwrap(),
        &[
            "time.end_time=1.2".into(),
            "output.shape_every=5".into(),
            "output.checkpoint_every=10".into(),
        ],
    )
    .unwrap();
    let fresh = || Start::fresh(ScenarioFile::from_toml(&text).unwrap()).unwrap();
    let root = common::temp_dir("driver-shape");
    let whole = root.join("whole");
    run(fresh(), &opts(&whole, None)).unwrap();
    let csv = std::fs::read_to_string(whole.join("shape.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let steps: Vec<u64> = rows.iter().map(|r| r[0] as u64).collect();
    assert_eq!(steps, (0..=60).step_by(5).collect::<Vec<u64>>());
    for r in &rows {
        // The liquid (most particles), centred in the 12 x 12 box, flat in z, a square's
        // gyration (equal in x and y) that stays near it while rounding.
        assert!(r[2] > 100.0, "count {}", r[2]);
        assert!((r[3] - 6.0).abs() < 1.0 && (r[4] - 6.0).abs() < 1.0 && r[5] == 0.0);
        assert!(r[6] > 0.5 && (r[6] - r[7]).abs() < 0.05 * r[6] && r[8] == 0.0);
        assert!(r[12].is_finite());
    }
    let dir = root.join("stopped");
    let r = run(fresh(), &opts(&dir, Some((1, 23)))).unwrap();
    assert!(r.interrupted, "{r:?}");
    resume(&dir);
    assert_eq!(csv, std::fs::read_to_string(dir.join("shape.csv")).unwrap());
    let _ = std::fs::remove_dir_all(&root);
}
