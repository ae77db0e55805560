//! The built-in `poiseuille` scenarios reproduce the transient series solution of MODEL.md
//! ("Validation targets") through the whole host path: scenario text, validation, setup, the
//! rayon executor and the automatic time step.

use meniscus::exec::Rayon;
use meniscus::scenario::builtin;
use meniscus::Scenario;
use meniscus_core::DVec3;

use meniscus::studies::poiseuille::series;

/// Largest binned error against the series at `t`, as a fraction of the steady peak.
fn error_at(name: &str, t_end: f64) -> f64 {
    let text = builtin::text(name).unwrap();
    let exp = Scenario::from_toml(text).unwrap().validate().unwrap();
    let meniscus::scenario::check::DtRule::Auto { safety, .. } = exp.dt else {
        panic!("auto dt")
    };
    let state = exp.initial_state().unwrap();
    let mut store = state.storage(0).unwrap();
    let mut sim = state.instantiate(&mut store).unwrap();
    let ex = Rayon::new(2).unwrap();
    sim.evaluate(&ex);
    sim.set_dt(safety * sim.stable_dt().dt()).unwrap();
    let fluid = 0u8;
    let (l, g, eta) = (4.0, exp.config.gravity.x, exp.kinds[0].viscosity);
    let rho: Vec<f64> = sim
        .kind_indices()
        .iter()
        .zip(sim.densities())
        .filter(|(k, _)| **k == fluid)
        .map(|(_, r)| *r)
        .collect();
    let nu = eta / (rho.iter().sum::<f64>() / rho.len() as f64);
    while sim.time() < t_end {
        sim.step_with(&ex).unwrap();
    }
    let bins = 8;
    let mut acc = vec![(0.0, 0.0, 0usize); bins];
    for ((p, v), k) in sim
        .positions()
        .iter()
        .zip(sim.velocities())
        .zip(sim.kind_indices())
    {
        if *k != fluid {
            continue;
        }
        let b = ((p.y / l) * bins as f64)
            .floor()
            .clamp(0.0, bins as f64 - 1.0) as usize;
        acc[b].0 += p.y;
        acc[b].1 += v.x;
        acc[b].2 += 1;
    }
    let peak = g * l * l / (8.0 * nu);
    let mut worst: f64 = 0.0;
    for (ys, vs, n) in acc {
        let (y, v) = (ys / n as f64, vs / n as f64);
        worst = worst.max((v - series(y, sim.time(), g, nu, l)).abs() / peak);
    }
    assert!(sim
        .velocities()
        .iter()
        .all(|v| v.z == 0.0 && *v != DVec3::splat(f64::NAN)));
    worst
}

#[test]
fn morris_walls_follow_the_series_solution() {
    let e = error_at("poiseuille", 8.0);
    assert!(e < 0.06, "max error {e:.3} of the peak");
}

#[test]
fn bounce_back_walls_follow_the_series_solution() {
    let e = error_at("poiseuille-bounce-back", 8.0);
    assert!(e < 0.12, "max error {e:.3} of the peak");
}
