//! Domain decomposition in the fracture plane: one rank per brick of the box ([`Bricks`]),
//! over any [`Comm`] (threads in one process, [`crate::comm::Local`]; MPI with the `mpi`
//! feature).
//!
//! Each rank holds a [`Simulation`] of the *whole box* (the same [`meniscus_core::Config`],
//! hence the same cell lattice and pair blocks) with only some particles in it: those it
//! owns (inside its brick) and, during a force evaluation, copies of the particles of other
//! bricks within one support `3h` (ghosts). [`Rank`] is the core's [`Halo`] for that:
//!
//! * before the grid (after the drift \[14\]): drop the previous ghosts; hand every particle
//!   that left the brick to its new owner with its whole state and take those that arrived
//!   (one [`Comm::exchange`]); send every particle within `3h` of another brick to that
//!   rank as a ghost, with its position and predicted velocity (a second exchange);
//! * after the density sum \[9\]: the owners send their ghosts' densities (a third exchange),
//!   which replace the incomplete ones, before the pressures \[10\] and forces \[8\].
//!
//! Pairs across a cut are computed on both sides, each side keeping its own particles'
//! share: no forces travel back. Because the core sorts each cell's particles by id and its
//! pair blocks depend on the lattice alone ([`meniscus_core::halo`]), every owned particle's
//! sums run in the single-process order: a decomposed run gives the same bits as one process
//! for every rank count and every placement of the cuts (tested for 1 to 4 ranks). Immobile
//! boundary particles never move: their ghosts are sent once and kept by the receiving rank
//! (sent again when the set changes, after the cuts moved); only their densities travel
//! every step.
//!
//! Rank-independent quantities (diagnostics, the automatic time step, fault checks) are
//! reduced over ranks ([`Rank::summary`], [`Rank::stable_dt`]); a checkpoint holds each rank's
//! own particles as a piece (`crate::run::checkpoint`), and the whole state read back from
//! it is split again for any rank count ([`Rank::split`]).

pub mod bricks;

pub use bricks::Bricks;

use crate::comm::{Comm, CommError};
use crate::run::state::State;
use meniscus_core::diagnostics::Summary;
use meniscus_core::exec::Executor;
use meniscus_core::halo::{Halo, HaloStepError, Moved};
use meniscus_core::kinds::KindId;
use meniscus_core::storage::Storage;
use meniscus_core::{DVec3, Particle, Simulation};
use std::collections::HashMap;

/// What a decomposed step reports.
#[derive(Debug, thiserror::Error)]
pub enum DecompError {
    /// The core's step failed on this rank.
    #[error("{0}")]
    Step(meniscus_core::error::StepError),
    /// The exchange between the ranks failed.
    #[error(transparent)]
    Comm(#[from] CommError),
    /// A particle handed to this rank could not be added (storage full, a bad value).
    #[error("rank {rank}: a particle handed over by another rank was refused: {message}")]
    Add {
        /// This rank.
        rank: usize,
        /// The core's reason.
        message: String,
    },
}

/// One rank of a decomposed run: its bricks, its transport and the ghosts it holds.
#[derive(Debug)]
pub struct Rank<C: Comm> {
    comm: C,
    bricks: Bricks,
    reach: f64,
    /// The ids of the ghosts now in the simulation.
    ghosts: Vec<u32>,
    /// Per rank, the ids this rank sent it as ghosts in the last evaluation, in order.
    sent: Vec<Vec<u32>>,
    /// Per rank, the ids of the ghosts received from it, in order.
    received: Vec<Vec<u32>>,
    /// Per rank, the ids of the immobile particles last sent to it as ghosts (in order).
    fixed_sent: Vec<Option<Vec<u32>>>,
    /// Per rank, the immobile ghosts last received from it (kept between steps).
    fixed_kept: Vec<Vec<Moved>>,
    /// Ghosts held in the last evaluation.
    ghosts_served: usize,
    /// An add that failed inside a hook (reported by the step).
    refused: Option<String>,
    /// Particles handed over by migration in this rank's lifetime (out, in).
    migrated: (u64, u64),
}

/// Bytes per particle on the wire: position, velocity, predicted velocity, acceleration (12
/// `f64`), kind (`u8`), id (`u32`).
const WIRE: usize = 12 * 8 + 1 + 4;

/// A ghost message with the immobile ghosts (which replace the receiver's kept ones).
const FULL: u8 = 1;
/// A ghost message with the mobile ghosts only (the receiver re-adds its kept immobile ones).
const MOBILE: u8 = 2;

/// The immobile part of a FULL message (a `u32` count, then the particles) and the rest.
fn get_counted(bytes: &[u8]) -> Result<(Vec<Moved>, &[u8]), CommError> {
    let bad = || CommError::Transport {
        message: format!("a ghost message of {} bytes is malformed", bytes.len()),
    };
    let head: [u8; 4] = bytes
        .get(..4)
        .ok_or_else(bad)?
        .try_into()
        .map_err(|_| bad())?;
    let end = 4 + u32::from_le_bytes(head) as usize * WIRE;
    let fixed = bytes.get(4..end).ok_or_else(bad)?;
    Ok((get(fixed)?, &bytes[end..]))
}

fn put_vec(out: &mut Vec<u8>, v: DVec3) {
    for x in [v.x, v.y, v.z] {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

fn put(out: &mut Vec<u8>, m: &Moved) {
    put_vec(out, m.particle.pos);
    put_vec(out, m.particle.vel);
    put_vec(out, m.vel_pred);
    put_vec(out, m.acc);
    out.push(m.particle.kind.0);
    out.extend_from_slice(&m.id.to_le_bytes());
}

fn get(bytes: &[u8]) -> Result<Vec<Moved>, CommError> {
    if !bytes.len().is_multiple_of(WIRE) {
        return Err(CommError::Transport {
            message: format!(
                "a particle message of {} bytes is not a whole number of {WIRE}-byte particles",
                bytes.len()
            ),
        });
    }
    let f = |b: &[u8], k: usize| f64::from_le_bytes(b[8 * k..8 * k + 8].try_into().unwrap());
    let v = |b: &[u8], k: usize| DVec3::new(f(b, k), f(b, k + 1), f(b, k + 2));
    Ok(bytes
        .chunks_exact(WIRE)
        .map(|b| Moved {
            particle: Particle {
                pos: v(b, 0),
                vel: v(b, 3),
                kind: KindId(b[96]),
            },
            vel_pred: v(b, 6),
            acc: v(b, 9),
            id: u32::from_le_bytes(b[97..101].try_into().unwrap()),
        })
        .collect())
}

/// Particle `i` of `sim` with its whole state.
fn moved<S: Storage>(sim: &Simulation<S>, i: usize) -> Moved {
    Moved {
        particle: Particle {
            pos: sim.positions()[i],
            vel: sim.velocities()[i],
            kind: KindId(sim.kind_indices()[i]),
        },
        vel_pred: sim.predicted_velocities()[i],
        acc: sim.accelerations()[i],
        id: sim.ids()[i],
    }
}

impl<C: Comm> Rank<C> {
    /// A rank over `comm` with `bricks` (one per rank) and ghosts within `reach` (the kernel
    /// support `3h`). Particle ids must be unique over all ranks (ghosts are told from own
    /// particles by id): split a whole state ([`Rank::split`]) rather than adding particles
    /// on each rank.
    pub fn new(comm: C, bricks: Bricks, reach: f64) -> Result<Self, CommError> {
        if bricks.len() != comm.size() {
            return Err(CommError::Mismatch {
                message: format!(
                    "{} bricks for {} ranks: the decomposition needs one brick per rank",
                    bricks.len(),
                    comm.size()
                ),
            });
        }
        let n = comm.size();
        Ok(Rank {
            comm,
            bricks,
            reach,
            ghosts: Vec::new(),
            ghosts_served: 0,
            sent: vec![Vec::new(); n],
            received: vec![Vec::new(); n],
            fixed_sent: vec![None; n],
            fixed_kept: vec![Vec::new(); n],
            refused: None,
            migrated: (0, 0),
        })
    }

    /// The transport back (a new phase makes a new rank over it).
    pub fn into_comm(self) -> C {
        self.comm
    }

    /// This rank.
    pub fn rank(&self) -> usize {
        self.comm.rank()
    }

    /// The transport.
    pub fn comm(&mut self) -> &mut C {
        &mut self.comm
    }

    /// The bricks.
    pub fn bricks(&self) -> &Bricks {
        &self.bricks
    }

    /// Ghosts this rank held in its last force evaluation.
    pub fn ghost_count(&self) -> usize {
        self.ghosts_served
    }

    /// Particles handed to other ranks and taken from them so far.
    pub fn migrated(&self) -> (u64, u64) {
        self.migrated
    }

    /// The part of a global `state` this rank owns (the same settings, its particles in the
    /// state's order).
    pub fn split(&self, state: &State) -> State {
        let me = self.rank();
        let keep: Vec<usize> = (0..state.len())
            .filter(|&i| self.bricks.owner(state.pos[i]) == me)
            .collect();
        let pick = |v: &Vec<DVec3>| keep.iter().map(|&i| v[i]).collect::<Vec<_>>();
        State {
            pos: pick(&state.pos),
            vel: pick(&state.vel),
            acc: state.acc.as_ref().map(pick),
            kind: keep.iter().map(|&i| state.kind[i]).collect(),
            id: keep.iter().map(|&i| state.id[i]).collect(),
            ..state.clone()
        }
    }

    /// Removes the ghosts from `sim` (after a step or evaluation, before the state is read);
    /// the owned particles' `a(t)` stays current ([`Simulation::drop_ghosts`]).
    pub fn drop_ghosts<S: Storage>(&mut self, sim: &mut Simulation<S>) {
        if self.ghosts.is_empty() {
            return;
        }
        let mut ghost = std::mem::take(&mut self.ghosts);
        ghost.sort_unstable();
        sim.drop_ghosts(|_, id| ghost.binary_search(&id).is_ok());
    }

    /// Whether any rank's `cond` holds (a collective call).
    fn any(&mut self, cond: bool) -> Result<bool, CommError> {
        let mut v = [u64::from(cond)];
        self.comm.sum_u64(&mut v)?;
        Ok(v[0] > 0)
    }

    /// One step of this rank: the core's step with this rank's halo, then the ghosts dropped.
    /// A stale `a(t)` on any rank (velocities of a viscous fluid changed, ...) makes every
    /// rank evaluate first, as the single process would. Every rank must call it together.
    pub fn step<S: Storage, E: Executor>(
        &mut self,
        sim: &mut Simulation<S>,
        ex: &E,
    ) -> Result<(), DecompError> {
        let stale = sim.accelerations_for_next_step().is_none();
        if self.any(stale)? {
            self.whole_evaluation(sim, ex)?;
        }
        let r = sim.step_with_halo(ex, self);
        self.ghosts_served = self.ghosts.len();
        self.drop_ghosts(sim);
        match r {
            Ok(()) => Ok(()),
            Err(HaloStepError::Step(e)) => Err(DecompError::Step(e)),
            Err(HaloStepError::Halo(e)) => Err(self.halo_error(e)),
        }
    }

    /// [`Simulation::evaluate`] of the whole set: when any rank needs it
    /// ([`Simulation::needs_evaluation`]), every rank evaluates (with the halo), as the
    /// single process evaluates the whole set; otherwise nothing. Every rank must call it
    /// together.
    pub fn evaluate<S: Storage, E: Executor>(
        &mut self,
        sim: &mut Simulation<S>,
        ex: &E,
    ) -> Result<(), DecompError> {
        if self.any(sim.needs_evaluation())? {
            self.whole_evaluation(sim, ex)?;
        }
        Ok(())
    }

    fn whole_evaluation<S: Storage, E: Executor>(
        &mut self,
        sim: &mut Simulation<S>,
        ex: &E,
    ) -> Result<(), DecompError> {
        let r = sim.evaluate_with_halo(ex, self);
        self.ghosts_served = self.ghosts.len();
        self.drop_ghosts(sim);
        r.map_err(|e| self.halo_error(e))
    }

    fn halo_error(&mut self, e: CommError) -> DecompError {
        match self.refused.take() {
            Some(message) => DecompError::Add {
                rank: self.rank(),
                message,
            },
            None => DecompError::Comm(e),
        }
    }

    /// Adds handed-over particles, keeping the first refusal.
    fn add_all<S: Storage>(
        &mut self,
        sim: &mut Simulation<S>,
        parts: &[Moved],
    ) -> Result<(), CommError> {
        for m in parts {
            if let Err(e) = sim.add_moved(*m) {
                let message = format!("particle id {}: {e}", m.id);
                self.refused = Some(message.clone());
                return Err(self.comm.abort(&message));
            }
        }
        Ok(())
    }

    /// The diagnostics of the whole set ([`Simulation::summary`] reduced over ranks): counts
    /// and energies summed in rank order, maxima taken. Ghosts must have been dropped.
    pub fn summary<S: Storage>(&mut self, sim: &Simulation<S>) -> Result<Summary, CommError> {
        let mut s = sim.summary();
        let mut sums = vec![s.kinetic_energy, s.momentum.x, s.momentum.y, s.momentum.z];
        self.comm.sum_f64(&mut sums)?;
        let mut max = vec![s.max_speed, s.max_density];
        self.comm.max_f64(&mut max)?;
        let mut counts: Vec<u64> = s.count_per_kind.iter().map(|&c| c as u64).collect();
        self.comm.sum_u64(&mut counts)?;
        s.kinetic_energy = sums[0];
        s.momentum = DVec3::new(sums[1], sums[2], sums[3]);
        s.max_speed = max[0];
        s.max_density = max[1];
        for (c, &total) in s.count_per_kind.iter_mut().zip(&counts) {
            *c = total as usize;
        }
        Ok(s)
    }

    /// Morris's stable time step \[14\] of the whole set: the smallest over ranks (each rank's
    /// limits use its particles' largest speed and acceleration, so the minimum is the
    /// single-process value, bit for bit).
    pub fn stable_dt<S: Storage>(&mut self, sim: &Simulation<S>) -> Result<f64, CommError> {
        let mut v = vec![-sim.stable_dt().dt()];
        self.comm.max_f64(&mut v)?;
        Ok(-v[0])
    }

    /// The work of each brick now, from a work model per particle: a mobile particle 1 (its
    /// pairs in both passes), an immobile one [`BOUNDARY_WORK`] (the density pass; in the
    /// force pass it keeps only its mobile partners). A collective call.
    pub fn work<S: Storage>(&mut self, sim: &Simulation<S>) -> Result<Vec<f64>, CommError> {
        let n = self.comm.size();
        let mut w = vec![0.0; n];
        w[self.rank()] = own_work(sim);
        self.comm.sum_f64(&mut w)?;
        Ok(w)
    }

    /// Moves the cuts when the bricks' work is out of balance: when the busiest brick has
    /// more than `threshold` times the mean work, the cuts move so that each brick holds the
    /// same work along each cut axis (histograms in bins of half a support, summed over the
    /// ranks), at least one support wide. The particles follow at the next step (they
    /// migrate to their new owners); results do not change, only who computes them. Returns
    /// the imbalance (max / mean) before and, if the cuts moved, after. A collective call.
    pub fn balance<S: Storage>(
        &mut self,
        sim: &Simulation<S>,
        threshold: f64,
    ) -> Result<(f64, Option<f64>), CommError> {
        let before = imbalance(&self.work(sim)?);
        if before <= threshold {
            return Ok((before, None));
        }
        let c = sim.config();
        let bin = 0.5 * self.reach;
        let mut hist: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        for (a, h) in hist.iter_mut().enumerate() {
            if self.bricks.shape()[a] < 2 {
                continue;
            }
            let len = c.domain.hi[a] - c.domain.lo[a];
            let bins = ((len / bin).ceil() as usize).clamp(1, 1 << 16);
            *h = vec![0.0; bins];
            for (p, &k) in sim.positions().iter().zip(sim.kind_indices()) {
                let x = ((p[a] - c.domain.lo[a]) / len * bins as f64).floor();
                let b = (x.max(0.0) as usize).min(bins - 1);
                h[b] += particle_work(sim, k);
            }
            self.comm.sum_f64(h)?;
        }
        self.bricks.balance([&hist[0], &hist[1]], self.reach);
        // The immobile ghosts each rank keeps are those of the old cuts: the next step sends
        // them anew.
        for f in &mut self.fixed_sent {
            *f = None;
        }
        // The work each brick will hold, from the histograms.
        let after = imbalance(&self.work_after(sim)?);
        Ok((before, Some(after)))
    }

    /// The bricks' work under the current cuts (before the particles have moved).
    fn work_after<S: Storage>(&mut self, sim: &Simulation<S>) -> Result<Vec<f64>, CommError> {
        let n = self.comm.size();
        let mut w = vec![0.0; n];
        for (p, &k) in sim.positions().iter().zip(sim.kind_indices()) {
            w[self.bricks.owner(*p)] += particle_work(sim, k);
        }
        self.comm.sum_f64(&mut w)?;
        Ok(w)
    }
}

impl<C: Comm> Halo for Rank<C> {
    type Error = CommError;

    fn before_grid<S: Storage>(&mut self, sim: &mut Simulation<S>) -> Result<(), CommError> {
        self.drop_ghosts(sim);
        let (me, n) = (self.rank(), self.comm.size());
        #[cfg(debug_assertions)]
        let before = conserved(sim);
        // Migration: every particle outside the brick goes to its owner.
        let mut out = vec![Vec::new(); n];
        let mut leaving = vec![false; sim.len()];
        for (i, leave) in leaving.iter_mut().enumerate() {
            let o = self.bricks.owner(sim.positions()[i]);
            if o != me {
                put(&mut out[o], &moved(sim, i));
                *leave = true;
            }
        }
        let gone = sim.retain(|i, _| !leaving[i]);
        let incoming = self.comm.exchange(out)?;
        let mut arrived = 0;
        for bytes in &incoming {
            let parts = get(bytes)?;
            arrived += parts.len();
            self.add_all(sim, &parts)?;
        }
        self.migrated.0 += gone as u64;
        self.migrated.1 += arrived as u64;
        #[cfg(debug_assertions)]
        self.check_conserved(sim, before)?;
        // Ghosts: every particle within reach of another brick goes to that rank. Immobile
        // (boundary) particles never move: the ghosts of them a rank received are kept and
        // re-added each step, and sent again only when the set changes (the first step of a
        // phase, after the cuts moved). A message starts with FULL (immobile and mobile
        // ghosts, the immobile ones first, replacing the receiver's kept ones) or MOBILE
        // (only mobile ghosts: reuse them); an empty message means no ghosts.
        let mut mobile_out = vec![Vec::new(); n];
        let mut fixed_out = vec![Vec::new(); n];
        let mut mobile_ids = vec![Vec::new(); n];
        let mut fixed_ids = vec![Vec::new(); n];
        for i in 0..sim.len() {
            let p = sim.positions()[i];
            if self.bricks.interior(me, p, self.reach) {
                continue;
            }
            let fixed = !sim.kinds().mobile(sim.kind_indices()[i]);
            for r in 0..n {
                if r != me && self.bricks.near(r, p, self.reach) {
                    let (buf, ids) = if fixed {
                        (&mut fixed_out[r], &mut fixed_ids[r])
                    } else {
                        (&mut mobile_out[r], &mut mobile_ids[r])
                    };
                    put(buf, &moved(sim, i));
                    ids.push(sim.ids()[i]);
                }
            }
        }
        let mut out = Vec::with_capacity(n);
        for r in 0..n {
            let same = self.fixed_sent[r].as_ref() == Some(&fixed_ids[r]);
            let mut msg = Vec::new();
            if !(fixed_ids[r].is_empty() && mobile_ids[r].is_empty() && same) {
                msg.push(if same { MOBILE } else { FULL });
                if !same {
                    msg.extend_from_slice(&(fixed_ids[r].len() as u32).to_le_bytes());
                    msg.extend_from_slice(&fixed_out[r]);
                }
                msg.extend_from_slice(&mobile_out[r]);
            }
            out.push(msg);
            self.sent[r] = fixed_ids[r].clone();
            self.sent[r].append(&mut mobile_ids[r]);
            self.fixed_sent[r] = Some(std::mem::take(&mut fixed_ids[r]));
        }
        let incoming = self.comm.exchange(out)?;
        for (r, bytes) in incoming.iter().enumerate() {
            let mobile = match bytes.split_first() {
                None => {
                    self.fixed_kept[r].clear();
                    &[][..]
                }
                Some((&MOBILE, rest)) => rest,
                Some((&FULL, rest)) => {
                    let parts = get_counted(rest)?;
                    self.fixed_kept[r] = parts.0;
                    parts.1
                }
                Some((tag, _)) => {
                    return Err(CommError::Transport {
                        message: format!("a ghost message from rank {r} starts with {tag}"),
                    })
                }
            };
            let mobile = get(mobile)?;
            let kept = std::mem::take(&mut self.fixed_kept[r]);
            self.received[r] = kept.iter().chain(&mobile).map(|m| m.id).collect();
            self.add_all(sim, &kept)?;
            self.add_all(sim, &mobile)?;
            self.ghosts.extend(self.received[r].iter().copied());
            self.fixed_kept[r] = kept;
        }
        Ok(())
    }

    fn after_density(&mut self, ids: &[u32], rho: &mut [f64]) -> Result<(), CommError> {
        let index: HashMap<u32, usize> = ids.iter().enumerate().map(|(i, &id)| (id, i)).collect();
        let missing = |id: u32| CommError::Mismatch {
            message: format!("particle id {id} is not on the rank that exchanges its density"),
        };
        let mut out = Vec::with_capacity(self.sent.len());
        for list in &self.sent {
            let mut bytes = Vec::with_capacity(8 * list.len());
            for id in list {
                let i = *index.get(id).ok_or_else(|| missing(*id))?;
                bytes.extend_from_slice(&rho[i].to_le_bytes());
            }
            out.push(bytes);
        }
        let incoming = self.comm.exchange(out)?;
        for (r, bytes) in incoming.iter().enumerate() {
            let list = &self.received[r];
            if bytes.len() != 8 * list.len() {
                return Err(CommError::Mismatch {
                    message: format!(
                        "rank {r} sent {} densities for {} ghosts",
                        bytes.len() / 8,
                        list.len()
                    ),
                });
            }
            for (id, b) in list.iter().zip(bytes.chunks_exact(8)) {
                let i = *index.get(id).ok_or_else(|| missing(*id))?;
                rho[i] = f64::from_le_bytes(b.try_into().unwrap());
            }
        }
        Ok(())
    }
}

/// The work of an immobile (boundary) particle relative to a mobile one in the balance's
/// model ([`Rank::work`]).
pub const BOUNDARY_WORK: f64 = 0.5;

fn particle_work<S: Storage>(sim: &Simulation<S>, kind: u8) -> f64 {
    if sim.kinds().mobile(kind) {
        1.0
    } else {
        BOUNDARY_WORK
    }
}

fn own_work<S: Storage>(sim: &Simulation<S>) -> f64 {
    sim.kind_indices()
        .iter()
        .map(|&k| particle_work(sim, k))
        .sum()
}

/// The busiest brick's work over the mean (1: balanced).
pub fn imbalance(work: &[f64]) -> f64 {
    let mean = work.iter().sum::<f64>() / work.len().max(1) as f64;
    let max = work.iter().copied().fold(0.0, f64::max);
    if mean > 0.0 {
        max / mean
    } else {
        1.0
    }
}

/// What migration must conserve over all ranks: the particle count and the sum of the ids
/// (exact), and the momentum (to round-off: summed in another order after).
#[cfg(debug_assertions)]
fn conserved<S: Storage>(sim: &Simulation<S>) -> (u64, u64, DVec3, f64) {
    let ids: u64 = sim.ids().iter().map(|&i| u64::from(i)).sum();
    let m = sim.summary().momentum;
    // The scale of the momentum's round-off: the sum of |m v|.
    let scale: f64 = sim
        .velocities()
        .iter()
        .zip(sim.kind_indices())
        .map(|(v, &k)| sim.kinds().mass(k) * v.length())
        .sum();
    (sim.len() as u64, ids, m, scale)
}

impl<C: Comm> Rank<C> {
    /// Debug builds: the count, the id sum and the momentum of the whole set are the same
    /// after the migration as before it (an all-reduce each step).
    #[cfg(debug_assertions)]
    fn check_conserved<S: Storage>(
        &mut self,
        sim: &Simulation<S>,
        before: (u64, u64, DVec3, f64),
    ) -> Result<(), CommError> {
        let after = conserved(sim);
        let mut exact = [before.0, before.1, after.0, after.1];
        self.comm.sum_u64(&mut exact)?;
        let mut p = [
            before.2.x, before.2.y, before.2.z, after.2.x, after.2.y, after.2.z, before.3,
        ];
        self.comm.sum_f64(&mut p)?;
        let scale = p[6].max(1e-300);
        let drift = (0..3).map(|a| (p[a] - p[a + 3]).abs()).fold(0.0, f64::max);
        if exact[0] != exact[2] || exact[1] != exact[3] || drift > 1e-9 * scale {
            return Err(CommError::Mismatch {
                message: format!(
                    "migration lost or made particles: {} before, {} after (id sums {} and {}), momentum change {drift:e}",
                    exact[0], exact[2], exact[1], exact[3]
                ),
            });
        }
        Ok(())
    }
}
