//! A drop of the inviscid drop set (MODEL.md, experiment 1) given a mode-2 velocity field,
//! its period against Lamb's. `cargo run --release --example drop_oscillation -- [2|3] [R] [THREADS]`
//! (defaults: 3D, R = 3, all cores). σ comes from a Kirkwood-Buff slab at the measured liquid density.

use meniscus::studies::{drop, oscillation, slab};
use meniscus_core::prelude::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dim = match args.get(1).map(String::as_str) {
        Some("2") => Dim::Two,
        _ => Dim::Three,
    };
    let radius: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(3.0);
    let threads: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0);
    let ex = meniscus::Rayon::new(threads).expect("a thread pool");
    let t = std::time::Instant::now();
    let rho = drop::liquid_density(drop::DropSetup::new(dim, 3.0), &ex);
    let mut s = slab::SlabSetup::new(dim);
    s.density = rho;
    let kb = slab::run(s, &ex);
    println!(
        "liquid density {rho:.3}, sigma (Kirkwood-Buff) {:.4}",
        kb.sigma
    );
    let mut setup = oscillation::OscillationSetup::new(dim, radius, 200.0);
    setup.squeeze = oscillation::Squeeze::Kick;
    setup.strain = 0.1;
    setup.drop.density = rho;
    let r = oscillation::run(setup, &ex);
    let lamb = r.lamb_period(kb.sigma, dim);
    println!(
        "{} particles, radius {:.3}: period {:.2} over {} half periods, Lamb {:.2} ({:+.1}%), decay rate {:.4}",
        r.particles,
        r.radius,
        r.period,
        r.half_periods,
        lamb,
        100.0 * (r.period - lamb) / lamb,
        r.damping_rate
    );
    println!("wall time {:.0} s", t.elapsed().as_secs_f64());
}
