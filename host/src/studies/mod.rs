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
