//! The validation studies of MODEL.md ("Validation targets"): each sets up its experiment,
//! runs it, and compares the measured figures with theory.
//!
//! * [`drop`]: drops at rest: shape, liquid and vapour density, Laplace pressure.
//! * [`slab`]: surface tension by Kirkwood-Buff on a planar slab.
//! * [`oscillation`]: mode-2 oscillations of a squeezed and released drop against Lamb.
//! * [`contact`]: contact angles of sessile drops against the wetting strength.
//! * [`poiseuille`]: 2D transient plane Poiseuille flow against the series solution.

// Small dense linear algebra reads best with index loops.
#![allow(clippy::needless_range_loop)]

pub mod contact;
pub mod drop;
pub mod oscillation;
pub mod poiseuille;
pub mod report;
pub mod slab;
pub mod suite;

use meniscus_core::exec::Executor;
use meniscus_core::Simulation;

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

/// Refreshes `a(t)` and sets `Δt` to Morris's limit at the current state times 0.8, the
/// safety factor every study uses; returns it.
pub fn set_stable_dt<E: Executor>(sim: &mut Simulation<'_>, ex: &E) -> f64 {
    sim.refresh(ex);
    let dt = 0.8 * sim.stable_dt().dt();
    sim.set_dt(dt).expect("Morris's limit is positive");
    dt
}

/// Steps for `time` (rounded up to whole steps of the current `Δt`), multiplying velocities
/// by `1 - damping` after each step when `damping > 0`.
pub fn advance<E: Executor>(sim: &mut Simulation<'_>, ex: &E, time: f64, damping: f64) {
    let steps = (time / sim.config().dt).ceil() as u64;
    advance_steps(sim, ex, steps, damping);
}

/// `steps` steps, damped as in [`advance`].
pub fn advance_steps<E: Executor>(sim: &mut Simulation<'_>, ex: &E, steps: u64, damping: f64) {
    for _ in 0..steps {
        sim.step_with(ex).expect("a stable study step");
        if damping > 0.0 {
            sim.damp_velocities(1.0 - damping)
                .expect("damping in [0, 1]");
        }
    }
}
