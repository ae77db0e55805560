//! The simulation box: its extent, which axes are periodic, wrapping of positions and the
//! periodic image shifts used by the neighbour search (MODEL.md, "Boundaries" and
//! "Neighbour search"). One code path serves 2D and 3D: in 2D every `z` is zero.

use crate::error::{check, ConfigError};
use glam::DVec3;

/// Two or three space dimensions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dim {
    /// The `x`-`y` plane; `z` is zero everywhere.
    Two,
    /// Space.
    Three,
}

impl Dim {
    /// 2 or 3.
    pub fn count(self) -> usize {
        match self {
            Dim::Two => 2,
            Dim::Three => 3,
        }
    }
}

/// An axis-aligned box `[lo, hi)`, each axis periodic or not. Non-periodic axes may be
/// crossed (particles outside still find their neighbours); walls keep fluid inside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    /// Lower corner.
    pub lo: DVec3,
    /// Upper corner.
    pub hi: DVec3,
    /// Periodicity per axis (`z` is ignored in 2D).
    pub periodic: [bool; 3],
}

impl Domain {
    /// Checks that the box is finite and non-empty on the axes in use.
    pub fn validate(&self, dim: Dim) -> Result<(), ConfigError> {
        const LO: [&str; 3] = ["domain.lo.x", "domain.lo.y", "domain.lo.z"];
        const HI: [&str; 3] = ["domain.hi.x", "domain.hi.y", "domain.hi.z"];
        for a in 0..dim.count() {
            check(LO[a], self.lo[a], true, "")?;
            check(
                HI[a],
                self.hi[a],
                self.hi[a] > self.lo[a],
                "hi must exceed lo",
            )?;
        }
        Ok(())
    }

    /// The box's edge lengths.
    pub fn size(&self) -> DVec3 {
        self.hi - self.lo
    }

    /// Brings `p` into the box along periodic axes (others are untouched).
    #[inline]
    pub fn wrap(&self, mut p: DVec3) -> DVec3 {
        for a in 0..3 {
            if self.periodic[a] {
                let l = self.hi[a] - self.lo[a];
                let mut x = p[a];
                if x < self.lo[a] || x >= self.hi[a] {
                    x -= l * libm::floor((x - self.lo[a]) / l);
                    // Guard against x == hi after rounding.
                    if x >= self.hi[a] {
                        x -= l;
                    }
                    if x < self.lo[a] {
                        x = self.lo[a];
                    }
                }
                p[a] = x;
            }
        }
        p
    }

    /// The minimum-image separation `a - b` (used by diagnostics and tests; the step itself
    /// uses the grid's per-cell image shifts).
    pub fn min_image(&self, a: DVec3, b: DVec3) -> DVec3 {
        let mut d = a - b;
        for ax in 0..3 {
            if self.periodic[ax] {
                let l = self.hi[ax] - self.lo[ax];
                d[ax] -= l * libm::round(d[ax] / l);
            }
        }
        d
    }

    /// Area (2D) or volume (3D).
    pub fn measure(&self, dim: Dim) -> f64 {
        let s = self.size();
        match dim {
            Dim::Two => s.x * s.y,
            Dim::Three => s.x * s.y * s.z,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_and_min_image() {
        let d = Domain {
            lo: DVec3::ZERO,
            hi: DVec3::new(3.0, 4.0, 5.0),
            periodic: [true, false, true],
        };
        let p = d.wrap(DVec3::new(-0.5, -0.5, 11.0));
        assert!((p - DVec3::new(2.5, -0.5, 1.0)).length() < 1e-12);
        let m = d.min_image(DVec3::new(0.1, 0.0, 0.0), DVec3::new(2.9, 0.0, 4.9));
        assert!((m - DVec3::new(0.2, 0.0, 0.1)).length() < 1e-12);
        assert!(d.wrap(DVec3::new(3.0, 0.0, 0.0)).x < 3.0);
    }
}
