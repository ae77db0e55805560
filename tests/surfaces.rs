//! A fracture's reflecting surfaces in the step (`Simulation::set_surfaces`,
//! `meniscus_core::surfaces`):
//!
//! * a flat pair of height fields steps bit for bit as two reflecting planes;
//! * over a rough pair no mobile particle is outside the aperture after any step, with
//!   every executor giving the same bits and the same bounce counts;
//! * bad grids, heights and too little storage are refused by name.

mod common;

use common::{state_hash, SplitMix};
use meniscus::run::storage::HostStorage;
use meniscus_core::exec::Chunked;
use meniscus_core::params::FRACTURE;
use meniscus_core::placement::uniform;
use meniscus_core::prelude::*;
use meniscus_core::surfaces::{Bounce, Side, SurfaceGrid};

const L: f64 = 4.0;
const N: usize = 16;

fn grid(bounce: Bounce) -> SurfaceGrid {
    SurfaceGrid {
        nx: N,
        ny: N,
        origin: [0.0, 0.0],
        spacing: [L / N as f64, L / N as f64],
        bounce,
    }
}

/// A periodic box of side `L` in x and y, 3 high, a fluid between `lower` and `upper`
/// with gravity pushing it down and sideways and random velocities, so that particles
/// strike both walls.
fn make<'a>(
    store: &'a mut HostStorage,
    lower: impl Fn(f64, f64) -> f64,
    upper: impl Fn(f64, f64) -> f64,
) -> Simulation<Buffers<'a>> {
    let mut config = Config::periodic_box(Dim::Three, DVec3::ZERO, DVec3::new(L, L, 3.0));
    config.domain.periodic = [true, true, false];
    config.eos = FRACTURE.eos(Default::default());
    config.dt = 0.01;
    config.gravity = DVec3::new(0.05, 0.0, -0.2);
    let mut sim = Simulation::new(config, store.buffers()).unwrap();
    let f = sim.add_kind(Kind::fluid(1.0, 1.0)).unwrap();
    sim.set_interaction(f, f, 0.01).unwrap();
    let mut rng = SplitMix::new(7);
    let mut added = 0;
    while added < 500 {
        let p = DVec3::new(
            uniform(&mut rng) * L,
            uniform(&mut rng) * L,
            3.0 * uniform(&mut rng),
        );
        if p.z <= lower(p.x, p.y) + 0.05 || p.z >= upper(p.x, p.y) - 0.05 {
            continue;
        }
        let v = DVec3::new(
            uniform(&mut rng) - 0.5,
            uniform(&mut rng) - 0.5,
            2.0 * (uniform(&mut rng) - 0.5),
        );
        sim.add_particle(Particle {
            pos: p,
            vel: v,
            kind: f,
        })
        .unwrap();
        added += 1;
    }
    sim
}

fn heights(f: impl Fn(f64, f64) -> f64) -> Vec<f64> {
    let d = L / N as f64;
    (0..N * N)
        .map(|k| f((k % N) as f64 * d, (k / N) as f64 * d))
        .collect()
}

#[test]
fn a_flat_height_field_steps_bit_for_bit_as_two_planes() {
    let (lo, hi) = (0.5, 2.5);
    let mut s1 = HostStorage::new(600, 1 << 12);
    let mut planes = make(&mut s1, |_, _| lo, |_, _| hi);
    planes
        .walls_mut()
        .add_plane(Plane::new(DVec3::new(0.0, 0.0, lo), DVec3::Z))
        .unwrap();
    planes
        .walls_mut()
        .add_plane(Plane::new(DVec3::new(0.0, 0.0, hi), DVec3::NEG_Z))
        .unwrap();
    let mut s2 = HostStorage::new(600, 1 << 12).with_surfaces(N * N);
    let mut field = make(&mut s2, |_, _| lo, |_, _| hi);
    field
        .set_surfaces(
            grid(Bounce::Specular),
            &heights(|_, _| lo),
            &heights(|_, _| hi),
        )
        .unwrap();
    let mut bounced = 0;
    for step in 0..300 {
        planes.step().unwrap();
        field.step().unwrap();
        bounced += field.surface_bounces();
        assert_eq!(state_hash(&planes), state_hash(&field), "step {step}");
    }
    assert!(bounced > 50, "the walls were struck {bounced} times");
}

#[test]
fn no_particle_leaves_a_rough_aperture_and_executors_agree() {
    let tau = 2.0 * std::f64::consts::PI;
    let lower = move |x: f64, y: f64| 0.8 + 0.3 * (tau * x / L).sin() * (tau * y / L).cos();
    let upper =
        move |x: f64, y: f64| 2.2 + 0.25 * (tau * 2.0 * x / L).cos() - 0.1 * (tau * y / L).sin();
    for bounce in [Bounce::Specular, Bounce::NoSlip] {
        let mut s1 = HostStorage::new(600, 1 << 12).with_surfaces(N * N);
        let mut s2 = HostStorage::new(600, 1 << 12).with_surfaces(N * N);
        let mut a = make(&mut s1, lower, upper);
        let mut b = make(&mut s2, lower, upper);
        for sim in [&mut a, &mut b] {
            sim.set_surfaces(grid(bounce), &heights(lower), &heights(upper))
                .unwrap();
        }
        let chunked = Chunked { size: 7 };
        let mut total = 0;
        for step in 0..300 {
            a.step().unwrap();
            b.step_with(&chunked).unwrap();
            assert_eq!(state_hash(&a), state_hash(&b), "{bounce:?} step {step}");
            assert_eq!(a.surface_bounces(), b.surface_bounces());
            total += a.surface_bounces();
            let s = a.surfaces().unwrap();
            for p in a.positions() {
                assert!(
                    !s.outside(*p),
                    "{bounce:?} step {step}: {p:?} outside the aperture"
                );
                assert!(s.distance(Side::Lower, *p) >= 0.0 && s.distance(Side::Upper, *p) >= 0.0);
            }
        }
        assert!(
            total > 50,
            "{bounce:?}: the walls were struck {total} times"
        );
    }
}

#[test]
fn bad_surfaces_are_refused_by_name() {
    let mut none = HostStorage::new(600, 1 << 12);
    let mut sim = make(&mut none, |_, _| 0.5, |_, _| 2.5);
    let flat = heights(|_, _| 1.0);
    let e = sim
        .set_surfaces(grid(Bounce::Specular), &flat, &flat)
        .unwrap_err();
    assert!(e.to_string().contains("with_surfaces"), "{e}");
    assert!(sim.surfaces().is_none());

    let mut store = HostStorage::new(600, 1 << 12).with_surfaces(N * N);
    let mut sim = make(&mut store, |_, _| 0.5, |_, _| 2.5);
    let mut g = grid(Bounce::Specular);
    g.nx = 2;
    assert!(sim.set_surfaces(g, &flat[..2 * N], &flat[..2 * N]).is_err());
    let crossing = heights(|x, _| x);
    let e = sim
        .set_surfaces(grid(Bounce::Specular), &crossing, &flat)
        .unwrap_err();
    assert!(e.to_string().contains("lower surface"), "{e}");
    let mut nan = flat.clone();
    nan[3] = f64::NAN;
    assert!(sim
        .set_surfaces(grid(Bounce::Specular), &nan, &flat)
        .is_err());
    assert!(sim
        .set_surfaces(grid(Bounce::Specular), &flat[1..], &flat)
        .is_err());
    assert!(sim.surfaces().is_none());
}

/// A liquid over a layer of boundary particles 0.6 thick with nothing below it: the back of
/// the layer sees half a support, so its summed density is low and, by the van der Waals
/// EOS, its pressure negative.
fn layer<'a>(store: &'a mut HostStorage) -> Simulation<Buffers<'a>> {
    let mut config = Config::periodic_box(Dim::Three, DVec3::ZERO, DVec3::new(3.0, 3.0, 3.0));
    config.domain.periodic = [true, true, false];
    config.eos = FRACTURE.eos(Default::default());
    config.dt = 0.005;
    config.gravity = DVec3::new(0.0, 0.0, -0.01);
    let mut sim = Simulation::new(config, store.buffers()).unwrap();
    let f = sim.add_kind(Kind::fluid(1.0, 1.0)).unwrap();
    let w = sim.add_kind(Kind::boundary(1.0, 1.0)).unwrap();
    sim.set_interaction(f, f, 0.01).unwrap();
    sim.set_interaction(f, w, 0.02).unwrap();
    for (p, _, _) in common::liquid(Dim::Three, 3.0, 3, 0.0, f64::NEG_INFINITY) {
        let kind = if p.z < 0.6 { w } else { f };
        if p.z < 1.6 {
            sim.add_particle(Particle::at_rest(p, kind)).unwrap();
        }
    }
    sim
}

#[test]
fn a_boundary_pressure_floor_keeps_the_wall_from_pulling() {
    let mut s1 = HostStorage::new(1200, 1 << 12);
    let mut plain = layer(&mut s1);
    plain.evaluate(&Serial);
    let wall = |s: &Simulation<Buffers<'_>>| -> Vec<f64> {
        s.pressures()
            .iter()
            .zip(s.kind_indices())
            .filter(|(_, &k)| k == 1)
            .map(|(p, _)| *p)
            .collect()
    };
    let negative = wall(&plain).iter().filter(|p| **p < 0.0).count();
    assert!(
        negative > 10,
        "only {negative} boundary particles in tension"
    );

    let mut s2 = HostStorage::new(1200, 1 << 12);
    let mut floored = layer(&mut s2);
    floored.evaluate(&Serial);
    floored.set_boundary_pressure_floor(Some(0.0)).unwrap();
    assert!(
        floored.accelerations_for_next_step().is_none(),
        "a(t) is stale"
    );
    floored.evaluate(&Serial);
    assert_eq!(floored.boundary_pressure_floor(), Some(0.0));
    assert!(wall(&floored).iter().all(|p| *p >= 0.0));
    // The fluid's pressures are the plain ones; the wall pulls less on the fluid near it.
    let fluid = |s: &Simulation<Buffers<'_>>| -> Vec<(f64, f64)> {
        s.pressures()
            .iter()
            .zip(s.accelerations())
            .zip(s.kind_indices())
            .zip(s.positions())
            .filter(|((_, &k), p)| k == 0 && p.z < 1.0)
            .map(|(((pr, a), _), _)| (*pr, a.z))
            .collect()
    };
    let (a, b) = (fluid(&plain), fluid(&floored));
    assert!(a.iter().zip(&b).all(|(x, y)| x.0 == y.0));
    let mean = |v: &[(f64, f64)]| v.iter().map(|x| x.1).sum::<f64>() / v.len() as f64;
    assert!(mean(&b) > mean(&a), "{} against {}", mean(&b), mean(&a));
    // Cleared again: the plain summation's bits.
    floored.set_boundary_pressure_floor(None).unwrap();
    floored.evaluate(&Serial);
    assert_eq!(floored.accelerations(), plain.accelerations());
    assert!(floored.set_boundary_pressure_floor(Some(f64::NAN)).is_err());
}
