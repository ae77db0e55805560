//! Pair lists kept over several steps: a neighbour list with a skin (Verlet 1967; MODEL.md,
//! "Neighbour search").
//!
//! With a skin `s > 0` ([`crate::Simulation::set_pair_list_skin`]) a grid rebuild sorts the
//! particles by cell as always, then lists each particle's forward partners within
//! `3h + s`: the grid's forward half-stencil ([`GridView::forward_spans`]), in the order the
//! search visits them, each entry the partner's index and the image shift of its span. The
//! pair passes of the following steps take their candidates from the list instead of
//! searching the cells, and the particles keep their places in the arrays, until some
//! particle has moved `s/2` from where it was at the build ([`moved_too_far`]). Then no pair
//! closer than `3h` can be missing: both partners moved less than `s/2`, so they were closer
//! than `3h + s` at the build. A particle that wrapped across a periodic side since the build
//! is seen by the pair passes in its build's image ([`in_build_images`]: its position plus
//! or minus the box length), so an entry's image shift stays right without a rebuild.
//!
//! **The bits.** A pair pass takes the listed candidates closer than `3h` in list order,
//! with `x_i - shift - x_j` as the search computes it, so a step right after a rebuild sums
//! exactly as the search would over cells of side `(3h + s)/reach`. Between rebuilds the
//! order is the build's. The rebuild schedule depends only on the positions, which every
//! executor and every lane width computes bitwise alike, so results stay bitwise the same
//! across thread counts and lanes; they differ in the last bits from a run without a skin
//! (or with another one), which sums in another order. A resumed run rebuilds its list from
//! the positions saved at the last build ([`crate::Simulation::pair_list_origin`]), so it
//! continues bitwise.
//!
//! Pairs of two immobile particles are not listed: their positions never change, so their
//! density terms are summed once per build into a fixed share of each one's density
//! ([`fixed_densities`]), and they have no force terms (the force pass drops them anyway).
//!
//! The list is the caller's memory ([`crate::storage::Buffers::with_pair_list`]): the build positions
//! and the current ones in the build's images, `n + 1` starts and the entries. Any change of the particle set between steps (added,
//! removed, ids restored) rebuilds it at the next step.

use crate::domain::Domain;
use crate::exec::Executor;
use crate::grid::{GridSpec, GridView, Hits, Span, MAX_RANGES};
use crate::kinds::KindTable;
use crate::passes::Physics;
use crate::scatter::Shared;
use crate::simd::Lanes;
use core::sync::atomic::{AtomicBool, Ordering};
use glam::DVec3;

/// Bits of an entry that hold the partner's index; the top ones hold its image-shift code.
pub(crate) const INDEX_BITS: u32 = 27;
const INDEX_MASK: u32 = (1 << INDEX_BITS) - 1;

/// Most particles a pair list can index (`2^27`).
pub const MAX_LISTED_PARTICLES: usize = 1 << INDEX_BITS;

/// What the pair list holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ListState {
    /// No list is kept (no skin, no storage lent, or a list outgrew it): the pair passes
    /// search the cells at every step.
    Off,
    /// Out of date: rebuild at the next grid update.
    Stale,
    /// The build positions were restored ([`crate::Simulation::restore`]),
    /// in the particles' current order: build from them.
    Restored,
    /// Matches the particles' order and the build positions in the origin.
    Valid,
}

/// A simulation's pair-list bookkeeping, kept over steps: the skin (0: none), the lattice of a
/// list build (cells of side at least `(3h + skin)/reach`), what the list holds, the image
/// shifts by code, the lists built so far and whether one outgrew its storage, the kinds it
/// was built with, and whether the fixed densities hold.
#[derive(Debug)]
pub(crate) struct PairLists {
    /// The skin, a length (0: no lists).
    pub(crate) skin: f64,
    /// The lattice of a list build.
    pub(crate) spec: GridSpec,
    /// What the list holds.
    pub(crate) state: ListState,
    /// The image shift of each code ([`shift_table`]).
    pub(crate) shifts: [DVec3; 32],
    /// Lists built so far.
    pub(crate) builds: u64,
    /// Whether a list outgrew its storage (lists then off).
    pub(crate) overflowed: bool,
    /// The kinds the list was built with (the fixed densities depend on their masses and
    /// mobility: a change rebuilds it).
    pub(crate) kinds: KindTable,
    /// The fixed densities hold for the particles in their current order: moved with them
    /// by the sort and by removals, cleared when an immobile particle comes or goes.
    /// Immobile particles never move and a cell's particles are in id order, so a fixed
    /// density computed at any build has the same bits.
    pub(crate) fixed_valid: bool,
}

impl PairLists {
    /// No lists, over the lattice `spec` of a box of edges `length`.
    pub(crate) fn off(spec: GridSpec, length: DVec3) -> Self {
        PairLists {
            skin: 0.0,
            spec,
            state: ListState::Off,
            shifts: shift_table(length),
            builds: 0,
            overflowed: false,
            kinds: KindTable::new(),
            fixed_valid: false,
        }
    }
}

/// The image shift of each code: `(sx + 1) + 3 (sy + 1) + 9 (sz + 1)` for shifts of `sx`,
/// `sy`, `sz` box lengths (each -1, 0 or 1); codes 27 to 31 are unused (zero).
pub(crate) fn shift_table(length: DVec3) -> [DVec3; 32] {
    let mut t = [DVec3::ZERO; 32];
    for (code, s) in t.iter_mut().enumerate().take(27) {
        let (sx, sy, sz) = (code % 3, (code / 3) % 3, code / 9);
        let axis = |k: usize, l: f64| match k {
            0 => -l,
            1 => 0.0,
            _ => l,
        };
        *s = DVec3::new(axis(sx, length.x), axis(sy, length.y), axis(sz, length.z));
    }
    t
}

/// A built list over `n` particles.
#[derive(Clone, Copy, Debug)]
pub struct PairList<'a> {
    /// Particle `i`'s entries are `entries[start[i]..start[i + 1]]`.
    pub start: &'a [u32],
    /// Partner index (low [`INDEX_BITS`]) and shift code (top bits).
    pub entries: &'a [u32],
    /// The shifts by code.
    pub shifts: &'a [DVec3; 32],
}

impl PairList<'_> {
    /// The list over the first `n` particles in `words` (as [`build`] left it).
    pub(crate) fn over<'a>(words: &'a [u32], n: usize, shifts: &'a [DVec3; 32]) -> PairList<'a> {
        let (start, entries) = words.split_at(n + 1);
        PairList {
            start,
            entries,
            shifts,
        }
    }

    /// Hands the partners of particle `i` at `x` closer than `√support2` to `flush`, in list
    /// order and with the separations the search computes (`(x - shift) - x_j` and `r²` as
    /// `DVec3::dot` rounds it), as [`crate::simd::gather_spans`] does: `hits` (empty on
    /// entry) goes to `flush` in whole groups of four whenever it fills, then with the rest;
    /// it is left empty. Every entry of `hits.j` it writes, past the hits too, indexes `pos`.
    #[inline(always)]
    pub(crate) fn gather<F: FnMut(&crate::grid::Hits)>(
        &self,
        i: usize,
        x: DVec3,
        pos: &[DVec3],
        support2: f64,
        hits: &mut crate::grid::Hits,
        flush: &mut F,
    ) {
        let (a, b) = (self.start[i] as usize, self.start[i + 1] as usize);
        for &e in &self.entries[a..b] {
            if hits.len == crate::grid::HIT_CAPACITY {
                hits.flush_groups(flush);
            }
            let j = (e & INDEX_MASK) as usize;
            let d = (x - self.shifts[(e >> INDEX_BITS) as usize]) - pos[j];
            let m = hits.len;
            hits.j[m] = j as u32;
            (hits.dx[m], hits.dy[m], hits.dz[m]) = (d.x, d.y, d.z);
            hits.len = m + (d.dot(d) < support2) as usize;
        }
        flush(hits);
        hits.len = 0;
    }
}

/// Lists the forward partners closer than `√cut2` of the particles of the built `grid` at
/// `pos` into `words` (`pos.len() + 1` starts, then the entries), in two passes run by `ex`
/// over chunks of particles (`scratch`, one entry per particle, only marks the chunks): each
/// particle's count, then, after their running sum gives the starts, its entries. Both
/// passes search with `lanes` ([`crate::simd::gather_spans`], which finds the scalar
/// search's hits in its order), so the list is the same for every executor and lanes.
/// Returns the words used, or `None` when they do not fit.
#[allow(unsafe_code)] // `Shared`, with its contract argued at the call.
#[allow(clippy::too_many_arguments)]
pub(crate) fn build<E: Executor>(
    ex: &E,
    lanes: Lanes,
    grid: &GridView<'_>,
    pos: &[DVec3],
    (kind, kinds): (&[u8], &KindTable),
    cut2: f64,
    words: &mut [u32],
    scratch: &mut [u32],
) -> Option<usize> {
    // Pairs of two immobile particles are left out: their density terms are fixed
    // ([`fixed_densities`]) and they have no force terms.
    let listed = |mobile_i: bool, j: u32| mobile_i || kinds.mobile(kind[j as usize]);
    let n = pos.len();
    if words.len() < n + 1 {
        return None;
    }
    let (start, entries) = words.split_at_mut(n + 1);
    let wide = GridView {
        spec: grid.spec.with_cutoff2(cut2),
        ..*grid
    };
    start[0] = 0;
    ex.run(&mut start[1..], |s, counts: &mut [u32]| {
        let mut search = Search::new(&wide);
        for (k, c) in counts.iter_mut().enumerate() {
            let mut count = 0u32;
            let mobile = kinds.mobile(kind[s + k]);
            search.each(lanes, s + k, pos, &mut |hits| {
                if mobile {
                    count += hits.len as u32;
                } else {
                    for &j in &hits.j[..hits.len] {
                        count += listed(false, j) as u32;
                    }
                }
            });
            *c = count;
        }
    });
    let mut total = 0u64;
    for c in start[1..].iter_mut() {
        total += u64::from(*c);
        *c = u32::try_from(total).ok()?;
    }
    let total = total as usize;
    if total > entries.len() {
        return None;
    }
    let (length, periodic) = (grid.spec.length(), grid.spec.periodic());
    let start = &*start;
    // SAFETY: each chunk below writes only the entries of its own particles,
    // `start[i]..start[i + 1]` for the `i` of the chunk, disjoint for distinct particles, and
    // nothing else reads or writes `entries` while the handle lives.
    let out = unsafe { Shared::new(&mut entries[..total]) };
    ex.run(&mut scratch[..n], |s, chunk: &mut [u32]| {
        let mut search = Search::new(&wide);
        for k in 0..chunk.len() {
            let i = s + k;
            let (a, b) = (start[i] as usize, start[i + 1] as usize);
            // SAFETY: particle i's own entries (see above).
            let mine = unsafe { out.slice(a..b) };
            let mut w = 0;
            let (x, mobile) = (pos[i], kinds.mobile(kind[i]));
            search.each(lanes, i, pos, &mut |hits| {
                for h in 0..hits.len {
                    if !listed(mobile, hits.j[h]) {
                        continue;
                    }
                    let j = hits.j[h] as usize;
                    // The span's shift is `(x_i - x_j) - d`: 0 or a box length by axis.
                    let (d, y) = (hits.d(h), pos[j]);
                    let mut code = 0;
                    for axis in (0..3).rev() {
                        let shift = (x[axis] - y[axis]) - d[axis];
                        let c = if !periodic[axis] || libm::fabs(shift) < 0.5 * length[axis] {
                            1
                        } else if shift > 0.0 {
                            2
                        } else {
                            0
                        };
                        code = 3 * code + c;
                    }
                    mine[w] = j as u32 | (code << INDEX_BITS);
                    w += 1;
                }
            });
            debug_assert_eq!(w, b - a, "the fill finds the count's hits");
        }
    });
    Some(n + 1 + total)
}

/// The fixed share of each immobile particle's density \[9\]: `Σ m_j W_ij` over its immobile
/// partners `j ≠ i` within the support, found by a full query of `grid`
/// ([`GridView::for_each_neighbor`]) and summed in its order; zero for mobile particles. As
/// immobile particles never move, it holds until the particle set changes.
pub(crate) fn fixed_densities<E: Executor>(
    ex: &E,
    grid: &GridView<'_>,
    pos: &[DVec3],
    kind: &[u8],
    phys: &Physics,
    out: &mut [f64],
) {
    let kinds = &phys.kinds;
    ex.run(out, |s, chunk: &mut [f64]| {
        for (k, o) in chunk.iter_mut().enumerate() {
            let i = s + k;
            let mut sum = 0.0;
            if !kinds.mobile(kind[i]) {
                grid.for_each_neighbor(i, pos, |j, _, r2| {
                    if j != i && !kinds.mobile(kind[j]) {
                        sum += kinds.mass(kind[j]) * phys.kernel.w(libm::sqrt(r2));
                    }
                });
            }
            *o = sum;
        }
    });
}

/// The search of one chunk of particles: the forward spans of the last cell, kept while the
/// particles are of the same cell, and the hit buffer.
struct Search<'g, 'a> {
    grid: &'g GridView<'a>,
    cell: usize,
    spans: [Span; MAX_RANGES],
    m: usize,
    hits: Hits,
}

impl<'g, 'a> Search<'g, 'a> {
    fn new(grid: &'g GridView<'a>) -> Self {
        Search {
            grid,
            cell: usize::MAX,
            spans: [EMPTY_SPAN; MAX_RANGES],
            m: 0,
            hits: Hits::default(),
        }
    }

    /// Hands particle `i`'s forward partners to `flush`, as the pair passes' search finds
    /// them.
    fn each<F: FnMut(&Hits)>(&mut self, lanes: Lanes, i: usize, pos: &[DVec3], flush: &mut F) {
        let c = self.grid.cell_of[i] as usize;
        if c != self.cell {
            self.m = self.grid.forward_spans(c, &mut self.spans);
            self.cell = c;
        }
        let spans = &self.spans[..self.m];
        crate::simd::gather_spans(
            lanes,
            self.grid,
            pos[i],
            spans,
            None,
            crate::simd::Marks::None,
            i + 1,
            pos,
            &mut self.hits,
            flush,
        );
    }
}

/// The positions `pos` (wrapped into the box) in the periodic images of their build
/// positions `origin`: a particle that wrapped since the build is moved back by the box
/// length, exactly (`x + L`), so the list's image shifts stay right without a rebuild.
pub(crate) fn in_build_images(domain: &Domain, pos: &[DVec3], origin: &[DVec3], out: &mut [DVec3]) {
    let (length, periodic) = (domain.size(), domain.periodic);
    for ((o, p), q) in out.iter_mut().zip(pos).zip(origin) {
        let mut x = *p;
        for a in 0..3 {
            if periodic[a] {
                let d = q[a] - p[a];
                if d > 0.5 * length[a] {
                    x[a] = p[a] + length[a];
                } else if d < -0.5 * length[a] {
                    x[a] = p[a] - length[a];
                }
            }
        }
        *o = x;
    }
}

/// [`in_build_images`] in the executor's chunks, then whether some particle has moved
/// `√limit2` or more from its build position ([`moved_too_far`]): one parallel pass. The
/// answer is an OR over the chunks, the same for every executor.
pub(crate) fn to_build_images<E: Executor>(
    ex: &E,
    domain: &Domain,
    pos: &[DVec3],
    origin: &[DVec3],
    out: &mut [DVec3],
    limit2: f64,
) -> bool {
    let moved = AtomicBool::new(false);
    ex.run(out, |s, out| {
        let (pos, origin) = (&pos[s..s + out.len()], &origin[s..s + out.len()]);
        in_build_images(domain, pos, origin, out);
        if moved_too_far(out, origin, limit2) {
            moved.store(true, Ordering::Relaxed);
        }
    });
    moved.into_inner()
}

/// Whether some particle has moved `√limit2` or more from its position at the build (a NaN
/// counts as moved).
pub(crate) fn moved_too_far(pos: &[DVec3], origin: &[DVec3], limit2: f64) -> bool {
    pos.iter().zip(origin).any(|(p, o)| {
        let d2 = (*p - *o).length_squared();
        d2 >= limit2 || d2.is_nan()
    })
}

const EMPTY_SPAN: Span = Span {
    start: 0,
    end: 0,
    shift: DVec3::ZERO,
};
