//! Domain decomposition (`meniscus::decomp`) over the in-process transport: a run cut into 1
//! to 4 bricks gives the same bits as the single-process run, for a 3D liquid on a no-slip
//! wall, the built-in Poiseuille channel (2D, automatic time step) and the 2D drop.

mod common;

use meniscus::comm::Local;
use meniscus::decomp::{Bricks, Rank};
use meniscus::run::state::State;
use meniscus::Scenario;
use meniscus_core::exec::Serial;
use meniscus_core::storage::Storage;
use meniscus_core::{DVec3, Simulation};
use std::collections::HashMap;

/// Every particle's position, velocity, acceleration and density bits, by id.
fn bits<S: Storage>(sim: &Simulation<S>) -> HashMap<u32, Vec<u64>> {
    (0..sim.len())
        .map(|i| {
            let (p, v, a) = (
                sim.positions()[i],
                sim.velocities()[i],
                sim.accelerations()[i],
            );
            let mut b: Vec<u64> = [p, v, a]
                .iter()
                .flat_map(|x| x.to_array())
                .map(f64::to_bits)
                .collect();
            b.push(sim.densities()[i].to_bits());
            (sim.ids()[i], b)
        })
        .collect()
}

/// How a test steps: a fixed `dt`, or Morris's limit times `safety` re-taken every step.
#[derive(Clone, Copy)]
enum Dt {
    Fixed,
    Auto(f64),
}

/// The scenario's initial state, its mobile particles given `drift` on top of their
/// velocities (so that many cross the cuts).
fn initial(text: &str, drift: DVec3) -> State {
    let mut s = Scenario::from_toml(text)
        .unwrap()
        .validate()
        .unwrap()
        .initial_state()
        .unwrap();
    for (v, &k) in s.vel.iter_mut().zip(&s.kind) {
        if s.kinds.mobile(k) {
            *v += drift;
        }
    }
    s
}

/// The single-process run: `steps` steps, with a damping of the velocities at `damp`.
fn single(text: &str, steps: u64, dt: Dt, damp: u64, drift: DVec3) -> HashMap<u32, Vec<u64>> {
    let state = initial(text, drift);
    let mut store = state.storage(0).unwrap();
    let mut sim = state.instantiate(&mut store).unwrap();
    for s in 0..steps {
        if s == damp {
            sim.damp_velocities(0.5).unwrap();
        }
        if let Dt::Auto(safety) = dt {
            sim.evaluate(&Serial);
            sim.set_dt(safety * sim.stable_dt().dt()).unwrap();
        }
        sim.step_with(&Serial).unwrap();
    }
    bits(&sim)
}

/// The same on `ranks` ranks; every rank's particles, merged, and the ghosts and migrations
/// seen.
fn decomposed(
    text: &str,
    steps: u64,
    dt: Dt,
    damp: u64,
    drift: DVec3,
    ranks: usize,
) -> (HashMap<u32, Vec<u64>>, usize, u64) {
    let results = Local::run(ranks, |comm| {
        let global = initial(text, drift);
        let bricks = Bricks::even(&global.config.domain, global.config.dim, ranks);
        let mut rank = Rank::new(comm, bricks, 3.0 * global.config.h).unwrap();
        let local = rank.split(&global);
        let mut store = local.storage(global.len()).unwrap();
        let mut sim = local.instantiate(&mut store).unwrap();
        let mut ghosts = 0;
        for s in 0..steps {
            if s == damp {
                sim.damp_velocities(0.5).unwrap();
            }
            if let Dt::Auto(safety) = dt {
                rank.evaluate(&mut sim, &Serial).unwrap();
                let dt = rank.stable_dt(&sim).unwrap();
                sim.set_dt(safety * dt).unwrap();
            }
            rank.step(&mut sim, &Serial).unwrap();
            ghosts = ghosts.max(rank.ghost_count());
        }
        (bits(&sim), ghosts, rank.migrated().0)
    });
    let mut all = HashMap::new();
    let (mut ghosts, mut migrated) = (0, 0);
    for (b, g, m) in results {
        for (id, v) in b {
            assert!(all.insert(id, v).is_none(), "particle {id} owned twice");
        }
        ghosts = ghosts.max(g);
        migrated += m;
    }
    (all, ghosts, migrated)
}

fn check(text: &str, steps: u64, dt: Dt, damp: u64, drift: DVec3) -> u64 {
    let reference = single(text, steps, dt, damp, drift);
    let mut most = 0;
    for ranks in 1..=4 {
        let (got, ghosts, migrated) = decomposed(text, steps, dt, damp, drift, ranks);
        most = most.max(migrated);
        assert_eq!(got.len(), reference.len(), "{ranks} ranks: particle count");
        let differing = got.iter().filter(|(id, b)| reference[*id] != **b).count();
        assert_eq!(
            differing, 0,
            "{ranks} ranks: particles differing from one process"
        );
        if ranks > 1 {
            assert!(ghosts > 0, "{ranks} ranks exchanged ghosts");
        }
        eprintln!("{ranks} ranks: bitwise equal; at most {ghosts} ghosts on a rank, {migrated} migrations");
    }
    most
}

#[test]
fn a_liquid_on_a_no_slip_wall_is_the_same_on_1_to_4_ranks() {
    check(common::SMALL_3D, 30, Dt::Fixed, 12, DVec3::ZERO);
}

#[test]
fn the_poiseuille_channel_is_the_same_on_1_to_4_ranks() {
    let text = meniscus::scenario::builtin::text("poiseuille").unwrap();
    check(text, 40, Dt::Auto(0.5), u64::MAX, DVec3::ZERO);
}

#[test]
fn the_2d_drop_is_the_same_on_1_to_4_ranks() {
    let text = meniscus::scenario::builtin::text("drop-2d").unwrap();
    check(text, 25, Dt::Fixed, 10, DVec3::ZERO);
}

#[test]
fn particles_that_cross_the_cuts_keep_their_bits() {
    // The 3D liquid carried diagonally through the periodic box: particles change ranks
    // every few steps.
    let migrated = check(
        common::SMALL_3D,
        40,
        Dt::Fixed,
        20,
        DVec3::new(1.5, 1.0, 0.0),
    );
    assert!(migrated > 30, "only {migrated} particles changed ranks");
}

#[test]
fn moving_the_cuts_balances_the_work_and_changes_no_bit() {
    let text = meniscus::scenario::builtin::text("drop-2d").unwrap();
    let steps = 20;
    let reference = single(text, steps, Dt::Fixed, u64::MAX, DVec3::ZERO);
    let results = Local::run(4, |comm| {
        let global = initial(text, DVec3::ZERO);
        let bricks = Bricks::even(&global.config.domain, global.config.dim, 4);
        let mut rank = Rank::new(comm, bricks, 3.0 * global.config.h).unwrap();
        let local = rank.split(&global);
        let mut store = local.storage(global.len()).unwrap();
        let mut sim = local.instantiate(&mut store).unwrap();
        let mut seen = None;
        for s in 0..steps {
            if s == 5 {
                seen = Some(rank.balance(&sim, 1.05).unwrap());
            }
            rank.step(&mut sim, &Serial).unwrap();
        }
        let work = rank.work(&sim).unwrap();
        (
            bits(&sim),
            seen.unwrap(),
            meniscus::decomp::imbalance(&work),
        )
    });
    let mut all = HashMap::new();
    for (b, (before, after), now) in &results {
        all.extend(b.clone());
        let after = after.expect("the drop in the middle of four slabs is out of balance");
        assert!(*before > 1.5, "imbalance before {before}");
        assert!(
            after < 1.2 && *now < 1.2,
            "imbalance after {after}, at the end {now}"
        );
    }
    assert_eq!(all, reference);
}

/// Every pair within the support is seen by the owner of each of its particles: the owner
/// holds the partner, as its own or as a ghost, exactly once (checked against brute force on
/// random sets in periodic and closed boxes, with random cuts).
#[test]
fn every_pair_is_seen_by_both_owners_exactly_once() {
    use meniscus_core::domain::{Dim, Domain};
    let mut rng = meniscus::rng::SplitMix64::new(11);
    let mut u = || meniscus_core::placement::uniform(&mut rng);
    for periodic in [
        [true, true, false],
        [false, true, false],
        [false, false, true],
    ] {
        for ranks in [2usize, 3, 4, 6] {
            let domain = Domain {
                lo: DVec3::ZERO,
                hi: DVec3::new(6.0, 4.0, 2.0),
                periodic,
            };
            let mut bricks = Bricks::even(&domain, Dim::Three, ranks);
            // Random cuts, at least a tenth of a support apart.
            for a in 0..2 {
                let n = bricks.shape()[a];
                let len = [6.0, 4.0][a];
                let mut inner: Vec<f64> = (1..n).map(|_| 0.05 + 0.9 * len * u()).collect();
                inner.sort_by(f64::total_cmp);
                let mut cuts = vec![0.0];
                for c in inner {
                    let last = *cuts.last().unwrap();
                    cuts.push(c.max(last + 0.1).min(len - 0.1 * (n - cuts.len()) as f64));
                }
                cuts.push(len);
                bricks.set_cuts(a, cuts).unwrap();
            }
            let reach = 1.0;
            let pos: Vec<DVec3> = (0..300)
                .map(|_| domain.wrap(DVec3::new(6.0 * u(), 4.0 * u(), 2.0 * u())))
                .collect();
            let owner: Vec<usize> = pos.iter().map(|&p| bricks.owner(p)).collect();
            // What each rank holds: its own and the ghosts their owners send it.
            let mut held = vec![Vec::new(); ranks];
            for (i, &p) in pos.iter().enumerate() {
                held[owner[i]].push(i);
                if bricks.interior(owner[i], p, reach) {
                    continue;
                }
                for (r, h) in held.iter_mut().enumerate() {
                    if r != owner[i] && bricks.near(r, p, reach) {
                        h.push(i);
                    }
                }
            }
            for (r, h) in held.iter().enumerate() {
                let mut sorted = h.clone();
                sorted.sort_unstable();
                sorted.dedup();
                assert_eq!(sorted.len(), h.len(), "rank {r} holds a particle twice");
            }
            let mut pairs = 0;
            for i in 0..pos.len() {
                for j in 0..pos.len() {
                    if i != j && domain.min_image(pos[i], pos[j]).length() < reach {
                        pairs += 1;
                        assert!(
                            held[owner[i]].contains(&j),
                            "{periodic:?}, {ranks} ranks: the owner of {i} misses its partner {j}"
                        );
                    }
                }
            }
            assert!(pairs > 1000);
        }
    }
}

/// Immobile ghosts are sent once and kept: after the first step a rank sends, per ghost,
/// less than a whole particle (the boundary ghosts' densities only), and the run stays
/// bitwise (the other tests).
#[test]
fn boundary_ghosts_are_sent_once_then_kept() {
    use meniscus::comm::Comm as _;
    let results = Local::run(2, |comm| {
        let global = initial(common::SMALL_3D, DVec3::ZERO);
        let bricks = Bricks::even(&global.config.domain, global.config.dim, 2);
        let mut rank = Rank::new(comm, bricks, 3.0 * global.config.h).unwrap();
        let local = rank.split(&global);
        let mut store = local.storage(global.len()).unwrap();
        let mut sim = local.instantiate(&mut store).unwrap();
        let mut per_step = Vec::new();
        for _ in 0..4 {
            let before = rank.comm().bytes_sent();
            rank.step(&mut sim, &Serial).unwrap();
            per_step.push((rank.comm().bytes_sent() - before, rank.ghost_count()));
        }
        let fixed = sim
            .kind_indices()
            .iter()
            .filter(|&&k| !sim.kinds().mobile(k))
            .count();
        (per_step, fixed)
    });
    for (per_step, fixed) in results {
        assert!(fixed > 0, "the scenario has boundary particles");
        let (first, ghosts) = per_step[0];
        // The first step sends every ghost whole (101 bytes) and its density (8).
        assert!(
            first as usize >= 109 * ghosts,
            "{first} bytes for {ghosts} ghosts"
        );
        for &(bytes, ghosts) in &per_step[1..] {
            assert!(
                (bytes as usize) < 109 * ghosts * 9 / 10,
                "{bytes} bytes for {ghosts} ghosts after the first step: the boundary ghosts were sent again"
            );
        }
    }
}
