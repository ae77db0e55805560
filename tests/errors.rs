//! Typed errors: capacity overflow hands the item back, non-finite input and invalid
//! parameters are rejected with the field named, and nothing panics.

use meniscus::run::storage::HostStorage;
use meniscus_core::error::AddErrorKind;
use meniscus_core::prelude::*;

fn box2() -> Config {
    Config::periodic_box(Dim::Two, DVec3::ZERO, DVec3::new(3.0, 3.0, 0.0))
}

#[test]
fn particle_capacity_overflow_hands_the_particle_back() {
    let mut store = FixedStorage::<4, 64>::new();
    let mut sim = Simulation::new(box2(), store.buffers()).unwrap();
    let k = sim.add_kind(Kind::fluid(1.0, 1.0)).unwrap();
    for i in 0..4 {
        sim.add_particle(Particle::at_rest(
            DVec3::new(0.5 + 0.5 * i as f64, 1.0, 0.0),
            k,
        ))
        .unwrap();
    }
    let extra = Particle::at_rest(DVec3::new(2.5, 2.5, 0.0), k);
    let err = sim.add_particle(extra).unwrap_err();
    assert_eq!(err.kind, AddErrorKind::Full);
    assert_eq!(err.particle, extra);
    assert!(err.to_string().contains("capacity"));
    assert_eq!(sim.len(), 4);
    sim.step().unwrap();
}

#[test]
fn kind_capacity_overflow_hands_the_kind_back() {
    let mut store = FixedStorage::<4, 64>::new();
    let mut sim = Simulation::new(box2(), store.buffers()).unwrap();
    for _ in 0..MAX_KINDS {
        sim.add_kind(Kind::fluid(1.0, 1.0)).unwrap();
    }
    let ninth = Kind::boundary(2.0, 0.5);
    assert_eq!(sim.add_kind(ninth), Err(KindError::Full(ninth)));
    assert_eq!(
        sim.set_interaction(KindId(0), KindId(9), 0.1),
        Err(KindError::Unknown(9))
    );
}

#[test]
fn too_few_cells_is_a_config_error() {
    let mut store = FixedStorage::<4, 5>::new();
    let err = Simulation::new(box2(), store.buffers()).unwrap_err();
    assert_eq!(
        err,
        ConfigError::TooManyCells {
            needed: 9,
            capacity: 4
        }
    );
    assert!(err.to_string().contains("cell capacity"));
}

#[test]
fn non_finite_and_out_of_plane_particles_are_rejected() {
    let mut store = FixedStorage::<8, 64>::new();
    let mut sim = Simulation::new(box2(), store.buffers()).unwrap();
    let k = sim.add_kind(Kind::fluid(1.0, 1.0)).unwrap();
    let nan = Particle::at_rest(DVec3::new(f64::NAN, 1.0, 0.0), k);
    assert_eq!(
        sim.add_particle(nan).unwrap_err().kind,
        AddErrorKind::NonFinite
    );
    let fast = Particle {
        vel: DVec3::new(f64::INFINITY, 0.0, 0.0),
        ..Particle::at_rest(DVec3::ONE.with_z(0.0), k)
    };
    assert_eq!(
        sim.add_particle(fast).unwrap_err().kind,
        AddErrorKind::NonFinite
    );
    let lifted = Particle::at_rest(DVec3::new(1.0, 1.0, 0.5), k);
    assert_eq!(
        sim.add_particle(lifted).unwrap_err().kind,
        AddErrorKind::OutOfPlane
    );
    let stranger = Particle::at_rest(DVec3::new(1.0, 1.0, 0.0), KindId(5));
    assert_eq!(
        sim.add_particle(stranger).unwrap_err().kind,
        AddErrorKind::UnknownKind
    );
    assert!(sim.is_empty());
    assert!(sim.set_velocity(0, DVec3::ZERO).is_err());
}

#[test]
fn invalid_settings_name_their_field() {
    let cases: Vec<(Config, &str)> = vec![
        (Config { h: -1.0, ..box2() }, "h"),
        (
            Config {
                h: f64::NAN,
                ..box2()
            },
            "h",
        ),
        (Config { dt: 0.0, ..box2() }, "dt"),
        (
            Config {
                gravity: DVec3::new(0.0, f64::INFINITY, 0.0),
                ..box2()
            },
            "gravity.y",
        ),
        (
            Config {
                gravity: DVec3::new(0.0, 0.0, 1.0),
                ..box2()
            },
            "gravity.z",
        ),
    ];
    for (config, field) in cases {
        let mut store = FixedStorage::<4, 64>::new();
        let err = Simulation::new(config, store.buffers()).unwrap_err();
        let named = match err {
            ConfigError::NonFinite { field } => field,
            ConfigError::OutOfRange { field, .. } => field,
            other => panic!("unexpected {other:?}"),
        };
        assert_eq!(named, field, "{err}");
        assert!(err.to_string().contains(field));
    }
    let mut eos_bad = box2();
    eos_bad.eos.kt = -0.1;
    let mut store = FixedStorage::<4, 64>::new();
    let err = Simulation::new(eos_bad, store.buffers()).unwrap_err();
    assert!(err.to_string().contains("kt"), "{err}");

    let short = Config::periodic_box(Dim::Two, DVec3::ZERO, DVec3::new(2.0, 3.0, 0.0));
    let mut store = FixedStorage::<4, 64>::new();
    assert!(matches!(
        Simulation::new(short, store.buffers()),
        Err(ConfigError::PeriodicAxisTooShort { axis: 0, .. })
    ));

    let empty = Config::periodic_box(Dim::Two, DVec3::ZERO, DVec3::new(3.0, -1.0, 0.0));
    let mut store = FixedStorage::<4, 64>::new();
    let err = Simulation::new(empty, store.buffers()).unwrap_err();
    assert!(err.to_string().contains("domain.hi.y"), "{err}");
}

#[test]
fn invalid_kinds_and_walls_are_rejected() {
    let mut table = KindTable::new();
    assert!(matches!(
        table.add(Kind::fluid(0.0, 1.0)),
        Err(KindError::Invalid {
            field: "kind.mass",
            ..
        })
    ));
    assert!(matches!(
        table.add(Kind::fluid(1.0, -1.0)),
        Err(KindError::Invalid {
            field: "kind.viscosity",
            ..
        })
    ));
    let a = table.add(Kind::fluid(1.0, 1.0)).unwrap();
    assert!(table.set_interaction(a, a, f64::NAN).is_err());

    let mut store = FixedStorage::<4, 64>::new();
    let mut sim = Simulation::new(box2(), store.buffers()).unwrap();
    let walls = sim.walls_mut();
    assert!(walls
        .add_plane(Plane::new(DVec3::ZERO, DVec3::ZERO))
        .is_err());
    assert!(walls.set_beta_max(0.5).is_err());
    assert!(sim.set_dt(f64::NAN).is_err());
}

#[test]
fn a_blow_up_is_reported_with_step_and_particle() {
    // Two particles almost on top of each other with the largest accepted time step and
    // the largest finite pairwise force: the step must fail with a typed error, not return
    // NaN. (A huge time step is refused up front: `Config::max_dt`.)
    let mut store = HostStorage::new(16, 64);
    let mut config = box2();
    config.dt = 1e6;
    assert!(matches!(
        config.validate(),
        Err(ConfigError::TimeStepTooLarge { .. })
    ));
    config.dt = config.max_dt();
    let mut sim = Simulation::new(config, store.buffers()).unwrap();
    let k = sim.add_kind(Kind::fluid(1.0, 1.0)).unwrap();
    sim.set_interaction(k, k, f64::MAX).unwrap();
    sim.add_particle(Particle::at_rest(DVec3::new(1.0, 1.0, 0.0), k))
        .unwrap();
    sim.add_particle(Particle::at_rest(DVec3::new(1.0001, 1.0, 0.0), k))
        .unwrap();
    let mut failed = None;
    for _ in 0..10 {
        if let Err(e) = sim.step() {
            failed = Some(e);
            break;
        }
    }
    match failed {
        Some(StepError::NonFinite { step, particle }) => {
            assert!(step >= 1 && particle < 2);
        }
        other => panic!("expected a NonFinite error, got {other:?}"),
    }
}
