//! A fracture's two reflecting surfaces, given as height fields (MODEL.md, "Boundaries";
//! `docs/MODEL.md` of this repository, "Bounce-back at the fracture surfaces").
//!
//! The open aperture is `lower(x, y) < z < upper(x, y)`. Both heights live on one periodic
//! grid of `nx` by `ny` points ([`SurfaceGrid`]: point `(i, j)` at `origin + (i dx, j dy)`,
//! periods `nx dx` and `ny dy`) and are interpolated by the tensor product of Catmull-Rom
//! cubics: the surface passes through the grid values and is continuously differentiable,
//! so it has a normal everywhere. A constant field interpolates to exactly its value with a
//! gradient of exactly zero (the cubic is written in differences from the nearest point),
//! so a flat field reflects bit for bit as a [`crate::walls::Plane`].
//!
//! **Bounce-back** (Tartakovsky & Meakin 2005: "particles are prevented from penetrating the
//! fracture walls by using bounce-back boundary conditions in combination with the
//! interaction with boundary particles"). In the drift \[14\], after `r += Δt v + ½Δt² a`, a
//! mobile particle below the lower surface or above the upper one is put back along the
//! local unit normal `n` (into the aperture) by twice its normal distance `d` (the distance
//! to the tangent plane at its `(x, y)`, exact for a planar surface): `r -= 2 d n`, and its
//! velocity and `a(t)` are reflected with it, so the second half kick of velocity Verlet
//! stays consistent with the mirrored trajectory ([`Bounce::Specular`]: `v -= 2 (v·n) n`,
//! `a -= 2 (a·n) n`; [`Bounce::NoSlip`]: `v -= 2 v`, `a -= 2 (a·n) n`, the whole velocity
//! reversed). Where the mirrored point is still outside the aperture (a surface curved on
//! the scale of the penetration, or an aperture narrower than it) the particle is mirrored
//! vertically at its new `(x, y)`, and put at mid-aperture if that too fails; no mobile
//! particle ends a drift outside the aperture. Each bounce is counted
//! ([`crate::Simulation::surface_bounces`]).
//!
//! The heights are storage lent by the caller ([`crate::storage::Buffers::with_surfaces`]);
//! [`crate::Simulation::set_surfaces`] copies and checks them.

use crate::error::WallError;
use glam::DVec3;

/// How a particle's velocity is reflected at a surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Bounce {
    /// The normal component reversed, the tangential kept (a free-slip mirror).
    #[default]
    Specular,
    /// The whole velocity reversed (no-slip bounce-back, as in lattice Boltzmann).
    NoSlip,
}

/// The grid of a pair of height fields.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceGrid {
    /// Points along `x` (at least 4: the cubic's stencil).
    pub nx: usize,
    /// Points along `y` (at least 4).
    pub ny: usize,
    /// The position `(x, y)` of point `(0, 0)`.
    pub origin: [f64; 2],
    /// The spacing `(dx, dy)`; the periods are `nx dx` and `ny dy`.
    pub spacing: [f64; 2],
    /// How velocities are reflected.
    pub bounce: Bounce,
}

impl SurfaceGrid {
    /// Heights per surface (`nx ny`).
    pub fn points(&self) -> usize {
        self.nx * self.ny
    }

    /// Checks the grid: at least 4 points per axis, finite origin, finite positive spacing.
    pub fn validate(&self) -> Result<(), WallError> {
        if self.nx < 4 || self.ny < 4 || self.nx.checked_mul(self.ny).is_none() {
            return Err(WallError::Invalid {
                field: "surfaces.nx, surfaces.ny",
                allowed: "at least 4 points along each axis",
            });
        }
        if !(self.origin[0].is_finite() && self.origin[1].is_finite()) {
            return Err(WallError::Invalid {
                field: "surfaces.origin",
                allowed: "must be finite",
            });
        }
        let ok = |d: f64| d.is_finite() && d > 0.0;
        if !(ok(self.spacing[0]) && ok(self.spacing[1])) {
            return Err(WallError::Invalid {
                field: "surfaces.spacing",
                allowed: "must be finite and > 0",
            });
        }
        Ok(())
    }
}

/// A height and its gradient.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Height {
    /// The height `z`.
    pub z: f64,
    /// `∂z/∂x`.
    pub dzdx: f64,
    /// `∂z/∂y`.
    pub dzdy: f64,
}

/// Which of the two surfaces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The lower surface (the fluid above it).
    Lower,
    /// The upper surface (the fluid below it).
    Upper,
}

/// The two surfaces over their grid: `heights` holds the lower surface's `nx ny` heights
/// (row-major in `y`: point `(i, j)` at `j nx + i`) and then the upper one's.
#[derive(Clone, Copy, Debug)]
pub struct Surfaces<'a> {
    grid: SurfaceGrid,
    heights: &'a [f64],
}

/// Catmull-Rom cubic through `p0..p3` at `t` in `[0, 1)` between `p1` and `p2`, and its
/// derivative in `t`, written in differences from `p1` (a constant gives `p1` and `0`
/// exactly).
#[inline]
fn cubic(p: [f64; 4], t: f64) -> (f64, f64) {
    let (d0, d2, d3) = (p[0] - p[1], p[2] - p[1], p[3] - p[1]);
    let c1 = 0.5 * (d2 - d0);
    let c2 = d0 + 2.0 * d2 - 0.5 * d3;
    let c3 = -0.5 * d0 - 1.5 * d2 + 0.5 * d3;
    let value = p[1] + t * (c1 + t * (c2 + t * c3));
    let slope = c1 + t * (2.0 * c2 + t * (3.0 * c3));
    (value, slope)
}

/// Where `x` falls on a periodic axis of `n` points from `o` at spacing `d`: the point
/// below (wrapped into `0..n`) and the fraction past it.
#[inline]
fn locate(x: f64, o: f64, d: f64, n: usize) -> (usize, f64) {
    let f = (x - o) / d;
    let f0 = libm::floor(f);
    let t = f - f0;
    let n = n as f64;
    let i = f0 - n * libm::floor(f0 / n);
    // Rounding may leave `i` at `n` for `f0` just below a multiple of `n`.
    let i = if i >= n { 0 } else { i as usize };
    (i, t)
}

impl<'a> Surfaces<'a> {
    /// The surfaces over `heights` (at least `2 nx ny`; the first `2 nx ny` are used).
    pub fn new(grid: SurfaceGrid, heights: &'a [f64]) -> Result<Self, WallError> {
        grid.validate()?;
        let n = grid.points();
        if heights.len() < 2 * n {
            return Err(WallError::Invalid {
                field: "surfaces.heights",
                allowed: "two heights per grid point (the lower surface's, then the upper's)",
            });
        }
        Ok(Surfaces {
            grid,
            heights: &heights[..2 * n],
        })
    }

    /// The grid.
    pub fn grid(&self) -> &SurfaceGrid {
        &self.grid
    }

    /// The grid heights of one side.
    pub fn heights(&self, side: Side) -> &'a [f64] {
        let n = self.grid.points();
        match side {
            Side::Lower => &self.heights[..n],
            Side::Upper => &self.heights[n..],
        }
    }

    /// The interpolated height of `side` at `(x, y)` with its gradient.
    pub fn height(&self, side: Side, x: f64, y: f64) -> Height {
        interpolate(&self.grid, self.heights(side), x, y)
    }

    /// The unit normal of `side` at `(x, y)`, pointing into the aperture.
    pub fn normal(&self, side: Side, x: f64, y: f64) -> DVec3 {
        normal_of(side, self.height(side, x, y))
    }

    /// The signed normal distance of `p` from `side` (to the tangent plane at its `(x, y)`;
    /// positive inside the aperture).
    pub fn distance(&self, side: Side, p: DVec3) -> f64 {
        let h = self.height(side, p.x, p.y);
        normal_of(side, h).dot(DVec3::new(0.0, 0.0, p.z - h.z))
    }

    /// Whether `p` is strictly outside the aperture (below the lower surface or above the
    /// upper one at its `(x, y)`).
    pub fn outside(&self, p: DVec3) -> bool {
        p.z < self.height(Side::Lower, p.x, p.y).z || p.z > self.height(Side::Upper, p.x, p.y).z
    }

    /// Bounce-back of one particle (module docs); whether it bounced.
    #[inline]
    pub fn reflect(&self, x: &mut DVec3, v: &mut DVec3, a: &mut DVec3) -> bool {
        let mut bounced = false;
        for side in [Side::Lower, Side::Upper] {
            let h = self.height(side, x.x, x.y);
            let n = normal_of(side, h);
            let d = n.dot(DVec3::new(0.0, 0.0, x.z - h.z));
            if d < 0.0 {
                *x -= 2.0 * d * n;
                self.reflect_velocity(n, v, a);
                bounced = true;
            }
        }
        if bounced {
            // The fallback where the mirror along the normal did not land inside.
            let lo = self.height(Side::Lower, x.x, x.y).z;
            let hi = self.height(Side::Upper, x.x, x.y).z;
            if x.z < lo || x.z > hi {
                let z = if x.z < lo {
                    2.0 * lo - x.z
                } else {
                    2.0 * hi - x.z
                };
                x.z = if z >= lo && z <= hi {
                    z
                } else {
                    0.5 * (lo + hi)
                };
            }
        }
        bounced
    }

    #[inline]
    fn reflect_velocity(&self, n: DVec3, v: &mut DVec3, a: &mut DVec3) {
        match self.grid.bounce {
            // As `Walls::reflect` for a resting plane, operation for operation.
            Bounce::Specular => *v -= 2.0 * (v.dot(n) - 0.0) * n,
            Bounce::NoSlip => *v -= 2.0 * *v,
        }
        *a -= 2.0 * a.dot(n) * n;
    }
}

/// The height at `(x, y)` of one surface of `grid.nx * grid.ny` heights (row-major in `y`),
/// with its gradient: the Catmull-Rom interpolation of the module docs, periodic over the
/// grid. `heights` must hold at least `grid.nx * grid.ny` values and `grid` be valid
/// ([`SurfaceGrid::validate`]); what [`Surfaces`] reflects with.
pub fn interpolate(grid: &SurfaceGrid, heights: &[f64], x: f64, y: f64) -> Height {
    let (g, h) = (grid, heights);
    let (i, tx) = locate(x, g.origin[0], g.spacing[0], g.nx);
    let (j, ty) = locate(y, g.origin[1], g.spacing[1], g.ny);
    let wrap = |k: usize, off: usize, n: usize| (k + off + n - 1) % n;
    let mut rows = [0.0; 4];
    let mut slopes = [0.0; 4];
    for r in 0..4 {
        let jj = wrap(j, r, g.ny) * g.nx;
        let p = [
            h[jj + wrap(i, 0, g.nx)],
            h[jj + wrap(i, 1, g.nx)],
            h[jj + wrap(i, 2, g.nx)],
            h[jj + wrap(i, 3, g.nx)],
        ];
        (rows[r], slopes[r]) = cubic(p, tx);
    }
    let (z, dy) = cubic(rows, ty);
    let (dx, _) = cubic(slopes, ty);
    Height {
        z,
        dzdx: dx / g.spacing[0],
        dzdy: dy / g.spacing[1],
    }
}

/// The unit normal into the aperture for a height with its gradient.
#[inline]
fn normal_of(side: Side, h: Height) -> DVec3 {
    let (gx, gy) = (h.dzdx, h.dzdy);
    if gx == 0.0 && gy == 0.0 {
        // Exactly the plane's normal.
        return match side {
            Side::Lower => DVec3::Z,
            Side::Upper => DVec3::NEG_Z,
        };
    }
    let len = libm::sqrt(1.0 + gx * gx + gy * gy);
    match side {
        Side::Lower => DVec3::new(-gx / len, -gy / len, 1.0 / len),
        Side::Upper => DVec3::new(gx / len, gy / len, -1.0 / len),
    }
}

/// Checks heights for a pair of surfaces: finite, and the lower never above the upper at a
/// grid point.
pub fn check_heights(lower: &[f64], upper: &[f64]) -> Result<(), WallError> {
    if lower.iter().chain(upper).any(|h| !h.is_finite()) {
        return Err(WallError::Invalid {
            field: "surfaces.heights",
            allowed: "must be finite",
        });
    }
    if lower.iter().zip(upper).any(|(l, u)| l > u) {
        return Err(WallError::Invalid {
            field: "surfaces.heights",
            allowed: "the lower surface must not be above the upper one at any grid point",
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(nx: usize, ny: usize, d: f64) -> SurfaceGrid {
        SurfaceGrid {
            nx,
            ny,
            origin: [0.0, 0.0],
            spacing: [d, d],
            bounce: Bounce::Specular,
        }
    }

    /// Heights `f(x, y)` for the lower surface and `f + gap` for the upper one.
    fn heights(g: &SurfaceGrid, f: impl Fn(f64, f64) -> f64, gap: f64) -> [f64; 2 * 64 * 64] {
        let mut h = [0.0; 2 * 64 * 64];
        let n = g.points();
        for j in 0..g.ny {
            for i in 0..g.nx {
                let (x, y) = (i as f64 * g.spacing[0], j as f64 * g.spacing[1]);
                h[j * g.nx + i] = f(x, y);
                h[n + j * g.nx + i] = f(x, y) + gap;
            }
        }
        h
    }

    #[test]
    fn interpolation_passes_through_the_grid_and_is_exact_for_planes() {
        let g = grid(16, 16, 0.25);
        // A tilted plane, periodic neither way: test away from the wrap.
        let h = heights(&g, |x, y| 0.3 * x - 0.2 * y + 1.0, 2.0);
        let s = Surfaces::new(g, &h).unwrap();
        for (x, y) in [(1.0, 1.0), (1.37, 2.11), (2.6, 1.9)] {
            let l = s.height(Side::Lower, x, y);
            assert!((l.z - (0.3 * x - 0.2 * y + 1.0)).abs() < 1e-12);
            assert!((l.dzdx - 0.3).abs() < 1e-12 && (l.dzdy + 0.2).abs() < 1e-12);
        }
        // A constant: exactly its value and a zero gradient, anywhere (the wrap included).
        let h = heights(&g, |_, _| 1.7, 2.0);
        let s = Surfaces::new(g, &h).unwrap();
        for (x, y) in [(0.0, 0.0), (-3.3, 7.9), (3.99, 0.01), (1e6, -1e6)] {
            let l = s.height(Side::Lower, x, y);
            assert_eq!((l.z, l.dzdx, l.dzdy), (1.7, 0.0, 0.0));
        }
    }

    #[test]
    fn the_surface_is_smooth_and_periodic() {
        let g = grid(32, 32, 0.125);
        let tau = 2.0 * core::f64::consts::PI;
        let f = |x: f64, y: f64| 0.2 * libm::sin(tau * x / 4.0) * libm::cos(tau * y / 4.0);
        let h = heights(&g, f, 1.0);
        let s = Surfaces::new(g, &h).unwrap();
        let a = s.height(Side::Lower, 0.3, 0.7);
        let b = s.height(Side::Lower, 0.3 + 4.0, 0.7 - 8.0);
        assert!((a.z - b.z).abs() < 1e-12);
        // Close to the smooth function and its slope (a cubic between grid points).
        for (x, y) in [(0.3, 0.7), (1.06, 2.93), (3.9, 3.1)] {
            let e = s.height(Side::Lower, x, y);
            let dfx = 0.2 * tau / 4.0 * libm::cos(tau * x / 4.0) * libm::cos(tau * y / 4.0);
            assert!((e.z - f(x, y)).abs() < 2e-4, "{} {}", e.z, f(x, y));
            assert!((e.dzdx - dfx).abs() < 5e-3, "{} {dfx}", e.dzdx);
        }
        // Continuous slope across a grid line (C1): the two sides agree closely.
        let (l, r) = (
            s.height(Side::Lower, 0.5 - 1e-9, 1.3),
            s.height(Side::Lower, 0.5 + 1e-9, 1.3),
        );
        assert!((l.dzdx - r.dzdx).abs() < 1e-6);
    }

    #[test]
    fn a_particle_thrown_at_a_tilted_surface_comes_back_mirrored() {
        let g = grid(16, 16, 0.25);
        let slope = 0.5;
        let h = heights(&g, |x, _| slope * x, 3.0);
        let s = Surfaces::new(g, &h).unwrap();
        let n = DVec3::new(-slope, 0.0, 1.0).normalize();
        // A point 0.05 below the plane (normally), moving into it.
        let on = DVec3::new(2.0, 1.5, slope * 2.0);
        let mut x = on - 0.05 * n;
        let v0 = DVec3::new(0.3, 0.2, -1.0);
        let mut v = v0;
        let mut a = DVec3::new(0.0, 0.0, -2.0);
        let a0 = a;
        assert!(s.reflect(&mut x, &mut v, &mut a));
        assert!((x - (on + 0.05 * n)).length() < 1e-12);
        assert!((v - (v0 - 2.0 * v0.dot(n) * n)).length() < 1e-12);
        assert!((a - (a0 - 2.0 * a0.dot(n) * n)).length() < 1e-12);
        assert!(!s.outside(x) && s.distance(Side::Lower, x) > 0.0);
        // The upper surface, from above.
        let on = DVec3::new(2.0, 1.5, slope * 2.0 + 3.0);
        let mut x = on + 0.05 * n;
        let mut v = -v0;
        assert!(s.reflect(&mut x, &mut v, &mut a));
        assert!((x - (on - 0.05 * n)).length() < 1e-12);
        assert!((v - (-v0 + 2.0 * v0.dot(n) * n)).length() < 1e-12);
        // Inside: untouched.
        let mut y = DVec3::new(1.0, 1.0, 1.0);
        assert!(!s.reflect(&mut y, &mut v, &mut a));
        assert_eq!(y, DVec3::new(1.0, 1.0, 1.0));
    }

    #[test]
    fn a_curved_or_narrow_surface_never_leaves_a_particle_outside() {
        let g = grid(32, 32, 0.125);
        let tau = 2.0 * core::f64::consts::PI;
        let f = |x: f64, y: f64| 0.4 * libm::sin(tau * x / 2.0) * libm::sin(tau * y / 4.0);
        for gap in [0.05, 0.3, 1.0] {
            let h = heights(&g, f, gap);
            let s = Surfaces::new(g, &h).unwrap();
            let mut seed = 12345u64;
            let mut next = || {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (seed >> 11) as f64 / (1u64 << 53) as f64
            };
            for _ in 0..2000 {
                let (px, py) = (4.0 * next(), 4.0 * next());
                let z = f(px, py) + (next() - 0.5) * 2.0 * (gap + 0.4);
                let mut x = DVec3::new(px, py, z);
                let (mut v, mut a) = (DVec3::new(0.1, 0.0, -0.5), DVec3::ZERO);
                s.reflect(&mut x, &mut v, &mut a);
                assert!(!s.outside(x), "gap {gap}: {x:?} outside");
            }
        }
    }

    #[test]
    fn no_slip_reverses_the_whole_velocity() {
        let mut g = grid(8, 8, 0.5);
        g.bounce = Bounce::NoSlip;
        let h = heights(&g, |_, _| 0.0, 2.0);
        let s = Surfaces::new(g, &h).unwrap();
        let (mut x, mut v, mut a) = (
            DVec3::new(1.0, 1.0, -0.1),
            DVec3::new(0.4, -0.3, -1.0),
            DVec3::ZERO,
        );
        assert!(s.reflect(&mut x, &mut v, &mut a));
        assert_eq!(v, DVec3::new(-0.4, 0.3, 1.0));
        assert!((x.z - 0.1).abs() < 1e-15);
    }

    #[test]
    fn bad_grids_and_heights_are_refused() {
        let h = [0.0; 64];
        assert!(Surfaces::new(grid(3, 8, 0.5), &h).is_err());
        assert!(Surfaces::new(grid(8, 8, 0.0), &h).is_err());
        assert!(Surfaces::new(grid(8, 8, 0.5), &h[..127.min(h.len())]).is_err());
        assert!(check_heights(&[0.0, 1.0], &[1.0, 0.5]).is_err());
        assert!(check_heights(&[f64::NAN], &[1.0]).is_err());
        assert!(check_heights(&[0.0, 0.5], &[0.0, 1.0]).is_ok());
    }
}
