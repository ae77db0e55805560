//! The permeability experiment between parallel plates (`permeability-slit`): single-phase
//! flow, periodic along the flow, driven by a body force, against the cubic law
//! (`host/src/observe/flux.rs`). Two runs of 9000 steps on the 6 x 3 slab.
mod common;

use meniscus::run::progress::ProgressMode;
use meniscus::run::RunOptions;
use meniscus::scenario::{builtin, with_overrides, InvasionScenario};
use std::sync::atomic::AtomicBool;

/// What a run of `permeability-slit` with the pairwise strengths `fluid` (between fluid
/// particles) and `boundary` (with the walls) ends with.
struct Ended {
    /// The hydraulic aperture at the end.
    a_h: f64,
    /// Fluid particles lost.
    leaked: u64,
    /// The profile's parabola: the effective viscosity over the given one.
    viscosity_ratio: f64,
    /// Where it crosses zero from the mid-plane.
    half_width: f64,
}

/// Runs `s` on 2 threads into a fresh folder `folder`, which it returns.
fn run_in(s: InvasionScenario, folder: &str) -> std::path::PathBuf {
    static NO_STOP: AtomicBool = AtomicBool::new(false);
    let dir = common::temp_dir(folder);
    let opts = RunOptions {
        out_dir: dir.clone(),
        threads: 2,
        progress: ProgressMode::Quiet,
        stop: &NO_STOP,
        stop_at: None,
        force: true,
    };
    meniscus::fracture::invasion::run(s, &opts).unwrap();
    dir
}

fn table(path: &std::path::Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

fn run(fluid: f64, boundary: f64, folder: &str) -> Ended {
    let text = with_overrides(
        builtin::text("permeability-slit").unwrap(),
        &[
            format!("invasion.fluid.fluid={fluid}"),
            format!("invasion.fluid.boundary={boundary}"),
        ],
    )
    .unwrap();
    let dir = run_in(InvasionScenario::from_toml(&text).unwrap(), folder);
    let rows = table(&dir.join("flux.csv"));
    // One row every 20 steps of the 8000, and the fluid count constant (nothing leaked).
    assert_eq!(rows.len(), 401, "{}", rows.len());
    let n0 = rows[0][2];
    assert!(rows.iter().all(|r| r[2] == n0), "the fluid count changed");
    let diag = std::fs::read_to_string(dir.join("diagnostics.csv")).unwrap();
    assert!(diag.lines().count() > 10);
    // The profile at the last step: slabs across the gap and one fit.
    let slabs = table(&dir.join("profile.csv"));
    assert!(slabs.len() >= 20 && slabs.iter().all(|r| r[0] == 8000.0));
    let fit = table(&dir.join("profile_fit.csv"));
    assert_eq!(fit.len(), 1);
    let _ = std::fs::remove_dir_all(&dir);
    let last = rows.last().unwrap();
    Ended {
        a_h: last[5],
        leaked: (n0 - last[2]) as u64,
        viscosity_ratio: fit[0][4],
        half_width: fit[0][5],
    }
}

#[test]
#[ignore = "long: `cargo test --workspace -- --ignored`, which .ci/run runs"]
fn the_flux_between_plates_follows_the_cubic_law_and_the_paper_liquid_flows_as_a_plug() {
    // Weak pairwise forces (the built-in): a parabolic profile of uniform density. Measured
    // (docs/CURVES.md): a_h = 3.05 of the gap 3, the flux 1.053 of the cubic law; the
    // parabola's curvature reads a viscosity 1.2 times the given one and its zeros lie 0.13
    // beyond each wall, two offsets of opposite sign. Held within 8% of the cubic law's flux.
    let weak = run(0.001, 0.001, "perm-weak");
    assert_eq!(weak.leaked, 0);
    let flux_ratio = (weak.a_h / 3.0).powi(3);
    assert!(
        (flux_ratio - 1.0).abs() < 0.08,
        "flux {flux_ratio} of the cubic law"
    );
    assert!(
        (0.9..1.4).contains(&weak.viscosity_ratio),
        "viscosity ratio {}",
        weak.viscosity_ratio
    );
    assert!(
        (1.45..1.8).contains(&weak.half_width),
        "no-slip half-width {}",
        weak.half_width
    );
    // The paper's fluid (s = 0.01) layers in a gap of ten particle spacings and moves as a
    // plug over slipping walls: its parabola is flat (measured ratio 2.7), whatever the flux.
    let paper = run(0.01, 0.001, "perm-paper");
    assert!(
        paper.viscosity_ratio > 2.0,
        "viscosity ratio {} (a_h {})",
        paper.viscosity_ratio,
        paper.a_h
    );
}

#[test]
#[ignore = "long: `cargo test --workspace -- --ignored`, which .ci/run runs"]
fn two_layers_between_plates_carry_the_fluxes_of_two_layer_poiseuille_flow() {
    // relperm-slit: a resident of viscosity 4 below z = 3 (the lower half of the gap 1.5 to
    // 4.5), the invader of viscosity 1 above. Two-layer Poiseuille flow puts the resident's
    // flux at 0.659 of the invader's (relative permeabilities 0.725 and 0.275). Measured
    // (docs/CURVES.md): 0.764, 16% above: Morris's viscous term couples a pair across the
    // interface with the mean of the two viscosities, so the viscous layer's edge shears more
    // easily than the step in viscosity allows. Held within 20%, and above: equal fluxes (the
    // viscosities lost) or swapped viscosities (1.52) fail.
    let s = InvasionScenario::from_toml(builtin::text("relperm-slit").unwrap()).unwrap();
    let dir = run_in(s, "perm-layers");
    let rows = table(&dir.join("flux.csv"));
    let _ = std::fs::remove_dir_all(&dir);
    let (first, last) = (&rows[0], rows.last().unwrap());
    // Both fluids are there, about half each, and none is lost.
    assert!(first[2] > 900.0 && first[6] > 900.0, "{first:?}");
    assert_eq!((first[2], first[6]), (last[2], last[6]));
    let (q_low, q_high) =
        meniscus::observe::flux::two_layer_fluxes(3.0, 1.5, 4.0, 1.0, 38.0 * 0.001);
    let expected = q_low / q_high;
    // Averaged over the last quarter (t = 150-200: steady within the rows' scatter).
    let tail = &rows[rows.len() * 3 / 4..];
    let mean = |c: usize| tail.iter().map(|r| r[c]).sum::<f64>() / tail.len() as f64;
    let ratio = mean(8) / mean(4);
    assert!(
        ratio > expected && ratio / expected - 1.0 < 0.20,
        "resident / invader flux {ratio} against {expected}"
    );
}

/// A shortened run of the built-in `name` with `sets` into a fresh folder `folder`.
fn short_run(name: &str, sets: &[&str], folder: &str) -> std::path::PathBuf {
    let mut all: Vec<String> = vec![
        "phases.relax.steps=200".into(),
        "phases.flow.steps=1200".into(),
    ];
    all.extend(sets.iter().map(|s| s.to_string()));
    let text = with_overrides(builtin::text(name).unwrap(), &all).unwrap();
    run_in(InvasionScenario::from_toml(&text).unwrap(), folder)
}

#[test]
fn relperm_divides_by_the_single_phase_flux_and_follows_the_layered_local_cubic_law() {
    // Two fluids of equal viscosity in layers split at mid-gap, and the same gap full of one:
    // with equal viscosities the layers do not change the flow, from rest on, so even in
    // the first 1200 steps of flow (t = 30, about one viscous time) each layer carries its
    // two-layer Poiseuille share of the single-phase flux, 0.5 at S = 0.5. Measured 0.498 for
    // the lower layer and 0.500 for the upper at S = 0.500; held within 3%, and the sum
    // within 3% of 1. A resident flux of the invader's, or divided by the wrong
    // single-phase flux, fails.
    let single = short_run("permeability-slit", &[], "relperm-single");
    let layers = short_run(
        "relperm-slit",
        &[
            "invasion.resident.viscosity=1.0",
            "invasion.resident.below=3.0",
        ],
        "relperm-layers",
    );
    let c = meniscus::relperm::analyse(&single, std::slice::from_ref(&layers)).unwrap();
    assert_eq!(c.points.len(), 1);
    let p = &c.points[0];
    println!("{p:?}");
    assert!((p.saturation - 0.5).abs() < 0.05, "{p:?}");
    assert!((p.reference - 0.5).abs() < 0.05, "{p:?}");
    assert_eq!(p.viscosity_ratio, 1.0);
    assert!(
        (p.kr_resident / p.reference - 1.0).abs() < 0.03,
        "resident {} against {}",
        p.kr_resident,
        p.reference
    );
    assert!(
        (p.kr_invader / (1.0 - p.reference) - 1.0).abs() < 0.03,
        "invader {} against {}",
        p.kr_invader,
        1.0 - p.reference
    );
    assert!((p.kr_resident + p.kr_invader - 1.0).abs() < 0.03, "{p:?}");
    let csv = meniscus::relperm::csv(&c);
    assert_eq!(csv.lines().count(), 2, "{csv}");
    // The runs the wrong way round, or none, are refused with what to give.
    let e = meniscus::relperm::analyse(&layers, std::slice::from_ref(&single)).unwrap_err();
    assert!(e.contains("a two-fluid run"), "{e}");
    let e = meniscus::relperm::analyse(&single, &[]).unwrap_err();
    assert!(e.contains("no two-fluid run"), "{e}");
    let _ = std::fs::remove_dir_all(&single);
    let _ = std::fs::remove_dir_all(&layers);
}
