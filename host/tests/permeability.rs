//! The permeability experiment between parallel plates (`permeability-slit`): single-phase
//! flow, periodic along the flow, driven by a body force, against the cubic law
//! (`host/src/observe/flux.rs`). Two runs of 9000 steps on the 6 x 3 slab.
mod common;

use meniscus::run::progress::ProgressMode;
use meniscus::run::RunOptions;
use meniscus::scenario::{builtin, with_overrides, InvasionScenario};
use std::sync::atomic::AtomicBool;

/// The final hydraulic aperture and the leaks of `permeability-slit` with the walls'
/// strength `boundary`.
fn hydraulic_aperture(boundary: f64, folder: &str) -> (f64, u64) {
    static NO_STOP: AtomicBool = AtomicBool::new(false);
    let text = with_overrides(
        builtin::text("permeability-slit").unwrap(),
        &[format!("invasion.fluid.boundary={boundary}")],
    )
    .unwrap();
    let s = InvasionScenario::from_toml(&text).unwrap();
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
    let csv = std::fs::read_to_string(dir.join("flux.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // One row every 20 steps of the 8000, and the fluid count constant (nothing leaked).
    assert_eq!(rows.len(), 401, "{}", rows.len());
    let n0 = rows[0][2];
    assert!(rows.iter().all(|r| r[2] == n0), "the fluid count changed");
    let diag = std::fs::read_to_string(dir.join("diagnostics.csv")).unwrap();
    assert!(diag.lines().count() > 10);
    let _ = std::fs::remove_dir_all(&dir);
    let last = rows.last().unwrap();
    (last[5], (n0 - last[2]) as u64)
}

#[test]
fn the_flux_between_plates_follows_the_cubic_law_and_falls_with_the_walls_attraction() {
    // Weakly attracting walls: measured a_h = 2.93 of the plates' 3 (the cubic law's flux
    // within 7%: the no-slip plane sits about 0.03 inside the gap).
    let (weak, leaked) = hydraulic_aperture(0.001, "perm-weak");
    assert_eq!(leaked, 0);
    assert!((weak - 3.0).abs() < 0.15, "a_h = {weak}");
    // The paper's wetting walls (s_fb = 2 s_ff): an immobile layer next to each wall, a_h
    // about 1.6 (measured).
    let (wet, _) = hydraulic_aperture(0.02, "perm-wet");
    assert!(wet < 0.7 * weak && wet > 1.0, "a_h = {wet} against {weak}");
}
