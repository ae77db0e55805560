//! Pair lists kept over several steps with a skin (`Simulation::set_pair_list_skin`,
//! MODEL.md "Neighbour search"):
//!
//! * between rebuilds no partner within the support is missed: every density equals a
//!   brute-force sum \[9\] over all pairs to round-off, at every step;
//! * a run with lists follows a run without to round-off (the sums run in another order);
//! * lists keep results bitwise the same across executors and lanes, and a run resumed with
//!   its list's build positions continues bitwise;
//! * a change of the particle set rebuilds the list; a list that outgrows its storage turns
//!   lists off and the run goes on searching; bad settings are refused by name.

mod common;

use common::{liquid, state_hash};
use meniscus::run::storage::HostStorage;
use meniscus_core::error::ConfigError;
use meniscus_core::exec::Chunked;
use meniscus_core::params::FRACTURE;
use meniscus_core::prelude::*;

/// The liquid's layer of boundary particles lies below `y = 0.8` (pairs of two of them are
/// not listed: their density terms are fixed).
const WALL: f64 = 0.8;

/// Storage for `n` particles, with room for lists of skin `skin` (0: none).
fn storage(dim: Dim, n: usize, skin: f64) -> HostStorage {
    let store = HostStorage::new(n + 8, 1 << 14);
    if skin > 0.0 {
        store.with_pair_list(Buffers::pair_list_words_per_particle(dim, 160.0, skin, 1.0))
    } else {
        store
    }
}

/// The liquid in a periodic box, gravity along x, lists of skin `skin` (0: none).
fn make<'a>(
    store: &'a mut HostStorage,
    dim: Dim,
    side: f64,
    particles: &[(DVec3, DVec3, u8)],
    skin: f64,
) -> Simulation<Buffers<'a>> {
    let hi = match dim {
        Dim::Two => DVec3::new(side, side, 0.0),
        Dim::Three => DVec3::splat(side),
    };
    let mut config = Config::periodic_box(dim, DVec3::ZERO, hi);
    config.eos = FRACTURE.eos(Default::default());
    config.dt = 0.01;
    config.gravity = DVec3::new(0.02, 0.0, 0.0);
    let mut sim = Simulation::new(config, store.buffers()).unwrap();
    let a = sim.add_kind(Kind::fluid(1.0, 1.0)).unwrap();
    let b = sim.add_kind(Kind::fluid(1.5, 0.5)).unwrap();
    sim.set_interaction(a, a, 0.01).unwrap();
    sim.set_interaction(a, b, 0.004).unwrap();
    sim.set_interaction(b, b, 0.02).unwrap();
    let wall = sim.add_kind(Kind::boundary(1.2, 1.0)).unwrap();
    sim.set_interaction(a, wall, 0.006).unwrap();
    sim.set_interaction(b, wall, 0.003).unwrap();
    for &(p, v, k) in particles {
        let kind = [a, b, wall][k as usize];
        sim.add_particle(Particle {
            pos: p,
            vel: v,
            kind,
        })
        .unwrap();
    }
    if skin > 0.0 {
        sim.set_pair_list_skin(skin).unwrap();
    }
    sim
}

/// The largest difference of position, velocity and relative density between two runs of
/// the same particles, matched by id.
fn difference(a: &Simulation<Buffers<'_>>, b: &Simulation<Buffers<'_>>) -> f64 {
    let mut in_b = vec![usize::MAX; b.len()];
    for (k, &id) in b.ids().iter().enumerate() {
        in_b[id as usize] = k;
    }
    let domain = a.config().domain;
    let mut worst: f64 = 0.0;
    for (i, &id) in a.ids().iter().enumerate() {
        let k = in_b[id as usize];
        worst = worst.max(
            domain
                .min_image(a.positions()[i], b.positions()[k])
                .length(),
        );
        worst = worst.max((a.velocities()[i] - b.velocities()[k]).length());
        worst = worst.max((a.densities()[i] - b.densities()[k]).abs() / a.densities()[i]);
    }
    worst
}

#[test]
fn no_partner_is_missed_between_rebuilds() {
    for (dim, side) in [(Dim::Two, 4.0), (Dim::Three, 3.4)] {
        let particles = liquid(dim, side, 3, 1.0, WALL);
        let skin = 0.05;
        let mut store = storage(dim, particles.len(), skin);
        let mut sim = make(&mut store, dim, side, &particles, skin);
        let domain = sim.config().domain;
        let kernel = *sim.kernel();
        let mut reused = 0;
        for _ in 0..30 {
            let builds = sim.pair_list_builds();
            sim.step().unwrap();
            reused += (sim.pair_list_builds() == builds) as usize;
            let (pos, kind) = (sim.positions(), sim.kind_indices());
            for i in 0..sim.len() {
                let mut rho = 0.0;
                for j in 0..sim.len() {
                    let r = domain.min_image(pos[i], pos[j]).length();
                    rho += sim.kinds().mass(kind[j]) * kernel.w(r);
                }
                let got = sim.densities()[i];
                assert!(
                    (got - rho).abs() <= 1e-12 * rho,
                    "{dim:?}: particle {i} density {got} against {rho} by brute force"
                );
            }
        }
        // Half the steps at least reused a list (a step moves a particle ~0.005 here).
        assert!(
            reused >= 15,
            "{dim:?}: only {reused} of 30 steps reused their list"
        );
        assert!(sim.pair_list_builds() >= 3, "{dim:?}: lists were rebuilt");
        assert!(!sim.pair_list_overflowed());
    }
}

#[test]
fn a_run_with_lists_follows_one_without_to_round_off() {
    for (dim, side) in [(Dim::Two, 6.4), (Dim::Three, 3.4)] {
        let particles = liquid(dim, side, 9, 0.3, WALL);
        let mut s0 = storage(dim, particles.len(), 0.0);
        let mut s1 = storage(dim, particles.len(), 0.1);
        let mut a = make(&mut s0, dim, side, &particles, 0.0);
        let mut b = make(&mut s1, dim, side, &particles, 0.1);
        a.run(60).unwrap();
        b.run(60).unwrap();
        let d = difference(&a, &b);
        println!(
            "{dim:?}: largest difference after 60 steps {d:e}, {} list builds",
            b.pair_list_builds()
        );
        assert!(d < 1e-9, "{dim:?}: {d:e}");
        assert!(b.pair_list_builds() >= 2 && a.pair_list_builds() == 0);
        assert!(
            state_hash(&a) != state_hash(&b),
            "the sums run in another order"
        );
    }
}

#[test]
fn lists_keep_the_bits_across_executors_and_lanes() {
    let lanes = Lanes::detect();
    for (dim, side) in [(Dim::Two, 6.4), (Dim::Three, 3.4)] {
        let particles = liquid(dim, side, 13, 0.6, WALL);
        let mut hashes = Vec::new();
        for (l, size) in [
            (Lanes::scalar(), usize::MAX),
            (lanes.at_most_avx2(), usize::MAX),
            (lanes, usize::MAX),
            (lanes, 7),
            (lanes.at_most_avx2(), 1),
        ] {
            let mut store = storage(dim, particles.len(), 0.1);
            let mut sim = make(&mut store, dim, side, &particles, 0.1);
            sim.set_lanes(l);
            let ex = Chunked { size };
            for _ in 0..40 {
                sim.step_with(&ex).unwrap();
            }
            assert!(sim.pair_list_builds() >= 3, "{dim:?}: rebuilds happened");
            hashes.push(state_hash(&sim));
        }
        assert!(
            hashes.iter().all(|&h| h == hashes[0]),
            "{dim:?}: {hashes:x?}"
        );
    }
}

/// A new simulation over `store` from `first`'s particles, ids, clock and accelerations and
/// the pair lists `lists`, restored as a checkpoint restores one ([`Simulation::restore`]).
fn restored<'a>(
    store: &'a mut HostStorage,
    dim: Dim,
    side: f64,
    first: &Simulation<Buffers<'_>>,
    lists: SavedPairList<'_>,
) -> Simulation<Buffers<'a>> {
    let mut resumed = make(store, dim, side, &[], 0.0);
    for i in 0..first.len() {
        resumed
            .add_particle(Particle {
                pos: first.positions()[i],
                vel: first.velocities()[i],
                kind: KindId(first.kind_indices()[i]),
            })
            .unwrap();
    }
    resumed
        .restore(&Restore {
            ids: first.ids(),
            next_id: first.next_id(),
            time: first.time(),
            steps: first.steps(),
            accelerations: Some(first.accelerations_for_next_step().unwrap()),
            pair_list: lists,
        })
        .unwrap();
    resumed
}

#[test]
fn a_run_resumed_with_its_list_origin_continues_bitwise() {
    let (dim, side) = (Dim::Three, 3.4);
    let particles = liquid(dim, side, 21, 0.6, WALL);
    let mut s0 = storage(dim, particles.len(), 0.1);
    let mut whole = make(&mut s0, dim, side, &particles, 0.1);
    whole.run(40).unwrap();
    for stop in [7, 16, 23] {
        let mut s1 = storage(dim, particles.len(), 0.1);
        let mut first = make(&mut s1, dim, side, &particles, 0.1);
        first.run(stop).unwrap();
        let origin = first.pair_list_origin().expect("a list in use").to_vec();
        let mut s2 = storage(dim, particles.len(), 0.1);
        let lists = SavedPairList::Skin {
            skin: 0.1,
            origin: Some(&origin),
        };
        let mut resumed = restored(&mut s2, dim, side, &first, lists);
        assert_eq!(resumed.pair_list_origin(), Some(&origin[..]));
        resumed.run(40 - stop).unwrap();
        assert_eq!(
            state_hash(&resumed),
            state_hash(&whole),
            "stopped at step {stop} and resumed"
        );
    }
}

/// Every boundary particle's density against a brute-force sum \[9\].
fn boundary_densities_by_brute_force(sim: &Simulation<Buffers<'_>>, what: &str) {
    densities_by_brute_force(sim, what, |k| k == 2);
}

/// The density of every particle whose kind passes `which` against a brute-force sum \[9\].
fn densities_by_brute_force(sim: &Simulation<Buffers<'_>>, what: &str, which: fn(u8) -> bool) {
    let (domain, kernel) = (sim.config().domain, *sim.kernel());
    let (pos, kind) = (sim.positions(), sim.kind_indices());
    for i in (0..sim.len()).filter(|&i| which(kind[i])) {
        let rho: f64 = (0..sim.len())
            .map(|j| {
                let r = domain.min_image(pos[i], pos[j]).length();
                sim.kinds().mass(kind[j]) * kernel.w(r)
            })
            .sum();
        let got = sim.densities()[i];
        assert!(
            (got - rho).abs() <= 1e-12 * rho,
            "{what}: particle {i} (kind {}): {got} against {rho}",
            kind[i]
        );
    }
}

#[test]
fn changing_the_particles_rebuilds_the_list() {
    let (dim, side) = (Dim::Two, 4.0);
    let particles = liquid(dim, side, 5, 0.0, WALL);
    let mut store = storage(dim, particles.len(), 0.1);
    let mut sim = make(&mut store, dim, side, &particles, 0.1);
    sim.set_gravity(DVec3::ZERO).unwrap();
    sim.run(3).unwrap();
    let builds = sim.pair_list_builds();
    sim.run(3).unwrap();
    assert_eq!(
        sim.pair_list_builds(),
        builds,
        "nothing moved far: no rebuild"
    );
    let kind = KindId(0);
    sim.add_particle(Particle::at_rest(DVec3::new(2.0, 2.01, 0.0), kind))
        .unwrap();
    assert!(sim.pair_list_origin().is_none(), "the list is out of date");
    sim.step().unwrap();
    assert_eq!(sim.pair_list_builds(), builds + 1, "an added particle");
    boundary_densities_by_brute_force(&sim, "a fluid particle added");
    // Fluid particles removed (the fixed boundary densities move with the rest), then a
    // boundary particle (they are recomputed).
    let kinds = sim.kind_indices().to_vec();
    let fluid: Vec<usize> = (0..sim.len()).filter(|&i| kinds[i] != 2).take(3).collect();
    sim.retain(|i, _| !fluid.contains(&i));
    sim.step().unwrap();
    assert_eq!(
        sim.pair_list_builds(),
        builds + 2,
        "removed fluid particles"
    );
    boundary_densities_by_brute_force(&sim, "fluid particles removed");
    let kinds = sim.kind_indices().to_vec();
    let wall = (0..sim.len()).find(|&i| kinds[i] == 2).unwrap();
    sim.retain(|i, _| i != wall);
    sim.step().unwrap();
    assert_eq!(
        sim.pair_list_builds(),
        builds + 3,
        "a removed boundary particle"
    );
    boundary_densities_by_brute_force(&sim, "a boundary particle removed");
    // A heavier boundary kind: the fixed densities of the boundary layer follow.
    sim.kinds_mut()
        .set(KindId(2), Kind::boundary(2.0, 1.0))
        .unwrap();
    sim.step().unwrap();
    assert_eq!(sim.pair_list_builds(), builds + 4, "a changed kind");
    boundary_densities_by_brute_force(&sim, "a heavier boundary kind");
}

#[test]
fn a_list_that_outgrows_its_storage_turns_lists_off() {
    let (dim, side) = (Dim::Two, 4.0);
    let particles = liquid(dim, side, 5, 0.3, WALL);
    let mut s0 = storage(dim, particles.len(), 0.0);
    let mut a = make(&mut s0, dim, side, &particles, 0.0);
    let mut s1 = HostStorage::new(particles.len() + 8, 1 << 14).with_pair_list(3);
    let mut b = make(&mut s1, dim, side, &particles, 0.1);
    a.run(10).unwrap();
    b.run(10).unwrap();
    assert!(b.pair_list_overflowed());
    assert_eq!((b.pair_list_skin(), b.pair_list_builds()), (0.0, 0));
    assert!(b.pair_list_origin().is_none());
    let d = difference(&a, &b);
    assert!(d < 1e-9, "{d:e}");
}

#[test]
fn a_run_resumed_after_an_overflow_keeps_its_lists_off() {
    let (dim, side) = (Dim::Two, 4.0);
    let particles = liquid(dim, side, 9, 0.3, WALL);
    let tight = || HostStorage::new(particles.len() + 8, 1 << 14).with_pair_list(3);
    let mut s0 = tight();
    let mut whole = make(&mut s0, dim, side, &particles, 0.1);
    whole.run(12).unwrap();
    assert!(whole.pair_list_overflowed());
    let mut s1 = tight();
    let mut first = make(&mut s1, dim, side, &particles, 0.1);
    first.run(5).unwrap();
    // Resumed with room enough for lists: the overflow restored keeps them off.
    let mut s2 = storage(dim, particles.len(), 0.1);
    let mut resumed = restored(&mut s2, dim, side, &first, SavedPairList::Overflowed);
    resumed.run(7).unwrap();
    assert!(resumed.pair_list_overflowed());
    assert_eq!(
        (resumed.pair_list_skin(), resumed.pair_list_builds()),
        (0.0, 0)
    );
    assert_eq!(state_hash(&resumed), state_hash(&whole));
}

#[test]
fn a_restored_list_that_overflows_still_finds_every_partner() {
    let (dim, side) = (Dim::Two, 4.0);
    let particles = liquid(dim, side, 13, 0.6, WALL);
    let mut s0 = storage(dim, particles.len(), 0.2);
    let mut whole = make(&mut s0, dim, side, &particles, 0.2);
    whole.run(6).unwrap();
    let origin = whole.pair_list_origin().expect("a list in use").to_vec();
    // The particles have moved since the build: the overflowing rebuild sorts them from
    // the build positions, then again from their own for the search that replaces it.
    let moved = (0..whole.len())
        .map(|i| {
            let d = whole.config().domain;
            d.min_image(whole.positions()[i], origin[i]).length()
        })
        .fold(0.0, f64::max);
    assert!(moved > 0.01, "moved {moved}");
    let mut s1 = HostStorage::new(particles.len() + 8, 1 << 14).with_pair_list(3);
    let lists = SavedPairList::Skin {
        skin: 0.2,
        origin: Some(&origin),
    };
    let mut resumed = restored(&mut s1, dim, side, &whole, lists);
    resumed.step().unwrap();
    assert!(resumed.pair_list_overflowed());
    densities_by_brute_force(&resumed, "after the overflow", |_| true);
    whole.step().unwrap();
    let d = difference(&whole, &resumed);
    assert!(d < 1e-9, "{d:e}");
}

#[test]
fn bad_list_settings_are_refused_by_name() {
    let (dim, side) = (Dim::Two, 4.0);
    let particles = liquid(dim, side, 5, 0.3, WALL);
    let mut s0 = HostStorage::new(particles.len(), 1 << 14);
    let mut sim = make(&mut s0, dim, side, &particles, 0.0);
    assert!(matches!(
        sim.set_pair_list_skin(0.1),
        Err(ConfigError::BufferTooSmall {
            buffer: "pair list origin",
            ..
        })
    ));
    for bad in [-0.1, f64::NAN, f64::INFINITY] {
        let e = sim.set_pair_list_skin(bad).unwrap_err();
        assert!(e.to_string().contains("skin"), "{e}");
    }
    let mut s1 = storage(dim, particles.len(), 0.1);
    let mut sim = make(&mut s1, dim, side, &particles, 0.1);
    let ids = sim.ids().to_vec();
    let saved = Restore {
        ids: &ids,
        next_id: sim.next_id(),
        time: 0.0,
        steps: 0,
        accelerations: None,
        pair_list: SavedPairList::Skin {
            skin: 0.1,
            origin: Some(&[DVec3::ZERO; 3]),
        },
    };
    let e = sim.restore(&saved).unwrap_err();
    assert!(matches!(
        e,
        ConfigError::LengthMismatch {
            what: "pair list origin",
            ..
        }
    ));
    assert!(e.to_string().contains("pair list origin"), "{e}");
    // A skin the periodic axis cannot take is refused before anything is restored.
    let far = Restore {
        time: 5.0,
        pair_list: SavedPairList::Skin {
            skin: 0.7,
            origin: None,
        },
        ..saved
    };
    let e = sim.restore(&far).unwrap_err();
    assert!(matches!(e, ConfigError::PeriodicAxisTooShort { .. }), "{e}");
    assert_eq!((sim.time(), sim.pair_list_skin()), (0.0, 0.1));
    // A periodic side of 4 allows a skin up to 0.6 (five cells of (1 + skin)/2), as the
    // limit says.
    let limit = sim.pair_list_skin_limit();
    assert!((limit - 0.6).abs() < 1e-12, "{limit}");
    let e = sim.set_pair_list_skin(0.7).unwrap_err();
    assert!(matches!(e, ConfigError::PeriodicAxisTooShort { .. }), "{e}");
    let e = sim.set_pair_list_skin(limit * 1.001).unwrap_err();
    assert!(matches!(e, ConfigError::PeriodicAxisTooShort { .. }), "{e}");
    sim.set_pair_list_skin(0.99 * limit).unwrap();
}
