//! Fault detection after every step: the core's own [`StepError`] (a non-finite position,
//! velocity or acceleration), a particle far outside a non-periodic axis of the domain (a
//! leaking wall or an exploding run), and a density past the equation of state's co-volume
//! pole \[10\] by [`CRUSH_MARGIN`] (`ρ > 1.1 / b̄`, well beyond the `limit_fraction / b̄` where the
//! core continues the pressure along its tangent: a
//! crushed fluid, usually a time step too large for the sound speed, MODEL.md \[14\]-\[15\]).
//! Each [`Fault`] names the step, the particle and the likely cause.

use crate::error::Fault;
use meniscus_core::error::StepError;
use meniscus_core::exec::Executor;
use meniscus_core::storage::Buffers;
use meniscus_core::{DVec3, Simulation};

/// How far past the co-volume pole `1/b̄` \[10\] a density is a fault (a crushed fluid).
pub const CRUSH_MARGIN: f64 = 0.1;

/// How far beyond a non-periodic face a particle may stray, in kernel ranges.
pub const OUTSIDE_RANGES: f64 = 2.0;

/// Converts the core's error.
pub fn step_fault(sim: &Simulation<Buffers<'_>>, e: StepError, names: &[String]) -> Fault {
    let message = match e {
        StepError::NonFinite { particle, .. } => {
            let k = sim.kind_indices().get(particle).copied().unwrap_or(0);
            format!("{e} (particle {particle} is of kind {})", name(names, k))
        }
        other => other.to_string(),
    };
    Fault::Step {
        step: sim.steps(),
        message,
    }
}

fn name(names: &[String], k: u8) -> String {
    names
        .get(k as usize)
        .cloned()
        .unwrap_or_else(|| format!("#{k}"))
}

/// Checks positions and densities; the first offending particle is reported.
pub fn check(sim: &Simulation<Buffers<'_>>, names: &[String]) -> Result<(), Fault> {
    check_with(sim, names, &|_| true)
}

/// [`check`], with the density limit checked only at positions where `density` is true (a
/// random fill being relaxed starts with overlapping particles, past the limit until they
/// part; so do particles just put into an inlet pool).
pub fn check_with(
    sim: &Simulation<Buffers<'_>>,
    names: &[String],
    density: &dyn Fn(DVec3) -> bool,
) -> Result<(), Fault> {
    let c = sim.config();
    let d = &c.domain;
    let margin = OUTSIDE_RANGES * 3.0 * c.h;
    let n = c.dim.count();
    // No van der Waals fluid is denser than the co-volume pole `1/b̄`; past
    // `limit_fraction/b̄` the core continues the pressure along its tangent, and a liquid does
    // touch the pole in ordinary runs (the paper-scale wetting invasion: 45.49 against 45.45
    // at a wall; a dense 2D drop at dt = 0.1: 71.5 against 71.4, and it runs stably to the
    // end). A crushed fluid (dt = 0.15 there) goes on past it: the fault is CRUSH_MARGIN
    // beyond the pole.
    let limit = (1.0 + CRUSH_MARGIN) / c.eos.covolume;
    let kinds = sim.kinds();
    for (i, ((p, &rho), &k)) in sim
        .positions()
        .iter()
        .zip(sim.densities())
        .zip(sim.kind_indices())
        .enumerate()
    {
        for a in 0..n {
            if d.periodic[a] {
                continue;
            }
            let beyond = (d.lo[a] - p[a]).max(p[a] - d.hi[a]);
            if beyond > margin {
                return Err(Fault::LeftDomain {
                    step: sim.steps(),
                    particle: i,
                    kind: name(names, k),
                    axis: ["x", "y", "z"][a],
                    position: p[a],
                    distance: beyond,
                    lo: d.lo[a],
                    hi: d.hi[a],
                });
            }
        }
        if kinds.mobile(k) && rho > limit && density(*p) {
            return Err(Fault::Density {
                step: sim.steps(),
                particle: i,
                kind: name(names, k),
                position: *p,
                density: rho,
                limit,
            });
        }
    }
    Ok(())
}

/// One step followed by the checks: the unit a run loop (or a benchmark) repeats.
pub fn advance<E: Executor>(
    sim: &mut Simulation<Buffers<'_>>,
    ex: &E,
    names: &[String],
) -> Result<(), Fault> {
    sim.step_with(ex).map_err(|e| step_fault(sim, e, names))?;
    check(sim, names)
}

/// [`advance`] with [`check_with`]'s choice of the density check.
pub fn advance_with<E: Executor>(
    sim: &mut Simulation<Buffers<'_>>,
    ex: &E,
    names: &[String],
    density: &dyn Fn(DVec3) -> bool,
) -> Result<(), Fault> {
    sim.step_with(ex).map_err(|e| step_fault(sim, e, names))?;
    check_with(sim, names, density)
}
