//! Shared helpers for the integration tests: a state hash, a small seeded generator and a
//! jittered liquid.
//! (Heap-backed buffers come from the host crate: `meniscus::run::storage::HostStorage`.)
#![allow(dead_code)]

use meniscus_core::placement::uniform;
use meniscus_core::prelude::*;

/// A hash over the bits of every position and velocity (FNV-1a, 64 bit, the host's).
pub fn state_hash(sim: &Simulation<Buffers<'_>>) -> u64 {
    let mut bytes = Vec::with_capacity(sim.len() * 48);
    for (p, v) in sim.positions().iter().zip(sim.velocities()) {
        for a in 0..3 {
            bytes.extend_from_slice(&p[a].to_bits().to_le_bytes());
            bytes.extend_from_slice(&v[a].to_bits().to_le_bytes());
        }
    }
    meniscus::run::manifest::fnv1a(&bytes)
}

/// The host's seeded generator (SplitMix64), for the tests' random states.
pub use meniscus::rng::SplitMix64 as SplitMix;

/// A jittered lattice of two fluid kinds (0 and 1, three in ten of kind 1) at about the
/// fracture set's liquid density (38 per unit volume, 45 per unit area) in a periodic box of
/// side `side`, with random velocities of up to `speed / 2` per axis; particles below
/// `y = wall_below` are boundary particles, kind 2 (`f64::NEG_INFINITY`: none).
pub fn liquid(
    dim: Dim,
    side: f64,
    seed: u64,
    speed: f64,
    wall_below: f64,
) -> Vec<(DVec3, DVec3, u8)> {
    let mut rng = SplitMix::new(seed);
    let dx = match dim {
        Dim::Two => 1.0 / 45f64.sqrt(),
        Dim::Three => 1.0 / 38f64.cbrt(),
    };
    let n = (side / dx).round() as usize;
    let dx = side / n as f64;
    let nz = if dim == Dim::Three { n } else { 1 };
    let mut out = Vec::new();
    for k in 0..nz {
        for j in 0..n {
            for i in 0..n {
                let mut p = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * dx;
                let mut v = DVec3::ZERO;
                for a in 0..dim.count() {
                    p[a] += 0.2 * dx * (uniform(&mut rng) - 0.5);
                    v[a] = speed * (uniform(&mut rng) - 0.5);
                }
                if dim == Dim::Two {
                    p.z = 0.0;
                }
                let kind = if p.y < wall_below {
                    2
                } else {
                    (uniform(&mut rng) < 0.3) as u8
                };
                out.push((p, v, kind));
            }
        }
    }
    out
}
