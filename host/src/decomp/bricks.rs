//! [`Bricks`]: the cut of the box into one brick per rank in the `x`-`y` plane (the fracture
//! plane), never along `z` (across the aperture, a few kernel ranges wide).
//!
//! The bricks are the cells of a tensor grid: `nx + 1` cuts along `x` and `ny + 1` along
//! `y`, the first and last at the box's faces. Rank `ix + nx · iy` owns the particles with
//! `x` in `[x_ix, x_ix+1)` and `y` in `[y_iy, y_iy+1)`. Along a non-periodic axis a particle
//! beyond a face (walls keep fluid inside, but a boundary layer may stand outside) belongs to
//! the brick at that face. The cuts can move ([`Bricks::balance`]); where they are never
//! changes a result, only who computes it ([`crate::decomp`]).

use meniscus_core::domain::{Dim, Domain};
use meniscus_core::DVec3;

/// The bricks of a decomposed run.
#[derive(Clone, Debug, PartialEq)]
pub struct Bricks {
    /// Cuts along `x` and `y`, ascending, from the box's `lo` to its `hi`.
    cuts: [Vec<f64>; 2],
    lo: [f64; 2],
    hi: [f64; 2],
    periodic: [bool; 2],
}

impl Bricks {
    /// `ranks` bricks of equal size, as `nx × ny` with `nx · ny = ranks` chosen for the
    /// shortest cuts (the least halo) in the box's `x`-`y` footprint; in 2D, slabs along `x`
    /// (`ny = 1`) unless the box is taller than wide.
    pub fn even(domain: &Domain, dim: Dim, ranks: usize) -> Self {
        let ranks = ranks.max(1);
        let (lx, ly) = (domain.size().x, domain.size().y);
        let mut best = (ranks, 1, f64::INFINITY);
        for nx in 1..=ranks {
            if !ranks.is_multiple_of(nx) {
                continue;
            }
            let ny = ranks / nx;
            // Total cut length in the plane (a 2D cut's "area" per unit z): interior cuts
            // along x have length ly each, along y lx each; a periodic axis's wrap is a cut
            // too when it has more than one brick.
            let cuts_x = if domain.periodic[0] && nx > 1 {
                nx
            } else {
                nx - 1
            };
            let cuts_y = if domain.periodic[1] && ny > 1 {
                ny
            } else {
                ny - 1
            };
            let mut length = cuts_x as f64 * ly + cuts_y as f64 * lx;
            if dim == Dim::Two && ny > 1 && lx >= ly {
                length += 1e-9; // prefer slabs along x in a wide 2D box at equal length
            }
            if length < best.2 {
                best = (nx, ny, length);
            }
        }
        let (nx, ny) = (best.0, best.1);
        let even = |n: usize, lo: f64, hi: f64| -> Vec<f64> {
            (0..=n)
                .map(|k| {
                    if k == n {
                        hi
                    } else {
                        lo + (hi - lo) * k as f64 / n as f64
                    }
                })
                .collect()
        };
        Bricks {
            cuts: [
                even(nx, domain.lo.x, domain.hi.x),
                even(ny, domain.lo.y, domain.hi.y),
            ],
            lo: [domain.lo.x, domain.lo.y],
            hi: [domain.hi.x, domain.hi.y],
            periodic: [domain.periodic[0], domain.periodic[1]],
        }
    }

    /// Bricks along `x` and `y`.
    pub fn shape(&self) -> [usize; 2] {
        [self.cuts[0].len() - 1, self.cuts[1].len() - 1]
    }

    /// Number of bricks (ranks).
    pub fn len(&self) -> usize {
        let [nx, ny] = self.shape();
        nx * ny
    }

    /// Whether there are none (never: at least one brick).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The cuts along axis `a` (0: `x`, 1: `y`).
    pub fn cuts(&self, a: usize) -> &[f64] {
        &self.cuts[a]
    }

    /// The brick index along axis `a` of coordinate `x` (wrapped into the box on a periodic
    /// axis).
    fn slot(&self, a: usize, mut x: f64) -> usize {
        if self.periodic[a] {
            let len = self.hi[a] - self.lo[a];
            x -= len * ((x - self.lo[a]) / len).floor();
        }
        let c = &self.cuts[a];
        let n = c.len() - 1;
        // The first interior cut above x; a coordinate beyond a face stays in the end brick.
        c[1..n].partition_point(|&cut| cut <= x)
    }

    /// The rank that owns a particle at `p`.
    pub fn owner(&self, p: DVec3) -> usize {
        let [nx, _] = self.shape();
        self.slot(0, p.x) + nx * self.slot(1, p.y)
    }

    /// The distance along axis `a` from `x` to the interval `[lo, hi)` (0 inside), through the
    /// periodic images on a periodic axis.
    fn axis_distance(&self, a: usize, x: f64, lo: f64, hi: f64) -> f64 {
        if (lo..hi).contains(&x) {
            return 0.0;
        }
        let direct = (lo - x).max(x - hi).max(0.0);
        if !self.periodic[a] {
            return direct;
        }
        let len = self.hi[a] - self.lo[a];
        let mut d = direct;
        for shift in [-len, len] {
            let x = x + shift;
            d = d.min((lo - x).max(x - hi).max(0.0));
        }
        d
    }

    /// The `x`-`y` bounds of `rank`'s brick, with the end bricks reaching to infinity beyond
    /// a non-periodic face (they own what stands outside).
    fn bounds(&self, rank: usize) -> [(f64, f64); 2] {
        let [nx, _] = self.shape();
        let (ix, iy) = (rank % nx, rank / nx);
        let mut out = [(0.0, 0.0); 2];
        for (a, i) in [(0, ix), (1, iy)] {
            let c = &self.cuts[a];
            let n = c.len() - 1;
            let lo = if i == 0 && !self.periodic[a] {
                f64::NEG_INFINITY
            } else {
                c[i]
            };
            let hi = if i + 1 == n && !self.periodic[a] {
                f64::INFINITY
            } else {
                c[i + 1]
            };
            out[a] = (lo, hi);
        }
        out
    }

    /// Whether a particle at `p` lies within `reach` of `rank`'s brick in the plane (the
    /// ghosts `rank` needs), measured along each axis: a point within `reach` of the brick
    /// lies within `reach` on both axes, so this keeps every ghost (and a few corner ones
    /// more, which change nothing).
    pub fn near(&self, rank: usize, p: DVec3, reach: f64) -> bool {
        let b = self.bounds(rank);
        self.axis_distance(0, p.x, b[0].0, b[0].1) < reach
            && self.axis_distance(1, p.y, b[1].0, b[1].1) < reach
    }

    /// Whether a particle at `p` owned by `rank` is at least `reach` inside its brick (no
    /// other rank needs it as a ghost, except through a periodic wrap of a one-brick axis,
    /// where the owner sees itself).
    pub fn interior(&self, rank: usize, p: DVec3, reach: f64) -> bool {
        let b = self.bounds(rank);
        let [nx, ny] = self.shape();
        let inside =
            |x: f64, (lo, hi): (f64, f64), n: usize| n == 1 || (x - lo >= reach && hi - x >= reach);
        inside(p.x, b[0], nx) && inside(p.y, b[1], ny)
    }

    /// Moves the interior cuts so that each brick holds about the same `work`: `work[a]` is
    /// a histogram of the work along axis `a` over `work[a].len()` equal bins of the box
    /// (summed over every rank). Cuts stay ordered and at least `min_width` apart.
    pub fn balance(&mut self, work: [&[f64]; 2], min_width: f64) {
        for (a, w) in work.iter().enumerate() {
            let n = self.cuts[a].len() - 1;
            if n < 2 || w.is_empty() {
                continue;
            }
            let total: f64 = w.iter().sum();
            if total.is_nan() || total <= 0.0 {
                continue;
            }
            let (lo, hi) = (self.lo[a], self.hi[a]);
            let bin = (hi - lo) / w.len() as f64;
            let mut cuts = vec![lo];
            let mut acc = 0.0;
            let mut b = 0;
            for k in 1..n {
                let target = total * k as f64 / n as f64;
                while b < w.len() && acc + w[b] < target {
                    acc += w[b];
                    b += 1;
                }
                // Within bin b, linearly.
                let frac = if b < w.len() && w[b] > 0.0 {
                    ((target - acc) / w[b]).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                cuts.push(lo + bin * (b as f64 + frac));
            }
            cuts.push(hi);
            // Keep the bricks at least min_width wide (from the low end, then from the high).
            let min_width = min_width.min((hi - lo) / n as f64);
            for k in 1..n {
                cuts[k] = cuts[k].max(cuts[k - 1] + min_width);
            }
            for k in (1..n).rev() {
                cuts[k] = cuts[k].min(cuts[k + 1] - min_width);
            }
            self.cuts[a] = cuts;
        }
    }

    /// Replaces the cuts (a checkpoint's, a test's); they must start and end at the box's
    /// faces and ascend.
    pub fn set_cuts(&mut self, a: usize, cuts: Vec<f64>) -> Result<(), String> {
        let ok = cuts.len() == self.cuts[a].len()
            && cuts.first() == Some(&self.lo[a])
            && cuts.last() == Some(&self.hi[a])
            && cuts.windows(2).all(|w| w[0] < w[1]);
        if !ok {
            return Err(format!(
                "cuts along {} must be {} ascending values from {} to {}",
                ["x", "y"][a],
                self.cuts[a].len(),
                self.lo[a],
                self.hi[a]
            ));
        }
        self.cuts[a] = cuts;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(periodic: [bool; 3]) -> Domain {
        Domain {
            lo: DVec3::ZERO,
            hi: DVec3::new(8.0, 4.0, 2.0),
            periodic,
        }
    }

    #[test]
    fn every_point_has_one_owner_and_is_near_it() {
        for periodic in [
            [true, true, false],
            [false, true, false],
            [false, false, false],
        ] {
            for ranks in [1, 2, 3, 4, 6] {
                let b = Bricks::even(&plane(periodic), Dim::Three, ranks);
                assert_eq!(b.len(), ranks);
                for k in 0..400 {
                    let p = DVec3::new(
                        -1.0 + 10.0 * ((k * 37) % 400) as f64 / 400.0,
                        -0.5 + 5.0 * ((k * 91) % 400) as f64 / 400.0,
                        1.0,
                    );
                    let o = b.owner(p);
                    assert!(o < ranks);
                    assert!(b.near(o, p, 1e-9), "{p} owned by {o} lies in it");
                }
            }
        }
    }

    #[test]
    fn four_ranks_on_a_wide_box_are_cut_along_x_first() {
        let b = Bricks::even(&plane([true, true, false]), Dim::Three, 4);
        // 4 x 1 cuts 4 * 4 = 16; 2 x 2 cuts 2 * 4 + 2 * 8 = 24.
        assert_eq!(b.shape(), [4, 1]);
        assert_eq!(b.cuts(0), &[0.0, 2.0, 4.0, 6.0, 8.0]);
    }

    #[test]
    fn periodic_images_bring_the_far_face_near() {
        let b = Bricks::even(&plane([true, true, false]), Dim::Three, 4);
        // Rank 0 owns x in [0, 2): a particle at x = 7.9 is 0.1 away through the wrap.
        assert!(b.near(0, DVec3::new(7.9, 1.0, 1.0), 0.2));
        assert!(!b.near(0, DVec3::new(5.0, 1.0, 1.0), 0.9));
        let open = Bricks::even(&plane([false, true, false]), Dim::Three, 4);
        assert!(!open.near(0, DVec3::new(7.9, 1.0, 1.0), 0.2));
    }

    #[test]
    fn balance_puts_equal_work_in_each_brick() {
        let mut b = Bricks::even(&plane([false, true, false]), Dim::Three, 4);
        // All the work in x < 2 (16 bins of 0.5): the cuts crowd there.
        let mut w = vec![0.0; 16];
        w[..4].iter_mut().for_each(|x| *x = 1.0);
        b.balance([&w, &[]], 0.1);
        assert_eq!(b.cuts(0), &[0.0, 0.5, 1.0, 1.5, 8.0]);
        // A minimum width keeps bricks apart.
        let mut b = Bricks::even(&plane([false, true, false]), Dim::Three, 4);
        b.balance([&w, &[]], 1.0);
        assert_eq!(b.cuts(0), &[0.0, 1.0, 2.0, 3.0, 8.0]);
    }
}
