//! Shared helpers for the integration tests: a state hash and a small seeded generator.
//! (Heap-backed buffers come from the host crate: `meniscus::run::storage::HostStorage`.)
#![allow(dead_code)]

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
