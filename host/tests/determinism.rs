//! The rayon executor is bitwise identical to the serial core: a golden
//! hash over `f64::to_bits` of positions and velocities after a fixed short 3D run, for the
//! serial executor and pools of 1, 2 and 8 threads.

mod common;

use meniscus::exec::{AnyExecutor, Rayon};
use meniscus::Scenario;
use meniscus_core::exec::{Executor, Serial};

/// Computed once with `Serial` and pinned: a change means the core's arithmetic or its order
/// changed. If that was intended (a core change), put the value the failure prints here; the
/// executors must still agree with each other.
// Changed with the domain decomposition: each cell's particles are sorted by id (was: by their previous order).
const GOLDEN: u64 = 0xf278_175d_9d14_8b87;

fn run_with<E: Executor>(ex: &E) -> (u64, usize) {
    let exp = Scenario::from_toml(common::SMALL_3D)
        .unwrap()
        .validate()
        .unwrap();
    let state = exp.initial_state().unwrap();
    let mut store = state.storage(0).unwrap();
    let mut sim = state.instantiate(&mut store).unwrap();
    for _ in 0..30 {
        sim.step_with(ex).unwrap();
    }
    let bits = sim
        .positions()
        .iter()
        .chain(sim.velocities())
        .flat_map(|v| [v.x, v.y, v.z]);
    (common::fnv_bits(bits), sim.len())
}

#[test]
fn every_executor_matches_the_golden_hash() {
    let (serial, n) = run_with(&Serial);
    assert!(n > 300, "{n} particles");
    let mut hashes = vec![("serial".to_string(), serial)];
    for threads in [1, 2, 8] {
        // Small chunks so a few hundred particles are really cut into many pieces.
        let ex = Rayon::new(threads).unwrap().with_min_chunk(16);
        hashes.push((format!("rayon, {threads} threads"), run_with(&ex).0));
    }
    hashes.push((
        "AnyExecutor, 2 threads".to_string(),
        run_with(&AnyExecutor::with_threads(2).unwrap()).0,
    ));
    for (name, h) in &hashes {
        assert_eq!(
            *h, serial,
            "{name} differs from serial: {h:#018x} vs {serial:#018x}"
        );
    }
    assert_eq!(serial, GOLDEN, "golden hash changed: {serial:#018x}");
}
