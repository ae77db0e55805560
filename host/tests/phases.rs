//! Experiments composed in the scenario file: an `[invasion]` table and the `[[phases]]` it
//! expands to run the same bits; a three-phase experiment with no code of its own
//! (`imbibition-slit`) runs its phases in order, its operators acting only in theirs, and
//! resumes bitwise from a stop in either of its last two phases; a malformed phase list is
//! refused with the key named.

mod common;

use meniscus::run::progress::ProgressMode;
use meniscus::run::{run, RunOptions, RunReport, Start};
use meniscus::scenario::{builtin, with_overrides, InvasionScenario, ScenarioFile};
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

fn start(text: &str) -> Start {
    Start::fresh(ScenarioFile::from_toml(text).unwrap()).unwrap()
}

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn invasion(text: &str) -> InvasionScenario {
    match ScenarioFile::from_toml(text).unwrap() {
        ScenarioFile::Invasion(s) => s,
        ScenarioFile::Particles(_) => panic!("not an invasion"),
    }
}

/// The column `name` of `invasion.csv`.
fn column(csv: &str, name: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let c = header.iter().position(|h| *h == name).unwrap();
    lines
        .map(|l| l.split(',').nth(c).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn an_invasion_table_and_its_expanded_phases_run_the_same_bits() {
    let sets: Vec<String> = [
        "invasion.relax_steps=40",
        "invasion.steps=200",
        "invasion.picture_steps=[0, 200]",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    // The quickstart in the compact form (no [[phases]]) and the built-in itself, which lists
    // the phases: shortened the same way, through the keys each has.
    let text = with_overrides(&common::compact("quickstart"), &sets).unwrap();
    let listed: Vec<String> = [
        "phases.relax.steps=40",
        "phases.invade.steps=200",
        "phases.invade.observers.pictures.steps=[0, 200]",
        "phases.invade.observers.snapshots.steps=[0, 200]",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let listed = with_overrides(builtin::text("quickstart").unwrap(), &listed).unwrap();
    assert_eq!(invasion(&listed).phases(), invasion(&text).phases());
    let expanded = invasion(&text).expanded().to_toml();
    assert!(expanded.contains("[[phases]]"), "{expanded}");
    assert!(expanded.contains("type = \"pool\""), "{expanded}");
    // The printed form reads back as the same scenario.
    assert_eq!(
        invasion(&expanded).phases(),
        invasion(&text).phases(),
        "{expanded}"
    );
    let (a, b, c) = (
        common::temp_dir("phases-table"),
        common::temp_dir("phases-expanded"),
        common::temp_dir("phases-built-in"),
    );
    run(start(&text), &opts(&a, None)).unwrap();
    run(start(&expanded), &opts(&b, None)).unwrap();
    run(start(&listed), &opts(&c, None)).unwrap();
    for f in [
        "invasion.csv",
        "diagnostics.csv",
        "snapshots/quickstart_00000200.vtu",
    ] {
        let want = std::fs::read(a.join(f)).unwrap();
        assert!(want == std::fs::read(b.join(f)).unwrap(), "{f} differs");
        assert!(
            want == std::fs::read(c.join(f)).unwrap(),
            "{f} of the built-in's [[phases]] differs"
        );
    }
    for d in [a, b, c] {
        let _ = std::fs::remove_dir_all(&d);
    }
}

/// The phase keys of `[invasion]` each built-in invasion was run from before its phases were
/// written out as `[[phases]]`: `(name, relax_steps, relax_damping, steps, record_every,
/// picture_steps, operate_every)`. Kept here, not read from the files, so that a phase that
/// drifts from what these expanded to fails the test below.
type CompactKeys = (&'static str, u64, f64, u64, u64, &'static [u64], u64);
const COMPACT: &[CompactKeys] = &[
    (
        "quickstart",
        1000,
        0.98,
        2400,
        20,
        &[0, 800, 1600, 2400],
        10,
    ),
    (
        "fracture-nonwetting",
        1000,
        0.98,
        4000,
        20,
        &[1000, 2000, 4000],
        10,
    ),
    (
        "fracture-wetting",
        1000,
        0.98,
        4000,
        20,
        &[1000, 2000, 4000],
        10,
    ),
    (
        "fracture-displacement",
        1000,
        0.98,
        4000,
        20,
        &[1000, 2000, 4000],
        10,
    ),
    (
        "fracture-nonwetting-small",
        1000,
        0.98,
        2000,
        20,
        &[700, 1400, 2000],
        10,
    ),
    (
        "fracture-wetting-small",
        1000,
        0.98,
        2000,
        20,
        &[700, 1400, 2000],
        10,
    ),
    (
        "fracture-displacement-small",
        1000,
        0.98,
        2000,
        20,
        &[700, 1400, 2000],
        10,
    ),
    (
        "fracture-nonwetting-reduced",
        1000,
        0.98,
        1200,
        20,
        &[400, 800, 1200],
        10,
    ),
    (
        "fracture-wetting-reduced",
        1000,
        0.98,
        1200,
        20,
        &[400, 800, 1200],
        10,
    ),
    (
        "fracture-displacement-reduced",
        1000,
        0.98,
        1200,
        20,
        &[400, 800, 1200],
        10,
    ),
];

/// The built-in invasions written with `[[phases]]` from the start.
const COMPOSED: &[&str] = &[
    "imbibition-slit",
    "permeability-slit",
    "relperm-slit",
    "pc-slit",
    "pc-rough",
];

#[test]
fn every_built_in_invasion_lists_exactly_the_phases_its_old_keys_expanded_to() {
    for &(name, relax_steps, relax_damping, steps, record_every, pictures, operate_every) in COMPACT
    {
        let s = invasion(builtin::text(name).unwrap());
        let listed = s
            .phases
            .clone()
            .unwrap_or_else(|| panic!("{name} lists no [[phases]]"));
        let mut c = s.invasion.clone();
        c.relax_steps = relax_steps;
        c.relax_damping = relax_damping;
        c.steps = steps;
        c.record_every = record_every;
        c.picture_steps = pictures.to_vec();
        c.operate_every = operate_every;
        let expanded = meniscus::experiment::expand(&c);
        assert_eq!(listed, expanded, "{name}");
        // Bit for bit: `{:?}` writes every float so that it reads back to the same bits.
        assert_eq!(format!("{listed:?}"), format!("{expanded:?}"), "{name}");
        // The rest of the set-up is unchanged, so the run is the one the old file made.
        assert_eq!(
            format!("{:?}", s.invasion),
            format!("{c:?}"),
            "{name}: [invasion]'s compact keys no longer hold the values its phases came from"
        );
        assert_eq!(s.phases(), listed, "{name}");
    }
    // Every built-in invasion is either in the table or was composed with phases.
    for name in builtin::names() {
        if let ScenarioFile::Invasion(s) = ScenarioFile::from_toml(builtin::text(name).unwrap())
            .unwrap_or_else(|e| panic!("{name}: {e}"))
        {
            assert!(s.phases.is_some(), "{name} lists no [[phases]]");
            assert!(
                COMPACT.iter().any(|c| c.0 == name) || COMPOSED.contains(&name),
                "{name}: add it to COMPACT (with the keys it was run from) or COMPOSED"
            );
        }
    }
}

/// The imbibition built-in, shortened: 40 relaxation steps, 300 of imbibition, 200 released.
fn short_imbibition() -> String {
    let sets: Vec<String> = [
        "phases[0].steps=40",
        "phases[1].steps=300",
        "phases[2].steps=200",
        "invasion.checkpoint_every=50",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    with_overrides(builtin::text("imbibition-slit").unwrap(), &sets).unwrap()
}

fn finished(r: RunReport) -> RunReport {
    assert!(!r.interrupted, "{r:?}");
    r
}

#[test]
fn imbibition_runs_its_three_phases_and_resumes_bitwise_in_each() {
    let text = short_imbibition();
    let one = common::temp_dir("phases-imbibition");
    let r = finished(run(start(&text), &opts(&one, None)).unwrap());
    assert_eq!((r.phase.as_str(), r.steps), ("release", 500), "{r:?}");
    let csv = read(&one, "invasion.csv");
    let step = column(&csv, "step");
    // One row every 20 steps over both fracture phases, none twice at the phase change.
    let want: Vec<f64> = (0..=25).map(|k| 20.0 * k as f64).collect();
    assert_eq!(step, want, "{csv}");
    // The pool holds the head while imbibing and is gone once released.
    let inflow = column(&csv, "inflow");
    assert!(inflow[15] > 0.0, "{csv}");
    assert!(inflow[15..].iter().all(|&v| v == inflow[15]), "{csv}");
    let saturation = column(&csv, "saturation");
    assert!(saturation[15] > saturation[0] + 0.01, "{csv}");
    assert!(one.join("figure.png").is_file());
    assert!(one.join("snapshots/imbibition-slit_00000000.vtu").is_file());
    // Stopped while imbibing and once released, resumed: the same files.
    for (phase, at) in [(1usize, 130u64), (2, 410)] {
        let d = common::temp_dir(&format!("phases-imbibition-{phase}"));
        let r = run(start(&text), &opts(&d, Some((phase, at)))).unwrap();
        assert!(r.interrupted && r.steps == at, "{r:?}");
        finished(run(Start::Resume(d.join("checkpoint.bin")), &opts(&d, None)).unwrap());
        assert_eq!(read(&d, "invasion.csv"), csv, "stopped in phase {phase}");
        assert_eq!(
            read(&d, "diagnostics.csv"),
            read(&one, "diagnostics.csv"),
            "stopped in phase {phase}"
        );
        let _ = std::fs::remove_dir_all(&d);
    }
    let _ = std::fs::remove_dir_all(&one);
}

#[test]
fn a_malformed_phase_list_is_refused_with_its_key() {
    let text = short_imbibition();
    for (set, needle) in [
        (
            "phases[0].leave=\"continue\"",
            "`phases`: one phase, not the last, must have leave = \"impose-fracture\"",
        ),
        (
            "phases[1].operators[1].every=0",
            "`phases[1].operators[1].every`",
        ),
        ("phases[0].dt=1.0", "`phases[0].dt`"),
        ("phases[2].name=\"imbibe\"", "`phases[2].name`"),
        ("phases[1].operators[0].kind=1", "`phases[1].operators[0]`"),
        ("phases[2].observers[4].every=1", "`phases[2].observers[4]`"),
    ] {
        let e = with_overrides(&text, &[set.to_string()])
            .and_then(|t| ScenarioFile::from_toml(&t))
            .and_then(|s| s.check())
            .expect_err(set)
            .to_string();
        assert!(e.contains(needle), "{set}: {e}");
    }
    // A key of [invasion] that the phases replace, set on the command line: refused, not
    // ignored.
    let e = meniscus::load_scenario_with("imbibition-slit", &["invasion.steps=400".into()])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("--set invasion.steps=400")
            && e.contains("use --set phases.imbibe.steps=400 or --set phases.release.steps=400"),
        "{e}"
    );
    let e = meniscus::load_scenario_with("quickstart", &["invasion.steps=400".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("use --set phases.invade.steps=400"), "{e}");
    assert!(
        meniscus::load_scenario_with("quickstart", &["phases.invade.steps=400".into()]).is_ok()
    );
    // The compact form still takes the [invasion] keys.
    let compact = with_overrides(
        &common::compact("quickstart"),
        &["invasion.steps=400".into()],
    );
    assert_eq!(invasion(&compact.unwrap()).phases()[1].steps, 400);
    // An operator of the fracture before the fracture is imposed.
    let bad = with_overrides(
        &text,
        &["phases[0].operators[0]={ type = \"pool\" }".to_string()],
    )
    .unwrap();
    let e = ScenarioFile::from_toml(&bad)
        .unwrap()
        .check()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`phases[0].operators[0].type`") && e.contains("after the one that imposes"),
        "{e}"
    );
}
