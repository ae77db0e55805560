//! The halo contract (`meniscus_core::halo`): a rank that holds only the particles of its
//! brick plus the ghosts within `3h`, with the ghosts' densities replaced by their owners',
//! steps its particles bitwise as the whole set steps them. Here the "other ranks" are a
//! reference simulation of the whole set, whose mid-step state a recording halo keeps.

use meniscus_core::halo::{Halo, Moved};
use meniscus_core::prelude::*;
use meniscus_core::storage::Storage;
use std::collections::{HashMap, HashSet};

/// The whole set's state at one `before_grid` call and its densities after the sum.
#[derive(Default)]
struct Snapshot {
    particles: Vec<Moved>,
    rho: HashMap<u32, f64>,
}

/// Records every evaluation of the reference simulation, in order.
#[derive(Default)]
struct Recorder {
    snaps: Vec<Snapshot>,
}

impl Halo for Recorder {
    type Error = ();
    fn before_grid<S: Storage>(&mut self, sim: &mut Simulation<S>) -> Result<(), ()> {
        let mut snap = Snapshot::default();
        for i in 0..sim.len() {
            snap.particles.push(Moved {
                particle: Particle {
                    pos: sim.positions()[i],
                    vel: sim.velocities()[i],
                    kind: KindId(sim.kind_indices()[i]),
                },
                vel_pred: sim.predicted_velocities()[i],
                acc: sim.accelerations()[i],
                id: sim.ids()[i],
            });
        }
        self.snaps.push(snap);
        Ok(())
    }
    fn after_density(&mut self, ids: &[u32], rho: &mut [f64]) -> Result<(), ()> {
        let snap = self.snaps.last_mut().ok_or(())?;
        snap.rho = ids.iter().copied().zip(rho.iter().copied()).collect();
        Ok(())
    }
}

/// One rank owning `x` in `[lo, hi)` of a box periodic along `x` with length `len`.
struct Brick<'r> {
    lo: f64,
    hi: f64,
    len: f64,
    reach: f64,
    rec: &'r Recorder,
    next: usize,
    ghosts: HashSet<u32>,
    moved_in: usize,
    moved_out: usize,
}

impl<'r> Brick<'r> {
    /// The rank of the tests: `x` in `[1.5, 4.5)`, replaying `rec`.
    fn middle(rec: &'r Recorder, reach: f64) -> Self {
        Brick {
            lo: 1.5,
            hi: 4.5,
            len: LEN,
            reach,
            rec,
            next: 0,
            ghosts: HashSet::new(),
            moved_in: 0,
            moved_out: 0,
        }
    }

    fn owns(&self, x: f64) -> bool {
        (self.lo..self.hi).contains(&x)
    }
    /// Distance along periodic `x` from `x` to the brick.
    fn distance(&self, x: f64) -> f64 {
        let d = |a: f64| {
            let mut t = (a - x).rem_euclid(self.len);
            if t > self.len / 2.0 {
                t = self.len - t;
            }
            t
        };
        if self.owns(x) {
            0.0
        } else {
            d(self.lo).min(d(self.hi))
        }
    }
}

impl Halo for Brick<'_> {
    type Error = ();
    fn before_grid<S: Storage>(&mut self, sim: &mut Simulation<S>) -> Result<(), ()> {
        let snap = self.rec.snaps.get(self.next).ok_or(())?;
        self.next += 1;
        let ghosts = std::mem::take(&mut self.ghosts);
        let ids: Vec<u32> = sim.ids().to_vec();
        let (lo, hi) = (self.lo, self.hi);
        let mut out = 0;
        sim.retain(|i, p| {
            let ghost = ghosts.contains(&ids[i]);
            let keep = !ghost && (lo..hi).contains(&p.pos.x);
            out += usize::from(!ghost && !keep);
            keep
        });
        self.moved_out += out;
        let present: HashSet<u32> = sim.ids().iter().copied().collect();
        for m in &snap.particles {
            if present.contains(&m.id) {
                continue;
            }
            if self.owns(m.particle.pos.x) {
                sim.add_moved(*m).map_err(|_| ())?;
                self.moved_in += 1;
            } else if self.distance(m.particle.pos.x) < self.reach {
                sim.add_moved(*m).map_err(|_| ())?;
                self.ghosts.insert(m.id);
            }
        }
        Ok(())
    }
    fn after_density(&mut self, ids: &[u32], rho: &mut [f64]) -> Result<(), ()> {
        let snap = &self.rec.snaps[self.next - 1];
        for (id, r) in ids.iter().zip(rho.iter_mut()) {
            if self.ghosts.contains(id) {
                *r = snap.rho[id];
            }
        }
        Ok(())
    }
}

const LEN: f64 = 6.0;

/// A sheared liquid layer across the whole periodic width over two rows of wall particles.
fn sheared_layer<S: Storage>(store: S) -> Simulation<S> {
    let mut config = Config::periodic_box(Dim::Two, DVec3::ZERO, DVec3::new(LEN, 3.0, 0.0));
    config.dt = 0.002;
    config.gravity = DVec3::new(0.0, -0.05, 0.0);
    let mut sim = Simulation::new(config, store).unwrap();
    let liquid = sim.add_kind(Kind::fluid(1.0, 0.5)).unwrap();
    let wall = sim.add_kind(Kind::boundary(1.0, 0.5)).unwrap();
    sim.set_interaction(liquid, liquid, 0.01).unwrap();
    sim.set_interaction(liquid, wall, 0.02).unwrap();
    let dx = 0.15;
    for a in 0..40 {
        for b in 0..2 {
            let pos = DVec3::new(dx * a as f64, 0.5 + dx * b as f64, 0.0);
            sim.add_particle(Particle::at_rest(pos, wall)).unwrap();
        }
        for b in 0..9 {
            let y = 0.8 + dx * b as f64;
            let pos = DVec3::new(dx * a as f64 + 0.03 * (b % 3) as f64, y, 0.0);
            let vel = DVec3::new(3.0 * (y - 0.8), 0.1 * ((a % 5) as f64 - 2.0), 0.0);
            sim.add_particle(Particle {
                pos,
                vel,
                kind: liquid,
            })
            .unwrap();
        }
    }
    sim
}

type Store = FixedStorage<1024, 512>;

fn state_by_id<S: Storage>(sim: &Simulation<S>) -> HashMap<u32, [u64; 7]> {
    (0..sim.len())
        .map(|i| {
            let (p, v, a) = (
                sim.positions()[i],
                sim.velocities()[i],
                sim.accelerations()[i],
            );
            let bits = [p.x, p.y, v.x, v.y, a.x, a.y, sim.densities()[i]].map(f64::to_bits);
            (sim.ids()[i], bits)
        })
        .collect()
}

#[test]
fn a_brick_with_its_ghosts_steps_bitwise_as_the_whole_set() {
    let (mut whole_store, mut part_store) = (Box::new(Store::new()), Box::new(Store::new()));
    let mut whole = sheared_layer(whole_store.buffers());
    let mut part = sheared_layer(part_store.buffers());
    let reach = 3.0 * whole.config().h;
    let mut rec = Recorder::default();
    // The rank keeps the particles of [1.5, 4.5).
    part.retain(|_, p| (1.5..4.5).contains(&p.pos.x));
    let owned0 = part.len();
    assert!(owned0 > 100 && owned0 < whole.len() - 100);

    let steps = 150;
    // Every evaluation of the whole set first, then the rank replays them.
    whole.evaluate_with_halo(&Serial, &mut rec).unwrap();
    for s in 0..steps {
        if s == 70 {
            // A viscous fluid's velocities change: the next step re-evaluates a(t) first,
            // through the halo.
            whole.damp_velocities(0.9).unwrap();
        }
        whole.step_with_halo(&Serial, &mut rec).unwrap();
    }
    let mut brick = Brick::middle(&rec, reach);
    part.evaluate_with_halo(&Serial, &mut brick).unwrap();
    let mut ghost_counts = Vec::new();
    for s in 0..steps {
        let ghosts = brick.ghosts.clone();
        let ids = part.ids().to_vec();
        part.retain(|i, _| !ghosts.contains(&ids[i]));
        if s == 70 {
            part.damp_velocities(0.9).unwrap();
        }
        part.step_with_halo(&Serial, &mut brick).unwrap();
        ghost_counts.push(brick.ghosts.len());
    }
    assert_eq!(brick.next, rec.snaps.len(), "the rank saw every evaluation");
    let ghosts = brick.ghosts.clone();
    let ids = part.ids().to_vec();
    part.retain(|i, _| !ghosts.contains(&ids[i]));

    let all = state_by_id(&whole);
    let mine = state_by_id(&part);
    let expected: HashSet<u32> = (0..whole.len())
        .filter(|&i| (1.5..4.5).contains(&whole.positions()[i].x))
        .map(|i| whole.ids()[i])
        .collect();
    assert_eq!(mine.keys().copied().collect::<HashSet<_>>(), expected);
    for (id, bits) in &mine {
        assert_eq!(bits, &all[id], "particle {id} differs from the whole set");
    }
    assert!(
        brick.moved_in > 5 && brick.moved_out > 5,
        "particles crossed the cuts: in {} out {}",
        brick.moved_in,
        brick.moved_out
    );
    assert!(ghost_counts.iter().all(|&g| g > 50));
}

/// The same without the density exchange differs: the test above can fail.
#[test]
fn without_the_ghosts_densities_the_brick_differs() {
    struct NoDensity<'r>(Brick<'r>);
    impl Halo for NoDensity<'_> {
        type Error = ();
        fn before_grid<S: Storage>(&mut self, sim: &mut Simulation<S>) -> Result<(), ()> {
            self.0.before_grid(sim)
        }
        fn after_density(&mut self, _: &[u32], _: &mut [f64]) -> Result<(), ()> {
            Ok(())
        }
    }
    let (mut whole_store, mut part_store) = (Box::new(Store::new()), Box::new(Store::new()));
    let mut whole = sheared_layer(whole_store.buffers());
    let mut part = sheared_layer(part_store.buffers());
    let reach = 3.0 * whole.config().h;
    let mut rec = Recorder::default();
    part.retain(|_, p| (1.5..4.5).contains(&p.pos.x));
    whole.evaluate_with_halo(&Serial, &mut rec).unwrap();
    let mut halo = NoDensity(Brick::middle(&rec, reach));
    part.evaluate_with_halo(&Serial, &mut halo).unwrap();
    let ghosts = halo.0.ghosts.clone();
    let ids = part.ids().to_vec();
    part.retain(|i, _| !ghosts.contains(&ids[i]));
    let (all, mine) = (state_by_id(&whole), state_by_id(&part));
    let differing = mine.iter().filter(|(id, b)| *b != &all[*id]).count();
    assert!(differing > 0, "the ghosts' densities matter near the cuts");
}
