//! `pool`: the constant head at the inlet (the paper's procedure, MODEL.md experiment 3).
//! After every `every` steps the number of invading fluid particles in the pool
//! (`x < length`, open aperture) is restored to its count at the start of the phase:
//! missing particles are added at seeded random positions in the pool's open space (the
//! best of eight random candidates, the one farthest from its nearest fluid neighbour, so no
//! two particles land on top of each other), moving with the pool's mean velocity; surplus
//! particles, chosen at random, are removed.
//!
//! It sees the whole pool: its count is summed over the ranks and, when off its target, the
//! pool is gathered from every rank in id order and the draws are taken from the pool's own
//! generator identically on every rank. Each rank removes the chosen ids it holds; new
//! particles get global ids from the whole set's next id, and only the rank whose brick
//! holds a new particle adds it ([`Engine::owns`]). One process takes the same path, so
//! one process and any rank count agree.

use super::{comm, fault, read_state, Acted, Operator, Sees, Tally};
use crate::experiment::{Setup, Site};
use crate::fracture::invasion::FLUID;
use crate::rng::SplitMix64;
use crate::run::engine::Engine;
use meniscus_core::halo::Moved;
use meniscus_core::placement::uniform;
use meniscus_core::storage::Buffers;
use meniscus_core::{DVec3, Particle, Simulation};
use rand_core::RngCore;

/// The constant-head pool.
#[derive(Clone, Debug, PartialEq)]
pub struct Pool {
    /// Its length along `x` from the inlet.
    pub length: f64,
    /// Cadence in steps.
    pub every: u64,
    /// Particles to keep (the pool's count at the start of the phase).
    pub target: u64,
    /// Added, net of removals, so far.
    pub inflow: i64,
    /// The draws of the additions and removals (continuing the fill's generator).
    pub rng: SplitMix64,
}

#[derive(serde::Serialize, serde::Deserialize)]
struct Saved {
    target: u64,
    inflow: i64,
    rng: u64,
}

impl Operator for Pool {
    fn name(&self) -> &'static str {
        "pool"
    }

    fn sees(&self) -> Sees {
        Sees::Whole
    }

    fn every(&self) -> u64 {
        self.every
    }

    fn begin(&mut self, setup: &Setup) {
        self.target = setup.pool;
        self.rng = setup.rng.clone();
    }

    fn apply(
        &mut self,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        site: &Site,
        tally: &mut Tally,
    ) -> Acted {
        let step = sim.steps();
        let comm = comm(step);
        let (f, length) = (&site.f, self.length);
        let (ly, lz) = (site.c.fracture.ly, site.c.fracture.thickness);
        let gravity = sim.config().gravity;
        let mut mine = None;
        let in_pool = |p: DVec3, k: u8| k == FLUID.0 && p.x < length;
        let local = sim
            .positions()
            .iter()
            .zip(sim.kind_indices())
            .filter(|(p, &k)| in_pool(**p, k))
            .count() as u64;
        let mut n = [local];
        eng.sum_u64(&mut n).map_err(&comm)?;
        let (count, target) = (n[0], self.target);
        if count == target {
            return Ok(None);
        }
        let pool = {
            let (pos, kind) = (sim.positions(), sim.kind_indices());
            eng.gather_particles(sim, |i| in_pool(pos[i], kind[i]))
                .map_err(&comm)?
        };
        let rng = &mut self.rng;
        if count > target {
            let surplus = (count - target) as usize;
            let mut idx = pool.id.clone();
            for k in 0..surplus {
                let r = k + (rng.next_u64() % (idx.len() - k) as u64) as usize;
                idx.swap(k, r);
            }
            let mut drop = idx[..surplus].to_vec();
            drop.sort_unstable();
            let ids = sim.ids().to_vec();
            sim.retain(|i, _| drop.binary_search(&ids[i]).is_err());
            self.inflow -= surplus as i64;
            tally.removed += surplus as u64;
            return Ok(None);
        }
        let mut pts = pool.pos.clone();
        let vel = pool.vel.iter().fold(DVec3::ZERO, |a, &v| a + v) / count.max(1) as f64;
        let mut new = Vec::new();
        for _ in 0..target - count {
            let mut best = (f64::NEG_INFINITY, DVec3::ZERO);
            let (mut tries, mut draws) = (0, 0);
            // Eight candidates in the open pool (and a bound on the draws, should the pool's
            // open space be tiny).
            while tries < 8 && draws < 100_000 {
                draws += 1;
                let p = DVec3::new(uniform(rng) * length, uniform(rng) * ly, uniform(rng) * lz);
                if !f.is_open(p.x, p.y, p.z) {
                    continue;
                }
                tries += 1;
                let d2 = pts
                    .iter()
                    .map(|q| {
                        let mut d = *q - p;
                        d.y -= ly * (d.y / ly).round();
                        d.length_squared()
                    })
                    .fold(f64::INFINITY, f64::min);
                if d2 > best.0 {
                    best = (d2, p);
                }
            }
            if tries == 0 {
                break;
            }
            pts.push(best.1);
            new.push(best.1);
        }
        self.inflow += new.len() as i64;
        // Global ids from the whole set's next one; each new particle is added by the rank
        // whose brick holds it.
        let next = eng.max_u64(u64::from(sim.next_id())).map_err(&comm)?;
        for (k, p) in new.into_iter().enumerate() {
            if mine.is_some() || !eng.owns(p) {
                continue;
            }
            let added = sim.add_moved(Moved {
                particle: Particle {
                    pos: p,
                    vel,
                    kind: FLUID,
                },
                vel_pred: vel,
                acc: gravity,
                id: (next + k as u64) as u32,
            });
            if let Err(e) = added {
                mine = Some(fault(
                    step,
                    format!(
                        "adding to the pool: {:?} ({} particles, capacity {})",
                        e.kind,
                        sim.len(),
                        sim.capacity()
                    ),
                ));
            }
        }
        Ok(mine)
    }

    fn count(&self, t: &mut Tally) {
        t.inflow += self.inflow;
    }

    fn save(&self) -> Option<(u32, serde_json::Value)> {
        let s = Saved {
            target: self.target,
            inflow: self.inflow,
            rng: self.rng.state(),
        };
        serde_json::to_value(s).ok().map(|v| (1, v))
    }

    fn restore(&mut self, version: u32, v: &serde_json::Value) -> Result<(), String> {
        let s: Saved = read_state("pool", version, 1, v)?;
        (self.target, self.inflow) = (s.target, s.inflow);
        self.rng = SplitMix64::new(s.rng);
        Ok(())
    }
}
