//! Bad input refused up front with a message naming the key or option, the value and what is
//! allowed: fills outside the domain, time steps that do not divide the run, scenarios too
//! big for memory, absurd `meniscus fracture` options, unknown study names, too many cells
//! and out-of-range invasion settings.

use meniscus::scenario::builtin;
use meniscus::Scenario;
use std::process::Command;

mod common;

fn exe() -> Command {
    Command::new(env!("CARGO_BIN_EXE_meniscus"))
}

/// The small 2D particle scenario (dt = 0.02, end_time = 60, a 12 x 12 periodic box).
fn drop_2d() -> String {
    builtin::text("drop-2d").unwrap().to_string()
}

/// The message a particle scenario is refused with.
fn reject(text: &str) -> String {
    match Scenario::from_toml(text).and_then(|s| s.validate().map(|_| ())) {
        Ok(()) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn accept(text: &str) {
    if let Err(e) = Scenario::from_toml(text).and_then(|s| s.validate().map(|_| ())) {
        panic!("refused: {e}\n{text}");
    }
}
use meniscus::scenario::ScenarioFile;

#[test]
fn an_out_of_range_invasion_setting_names_its_key() {
    let text = builtin::text("quickstart").unwrap().replace(
        "relax_steps = 1000\n",
        "relax_steps = 99999999999999999999\n",
    );
    let msg = match ScenarioFile::from_toml(&text) {
        Ok(_) => panic!("accepted an overflowing relax_steps"),
        Err(e) => e.to_string(),
    };
    assert!(msg.contains("invasion.relax_steps"), "{msg}");
    assert!(!msg.contains("unknown field"), "{msg}");
    let text = builtin::text("quickstart")
        .unwrap()
        .replace("relax_steps = 1000\n", "relax_steps = -1\n");
    let msg = ScenarioFile::from_toml(&text).unwrap_err().to_string();
    assert!(msg.contains("invasion.relax_steps"), "{msg}");
}

#[test]
fn an_unknown_study_creates_no_folder_and_lists_the_studies() {
    let dir = common::temp_dir("validate-nosuch");
    for with_out in [false, true] {
        let mut cmd = exe();
        cmd.current_dir(&dir).args(["validate", "nosuch"]);
        if with_out {
            cmd.args(["--out", "given"]);
        }
        let out = cmd.output().unwrap();
        assert_eq!(out.status.code(), Some(1));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("unknown study `nosuch`"), "{err}");
        for (name, _) in meniscus::studies::suite::STUDIES {
            assert!(err.contains(name), "lists {name}: {err}");
        }
    }
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert!(left.is_empty(), "left behind: {left:?}");
    // The library refuses before creating its folder too.
    let out = dir.join("lib");
    let ex = meniscus::Rayon::new(1).unwrap();
    let e = meniscus::studies::suite::run("nosuch", true, &out, &ex).unwrap_err();
    assert!(e.to_string().contains("contact-angle-3d"), "{e}");
    assert!(!out.exists());
}

#[test]
fn a_time_step_must_divide_the_run() {
    assert!(drop_2d().contains("end_time = 60.0") && drop_2d().contains("dt = 0.02"));
    let msg = reject(&drop_2d().replace("dt = 0.02", "dt = 100.0"));
    assert!(msg.contains("`time.dt` = 100"), "{msg}");
    assert!(msg.contains("end_time = 60"), "{msg}");
    let msg = reject(&drop_2d().replace("end_time = 60.0", "end_time = 60.01"));
    assert!(msg.contains("`time.end_time` = 60.01"), "{msg}");
    assert!(msg.contains("60 (3000 steps)"), "the multiple below: {msg}");
    assert!(
        msg.contains("60.02 (3001 steps)"),
        "the multiple above: {msg}"
    );
    // Floating point: 10 / 0.025 and 0.3 / 0.1 are whole numbers of steps.
    accept(
        &drop_2d()
            .replace("end_time = 60.0", "end_time = 10.0")
            .replace("dt = 0.02", "dt = 0.025"),
    );
    accept(
        &drop_2d()
            .replace("end_time = 60.0", "end_time = 0.3")
            .replace("dt = 0.02", "dt = 0.1"),
    );
    // One step that is the whole run (below the core's bound on dt, 0.25 h / sqrt(kT)).
    accept(
        &drop_2d()
            .replace("end_time = 60.0", "end_time = 0.2")
            .replace("dt = 0.02", "dt = 0.2"),
    );
    // An automatic time step is not checked against the end.
    accept(
        &drop_2d()
            .replace("dt = 0.02", "auto_dt = { safety = 0.5 }")
            .replace("end_time = 60.0", "end_time = 60.01"),
    );
}

#[test]
fn a_fill_outside_the_domain_is_refused() {
    let good = "shape = { type = \"box\", lo = [3.5, 3.5], hi = [8.5, 8.5] }";
    assert!(drop_2d().contains(good));
    // Periodic axes too: the points beyond would wrap onto the others.
    let msg = reject(&drop_2d().replace(
        good,
        "shape = { type = \"box\", lo = [3.5, 3.5], hi = [80.5, 80.5] }",
    ));
    assert!(
        msg.contains("`particles[0].shape.hi` = [80.5, 80.5]"),
        "{msg}"
    );
    assert!(msg.contains("[0, 12]"), "the domain's bounds: {msg}");
    let msg = reject(&drop_2d().replace(
        good,
        "shape = { type = \"box\", lo = [-30.0, 3.5], hi = [-20.0, 8.5] }",
    ));
    assert!(
        msg.contains("`particles[0].shape.lo` = [-30, 3.5]"),
        "{msg}"
    );
    let msg = reject(&drop_2d().replace(
        good,
        "shape = { type = \"disc\", center = [6.0, 6.0], radius = 7.0 }",
    ));
    assert!(msg.contains("`particles[0].shape.radius` = 7"), "{msg}");
    let msg = reject(&drop_2d().replace(
        good,
        "shape = { type = \"slab\", axis = \"x\", from = 2.0, to = 13.0 }",
    ));
    assert!(msg.contains("`particles[0].shape.to` = 13"), "{msg}");
    accept(&drop_2d().replace(
        good,
        "shape = { type = \"box\", lo = [0.0, 0.0], hi = [12.0, 12.0] }",
    ));
}

#[test]
fn too_many_cells_says_how_many_and_the_limit() {
    let domain = "hi = [12.0, 12.0]";
    assert!(drop_2d().contains(domain));
    // 4e7 x 24 cells of side 1/2: more than the host allocates.
    let msg = reject(&drop_2d().replace(domain, "hi = [2.0e7, 12.0]"));
    assert!(
        msg.contains("`domain` = 960000000 neighbour cells"),
        "{msg}"
    );
    assert!(msg.contains("at most 67108864 cells"), "{msg}");
    assert!(msg.contains("larger kernel.range"), "{msg}");
    // 1e15 x 1e15 cells: the count itself overflows.
    let msg = reject(&drop_2d().replace(domain, "hi = [1.0e15, 1.0e15]"));
    assert!(
        msg.contains("more neighbour cells than can be counted"),
        "{msg}"
    );
    assert!(!msg.contains("18446744073709551615"), "{msg}");
    assert!(msg.contains("at most 67108864 cells"), "{msg}");
}

#[test]
fn fracture_options_must_be_finite_and_in_range() {
    let dir = common::temp_dir("fracture-options");
    let cases: [(&[&str], &str, &str); 8] = [
        (&["--shift", "nan", "0"], "--shift", "[-1000, 1000]"),
        (&["--shift", "1e300", "0"], "--shift", "[-1000, 1000]"),
        (&["--size", "1e300", "32"], "--size", "(0, 1000]"),
        (&["--aperture", "0.5", "inf"], "--aperture", "[-1000, 1000]"),
        (&["--hurst", "nan"], "--hurst", "(0, 1)"),
        (&["--thickness", "1e300"], "--thickness", "(0, 1000]"),
        (&["--clamp", "nan"], "--clamp", "[0, 1000]"),
        (&["--resolution", "100000"], "--resolution", "1 to 64"),
    ];
    for (args, option, range) in cases {
        let out = exe()
            .current_dir(&dir)
            .arg("fracture")
            .args(args)
            .args(["--out", "f"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(&format!("{option} ")), "{args:?}: {err}");
        assert!(err.contains(range), "{args:?}: {err}");
        assert!(!dir.join("f").exists(), "{args:?} wrote output");
    }
}

#[test]
fn a_scenario_too_big_for_memory_is_refused() {
    use meniscus::scenario::check::{available_memory, check_memory, memory_estimate};
    let exp = Scenario::from_toml(&drop_2d()).unwrap().validate().unwrap();
    let need = memory_estimate(&exp);
    let particles = exp.initial_state().unwrap().len() as u64;
    assert!(
        need > 141 * particles,
        "at least the core's buffers: {need}"
    );
    assert!(need < 1 << 20, "{need} bytes for {particles} particles");
    assert!(check_memory(&exp, Some(need)).is_ok());
    assert!(check_memory(&exp, None).is_ok(), "no figure, no check");
    let msg = check_memory(&exp, Some(need / 2)).unwrap_err().to_string();
    assert!(msg.contains("`particles`"), "{msg}");
    assert!(msg.contains("GiB of particles and cells"), "{msg}");
    assert!(msg.contains("GiB of memory available"), "{msg}");
    // Through `validate`, with this machine's memory: 50 million random particles need
    // about 10 GiB, refused where less is available.
    let big = drop_2d().replace(
        "fill = \"lattice\"\nspacing = 0.15",
        "fill = \"random\"\ncount = 50000000\nseed = 1",
    );
    assert!(big.contains("count = 50000000"), "the fill was replaced");
    let s = Scenario::from_toml(&big).unwrap();
    match (s.validate(), available_memory()) {
        (Ok(exp), Some(avail)) => assert!(memory_estimate(&exp) <= avail),
        (Err(e), Some(avail)) => {
            assert!(
                e.to_string().contains("GiB of memory available"),
                "{e} ({avail} B)"
            )
        }
        (r, None) => assert!(r.is_ok(), "no figure, no check"),
    }
}

#[test]
fn a_relaxed_block_too_small_for_the_grid_is_refused_by_name() {
    let text = builtin::text("quickstart")
        .unwrap()
        .replace("relax_block = 4.0 ", "relax_block = 2.0 ");
    let ScenarioFile::Invasion(s) = ScenarioFile::from_toml(&text).unwrap() else {
        panic!("quickstart is an invasion");
    };
    let msg = s.validate().unwrap_err().to_string();
    assert!(msg.contains("relax_block") && msg.contains(">= 3"), "{msg}");
}
