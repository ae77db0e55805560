//! Shared helpers for the integration tests: heap-backed buffers lent to the core, a state
//! hash and a small seeded generator.
#![allow(dead_code)]

use meniscus_core::prelude::*;

/// Heap-owned buffers for `n` particles and `cells` cells.
pub struct VecStorage {
    pos: Vec<DVec3>,
    vel: Vec<DVec3>,
    vel_pred: Vec<DVec3>,
    acc: Vec<DVec3>,
    rho: Vec<f64>,
    pres: Vec<f64>,
    wall_d: Vec<f64>,
    kind: Vec<u8>,
    cell_of: Vec<u32>,
    order: Vec<u32>,
    cell_start: Vec<u32>,
}

impl VecStorage {
    pub fn new(n: usize, cells: usize) -> Self {
        VecStorage {
            pos: vec![DVec3::ZERO; n],
            vel: vec![DVec3::ZERO; n],
            vel_pred: vec![DVec3::ZERO; n],
            acc: vec![DVec3::ZERO; n],
            rho: vec![0.0; n],
            pres: vec![0.0; n],
            wall_d: vec![0.0; n],
            kind: vec![0; n],
            cell_of: vec![0; n],
            order: vec![0; n],
            cell_start: vec![0; cells + 1],
        }
    }

    pub fn buffers(&mut self) -> Buffers<'_> {
        Buffers {
            pos: &mut self.pos,
            vel: &mut self.vel,
            vel_pred: &mut self.vel_pred,
            acc: &mut self.acc,
            rho: &mut self.rho,
            pres: &mut self.pres,
            wall_d: &mut self.wall_d,
            kind: &mut self.kind,
            cell_of: &mut self.cell_of,
            order: &mut self.order,
            cell_start: &mut self.cell_start,
        }
    }
}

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
