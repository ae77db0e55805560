//! 2D transient plane Poiseuille flow against MODEL.md's series solution, with both wall
//! treatments, on the Poiseuille parameter set (η = 8, ρ ≈ 49 from a square lattice of
//! 7 particles per unit length, ν = η/ρ). The tolerances are the project's: with Morris's
//! artificial velocity [13] within 3% of the steady peak velocity at steady state and 5%
//! during the transient; with bounce-back and pairwise walls within 10% at steady state.
//!
//! Wall slip. Both treatments leave a uniform slip velocity (the profile is the analytic
//! parabola shifted up), so the relative error falls as 1/L:
//! * Morris with the paper's cap β_max = 1.5 slips by about 7% of the peak at L = 4 and 3.1%
//!   at L = 8: the cap keeps the artificial velocity of the boundary rows nearest the wall at
//!   half of what the linear extrapolation asks for. With β_max = 10 (at this resolution
//!   `1 + d_b/d_i <= 15`, so only the outermost rows are capped) the error is 0.6% at L = 4.
//! * Bounce-back with boundary particles at rest slips by about 16% at L = 4, 7.5% at L = 8.

use meniscus::studies::poiseuille::{run, Channel, Outcome, Walls};
use meniscus_core::exec::Serial;

/// Transient samples at 0.2, 0.5 and 1 viscous time, and steady state at 7.
const FRACTIONS: [f64; 4] = [0.2, 0.5, 1.0, 7.0];

fn report(label: &str, o: &Outcome) {
    println!(
        "{label}: {} particles, dt {:.4}, viscous time {:.2}, steady peak velocity {:.5}",
        o.particles, o.dt, o.tau, o.peak
    );
    for c in &o.comparisons {
        println!(
            "  t = {:7.2}: max error {:.2}% of peak",
            c.time,
            100.0 * c.max_error
        );
    }
    for (y, v, th) in &o.comparisons.last().unwrap().bins {
        println!("    y = {y:6.3}  sph {v:.5}  theory {th:.5}");
    }
}

#[test]
fn morris_no_slip_matches_series_solution() {
    let o = run(
        Channel::default(),
        Walls::MorrisNoSlip { beta_max: 10.0 },
        &FRACTIONS,
        14,
        &Serial,
    )
    .expect("a stable channel");
    report("Morris no-slip, beta_max 10, L = 4", &o);
    for c in &o.comparisons[..3] {
        assert!(
            c.max_error <= 0.05,
            "transient t = {}: {:.4}",
            c.time,
            c.max_error
        );
    }
    let steady = o.comparisons[3].max_error;
    assert!(steady <= 0.03, "steady: {steady:.4}");
}

#[test]
fn morris_with_the_papers_cap_slips_but_stays_close() {
    let o = run(
        Channel::default(),
        Walls::MorrisNoSlip { beta_max: 1.5 },
        &FRACTIONS,
        14,
        &Serial,
    )
    .expect("a stable channel");
    report("Morris no-slip, beta_max 1.5, L = 4", &o);
    let steady = o.comparisons[3].max_error;
    // The slip the cap leaves (about 7% here) is bounded, and is a slip: SPH runs faster
    // than theory at every bin.
    assert!(steady <= 0.09, "steady: {steady:.4}");
    for (_, v, th) in &o.comparisons[3].bins {
        assert!(v > th);
    }
}

#[test]
fn bounce_back_pairwise_walls_match_steady_profile() {
    let wide = Channel {
        width: 8.0,
        rows: 56,
        // The same peak velocity (about 0.1, Mach 0.08) as the narrow channel.
        g: 0.002,
        ..Channel::default()
    };
    let o = run(
        wide,
        Walls::BounceBack { s: 0.001 },
        &FRACTIONS,
        16,
        &Serial,
    )
    .expect("a stable channel");
    report("bounce-back + pairwise (s = 0.001), L = 8", &o);
    let steady = o.comparisons[3].max_error;
    assert!(steady <= 0.10, "steady: {steady:.4}");
}
