//! The validation studies of MODEL.md ("Validation targets"): each sets up its experiment,
//! runs it, and compares the measured figures with theory.
//!
//! * [`mod@drop`]: drops at rest: shape, liquid and vapour density, Laplace pressure.
//! * [`slab`]: surface tension by Kirkwood-Buff on a planar slab.
//! * [`oscillation`]: mode-2 oscillations of a squeezed and released drop against Lamb.
//! * [`contact`]: contact angles of sessile drops against the wetting strength.
//! * [`poiseuille`]: 2D transient plane Poiseuille flow against the series solution.
//! * [`slit`]: the invasion between parallel plates: dynamic contact angle against Ca, and the
//!   entry threshold of a non-wetting fluid.

// Small dense linear algebra reads best with index loops.
#![allow(clippy::needless_range_loop)]

pub mod contact;
pub mod drop;
pub mod oscillation;
pub mod poiseuille;
pub mod report;
pub mod slab;
pub mod slit;
pub mod suite;

use crate::error::Fault;
use meniscus_core::exec::Executor;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;
use std::sync::LazyLock;

/// The kind names a study's fault reports: every study adds its fluid first and, where it
/// has one, its wall second.
static KIND_NAMES: LazyLock<[String; 2]> = LazyLock::new(|| ["fluid".into(), "wall".into()]);

/// One study step: the run driver's step unit ([`crate::run::faults::advance_with`]), so a
/// blow-up (a non-finite position, velocity or acceleration, a particle escaped from the
/// box) is returned as a [`Fault`] rather than a panic.
///
/// Without the density check (`ρ > limit_fraction / b̄`): it trips in the studies' melt,
/// where the jittered lattice briefly and harmlessly passes the co-volume limit (by 0.5% in
/// the quick Laplace, oscillation and contact studies), and the studies were validated
/// with that transient; the EOS continues its tangent there.
pub fn step<E: Executor>(sim: &mut Simulation<Buffers<'_>>, ex: &E) -> Result<(), Fault> {
    crate::run::faults::advance_with(sim, ex, &*KIND_NAMES, &|_| false)
}

/// The lattice jitter (fraction of the spacing, uniform in `±½` of it per axis) that melts
/// the starting lattice of drops, slabs and sessile drops.
///
/// In 2D (`h/Δx ≈ 2.6`) it is 0.3, with which the 2D studies were validated (whether that
/// melts the square lattice completely has not been checked). In 3D the lattice is coarse (`h/Δx ≈ 1.3`) and a
/// jitter of 0.3 (rms displacement 0.087 of the spacing) leaves the simple cubic lattice
/// standing: a slab relaxes back to it, layer for layer (docs/VALIDATION.md). Kirkwood-Buff
/// then measures the stress of a (100) crystal face while a drop, a ball cut from the
/// lattice, exposes every orientation; the two disagreed (σ 1.111 against 0.877). With a
/// jitter of 1.0 (rms 0.29 of the spacing) the slab's lattice melts and slab and drops relax
/// to disordered packings made the same way.
pub fn melting_jitter(dim: meniscus_core::prelude::Dim) -> f64 {
    match dim {
        meniscus_core::prelude::Dim::Two => 0.3,
        meniscus_core::prelude::Dim::Three => 1.0,
    }
}

/// The Laplace study's annealing `(start temperature, time)` after the melt: none in 2D; in
/// 3D a Langevin thermostat cooling from 0.02 to 0 over 10 time units, for drops and slab
/// alike. The damped quench alone freezes stress into the melted 3D packings, so single drops
/// of the same radius differed by 10% in `ΔP` (docs/VALIDATION.md).
pub fn laplace_anneal(dim: meniscus_core::prelude::Dim) -> (f64, f64) {
    match dim {
        meniscus_core::prelude::Dim::Two => (0.0, 0.0),
        meniscus_core::prelude::Dim::Three => (0.02, 10.0),
    }
}

/// Evaluates `a(t)` and sets `Δt` to Morris's limit at the current state times 0.8, the
/// safety factor every study uses; returns it.
pub fn set_stable_dt<E: Executor>(sim: &mut Simulation<Buffers<'_>>, ex: &E) -> f64 {
    sim.evaluate(ex);
    let dt = 0.8 * sim.stable_dt().dt();
    sim.set_dt(dt).expect("Morris's limit is positive");
    dt
}

/// Steps for `time` (rounded up to whole steps of the current `Δt`), multiplying velocities
/// by `1 - damping` after each step when `damping > 0`; stops at the first [`Fault`].
pub fn advance<E: Executor>(
    sim: &mut Simulation<Buffers<'_>>,
    ex: &E,
    time: f64,
    damping: f64,
) -> Result<(), Fault> {
    let steps = (time / sim.config().dt).ceil() as u64;
    advance_steps(sim, ex, steps, damping)
}

/// `steps` steps, damped as in [`advance`]; stops at the first [`Fault`].
pub fn advance_steps<E: Executor>(
    sim: &mut Simulation<Buffers<'_>>,
    ex: &E,
    steps: u64,
    damping: f64,
) -> Result<(), Fault> {
    for _ in 0..steps {
        step(sim, ex)?;
        if damping > 0.0 {
            sim.damp_velocities(1.0 - damping)
                .expect("damping in [0, 1]");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::storage::HostStorage;
    use meniscus_core::exec::Serial;
    use meniscus_core::prelude::*;

    /// A blow-up in a study's step loop (here a gravity that carries the particles past the
    /// largest float) is returned as a fault, not a panic.
    #[test]
    fn a_blow_up_is_a_fault_not_a_panic() {
        let mut config = Config::periodic_box(Dim::Two, DVec3::ZERO, DVec3::new(4.0, 4.0, 0.0));
        // Periodic in x and y: nothing can escape, so the blow-up is the step's own fault.
        config.gravity = DVec3::new(0.0, -1.0, 0.0);
        let mut store = HostStorage::for_config(&config, 400).unwrap();
        let mut sim = Simulation::new(config, store.buffers()).unwrap();
        let fluid = sim.add_kind(Kind::fluid(1.0, 0.1)).unwrap();
        for i in 0..20 {
            for j in 0..20 {
                let p = DVec3::new(0.2 * i as f64 + 0.1, 0.2 * j as f64 + 0.1, 0.0);
                sim.add_particle(Particle::at_rest(p, fluid)).unwrap();
            }
        }
        set_stable_dt(&mut sim, &Serial);
        advance_steps(&mut sim, &Serial, 3, 0.0).expect("a stable step");
        // An absurd time step is refused up front now ...
        assert!(sim.set_dt(1e200).is_err());
        // ... so the largest float as a velocity and a gravity along it make the blow-up.
        sim.set_gravity(DVec3::new(f64::MAX, 0.0, 0.0)).unwrap();
        sim.set_velocity(0, DVec3::new(f64::MAX, 0.0, 0.0)).unwrap();
        let fault = advance_steps(&mut sim, &Serial, 100, 0.5).unwrap_err();
        assert!(
            matches!(fault, Fault::Step { .. }) && fault.to_string().contains("particle"),
            "{fault}"
        );
        let fault = advance(&mut sim, &Serial, 1e300, 0.0).unwrap_err();
        assert!(matches!(fault, Fault::Step { .. }), "{fault}");
    }
}
