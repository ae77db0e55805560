//! Conservation laws, symmetry and determinism of the core step (MODEL.md [8], [11]-[15]).
//!
//! * Total momentum is conserved to round-off in a periodic box without gravity or walls:
//!   every pair term of [8] is antisymmetric (Monaghan's pressure term, Morris's viscous
//!   term with `η_i + η_j`, the pairwise force [11] with a symmetric `s_ij`), for kinds of
//!   different mass and viscosity too.
//! * A periodic run is translation invariant (to round-off: the summation order changes).
//! * Cutting the passes into chunks changes no bit, and neither do the vector lanes of the
//!   pair arithmetic (`meniscus_core::Lanes`).

mod common;

use common::{liquid, state_hash};
use meniscus::run::storage::HostStorage;
use meniscus_core::exec::Chunked;
use meniscus_core::params::FRACTURE;
use meniscus_core::prelude::*;
use proptest::prelude::*;

fn make<'a>(
    store: &'a mut HostStorage,
    dim: Dim,
    side: f64,
    particles: &[(DVec3, DVec3, u8)],
    shift: DVec3,
) -> Simulation<Buffers<'a>> {
    let hi = match dim {
        Dim::Two => DVec3::new(side, side, 0.0),
        Dim::Three => DVec3::splat(side),
    };
    let mut config = Config::periodic_box(dim, DVec3::ZERO, hi);
    config.eos = FRACTURE.eos(Default::default());
    config.dt = 0.01;
    let mut sim = Simulation::new(config, store.buffers()).unwrap();
    let a = sim.add_kind(Kind::fluid(1.0, 1.0)).unwrap();
    let b = sim.add_kind(Kind::fluid(1.5, 0.5)).unwrap();
    sim.set_interaction(a, a, 0.01).unwrap();
    sim.set_interaction(a, b, 0.004).unwrap();
    sim.set_interaction(b, b, 0.02).unwrap();
    for &(p, v, k) in particles {
        let kind = if k == 0 { a } else { b };
        sim.add_particle(Particle {
            pos: p + shift,
            vel: v,
            kind,
        })
        .unwrap();
    }
    sim
}

fn momentum(sim: &Simulation<Buffers<'_>>) -> (DVec3, f64) {
    let mut p = DVec3::ZERO;
    let mut scale = 0.0;
    for (v, &k) in sim.velocities().iter().zip(sim.kind_indices()) {
        let m = sim.kinds().mass(k);
        p += m * *v;
        scale += m * v.length();
    }
    (p, scale)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn momentum_is_conserved_to_round_off(seed in any::<u64>(), three in any::<bool>()) {
        let dim = if three { Dim::Three } else { Dim::Two };
        let side = if three { 3.0 } else { 4.0 };
        let particles = liquid(dim, side, seed, 0.2, f64::NEG_INFINITY);
        let mut store = HostStorage::new(particles.len(), 1024);
        let mut sim = make(&mut store, dim, side, &particles, DVec3::ZERO);
        let (p0, scale) = momentum(&sim);
        sim.run(100).unwrap();
        let (p1, _) = momentum(&sim);
        // Forces reach |a| ~ 1 here: 100 steps of round-off on ~10³ pair terms each.
        let drift = (p1 - p0).length();
        prop_assert!(drift <= 1e-11 * scale.max(1.0), "momentum drift {drift:e}, scale {scale}");
    }
}

#[test]
fn periodic_run_is_translation_invariant() {
    for dim in [Dim::Two, Dim::Three] {
        let side = 3.0;
        let particles = liquid(dim, side, 7, 0.2, f64::NEG_INFINITY);
        let shift = match dim {
            Dim::Two => DVec3::new(1.37, -0.61, 0.0),
            Dim::Three => DVec3::new(1.37, -0.61, 2.29),
        };
        let mut s0 = HostStorage::new(particles.len(), 1024);
        let mut s1 = HostStorage::new(particles.len(), 1024);
        let mut a = make(&mut s0, dim, side, &particles, DVec3::ZERO);
        let mut b = make(&mut s1, dim, side, &particles, shift);
        a.run(50).unwrap();
        b.run(50).unwrap();
        let domain = a.config().domain;
        // The two runs sort their particles by different cells: match them by id.
        let mut in_b = vec![usize::MAX; b.len()];
        for (k, &id) in b.ids().iter().enumerate() {
            in_b[id as usize] = k;
        }
        let mut worst: f64 = 0.0;
        for (i, &id) in a.ids().iter().enumerate() {
            let k = in_b[id as usize];
            let d = domain.min_image(b.positions()[k], a.positions()[i] + shift);
            worst = worst.max(d.length());
            worst = worst.max((b.velocities()[k] - a.velocities()[i]).length());
            let dr = (b.densities()[k] - a.densities()[i]).abs() / a.densities()[i];
            worst = worst.max(dr);
        }
        println!("{dim:?}: largest difference after 50 steps {worst:e}");
        assert!(worst < 1e-9, "{dim:?}: {worst:e}");
        assert!(a.summary().max_speed > 0.0);
    }
}

#[test]
fn chunked_passes_are_bitwise_equal_to_serial() {
    // Side 3: one pair block per color; side 6.4: several, which `Chunked` runs last first.
    for (dim, side) in [
        (Dim::Two, 3.0),
        (Dim::Three, 3.0),
        (Dim::Two, 6.4),
        (Dim::Three, 6.4),
    ] {
        let particles = liquid(dim, side, 11, 0.3, f64::NEG_INFINITY);
        let mut hashes = Vec::new();
        for size in [usize::MAX, 1, 7, 64, 1000] {
            let mut store = HostStorage::new(particles.len(), 1 << 14);
            let mut sim = make(&mut store, dim, side, &particles, DVec3::ZERO);
            sim.set_gravity(match dim {
                Dim::Two => DVec3::new(0.01, 0.0, 0.0),
                Dim::Three => DVec3::new(0.01, 0.0, -0.003),
            })
            .unwrap();
            let ex = Chunked { size };
            for _ in 0..20 {
                sim.step_with(&ex).unwrap();
            }
            hashes.push(state_hash(&sim));
        }
        assert!(
            hashes.iter().all(|&h| h == hashes[0]),
            "{dim:?}: {hashes:x?}"
        );
    }
}

#[test]
fn vector_lanes_are_bitwise_equal_to_scalar() {
    use meniscus_core::Lanes;
    let lanes = Lanes::detect();
    // On a CPU without AVX2 (or AVX-512) the variants it lacks are the scalar code again:
    // say which ran, and on a CPU that has the extensions make sure they were used (the
    // test would otherwise compare the scalar code with itself).
    eprintln!(
        "comparing the scalar code with {} and {}",
        lanes.at_most_avx2().name(),
        lanes.name()
    );
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") {
            assert!(
                lanes.is_vector(),
                "the CPU has AVX2 but the lanes are {}",
                lanes.name()
            );
        }
        if std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx512vl") {
            assert_eq!(lanes.name(), "avx2+avx512", "the CPU has AVX-512 F and VL");
        }
    }
    let variants = [Lanes::scalar(), lanes.at_most_avx2(), lanes];
    // Two fluid kinds and a layer of boundary particles, with and without a no-slip wall over
    // it: every branch of the force pass, the kind gathers and the one-kind shortcut. In 3D
    // some particles have more partners than a hit buffer holds, so it is flushed midway.
    for (dim, side, no_slip) in [
        (Dim::Two, 4.0, true),
        (Dim::Three, 3.2, true),
        (Dim::Two, 4.0, false),
        (Dim::Three, 3.2, false),
    ] {
        let particles = liquid(dim, side, 5, 0.3, f64::NEG_INFINITY);
        let up = if dim == Dim::Two { 1 } else { 2 };
        let mut hashes = Vec::new();
        for l in variants {
            let mut store = HostStorage::new(particles.len(), 1 << 14);
            let mut sim = make(&mut store, dim, side, &particles, DVec3::ZERO);
            sim.set_lanes(l);
            let wall = sim.add_kind(Kind::boundary(1.2, 1.0)).unwrap();
            let fluids: Vec<KindId> = (0..2).map(KindId).collect();
            for &f in &fluids {
                sim.set_interaction(f, wall, 0.006).unwrap();
            }
            let mut normal = DVec3::ZERO;
            normal[up] = 1.0;
            if no_slip {
                sim.walls_mut()
                    .add_no_slip(NoSlipWall {
                        point: 0.6 * normal,
                        normal,
                    })
                    .unwrap();
            }
            let below: Vec<usize> = (0..sim.len())
                .filter(|&i| sim.positions()[i][up] < 0.6)
                .collect();
            sim.retain(|i, _| !below.contains(&i));
            for &i in &below {
                sim.add_particle(Particle::at_rest(particles[i].0, wall))
                    .unwrap();
            }
            sim.set_gravity(-0.01 * normal).unwrap();
            for _ in 0..30 {
                sim.step().unwrap();
            }
            hashes.push(state_hash(&sim));
        }
        assert!(
            hashes.iter().all(|&h| h == hashes[0]),
            "{dim:?}, no-slip {no_slip}: scalar, avx2, {}: {hashes:x?}",
            lanes.name()
        );
    }
}

#[test]
fn pair_marks_change_no_bit() {
    use meniscus_core::Lanes;
    // The density pass's hit masks, reused by the force pass (AVX2), with no scratch, a
    // share too small for most particles (some fit, the rest are searched again), the
    // default and plenty: same bits, for every lanes and on chunked executors. 6.4: several
    // pair blocks per color, with runs of cells of many particles.
    let lanes = Lanes::detect();
    for (dim, side) in [(Dim::Two, 6.4), (Dim::Three, 6.4)] {
        let particles = liquid(dim, side, 17, 0.3, f64::NEG_INFINITY);
        let mut hashes = Vec::new();
        for (l, marks, size) in [
            (Lanes::scalar(), 0, usize::MAX),
            (lanes.at_most_avx2(), 0, usize::MAX),
            (lanes.at_most_avx2(), 6, usize::MAX),
            (lanes.at_most_avx2(), 48, usize::MAX),
            (lanes.at_most_avx2(), 400, usize::MAX),
            (lanes.at_most_avx2(), 48, 7),
            (lanes.at_most_avx2(), 6, 1),
            (lanes, 48, usize::MAX),
        ] {
            let mut store = HostStorage::new(particles.len(), 1 << 14).with_pair_marks(marks);
            let mut sim = make(&mut store, dim, side, &particles, DVec3::ZERO);
            sim.set_lanes(l);
            sim.set_gravity(DVec3::new(0.01, -0.004, 0.0)).unwrap();
            let ex = Chunked { size };
            for _ in 0..15 {
                sim.step_with(&ex).unwrap();
            }
            hashes.push(state_hash(&sim));
        }
        assert!(
            hashes.iter().all(|&h| h == hashes[0]),
            "{dim:?}: {hashes:x?}"
        );
    }
}

#[test]
fn removing_particles_keeps_the_order_of_the_rest() {
    let particles = liquid(Dim::Two, 3.0, 3, 0.1, f64::NEG_INFINITY);
    let mut store = HostStorage::new(particles.len(), 1024);
    let mut sim = make(&mut store, Dim::Two, 3.0, &particles, DVec3::ZERO);
    sim.run(3).unwrap();
    let before: Vec<DVec3> = sim.positions().to_vec();
    let removed = sim.retain(|i, _| i % 3 != 0);
    assert_eq!(removed, before.len().div_ceil(3));
    let expected: Vec<DVec3> = before
        .iter()
        .enumerate()
        .filter(|(i, _)| i % 3 != 0)
        .map(|(_, p)| *p)
        .collect();
    assert_eq!(sim.positions(), &expected[..]);
    // The run goes on, and adding fills the freed capacity.
    sim.run(2).unwrap();
    let kind = KindId(0);
    for k in 0..removed {
        let p = DVec3::new(0.05 + 0.1 * k as f64 % 2.9, 1.5, 0.0);
        sim.add_particle(Particle::at_rest(p, kind)).unwrap();
    }
    assert_eq!(sim.len(), before.len());
}

#[test]
fn counts_per_kind_are_conserved_without_sources() {
    let particles = liquid(Dim::Three, 3.0, 5, 0.2, f64::NEG_INFINITY);
    let mut store = HostStorage::new(particles.len(), 1024);
    let mut sim = make(&mut store, Dim::Three, 3.0, &particles, DVec3::ZERO);
    let c0 = sim.summary().count_per_kind;
    sim.run(30).unwrap();
    assert_eq!(sim.summary().count_per_kind, c0);
    assert_eq!(c0.iter().sum::<usize>(), particles.len());
}
