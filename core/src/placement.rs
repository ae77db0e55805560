//! Initial particle positions: regular lattices and seeded random fills of simple shapes.
//! Points are handed to a callback (nothing is allocated); randomness comes from a caller's
//! `rand_core::RngCore`, so every fill is reproducible from its seed.

use crate::domain::Dim;
use glam::DVec3;
use rand_core::RngCore;

/// A region of space: a box or a ball. Fills place particles in one
/// ([`lattice`], [`random`]), and the diagnostics average over one
/// ([`crate::Simulation::mechanical_pressure`], [`crate::Simulation::pressure_tensor`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// Axis-aligned box `[lo, hi)`.
    Box {
        /// Lower corner.
        lo: DVec3,
        /// Upper corner.
        hi: DVec3,
    },
    /// Disc (2D) or sphere (3D).
    Ball {
        /// Centre.
        center: DVec3,
        /// Radius.
        radius: f64,
    },
}

impl Shape {
    /// Whether `p` is inside.
    pub fn contains(&self, p: DVec3, dim: Dim) -> bool {
        match *self {
            Shape::Box { lo, hi } => (0..dim.count()).all(|a| p[a] >= lo[a] && p[a] < hi[a]),
            Shape::Ball { center, radius } => {
                let mut d = p - center;
                if dim == Dim::Two {
                    d.z = 0.0;
                }
                d.dot(d) <= radius * radius
            }
        }
    }

    /// Area (2D) or volume (3D).
    pub fn measure(&self, dim: Dim) -> f64 {
        use core::f64::consts::PI;
        match (*self, dim) {
            (Shape::Ball { radius, .. }, Dim::Two) => PI * radius * radius,
            (Shape::Ball { radius, .. }, Dim::Three) => 4.0 / 3.0 * PI * radius * radius * radius,
            (Shape::Box { lo, hi }, Dim::Two) => (hi.x - lo.x) * (hi.y - lo.y),
            (Shape::Box { lo, hi }, Dim::Three) => (hi.x - lo.x) * (hi.y - lo.y) * (hi.z - lo.z),
        }
    }

    /// The bounding box.
    pub fn bounds(&self) -> (DVec3, DVec3) {
        match *self {
            Shape::Box { lo, hi } => (lo, hi),
            Shape::Ball { center, radius } => {
                (center - DVec3::splat(radius), center + DVec3::splat(radius))
            }
        }
    }
}

/// Calls `f` with every point of the square (2D) or cubic (3D) lattice of spacing `dx` inside
/// `shape`; lattice points sit at `lo + (k + ½) dx` of the bounding box. `f` returns `false`
/// to stop. Returns the number of points visited.
pub fn lattice<F: FnMut(DVec3) -> bool>(shape: &Shape, dim: Dim, dx: f64, mut f: F) -> usize {
    if !(dx.is_finite() && dx > 0.0) {
        return 0;
    }
    let (lo, hi) = shape.bounds();
    let count = |a: usize| -> usize {
        let n = libm::floor((hi[a] - lo[a]) / dx + 1e-9);
        if n > 0.0 {
            n as usize
        } else {
            0
        }
    };
    let (nx, ny) = (count(0), count(1));
    let nz = if dim == Dim::Three { count(2) } else { 1 };
    let mut visited = 0;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let z = if dim == Dim::Three {
                    lo.z + (k as f64 + 0.5) * dx
                } else {
                    0.0
                };
                let p = DVec3::new(
                    lo.x + (i as f64 + 0.5) * dx,
                    lo.y + (j as f64 + 0.5) * dx,
                    z,
                );
                if shape.contains(p, dim) {
                    visited += 1;
                    if !f(p) {
                        return visited;
                    }
                }
            }
        }
    }
    visited
}

/// A uniform number in `[0, 1)` from 53 random bits.
pub fn uniform<R: RngCore>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Calls `f` with `count` points drawn uniformly inside `shape` (rejection sampling in the
/// bounding box). Returns how many were drawn.
pub fn random<R: RngCore, F: FnMut(DVec3)>(
    shape: &Shape,
    dim: Dim,
    count: usize,
    rng: &mut R,
    mut f: F,
) -> usize {
    let (lo, hi) = shape.bounds();
    let mut made = 0;
    // A ball fills π/4 of its square and π/6 of its cube: 1000 tries per point is plenty.
    let mut tries = 0usize;
    while made < count && tries < count.saturating_mul(1000).max(1000) {
        tries += 1;
        let mut p = lo + DVec3::new(uniform(rng), uniform(rng), uniform(rng)) * (hi - lo);
        if dim == Dim::Two {
            p.z = 0.0;
        }
        if shape.contains(p, dim) {
            f(p);
            made += 1;
        }
    }
    made
}
