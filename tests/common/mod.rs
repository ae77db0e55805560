//! Shared helpers for the integration tests: a state hash and a small seeded generator.
//! (Heap-backed buffers come from the host crate: `meniscus::run::storage::HostStorage`.)
#![allow(dead_code)]

use meniscus_core::prelude::*;

/// A hash over the bits of every position and velocity (FNV-1a, 64 bit).
pub fn state_hash(sim: &Simulation<'_>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: f64| {
        for b in x.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for (p, v) in sim.positions().iter().zip(sim.velocities()) {
        for a in 0..3 {
            eat(p[a]);
            eat(v[a]);
        }
    }
    h
}

/// A small deterministic generator (SplitMix64) implementing `rand_core::RngCore`.
pub struct SplitMix(pub u64);

impl rand_core::RngCore for SplitMix {
    fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn fill_bytes(&mut self, dst: &mut [u8]) {
        for chunk in dst.chunks_mut(8) {
            let x = self.next_u64().to_le_bytes();
            chunk.copy_from_slice(&x[..chunk.len()]);
        }
    }
}
