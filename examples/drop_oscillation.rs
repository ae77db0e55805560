//! A drop of the inviscid drop set (MODEL.md, experiment 1) deformed into mode 2, its period
//! against Lamb's.
//! `cargo run --release --example drop_oscillation -- [2|3] [R] [THREADS] [kick|plates|cylinder] [SQUEEZE_DAMPING] [HOLD] [RECORD]`
//! (defaults: 3D, R = 3, all cores, the kick, 200 time units recorded; the walls move for 10 time units, undamped,
//! and let go at once; 0.02 and 5 give the damped, holding squeeze). σ comes from a Kirkwood-Buff slab at the measured liquid
//! density, prepared as the Laplace study prepares it (annealed in 3D).

use meniscus::studies::{oscillation, suite};
use meniscus_core::prelude::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dim = match args.get(1).map(String::as_str) {
        Some("2") => Dim::Two,
        _ => Dim::Three,
    };
    let radius: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(3.0);
    let threads: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0);
    let how = match args.get(4).map(String::as_str) {
        Some("plates") => oscillation::Squeeze::Plates,
        Some("cylinder") => oscillation::Squeeze::Cylinder,
        _ => oscillation::Squeeze::Kick,
    };
    let ex = meniscus::Rayon::new(threads).expect("a thread pool");
    let t = std::time::Instant::now();
    let rho = suite::measured_liquid_density(dim, false, &ex).expect("a stable drop");
    let kb = suite::slab_sigma(dim, rho, false, &ex).expect("a stable slab");
    println!(
        "liquid density {rho:.3}, sigma (Kirkwood-Buff) {:.4}",
        kb.sigma
    );
    let record: f64 = args.get(7).and_then(|s| s.parse().ok()).unwrap_or(200.0);
    let mut setup = oscillation::OscillationSetup::new(dim, radius, record);
    setup.squeeze = how;
    if let Some(d) = args.get(5).and_then(|s| s.parse().ok()) {
        setup.squeeze_damping = d;
    }
    if let Some(h) = args.get(6).and_then(|s| s.parse().ok()) {
        setup.hold_time = h;
    }
    setup.strain = 0.1;
    setup.drop.density = rho;
    let r = oscillation::run(setup, &ex).expect("a stable oscillation");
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
