//! An unstable run stops with a message naming the step, the particle and the likely cause,
//! and keeps the last good checkpoint.

mod common;

use meniscus::run::checkpoint::Checkpoint;
use meniscus::run::progress::ProgressMode;
use meniscus::run::{run, RunOptions, Start};
use meniscus::scenario::builtin;
use meniscus::{Fault, HostError, Scenario};
use std::sync::atomic::AtomicBool;

static NO_STOP: AtomicBool = AtomicBool::new(false);

fn go(text: &str, name: &str) -> (HostError, std::path::PathBuf) {
    let dir = common::temp_dir(name);
    let exp = Scenario::from_toml(text).unwrap().validate().unwrap();
    let o = RunOptions {
        out_dir: dir.clone(),
        threads: 1,
        progress: ProgressMode::Quiet,
        stop: &NO_STOP,
        stop_at: None,
        force: true,
    };
    (run(Start::Fresh(Box::new(exp)), &o).unwrap_err(), dir)
}

#[test]
fn a_particle_leaving_an_open_axis_is_named_and_the_last_checkpoint_kept() {
    // One particle falling out of a box that is open at the bottom.
    let text = r#"
name = "falling"
description = "a particle falls out of the box"
dim = 2
gravity = [0.0, -1.0]
[domain]
lo = [0.0, 0.0]
hi = [3.0, 3.0]
periodic = [true, false]
[eos]
kt = 0.08
attraction = 0.0075
covolume = 0.017
[time]
dt = 0.01
steps = 1000
[output]
snapshot_every = 1000
checkpoint_every = 100
png = false
[[kinds]]
name = "drip"
viscosity = 0.0
mobile = true
[[particles]]
kind = "drip"
fill = "lattice"
spacing = 1.0
shape = { type = "box", lo = [1.0, 1.0], hi = [2.0, 2.0] }
"#;
    let (err, dir) = go(text, "falling");
    let msg = err.to_string();
    match err {
        HostError::Fault {
            fault:
                Fault::LeftDomain {
                    step,
                    particle,
                    axis,
                    ..
                },
            checkpoint,
        } => {
            // y = 1.5 - t²/2 passes -2 (two ranges below the box) at t ≈ 2.65.
            assert!((260..=270).contains(&step), "step {step}");
            assert_eq!((particle, axis), (0, "y"));
            let ck = checkpoint.expect("a checkpoint was written");
            assert_eq!(
                Checkpoint::read(&ck).unwrap().state.steps,
                200,
                "the last good one"
            );
        }
        other => panic!("{other}"),
    }
    assert!(
        msg.contains("particle 0 (drip)") && msg.contains("wall is missing"),
        "{msg}"
    );
    assert!(dir.join("fault.vtu").exists());
}

#[test]
fn a_crushed_fluid_is_named_with_the_likely_cause() {
    // The 2D drop with the drop set's co-volume and a dense lattice: the liquid is
    // compressed 10% past the EOS's co-volume pole within a few tens of steps (at dt = 0.1
    // it only touches the pole and runs stably).
    let text = builtin::text("drop-2d")
        .unwrap()
        .replace("kt = 0.08", "kt = 0.067")
        .replace("attraction = 0.0075", "attraction = 0.0052")
        .replace("covolume = 0.017", "covolume = 0.014")
        .replace("strength = 0.003", "strength = 0.01")
        .replace("spacing = 0.15", "spacing = 0.14")
        .replace("dt = 0.02", "dt = 0.15");
    let (err, _) = go(&text, "crushed");
    let msg = err.to_string();
    match err {
        HostError::Fault {
            fault:
                Fault::Density {
                    step,
                    density,
                    limit,
                    ..
                },
            checkpoint,
        } => {
            assert!(step > 0 && density > limit, "{msg}");
            // The run's start is always kept as a good checkpoint to fall back on.
            let ck = Checkpoint::read(&checkpoint.expect("the start's checkpoint")).unwrap();
            assert!(ck.state.steps < step, "{msg}");
        }
        other => panic!("{other}"),
    }
    assert!(
        msg.contains("time step is too large") && msg.contains("step "),
        "{msg}"
    );
}
