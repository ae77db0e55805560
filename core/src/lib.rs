//! # meniscus-core
//!
//! The allocation-free, `no_std` pairwise-force SPH solver of Tartakovsky & Meakin (2005),
//! as written down in the workspace's `MODEL.md` (equation numbers `[n]` below refer to it).
//!
//! * [`kernel`]: the quintic spline \[5\] and its derivative.
//! * [`eos`]: the van der Waals equation of state \[10\].
//! * [`pairwise`]: the surface-tension and wetting force \[11\]-\[12\].
//! * [`kinds`]: particle kinds (mass, viscosity, mobile or boundary) and the symmetric
//!   interaction matrix `s_ij`.
//! * [`domain`]: the box, its periodic axes, wrapping and minimum images.
//! * [`GridSpec`]: the cell lattice of the neighbour search (size cell buffers with
//!   [`GridSpec::cells`]).
//! * [`walls`]: reflecting (bounce-back) planes and cylinders, Morris no-slip walls \[13\].
//! * [`Lanes`]: scalar or vector pair arithmetic (AVX2, and AVX-512 where the CPU has it),
//!   bitwise equal to the scalar code.
//! * [`exec`]: how a step runs its passes (serially here; on threads in the host crate):
//!   the `unsafe trait` [`Executor`](exec::Executor) and its contract.
//! * [`sim`]: [`Simulation`], which owns nothing: it borrows its buffers ([`storage`]).
//! * [`halo`]: the hooks of a domain-decomposed step (ghosts, particles handed between
//!   ranks); the communication is the caller's.
//! * [`timestep`], [`diagnostics`], [`placement`], [`params`], [`error`].
//!
//! A step never allocates; capacities are fixed when a simulation is made.
//!
//! ```
//! use meniscus_core::prelude::*;
//! let mut store = FixedStorage::<256, 64>::new();
//! let config = Config::periodic_box(Dim::Two, DVec3::ZERO, DVec3::new(3.0, 3.0, 0.0));
//! let mut sim = Simulation::new(config, store.buffers()).unwrap();
//! let water = sim.add_kind(Kind::fluid(1.0, 1.0)).unwrap();
//! sim.add_particle(Particle::at_rest(DVec3::new(1.0, 1.0, 0.0), water)).unwrap();
//! sim.step().unwrap();
//! assert_eq!(sim.len(), 1);
//! ```
//!
//! ## Soundness
//!
//! The step's internals (the passes, the neighbour grid's traversal, the shared writes of the
//! pair passes and the vector code) are private: the pair passes write to other blocks'
//! particles through shared pointers and are sound only when run one color at a time, so
//! safe code outside the crate cannot call them.
//!
//! ```compile_fail
//! // The pair passes are not reachable from outside the crate...
//! use meniscus_core::passes::density_block;
//! ```
//!
//! ```compile_fail
//! // ...nor is the shared-write handle they go through.
//! let mut rho = [0.0f64; 4];
//! let _shared = meniscus_core::scatter::Shared::new(&mut rho[..]);
//! ```
//!
//! What a step's executor must keep is the contract of the `unsafe trait`
//! [`Executor`](exec::Executor).
#![cfg_attr(not(test), no_std)]
#![deny(missing_docs)]
#![deny(unsafe_code)]
#![deny(clippy::undocumented_unsafe_blocks)]
#![warn(clippy::std_instead_of_core, clippy::alloc_instead_of_core)]

pub mod diagnostics;
pub mod domain;
pub mod eos;
pub mod error;
pub mod exec;
mod grid;
pub mod halo;
pub mod kernel;
pub mod kinds;
mod pairlist;
pub mod pairwise;
pub mod params;
mod passes;
pub mod placement;
mod scatter;
pub mod sim;
mod simd;
pub mod storage;
pub mod surfaces;
pub mod timestep;
pub mod walls;

pub use glam::DVec3;
pub use grid::GridSpec;
pub use pairlist::MAX_LISTED_PARTICLES;
pub use sim::{Config, Particle, Restore, SavedPairList, Simulation};
pub use simd::Lanes;

/// The step's internals, for the crate's own criterion bench (`core/benches/step.rs`) only:
/// present with the `bench-internals` feature, hidden from the docs, and not part of the
/// API (no stability, no semver). [`internals::Shared::new`] is `unsafe`: its contract is
/// what keeps the pair passes free of data races.
#[cfg(feature = "bench-internals")]
#[doc(hidden)]
pub mod internals {
    pub use crate::grid::{cell_pass, permute, sort_pass, Blocks, GridView};
    pub use crate::pairlist::PairList;
    pub use crate::passes::{
        density_block, density_init, forces_block, forces_finish, pressure, ForceInputs, MarksOut,
        Physics,
    };
    pub use crate::scatter::Shared;

    /// The block decomposition of the scatter passes for `spec`.
    pub fn blocks(spec: &crate::GridSpec) -> Blocks {
        spec.blocks()
    }

    /// One whole force evaluation (grid, densities, pressures, `a(t)`), even when nothing
    /// changed: what the bench times ([`crate::Simulation::evaluate`] would skip it).
    pub fn force_evaluation<S: crate::storage::Storage, E: crate::exec::Executor>(
        sim: &mut crate::Simulation<S>,
        ex: &E,
    ) {
        sim.refresh(ex);
    }
}

/// The names most programs need.
pub mod prelude {
    pub use crate::diagnostics::{MechanicalPressure, PressureTensor, Summary};
    pub use crate::domain::{Dim, Domain};
    pub use crate::eos::VanDerWaals;
    pub use crate::error::{AddError, ConfigError, KindError, StepError, WallError};
    pub use crate::exec::{Executor, Serial};
    pub use crate::grid::GridSpec;
    pub use crate::kernel::Kernel;
    pub use crate::kinds::{Kind, KindId, KindTable, MAX_KINDS};
    pub use crate::placement::Shape;
    pub use crate::sim::{Config, Particle, Restore, SavedPairList, Simulation};
    pub use crate::simd::Lanes;
    pub use crate::storage::{Buffers, BuffersRef, FixedStorage, Storage};
    pub use crate::walls::{Cylinder, NoSlipWall, Plane, Wall, WallMotion};
    pub use glam::DVec3;
}
