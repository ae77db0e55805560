//! The traversal of a built grid ([`GridView`]): every partner of a particle, the forward
//! half-stencil of a cell as runs of sorted particles ([`Span`]), and the branch-free scan of
//! a run into a buffer of hits.

use super::spec::GridSpec;
use super::{Hits, HIT_CAPACITY};
use glam::DVec3;

/// Candidates tested per batch in [`GridView::scan`].
const BATCH: usize = 32;

impl GridSpec {
    /// The runs of candidate cells forward of cell `c` (see [`GridView::forward_spans`]):
    /// rows `(z cell, y cell, z shift, y shift)` and the x runs of each, as
    /// `(first cell index, last cell index, shift)`. The first entry is the own row from `c`
    /// on (x offsets `0..=reach`).
    fn forward_cells(&self, c: usize, out: &mut [(usize, usize, DVec3); MAX_RANGES]) -> usize {
        let k = self.reach as i64;
        let cx = c % self.n[0];
        let cy = (c / self.n[0]) % self.n[1];
        let cz = c / (self.n[0] * self.n[1]);
        let mut m = 0;
        // The x runs of the own row (offsets 0..=reach) and of every other row (-reach..=reach).
        let own = self.axis_span(0, cx, 0, k);
        let full = self.axis_span(0, cx, -k, k);
        let mut push_row =
            |out: &mut [(usize, usize, DVec3); MAX_RANGES],
             zc: usize,
             yc: usize,
             zsh: f64,
             ysh: f64,
             (xs, nx): &([(usize, usize, f64); 3], usize)| {
                let row = (zc * self.n[1] + yc) * self.n[0];
                for &(x0, x1, xsh) in &xs[..*nx] {
                    out[m] = (row + x0, row + x1, DVec3::new(xsh, ysh, zsh));
                    m += 1;
                }
            };
        // Own row, offsets 0..=reach (the own cell first).
        push_row(out, cz, cy, 0.0, 0.0, &own);
        // Same layer, rows above.
        let (ys, ny) = self.axis_span(1, cy, 1, k);
        for &(y0, y1, ysh) in &ys[..ny] {
            for yc in y0..=y1 {
                push_row(out, cz, yc, 0.0, ysh, &full);
            }
        }
        // Layers above, every row.
        let (zs, nz) = self.axis_span(2, cz, 1, k);
        let (ys, ny) = self.axis_runs(1, cy);
        for &(z0, z1, zsh) in &zs[..nz] {
            for zc in z0..=z1 {
                for &(y0, y1, ysh) in &ys[..ny] {
                    for yc in y0..=y1 {
                        push_row(out, zc, yc, zsh, ysh, &full);
                    }
                }
            }
        }
        m
    }
}

/// Most candidate ranges forward of one cell: the own row (2 runs), `reach` rows above it
/// and `reach (2 reach + 1)` rows in the layers above, each in up to 2 runs.
pub const MAX_RANGES: usize = 2 + 2 * 2 + 2 * 2 * 5;

/// A read-only view of a built grid, shared by the passes of a step.
#[derive(Clone, Copy, Debug)]
pub struct GridView<'a> {
    /// The lattice.
    pub spec: GridSpec,
    /// Cell `c` holds particles `cell_start[c]..cell_start[c + 1]` (particles in cell order).
    pub cell_start: &'a [u32],
    /// Each particle's cell.
    pub cell_of: &'a [u32],
}

impl GridView<'_> {
    /// Calls `f(j, r_ij, r²)` for every particle `j` with `|r_ij| < 3h`, `i` itself included,
    /// where `r_ij = x_i - x_j` is the minimum-image separation. Order is deterministic:
    /// rows of cells by `z`, then `y`, each row's cells in ascending `x` offset.
    #[inline(always)]
    pub fn for_each_neighbor<F: FnMut(usize, DVec3, f64)>(
        &self,
        i: usize,
        pos: &[DVec3],
        mut f: F,
    ) {
        let s = &self.spec;
        let xi = pos[i];
        let c = self.cell_of[i] as usize;
        let cx = c % s.n[0];
        let cy = (c / s.n[0]) % s.n[1];
        let cz = c / (s.n[0] * s.n[1]);
        let (xs, nx) = s.axis_runs(0, cx);
        let (ys, ny) = s.axis_runs(1, cy);
        let (zs, nz) = s.axis_runs(2, cz);
        let mut hits = Hits::default();
        for &(z0, z1, zsh) in &zs[..nz] {
            for zc in z0..=z1 {
                for &(y0, y1, ysh) in &ys[..ny] {
                    for yc in y0..=y1 {
                        let row = (zc * s.n[1] + yc) * s.n[0];
                        for &(x0, x1, xsh) in &xs[..nx] {
                            let xi_shifted = xi - DVec3::new(xsh, ysh, zsh);
                            let a = self.cell_start[row + x0] as usize;
                            let b = self.cell_start[row + x1 + 1] as usize;
                            self.scan(xi_shifted, pos, a, b, &mut hits, &mut f);
                        }
                    }
                }
            }
        }
    }
}

/// A run of candidate partners: particles `start..end` (contiguous, as the particles are
/// sorted by cell) seen through the periodic image `shift` (subtract it from `x_i`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Span {
    /// First particle.
    pub start: u32,
    /// One past the last particle.
    pub end: u32,
    /// Image shift of the run's cells.
    pub shift: DVec3,
}

impl GridView<'_> {
    /// Calls `f(c)` for every cell of block `(outer, middle)` of [`GridSpec::blocks`], in
    /// ascending cell index.
    #[cfg(test)]
    pub fn for_each_cell_in_block<F: FnMut(usize)>(&self, outer: usize, middle: usize, mut f: F) {
        self.for_each_run_in_block(outer, middle, |run| run.for_each(&mut f));
    }

    /// Calls `f(cells)` for every run of consecutive cells of block `(outer, middle)`, in
    /// ascending cell index: the block's rows along `x` in 3D, its part of each row in 2D.
    /// A run's particles are one contiguous range, and no other block has a cell in it.
    pub fn for_each_run_in_block<F: FnMut(core::ops::Range<usize>)>(
        &self,
        outer: usize,
        middle: usize,
        mut f: F,
    ) {
        let s = &self.spec;
        let b = s.blocks();
        let (zo, ym) = (b.span(0, outer), b.span(1, middle));
        if s.block_axes().0 == 2 {
            for z in zo {
                for y in ym.clone() {
                    let row = (z * s.n[1] + y) * s.n[0];
                    f(row..row + s.n[0]);
                }
            }
        } else {
            for y in zo {
                f(y * s.n[0] + ym.start..y * s.n[0] + ym.end);
            }
        }
    }

    /// The candidate partners forward of cell `c`, for visiting each pair once: the own cell
    /// and the next `reach` cells of its row, the `reach` rows above in its layer, and the
    /// `reach` layers above (every row within reach). Every pair of cells within reach is
    /// then covered once, from the cell that comes first. The first span starts at the own
    /// cell: a particle `i` there takes its partners from `i + 1` on. Needs the particles
    /// in cell order, as [`crate::Simulation`] keeps them.
    pub fn forward_spans(&self, c: usize, out: &mut [Span; MAX_RANGES]) -> usize {
        let mut cells = [(0usize, 0usize, DVec3::ZERO); MAX_RANGES];
        let m = self.spec.forward_cells(c, &mut cells);
        for (o, &(c0, c1, shift)) in out.iter_mut().zip(&cells[..m]) {
            *o = Span {
                start: self.cell_start[c0],
                end: self.cell_start[c1 + 1],
                shift,
            };
        }
        m
    }

    /// Calls `f(j, x - x_j, r²)` for every `j` in `lo..hi` with `r² < (3h)²`, in order. The
    /// distances are batched without a branch and the hits compacted into `hits` first: the
    /// hit test is close to a coin toss, so a branch on it would be mispredicted often.
    #[inline(always)]
    pub fn scan<F: FnMut(usize, DVec3, f64)>(
        &self,
        x: DVec3,
        pos: &[DVec3],
        lo: usize,
        hi: usize,
        hits: &mut Hits,
        mut f: F,
    ) {
        let mut each = |h: &Hits| {
            for k in 0..h.len {
                f(h.j[k] as usize, h.d(k), h.r2(k));
            }
        };
        hits.len = 0;
        self.gather(x, pos, lo, hi, hits, &mut each);
        each(hits);
        hits.len = 0;
    }

    /// Appends the hits among `lo..hi` (as [`Self::scan`] finds them) to `hits`, in order.
    /// When `hits` could not take another batch of candidates it first hands its whole groups
    /// of four to `flush` ([`Hits::flush_groups`]). So a pass can collect the partners of one
    /// particle over all its spans and treat them together. Every entry of `hits.j`, also past
    /// `len`, is an index into `pos` (the vector lanes of [`crate::simd`] read whole groups of
    /// four).
    #[inline(always)]
    pub(crate) fn gather<F: FnMut(&Hits) + ?Sized>(
        &self,
        x: DVec3,
        pos: &[DVec3],
        lo: usize,
        hi: usize,
        hits: &mut Hits,
        flush: &mut F,
    ) {
        let support2 = self.spec.support2;
        let mut base = lo;
        for batch in pos[lo..hi].chunks(BATCH) {
            if hits.len + BATCH > HIT_CAPACITY {
                hits.flush_groups(flush);
            }
            let mut m = hits.len;
            for (k, &xj) in batch.iter().enumerate() {
                let d = x - xj;
                let r2 = d.dot(d);
                hits.j[m] = (base + k) as u32;
                (hits.dx[m], hits.dy[m], hits.dz[m]) = (d.x, d.y, d.z);
                m += (r2 < support2) as usize;
            }
            hits.len = m;
            base += batch.len();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::{Dim, Domain};
    use crate::grid::testing::brute;
    use crate::grid::{cell_pass, permute, sort_pass};
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn finds_exactly_the_brute_force_pairs(
            pts in proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0), 1..120),
            px in any::<bool>(), py in any::<bool>(), pz in any::<bool>(),
            three in any::<bool>(),
            lx in 0.5f64..5.5, ly in 0.5f64..4.5, lz in 0.5f64..4.0,
            outside in 0.0f64..0.5,
            reach in 1usize..=2,
        ) {
            let dim = if three { Dim::Three } else { Dim::Two };
            // Periodic axes need three supports; open ones may be shorter than one.
            let fit = |l: f64, p: bool| if p { 3.0 + 0.5 * l } else { l };
            let (lx, ly, lz) = (fit(lx, px), fit(ly, py), fit(lz, pz));
            let domain = Domain { lo: DVec3::new(-1.0, 0.5, 0.0), hi: DVec3::new(-1.0 + lx, 0.5 + ly, lz), periodic: [px, py, pz] };
            let support = 1.0;
            let spec = GridSpec::with_reach(&domain, dim, support, reach).unwrap();
            let size = domain.size();
            let pos: std::vec::Vec<DVec3> = pts.iter().map(|&(a, b, c)| {
                // Let some particles stray outside on non-periodic axes.
                let mut p = domain.lo + DVec3::new(a, b, c) * size * (1.0 + 2.0 * outside) - size * outside;
                if dim == Dim::Two { p.z = 0.0; }
                domain.wrap(p)
            }).collect();
            let mut cell_of = std::vec![0u32; pos.len()];
            cell_pass(&spec, &pos, 0, &mut cell_of);
            let mut cell_start = std::vec![0u32; spec.cells() + 1];
            let mut order = std::vec![0u32; pos.len()];
            let ids: std::vec::Vec<u32> = (0..pos.len() as u32).collect();
            sort_pass(&spec, &cell_of, &ids, &mut cell_start, &mut order);
            let mut pos = pos;
            permute(&mut order, &mut pos);
            permute(&mut order, &mut cell_of);
            let view = GridView { spec, cell_start: &cell_start, cell_of: &cell_of };
            let mut found = std::vec::Vec::new();
            for i in 0..pos.len() {
                view.for_each_neighbor(i, &pos, |j, d, r2| {
                    let md = domain.min_image(pos[i], pos[j]);
                    assert!((d - md).length() < 1e-9);
                    assert!((r2 - d.length_squared()).abs() < 1e-12);
                    found.push((i, j));
                });
            }
            found.sort_unstable();
            let expected = brute(&domain, &pos, support);
            prop_assert_eq!(found, expected);
        }
    }
}
