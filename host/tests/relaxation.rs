//! The optional relaxation phase moves the particles, then starts the run at rest at t = 0.

mod common;

use meniscus::run::progress::ProgressMode;
use meniscus::run::{run, RunOptions, Start};
use meniscus::Scenario;
use std::sync::atomic::AtomicBool;

static NO_STOP: AtomicBool = AtomicBool::new(false);

#[test]
fn relaxation_moves_particles_and_resets_the_clock() {
    let text = common::SMALL_3D.replacen(
        "[[kinds]]",
        "[relax]\nsteps = 6\ndamp_every = 2\n\n[[kinds]]",
        1,
    );
    let exp = Scenario::from_toml(&text).unwrap().validate().unwrap();
    assert!(exp.relax.is_some());
    let initial = exp.initial_state().unwrap();
    let dir = common::temp_dir("relax");
    let o = RunOptions {
        out_dir: dir.clone(),
        threads: 2,
        progress: ProgressMode::Quiet,
        stop: &NO_STOP,
        stop_at: Some((1, 0)),
        force: true,
    };
    let r = run(Start::Fresh(Box::new(exp)), &o).unwrap();
    assert_eq!((r.steps, r.time), (0, 0.0));
    let csv = std::fs::read_to_string(dir.join("diagnostics.csv")).unwrap();
    let first: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(
        (first[0], first[1], first[3]),
        ("0", "0", "0"),
        "t = 0, step 0, at rest: {csv}"
    );
    let ck = meniscus::run::checkpoint::Checkpoint::read(&r.checkpoint).unwrap();
    assert!(ck
        .state
        .vel
        .iter()
        .all(|v| *v == meniscus_core::DVec3::ZERO));
    let moved = ck
        .state
        .pos
        .iter()
        .zip(&initial.pos)
        .filter(|(a, b)| a != b)
        .count();
    assert!(moved > 250, "{moved} particles moved while relaxing");
}
