//! # meniscus-core
//!
//! The allocation-free, `no_std` pairwise-force SPH solver of Tartakovsky & Meakin (2005),
//! as written down in the workspace's `MODEL.md` (equation numbers `[n]` below refer to it).
//!
//! * [`kernel`]: the quintic spline [5] and its derivative.
//! * [`eos`]: the van der Waals equation of state [10].
//! * [`pairwise`]: the surface-tension and wetting force [11]-[12].
//! * [`kinds`]: particle kinds (mass, viscosity, mobile or boundary) and the symmetric
//!   interaction matrix `s_ij`.
//! * [`domain`]: the box, its periodic axes, wrapping and minimum images.
//! * [`grid`]: the cell-linked neighbour search in caller-lent buffers.
//! * [`walls`]: reflecting (bounce-back) planes and cylinders, Morris no-slip walls [13].
//! * [`passes`]: one SPH step split into passes over ranges of particles: density [9],
//!   forces [8], and the two halves of velocity Verlet [14]-[15].
//! * [`scatter`]: shared writes for the pair-once passes (`unsafe`).
//! * [`simd`]: the pair arithmetic four pairs at a time with AVX2, bitwise equal to the scalar
//!   code (`unsafe`: intrinsics).
//! * [`exec`]: how a step runs its passes (serially here; on threads in the host crate).
//! * [`sim`]: [`Simulation`], which owns nothing: it borrows its buffers ([`storage`]).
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
#![cfg_attr(not(test), no_std)]
#![deny(missing_docs)]
#![deny(unsafe_code)]
#![warn(clippy::std_instead_of_core, clippy::alloc_instead_of_core)]

pub mod diagnostics;
pub mod domain;
pub mod eos;
pub mod error;
pub mod exec;
pub mod grid;
pub mod kernel;
pub mod kinds;
pub mod pairwise;
pub mod params;
pub mod passes;
pub mod placement;
pub mod scatter;
pub mod sim;
pub mod simd;
pub mod storage;
pub mod timestep;
pub mod walls;

pub use glam::DVec3;
pub use sim::{Config, Particle, Simulation};

/// The names most programs need.
pub mod prelude {
    pub use crate::diagnostics::{MechanicalPressure, PressureTensor, Region, Summary};
    pub use crate::domain::{Dim, Domain};
    pub use crate::eos::VanDerWaals;
    pub use crate::error::{AddError, ConfigError, KindError, StepError, WallError};
    pub use crate::exec::{Executor, Serial};
    pub use crate::kernel::Kernel;
    pub use crate::kinds::{Kind, KindId, KindTable, MAX_KINDS};
    pub use crate::sim::{Config, Particle, Simulation};
    pub use crate::storage::{Buffers, FixedStorage};
    pub use crate::walls::{Cylinder, NoSlipWall, Plane, WallMotion};
    pub use glam::DVec3;
}
