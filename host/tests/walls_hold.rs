//! The fracture's walls hold the wetting fluid (`docs/MODEL.md`, "Bounce-back at the
//! fracture surfaces"): the reduced slab (12 x 3 x 6, plates of aperture 3) and the small
//! rough fracture (16 x 8 x 8, aperture 1 to 4), wetting fluid (`s_ww = 0.01`,
//! `s_wb = 0.02`), g = 0.01 and 0.001, 2000 invasion steps each with a record after every
//! step: no fluid particle is ever beyond a surface (`in_walls = 0` after every step) or
//! through the wall layer (`leaked = 0`), the surfaces bounce particles back (the paper's
//! "occasionally": the rate is printed), and the mass balance closes.

mod common;

use meniscus::fracture::invasion::{InvasionConfig, InvasionReport, Wettability};
use meniscus::scenario::InvasionScenario;

fn run(name: &str, mut c: InvasionConfig) -> InvasionReport {
    c.steps = 2000;
    c.record_every = 1;
    c.picture_steps.clear();
    c.checkpoint_every = 0;
    let s = InvasionScenario {
        name: name.into(),
        description: "walls_hold test".into(),
        invasion: c,
        phases: None,
    };
    common::run_invasion(s, &format!("walls-hold-{name}"), 1)
}

fn holds(name: &str, rep: &InvasionReport) {
    let (first, last) = (&rep.records[0], rep.last().unwrap());
    assert_eq!(rep.records.len(), 2001, "{name}: a record after every step");
    for r in &rep.records {
        assert_eq!(
            r.in_walls, 0,
            "{name}: fluid beyond a surface at step {}",
            r.step
        );
        assert_eq!(
            r.leaked, 0,
            "{name}: fluid through the walls by step {}",
            r.step
        );
    }
    assert_eq!(
        last.fluid as i64,
        first.fluid as i64 + last.inflow - last.outflow as i64,
        "{name}: the mass balance"
    );
    assert!(
        last.inflow > 0 && last.saturation > first.saturation,
        "{name}: {last:?}"
    );
    let fluid_steps: f64 = rep.records[1..].iter().map(|r| r.fluid as f64).sum();
    let rate = last.bounced as f64 / fluid_steps;
    eprintln!(
        "{name}: saturation {:.3}, {} bounces, {:.2} per thousand fluid particles per step",
        last.saturation,
        last.bounced,
        1e3 * rate
    );
    assert!(last.bounced > 0, "{name}: the surfaces were never struck");
}

#[test]
fn the_reduced_slab_holds_the_wetting_fluid() {
    for g in [0.01, 0.001] {
        let name = format!("reduced-g{}", g.to_string().replace(".", "_"));
        holds(
            &name,
            &run(&name, InvasionConfig::reduced(Wettability::WETTING, g)),
        );
    }
}

#[test]
#[ignore = "long: `cargo test --workspace -- --ignored`, which .ci/run runs"]
fn the_small_rough_fracture_holds_the_wetting_fluid() {
    for g in [0.01, 0.001] {
        let name = format!("small-g{}", g.to_string().replace(".", "_"));
        holds(
            &name,
            &run(&name, InvasionConfig::small(Wettability::WETTING, g)),
        );
    }
}
