//! Neighbour search: a cell-linked list over particles kept in cell order, in caller-lent
//! buffers (MODEL.md, "Neighbour search").
//!
//! The box is cut into `n_x × n_y × n_z` cells (`n_z = 1` in 2D) of side at least
//! `support / reach`, the kernel support being `3h`. The default is reach 2: cells of side at
//! least `1.5h` ([`crate::Config::validate`]); [`crate::Simulation::new`] falls back to
//! reach 1 (cells of side `>= 3h`, eight times fewer in 3D) when the lent cell buffer is too
//! small. Every partner of a particle lies within `reach` cells of its own along each axis:
//! a full query ([`GridView::for_each_neighbor`]) visits the `(2 reach + 1)^d` cells around
//! it (125 in 3D at reach 2, 27 at reach 1), and the pair passes visit each pair once through
//! the forward half of that stencil ([`GridView::forward_spans`]).
//! [`sort_pass`] is a stable counting sort: `order` lists particle indices cell by cell,
//! ascending within a cell, and [`permute`] then moves every per-particle array into that
//! order, so a cell's particles are one contiguous run and neighbour sums always run in the
//! same order (determinism).
//! Periodic axes need at least three supports (`3 reach` cells, so the visited cells are
//! distinct) and each visited cell carries the image shift of its wrap, so no per-pair minimum-image test is
//! needed. On non-periodic axes a particle outside the box is counted in the edge cell, which
//! keeps the search exact.

use crate::domain::{Dim, Domain};
use crate::error::ConfigError;
use glam::DVec3;

/// Candidates tested per batch in [`GridView::scan`].
const BATCH: usize = 32;

/// The cell lattice of a domain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridSpec {
    /// Cells per axis.
    pub n: [usize; 3],
    /// Cells per kernel support along each axis: 1 (cells of side `>= 3h`) or 2 (`>= 1.5h`).
    pub reach: usize,
    lo: DVec3,
    length: DVec3,
    inv_cell: DVec3,
    periodic: [bool; 3],
    support2: f64,
}

impl GridSpec {
    /// The cell lattice for `domain` with cells of side at least `support` (reach 1).
    pub fn new(domain: &Domain, dim: Dim, support: f64) -> Result<Self, ConfigError> {
        Self::with_reach(domain, dim, support, 1)
    }

    /// The lattice with cells of side at least `support / reach` (`reach` 1 or 2). Smaller
    /// cells visit fewer candidates: 5³ cells of `(1.5h)³` hold 4.6 supports³ against 27
    /// of `(3h)³`, at eight times the cells. Periodic axes need at least three supports
    /// either way.
    pub fn with_reach(
        domain: &Domain,
        dim: Dim,
        support: f64,
        reach: usize,
    ) -> Result<Self, ConfigError> {
        let reach = reach.clamp(1, 2);
        let len = domain.size();
        let mut cells = [1.0f64; 3];
        for a in 0..dim.count() {
            if domain.periodic[a] && len[a] < 3.0 * support {
                return Err(ConfigError::PeriodicAxisTooShort {
                    axis: a,
                    length: len[a],
                    minimum: 3.0 * support,
                });
            }
            let c = libm::floor(len[a] * reach as f64 / support);
            cells[a] = if c >= 1.0 { c } else { 1.0 };
        }
        // Counted in floating point: the product of three large axes overflows `usize`
        // (`as` then saturates to `usize::MAX`, which the error reports as uncountable).
        let total = cells[0] * cells[1] * cells[2];
        if total >= u32::MAX as f64 {
            return Err(ConfigError::TooManyCells {
                needed: total as usize,
                capacity: u32::MAX as usize - 1,
            });
        }
        let mut n = [1usize; 3];
        let mut inv_cell = DVec3::ZERO;
        for a in 0..dim.count() {
            n[a] = cells[a] as usize;
            inv_cell[a] = cells[a] / len[a];
        }
        let mut periodic = domain.periodic;
        if dim == Dim::Two {
            periodic[2] = false;
        }
        Ok(GridSpec {
            n,
            reach,
            lo: domain.lo,
            length: len,
            inv_cell,
            periodic,
            support2: support * support,
        })
    }

    /// The squared support `(3h)²`: partners are closer.
    #[inline(always)]
    pub(crate) fn support2(&self) -> f64 {
        self.support2
    }

    /// Total number of cells.
    pub fn cells(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    #[inline(always)]
    fn axis_cell(&self, a: usize, x: f64) -> usize {
        let f = libm::floor((x - self.lo[a]) * self.inv_cell[a]);
        // `as` saturates (NaN becomes 0), then clamp into the lattice.
        let c = f as i64;
        c.clamp(0, self.n[a] as i64 - 1) as usize
    }

    /// The cell holding `p` (edge cells on non-periodic axes take what lies outside).
    #[inline(always)]
    pub fn cell_of(&self, p: DVec3) -> usize {
        let cx = self.axis_cell(0, p.x);
        let cy = self.axis_cell(1, p.y);
        let cz = self.axis_cell(2, p.z);
        (cz * self.n[1] + cy) * self.n[0] + cx
    }

    /// Cells within `reach` of coordinate `c` along axis `a`, in ascending offset: up to
    /// five (cell, image shift), as runs of consecutive cells sharing a shift. Returns the runs
    /// `(first cell, last cell, shift)` and their count (at most 2: periodic axes have at
    /// least `2 reach + 1` cells, so at most one side wraps).
    #[inline(always)]
    fn axis_runs(&self, a: usize, c: usize) -> ([(usize, usize, f64); 3], usize) {
        let k = self.reach as i64;
        self.axis_span(a, c, -k, k)
    }

    /// Cells at offsets `lo..=hi` from coordinate `c` along axis `a` (`-reach <= lo`,
    /// `hi <= reach`), as runs like [`Self::axis_runs`]; none when `lo > hi` or all are off
    /// a non-periodic edge.
    #[inline(always)]
    fn axis_span(&self, a: usize, c: usize, lo: i64, hi: i64) -> ([(usize, usize, f64); 3], usize) {
        let n = self.n[a] as i64;
        let k = self.reach as i64;
        let c = c as i64;
        let mut out = [(0usize, 0usize, 0.0f64); 3];
        let mut m = 0;
        let (lo, hi) = (c + lo, c + hi);
        if self.periodic[a] && n > 2 * k {
            if lo < 0 {
                out[m] = (
                    (lo + n) as usize,
                    (hi.min(-1) + n) as usize,
                    -self.length[a],
                );
                m += 1;
            }
            let (a0, a1) = (lo.max(0), hi.min(n - 1));
            if a0 <= a1 {
                out[m] = (a0 as usize, a1 as usize, 0.0);
                m += 1;
            }
            if hi > n - 1 {
                out[m] = ((lo - n).max(0) as usize, (hi - n) as usize, self.length[a]);
                m += 1;
            }
        } else {
            let (a0, a1) = (lo.max(0), hi.min(n - 1));
            if a0 <= a1 {
                out[m] = (a0 as usize, a1 as usize, 0.0);
                m += 1;
            }
        }
        (out, m)
    }

    /// The axes of the block decomposition: `(outer, middle)`, `(z, y)` in 3D and `(y, x)` in
    /// 2D (or a 3D box one cell thick).
    fn block_axes(&self) -> (usize, usize) {
        if self.n[2] > 1 {
            (2, 1)
        } else {
            (1, 0)
        }
    }

    /// Blocks along one axis: as many of `reach` cells as fit (the cells shared out evenly,
    /// [`Blocks::span`]), so a cell's forward partners lie in its own block or the next. On a periodic axis with
    /// more than `colors` blocks the count is a multiple of `colors`, so blocks of one color
    /// never write to the same block across the wrap.
    fn blocks_along(&self, a: usize, colors: usize) -> usize {
        let b = (self.n[a] / self.reach).max(1);
        if self.periodic[a] && b > colors {
            b - b % colors
        } else {
            b
        }
    }

    /// The block decomposition of the scatter passes ([`Blocks`]).
    pub(crate) fn blocks(&self) -> Blocks {
        let (oa, ma) = self.block_axes();
        Blocks {
            count: [self.blocks_along(oa, 2), self.blocks_along(ma, 3)],
            cells: [self.n[oa], self.n[ma]],
            reach: self.reach,
        }
    }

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

/// The block decomposition of the scatter passes (density and forces).
///
/// Each pair of particles is visited once, from the particle whose cell comes first in the
/// forward stencil, and adds to both. The cells are cut into blocks of at least `reach` cells
/// along the outer and middle axes (`z`, `y` in 3D; `y`, `x` in 2D); a block's pairs reach only
/// its own block, the next along the outer axis and either neighbour along the middle one. So
/// blocks are colored by (outer index mod 2, middle index mod 3): blocks of one color write
/// to disjoint particles and may run at once, and the colors run one after the other. The
/// decomposition depends on the grid only, never on the number of threads, so every executor
/// sums in the same order and gets the same bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Blocks {
    /// Blocks along the outer and middle axes.
    pub count: [usize; 2],
    cells: [usize; 2],
    reach: usize,
}

impl Blocks {
    /// Number of colors (phases).
    pub const COLORS: usize = 6;

    /// Blocks of color `color` (in `0..COLORS`).
    pub fn in_color(&self, color: usize) -> usize {
        let (co, cm) = (color / 3, color % 3);
        let per = |n: usize, c: usize, k: usize| if c < n { (n - c).div_ceil(k) } else { 0 };
        per(self.count[0], co, 2) * per(self.count[1], cm, 3)
    }

    /// The `t`-th block of `color`: its `(outer, middle)` block coordinates.
    pub fn block(&self, color: usize, t: usize) -> (usize, usize) {
        let (co, cm) = (color / 3, color % 3);
        let per_m = if cm < self.count[1] {
            (self.count[1] - cm).div_ceil(3)
        } else {
            1
        };
        (co + 2 * (t / per_m), cm + 3 * (t % per_m))
    }

    /// The cell range of block `b` along axis `which` (0: outer, 1: middle). The cells are
    /// shared out evenly: every block has `n / count` cells (at least `reach`), and the first
    /// `n % count` one more, so consecutive blocks, which have different colors, take the
    /// extra cells in turn and every color has about the same work.
    pub fn span(&self, which: usize, b: usize) -> core::ops::Range<usize> {
        let (n, count) = (self.cells[which], self.count[which].max(1));
        let (base, extra) = (n / count, n % count);
        let start = b * base + b.min(extra);
        start..start + base + usize::from(b < extra)
    }
}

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

/// Hits [`Hits`] holds (a multiple of the vector lanes' 4, and at least a batch).
pub(crate) const HIT_CAPACITY: usize = 128;

/// Scratch for [`GridView::scan`]: compacted hits, up to [`HIT_CAPACITY`], as partner index
/// and separation (`r²` is recomputed from it: a store costs more). Make one per task
/// and reuse it (clearing it per call would cost more than the scan of a short run). Its
/// indices start at 0, so they stay valid for any non-empty particle array a scan fills them
/// from.
#[derive(Clone, Debug)]
pub struct Hits {
    pub(crate) len: usize,
    pub(crate) j: [u32; HIT_CAPACITY],
    pub(crate) dx: [f64; HIT_CAPACITY],
    pub(crate) dy: [f64; HIT_CAPACITY],
    pub(crate) dz: [f64; HIT_CAPACITY],
}

impl Hits {
    /// Hands the hits up to the last whole group of four to `flush`, then keeps only the rest
    /// (at most three), moved to the front. So every hit is handed over at an index that is
    /// its count among a particle's hits modulo four, wherever the flushes fall: the lanes of
    /// the partial sums in [`crate::simd`] do not depend on when the buffer fills.
    #[inline(always)]
    pub(crate) fn flush_groups<F: FnMut(&Hits) + ?Sized>(&mut self, flush: &mut F) {
        let (len, whole) = (self.len, self.len & !3);
        self.len = whole;
        flush(self);
        for (to, from) in (whole..len).enumerate() {
            self.j[to] = self.j[from];
            self.dx[to] = self.dx[from];
            self.dy[to] = self.dy[from];
            self.dz[to] = self.dz[from];
        }
        self.len = len - whole;
    }

    /// `r²` of hit `k`, as the search rounded it (`DVec3::dot`: `(dx² + dy²) + dz²`).
    #[inline(always)]
    pub(crate) fn r2(&self, k: usize) -> f64 {
        let d = self.d(k);
        d.dot(d)
    }

    /// Replaces these hits by those of `from` whose partner passes `keep`, in order (without
    /// a branch per hit). Every index stays one of `from`'s.
    #[inline(always)]
    pub(crate) fn keep_from<F: Fn(usize) -> bool>(&mut self, from: &Hits, keep: F) {
        let mut m = 0;
        for k in 0..from.len {
            let j = from.j[k];
            self.j[m] = j;
            (self.dx[m], self.dy[m], self.dz[m]) = (from.dx[k], from.dy[k], from.dz[k]);
            m += keep(j as usize) as usize;
        }
        self.len = m;
    }

    /// The separation `x_i - x_j` of hit `k`.
    #[inline(always)]
    pub(crate) fn d(&self, k: usize) -> DVec3 {
        DVec3::new(self.dx[k], self.dy[k], self.dz[k])
    }
}

impl Default for Hits {
    fn default() -> Self {
        Hits {
            len: 0,
            j: [0; HIT_CAPACITY],
            dx: [0.0; HIT_CAPACITY],
            dy: [0.0; HIT_CAPACITY],
            dz: [0.0; HIT_CAPACITY],
        }
    }
}

/// Applies the cell sort to one per-particle array in place: `data[k]` becomes the old
/// `data[order[k]]`. Follows the permutation's cycles, marking visited slots in the top bit of
/// `order` (particle counts stay below 2³¹) and clearing the marks at the end, so `order` is
/// unchanged. Cost: one pass, plus one move per particle that changed place.
pub fn permute<T: Copy>(order: &mut [u32], data: &mut [T]) {
    const MARK: u32 = 1 << 31;
    for k in 0..order.len() {
        if order[k] & MARK != 0 || order[k] as usize == k {
            continue;
        }
        let tmp = data[k];
        let mut j = k;
        loop {
            let src = (order[j] & !MARK) as usize;
            order[j] |= MARK;
            if src == k {
                data[j] = tmp;
                break;
            }
            data[j] = data[src];
            j = src;
        }
    }
    for o in order.iter_mut() {
        *o &= !MARK;
    }
}

/// Computes each particle's cell for `pos[start..start + out.len()]` (a parallel pass).
pub fn cell_pass(spec: &GridSpec, pos: &[DVec3], start: usize, out: &mut [u32]) {
    for (k, c) in out.iter_mut().enumerate() {
        *c = spec.cell_of(pos[start + k]) as u32;
    }
}

/// Counting sort of particles by the cells in `cell_of[..n]` into `order`, with
/// `cell_start` of length `cells + 1`. Stable: ascending index within each cell.
pub fn sort_pass(spec: &GridSpec, cell_of: &[u32], cell_start: &mut [u32], order: &mut [u32]) {
    let cells = spec.cells();
    let cell_start = &mut cell_start[..cells + 1];
    cell_start.fill(0);
    for &c in cell_of {
        cell_start[c as usize + 1] += 1;
    }
    for c in 0..cells {
        cell_start[c + 1] += cell_start[c];
    }
    // Fill using cell_start[c] as a cursor, then shift back.
    for (i, &c) in cell_of.iter().enumerate() {
        let slot = &mut cell_start[c as usize];
        order[*slot as usize] = i as u32;
        *slot += 1;
    }
    for c in (1..=cells).rev() {
        cell_start[c] = cell_start[c - 1];
    }
    cell_start[0] = 0;
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute(domain: &Domain, pos: &[DVec3], support: f64) -> std::vec::Vec<(usize, usize)> {
        let mut v = std::vec::Vec::new();
        for i in 0..pos.len() {
            for j in 0..pos.len() {
                let d = domain.min_image(pos[i], pos[j]);
                if d.length_squared() < support * support {
                    v.push((i, j));
                }
            }
        }
        v
    }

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
            sort_pass(&spec, &cell_of, &mut cell_start, &mut order);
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

    /// Sorts `pos` by cell as the simulation does and returns the sorted positions and grid.
    fn sorted(
        spec: &GridSpec,
        pos: &[DVec3],
    ) -> (std::vec::Vec<DVec3>, std::vec::Vec<u32>, std::vec::Vec<u32>) {
        let mut cell_of = std::vec![0u32; pos.len()];
        cell_pass(spec, pos, 0, &mut cell_of);
        let mut cell_start = std::vec![0u32; spec.cells() + 1];
        let mut order = std::vec![0u32; pos.len()];
        sort_pass(spec, &cell_of, &mut cell_start, &mut order);
        let mut p = pos.to_vec();
        permute(&mut order, &mut p);
        let mut cells = cell_of.clone();
        permute(&mut order, &mut cells);
        (p, cells, cell_start)
    }

    proptest! {
        #[test]
        fn pair_blocks_visit_each_pair_once_and_colors_write_disjoint_particles(
            pts in proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0), 1..300),
            px in any::<bool>(), py in any::<bool>(), pz in any::<bool>(),
            three in any::<bool>(),
            lx in 0.5f64..9.0, ly in 0.5f64..9.0, lz in 0.5f64..7.0,
            reach in 1usize..=2,
        ) {
            let dim = if three { Dim::Three } else { Dim::Two };
            let fit = |l: f64, p: bool| if p { 3.0 + 0.5 * l } else { l };
            let (lx, ly, lz) = (fit(lx, px), fit(ly, py), fit(lz, pz));
            let domain = Domain { lo: DVec3::ZERO, hi: DVec3::new(lx, ly, lz), periodic: [px, py, pz] };
            let spec = GridSpec::with_reach(&domain, dim, 1.0, reach).unwrap();
            let pos: std::vec::Vec<DVec3> = pts.iter().map(|&(a, b, c)| {
                let mut p = DVec3::new(a * lx, b * ly, c * lz);
                if dim == Dim::Two { p.z = 0.0; }
                p
            }).collect();
            let (pos, cell_of, cell_start) = sorted(&spec, &pos);
            let view = GridView { spec, cell_start: &cell_start, cell_of: &cell_of };
            // Cells ascend within the sorted arrays.
            prop_assert!(cell_of.windows(2).all(|w| w[0] <= w[1]));
            let blocks = spec.blocks();
            let mut found = std::vec::Vec::new();
            let mut hits = Hits::default();
            let mut spans = [Span { start: 0, end: 0, shift: DVec3::ZERO }; MAX_RANGES];
            let mut owner = std::vec![usize::MAX; pos.len()];
            let mut total_blocks = 0;
            for color in 0..Blocks::COLORS {
                owner.fill(usize::MAX);
                total_blocks += blocks.in_color(color);
                for t in 0..blocks.in_color(color) {
                    let mut writes = std::vec::Vec::new();
                    view.for_each_cell_in_block(blocks.block(color, t).0, blocks.block(color, t).1, |c| {
                        let m = view.forward_spans(c, &mut spans);
                        for i in cell_start[c] as usize..cell_start[c + 1] as usize {
                            writes.push(i);
                            for (s, sp) in spans[..m].iter().enumerate() {
                                let lo = if s == 0 { i + 1 } else { sp.start as usize };
                                view.scan(pos[i] - sp.shift, &pos, lo, sp.end as usize, &mut hits, |j, d, r2| {
                                    let md = domain.min_image(pos[i], pos[j]);
                                    assert!((d - md).length() < 1e-9);
                                    assert!((r2 - md.length_squared()).abs() < 1e-12);
                                    found.push((i.min(j), i.max(j)));
                                    writes.push(j);
                                });
                            }
                        }
                    });
                    for j in writes {
                        // No other block of this color writes to j.
                        prop_assert!(owner[j] == usize::MAX || owner[j] == t, "color {} blocks {} and {} both write {}", color, owner[j], t, j);
                        owner[j] = t;
                    }
                }
            }
            prop_assert_eq!(total_blocks, blocks.count[0] * blocks.count[1]);
            found.sort_unstable();
            let mut expected: std::vec::Vec<(usize, usize)> =
                brute(&domain, &pos, 1.0).into_iter().filter(|&(i, j)| i < j).collect();
            expected.sort_unstable();
            prop_assert_eq!(found, expected);
        }
    }

    #[test]
    fn permute_gathers_and_keeps_the_order() {
        let mut order = std::vec![3u32, 0, 4, 1, 2, 5];
        let mut data = std::vec!['a', 'b', 'c', 'd', 'e', 'f'];
        permute(&mut order, &mut data);
        assert_eq!(data, std::vec!['d', 'a', 'e', 'b', 'c', 'f']);
        assert_eq!(order, std::vec![3, 0, 4, 1, 2, 5]);
    }

    #[test]
    fn short_periodic_axis_is_rejected() {
        let domain = Domain {
            lo: DVec3::ZERO,
            hi: DVec3::new(2.5, 5.0, 5.0),
            periodic: [true, false, false],
        };
        assert!(matches!(
            GridSpec::new(&domain, Dim::Three, 1.0),
            Err(ConfigError::PeriodicAxisTooShort { axis: 0, .. })
        ));
    }
}
