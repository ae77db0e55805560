//! Invasion scenarios: a file with an `[invasion]` table describes the paper's fracture
//! invasion (experiment 3). It survives a TOML round trip, a misspelt or out-of-range key is
//! named with the fix, the particle-format reader points to `meniscus run`, and a tiny run
//! from a file through `meniscus run` writes `invasion.csv` with a growing saturation.

mod common;

use meniscus::scenario::builtin;
use meniscus::scenario::{InvasionScenario, ScenarioFile};
use meniscus::{Scenario, ScenarioError};

/// The quickstart in the compact form (its `[invasion]` keys, no `[[phases]]`), as a user's
/// own file writes it.
fn quickstart() -> String {
    common::compact("quickstart")
}

fn invasion(text: &str) -> InvasionScenario {
    match ScenarioFile::from_toml(text).unwrap() {
        ScenarioFile::Invasion(s) => s,
        other => panic!("not an invasion: {other:?}"),
    }
}

#[test]
fn invasion_scenario_round_trips() {
    for name in [
        "quickstart",
        "fracture-displacement",
        "fracture-wetting-reduced",
    ] {
        let s = invasion(builtin::text(name).unwrap());
        let text = s.to_toml();
        assert!(text.contains("[invasion]"), "{text}");
        assert_eq!(invasion(&text), s, "{name}");
    }
    // Run settings are optional in the file and survive too.
    let mut s = invasion(&quickstart());
    s.invasion.bounce = meniscus::fracture::invasion::BounceRule::NoSlip;
    s.invasion.wall_pressure = meniscus::fracture::invasion::WallPressure::Summation;
    s.invasion.bounce_depth = 0.2;
    assert_eq!(invasion(&s.to_toml()), s);
}

#[test]
fn a_bad_key_in_invasion_is_named_with_what_is_allowed() {
    // Misspelt key inside [invasion].
    let text = quickstart().replace("wall_layer = 1.0", "wall_layr = 1.0");
    let msg = ScenarioFile::from_toml(&text).unwrap_err().to_string();
    assert!(
        msg.contains("`invasion.wall_layr`"),
        "the dotted key: {msg}"
    );
    assert!(msg.contains("unknown field"), "{msg}");
    assert!(msg.contains("`wall_layer`"), "lists what is allowed: {msg}");
    // ... and in a sub-table.
    let text = quickstart().replace("hurst = 0.7", "hurts = 0.7");
    let msg = ScenarioFile::from_toml(&text).unwrap_err().to_string();
    assert!(msg.contains("`invasion.fracture.hurts`"), "{msg}");
    assert!(msg.contains("`hurst`"), "{msg}");
    // A particle-format key next to [invasion] says what the form holds.
    let text = format!("dim = 3\n{}", quickstart());
    let msg = ScenarioFile::from_toml(&text).unwrap_err().to_string();
    assert!(
        msg.contains("`dim`") && msg.contains("only `name`"),
        "{msg}"
    );
    // A missing key is named.
    let text = quickstart().replace("bin = 0.5", "");
    let msg = ScenarioFile::from_toml(&text).unwrap_err().to_string();
    assert!(msg.contains("missing field `bin`"), "{msg}");
    // Out-of-range values name the key, the value and the fix.
    let cases = [
        ("dt = 0.025", "dt = -1.0", "invasion.dt", "-1", "> 0"),
        (
            "hurst = 0.7",
            "hurst = 1.5",
            "invasion.fracture.hurst",
            "1.5",
            "(0, 1)",
        ),
        (
            "pool_length = 1.0",
            "pool_length = 11.0",
            "invasion.pool_length",
            "11",
            "lengthen the fracture",
        ),
        (
            "thickness = 6.0",
            "thickness = 4.0",
            "invasion.fracture.thickness",
            "4",
            "larger thickness",
        ),
        (
            "aperture = [3.0, 3.0]",
            "aperture = [3.0, 2.0]",
            "invasion.fracture.aperture[1]",
            "2",
            ">= the minimum",
        ),
        (
            "record_every = 20",
            "record_every = 0",
            "invasion.record_every",
            "0",
            ">= 1",
        ),
    ];
    for (from, to, key, value, allowed) in cases {
        let text = quickstart().replace(from, to);
        assert_ne!(text, quickstart(), "{from}");
        match invasion(&text).validate() {
            Err(e @ ScenarioError::Invalid { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains(key), "key {key}: {msg}");
                assert!(msg.contains(value), "value {value}: {msg}");
                assert!(msg.contains(allowed), "allowed {allowed}: {msg}");
            }
            other => panic!("{to}: {other:?}"),
        }
    }
    // The particle-format reader (and so the C API) points to `meniscus run`.
    let msg = Scenario::from_toml(&quickstart()).unwrap_err().to_string();
    assert!(
        msg.contains("fracture invasion") && msg.contains("meniscus run"),
        "{msg}"
    );
}

#[test]
fn a_tiny_invasion_from_a_file_writes_a_growing_saturation() {
    let dir = common::temp_dir("invasion-file");
    let file = dir.join("tiny.toml");
    let text = quickstart()
        .replace("name = \"quickstart\"", "name = \"tiny\"")
        .replace("relax_steps = 1000", "relax_steps = 20")
        .replace(
            "picture_steps = [0, 800, 1600, 2400]",
            "picture_steps = [0, 240]",
        );
    std::fs::write(&file, text).unwrap();
    let exe = env!("CARGO_BIN_EXE_meniscus");
    // `meniscus check` knows the form.
    let out = std::process::Command::new(exe)
        .arg("check")
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("ok: invasion `tiny`"));
    // `--set` replaces the file's values, checked like the file; `check` takes it too.
    let out = std::process::Command::new(exe)
        .arg("check")
        .arg(&file)
        .args(["--set", "invasion.steps=240", "--set", "invasion.g=0.02"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("g = 0.02, 240 steps"), "{stdout}");
    // The output goes to --out.
    let run = dir.join("run");
    let t = std::time::Instant::now();
    let out = std::process::Command::new(exe)
        .arg("run")
        .arg(&file)
        .args(["--threads", "1", "--set", "invasion.steps=240", "--set"])
        .arg("invasion.picture_steps=[0, 240]")
        .args(["--set", "invasion.g=0.02", "--out"])
        .arg(&run)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let ck = meniscus::run::checkpoint::Checkpoint::read(&run.join("checkpoint.bin")).unwrap();
    assert!(ck.scenario.contains("g = 0.02"), "{}", ck.scenario);
    eprintln!(
        "tiny invasion: {:.1} s\n{}",
        t.elapsed().as_secs_f64(),
        String::from_utf8_lossy(&out.stdout)
    );
    let csv = std::fs::read_to_string(run.join("invasion.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (c_step, c_sat) = (col("step"), col("saturation"));
    let rows: Vec<(u64, f64)> = lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (v[c_step].parse().unwrap(), v[c_sat].parse().unwrap())
        })
        .collect();
    assert_eq!(rows.first().unwrap().0, 0);
    assert_eq!(rows.last().unwrap().0, 240, "{csv}");
    assert_eq!(rows.len(), 240 / 20 + 1, "{csv}");
    let (first, last) = (rows[0].1, rows.last().unwrap().1);
    assert!(last > first + 0.02, "saturation {first} -> {last}\n{csv}");
    for w in rows.windows(2) {
        assert!(w[1].1 >= w[0].1 - 0.01, "saturation fell: {w:?}");
    }
    assert!(
        !run.join("snapshot_000000.vtu").exists(),
        "one naming scheme"
    );
    for f in [
        "aperture.png",
        "tiny.pvd",
        "snapshots/tiny_00000000.vtu",
        "snapshots/tiny_00000240.vtu",
        "pictures/tiny_00000000_xz.png",
        "pictures/tiny_00000240_xy.png",
        "figure.png",
    ] {
        assert!(run.join(f).exists(), "{f}");
    }
    // An invasion key set on a particle scenario is named, and nothing is written.
    let out = std::process::Command::new(exe)
        .args(["run", "drop-2d", "--set", "invasion.g=0.1", "--out"])
        .arg(dir.join("no"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("no `invasion`"), "{stderr}");
    assert!(!dir.join("no").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A run that ends before its first picture step has no stages for `figure.png`: it ends
/// well, without the figure (it used to fail at the end with "cannot write figure.png").
#[test]
fn a_run_shorter_than_its_first_picture_ends_well_without_the_figure() {
    let dir = common::temp_dir("invasion-no-pictures");
    let exe = env!("CARGO_BIN_EXE_meniscus");
    let out = std::process::Command::new(exe)
        .args(["run", "quickstart", "--threads", "1", "--plain"])
        .args([
            "--set",
            "phases.relax.steps=10",
            "--set",
            "phases.invade.steps=20",
        ])
        .args(["--set", "phases.invade.observers.pictures.steps=[400]"])
        .args([
            "--set",
            "phases.invade.observers.snapshots.steps=[400]",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(dir.join("invasion.csv").is_file());
    assert!(!dir.join("figure.png").exists());
}
