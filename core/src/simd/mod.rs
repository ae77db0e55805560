//! The inner loops of the density \[9\] and force \[8\] passes in vector lanes.
//!
//! The pair passes ([`crate::passes::density_block`], [`crate::passes::forces_block`]) take
//! one particle at a time. [`gather_spans`] collects its partners over all its forward spans
//! into a buffer of hits ([`Hits`]); then, per buffer, [`density_terms`] gives
//! the kernel `W(r)` \[5\] and adds `m_j W` to the particle's density, [`force_terms`] the four
//! coefficients of the two accelerations (below) from `r = √r²`, `(1/r) dW/dr`, the pressures
//! \[10\], the viscosities and the pairwise force's `s_ij cos(1.5 π r/3h)/r` \[11\], and
//! [`pair_accelerations`] the two accelerations. The passes then add the partners' shares to
//! the partners one by one.
//!
//! [`Lanes::detect`] finds at run time what the CPU has. With AVX2 the search tests four
//! candidates and the arithmetic treats four hits per instruction; with AVX-512, eight
//! ([`ops`], [`pairs`], [`search`]). The vector code performs the same IEEE operations in the
//! same order as the scalar code ([`crate::kernel::Kernel`], [`crate::pairwise::PairForce`]):
//! `+ - × ÷ √` are correctly rounded in both, no operation is fused (no FMA), and `max(x, 0)`
//! is the scalar `x > 0 ? x : 0`. So every width gives the scalar code's bits (tested here
//! hit by hit, and over whole runs in `tests/conservation.rs`), and results do not depend on
//! the machine. Without AVX2, or off x86-64, the scalar code runs.
//!
//! A particle's own sums are four partial sums ([`LaneSums`]): hit `k` of a buffer adds to
//! lane `k mod 4`, and a full buffer is handed over in whole groups of four
//! ([`Hits::flush_groups`]), so a hit's lane is its rank among the particle's
//! hits modulo four wherever the buffer fills. The scalar code sums the same way; four sums
//! also break the chain of dependent additions a single sum would be.
//!
//! The force coefficients of a pair `i, j` (`d = x_i - x_j`, `v_ij = v_i - v_j`, `g = (1/r)
//! dW/dr`, `press = (P_i/ρ_i² + P_j/ρ_j²) g`, `visc = (η_i + η_j)/(ρ_i ρ_j) g`, `pair = s_ij
//! cos(..)/r`):
//!
//! * `a_i += ci_v v_ij + ci_d d` with `ci_v = m_j visc`, `ci_d = pair/m_i - m_j press`;
//! * `a_j += cj_d d - cj_v v_ij` with `cj_d = m_i press - pair/m_j`, `cj_v = m_i visc`.
#![allow(unsafe_code)]

use crate::grid::{GridView, Span};
use hits::HIT_CAPACITY as BATCH;

mod hits;
pub use hits::Hits;
pub(crate) use hits::HIT_CAPACITY;

#[cfg(target_arch = "x86_64")]
mod ops;
#[cfg(target_arch = "x86_64")]
mod pairs;
#[cfg(target_arch = "x86_64")]
mod search;
#[cfg(target_arch = "x86_64")]
use crate::kinds::MAX_KINDS;
use crate::passes::Physics;
use glam::DVec3;

/// Which code the pair passes run: the scalar code; four lanes of AVX2 for the pair
/// arithmetic; and, with AVX-512, eight candidates at a time in the neighbour search. Only
/// [`Lanes::detect`] hands out vector lanes, and only those the CPU has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Lanes {
    avx2: bool,
    avx512: bool,
}

impl Lanes {
    /// The scalar code.
    pub const fn scalar() -> Self {
        Lanes {
            avx2: false,
            avx512: false,
        }
    }

    /// The widest lanes this CPU and operating system support: AVX2 if the CPU reports it
    /// and the OS saves the `ymm` registers, AVX-512 (F and VL) if it also saves the `zmm`
    /// and mask registers. Costs a few `cpuid`s: call it once.
    pub fn detect() -> Self {
        let (avx2, avx512) = cpu_features();
        Lanes {
            avx2,
            avx512: avx2 && avx512,
        }
    }

    /// These lanes without AVX-512 (for comparing the two searches).
    pub const fn at_most_avx2(self) -> Self {
        Lanes {
            avx2: self.avx2,
            avx512: false,
        }
    }

    /// Whether vector lanes are in use.
    pub fn is_vector(&self) -> bool {
        self.avx2
    }

    /// `"scalar"`, `"avx2"` or `"avx2+avx512"`.
    pub fn name(&self) -> &'static str {
        match (self.avx2, self.avx512) {
            (false, _) => "scalar",
            (true, false) => "avx2",
            (true, true) => "avx2+avx512",
        }
    }
}

impl Default for Lanes {
    fn default() -> Self {
        Self::detect()
    }
}

/// Whether the CPU and OS support AVX2, and AVX-512 F with VL.
#[cfg(target_arch = "x86_64")]
fn cpu_features() -> (bool, bool) {
    use core::arch::x86_64::__cpuid_count;
    #[allow(unused_unsafe)]
    // SAFETY: cpuid exists on every x86-64 CPU (leaves 0 and 1 always).
    let (max_leaf, l1) = unsafe { (__cpuid_count(0, 0).eax, __cpuid_count(1, 0)) };
    let (osxsave, avx) = (l1.ecx & (1 << 27) != 0, l1.ecx & (1 << 28) != 0);
    if max_leaf < 7 || !osxsave || !avx {
        return (false, false);
    }
    // SAFETY: OSXSAVE is set, so `xgetbv` exists.
    let xcr0 = unsafe { xcr0() };
    #[allow(unused_unsafe)]
    // SAFETY: cpuid exists on every x86-64 CPU, and leaf 7 is at most `max_leaf`.
    let l7 = unsafe { __cpuid_count(7, 0) };
    // The OS saves the xmm (bit 1) and ymm (bit 2) state, and the CPU has AVX2 (leaf 7,
    // ebx bit 5); for AVX-512 also the opmask and zmm state (bits 5 to 7), F (ebx bit 16),
    // VL (ebx bit 31) and POPCNT (leaf 1, ecx bit 23).
    let avx2 = xcr0 & 0b110 == 0b110 && l7.ebx & (1 << 5) != 0;
    let avx512 = xcr0 & 0b1110_0110 == 0b1110_0110
        && l7.ebx & (1 << 16) != 0
        && l7.ebx & (1 << 31) != 0
        && l1.ecx & (1 << 23) != 0;
    (avx2, avx512)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "xsave")]
unsafe fn xcr0() -> u64 {
    // SAFETY: the caller checked OSXSAVE.
    unsafe { core::arch::x86_64::_xgetbv(0) }
}

#[cfg(not(target_arch = "x86_64"))]
fn cpu_features() -> (bool, bool) {
    (false, false)
}

/// The density factors of a [`Hits`]: `W(r)` of each hit.
#[derive(Clone, Debug)]
pub(crate) struct DensityTerms {
    pub w: [f64; BATCH],
}

impl Default for DensityTerms {
    fn default() -> Self {
        DensityTerms { w: [0.0; BATCH] }
    }
}

/// Four partial sums of a particle's pair terms: hit `k` of a [`Hits`] adds to lane `k % 4`,
/// the lanes of the vector code, which the scalar code follows so that both round alike.
/// Four sums also break the chain of dependent additions one sum would be. Each starts at
/// `+0`, so none is ever `-0` and adding `+0` (a masked-off lane) leaves it unchanged.
pub(crate) type LaneSums = [f64; 4];

/// The total of [`LaneSums`]: `(s0 + s1) + (s2 + s3)`.
#[inline(always)]
pub(crate) fn total(s: &LaneSums) -> f64 {
    (s[0] + s[1]) + (s[2] + s[3])
}

/// The force coefficients of a [`Hits`] (see the module docs).
#[derive(Clone, Debug)]
pub(crate) struct ForceTerms {
    pub ci_v: [f64; BATCH],
    pub ci_d: [f64; BATCH],
    pub cj_d: [f64; BATCH],
    pub cj_v: [f64; BATCH],
    /// The partner's acceleration `a_j` of each hit, by axis ([`pair_accelerations`]).
    pub a_j: [[f64; BATCH]; 3],
}

impl Default for ForceTerms {
    fn default() -> Self {
        ForceTerms {
            ci_v: [0.0; BATCH],
            ci_d: [0.0; BATCH],
            cj_d: [0.0; BATCH],
            cj_v: [0.0; BATCH],
            a_j: [[0.0; BATCH]; 3],
        }
    }
}

/// What the force coefficients need of particle `i`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Side {
    /// Kind index.
    pub kind: u8,
    /// `m_i` and `1/m_i`.
    pub m: f64,
    pub inv_m: f64,
    /// `P_i/ρ_i²`.
    pub p_over_rho2: f64,
    /// `1/ρ_i`.
    pub inv_rho: f64,
    /// `η_i`.
    pub eta: f64,
}

/// What the force coefficients read of the partners: whole per-particle arrays, indexed by
/// the hits.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Partners<'a> {
    pub pres: &'a [f64],
    pub inv_rho: &'a [f64],
    pub kind: &'a [u8],
}

/// In a dispatching function: runs the AVX-512 body `$x8` or the AVX2 body `$x4` of the pair
/// arithmetic when `lanes` has them, and returns; otherwise falls through to the scalar code.
macro_rules! run_in_lanes {
    ($lanes:expr, $x8:path, $x4:path, ($($arg:expr),*)) => {
        #[cfg(target_arch = "x86_64")]
        {
            if $lanes.avx512 {
                // SAFETY: `avx512` comes from `Lanes::detect`, so the CPU has AVX-512 F (and
                // AVX2); the hits index the arrays read (the dispatching function's contract).
                unsafe { $x8($($arg),*) };
                return;
            }
            if $lanes.avx2 {
                // SAFETY: `avx2` comes from `Lanes::detect`, so the CPU has AVX2; as above.
                unsafe { $x4($($arg),*) };
                return;
            }
        }
        let _ = $lanes;
    };
}

/// `W` of the hits (and of the rest of their group of four); adds `m_j W` to `sums`.
///
/// # Safety
/// Every entry of `hits.j`, past `len` too, indexes `kind` (as
/// [`crate::grid::GridView::gather`] leaves them when it scans particles of `kind`'s length).
#[inline(always)]
pub(crate) unsafe fn density_terms(
    lanes: Lanes,
    phys: &Physics,
    kind: &[u8],
    hits: &Hits,
    out: &mut DensityTerms,
    sums: &mut LaneSums,
) {
    run_in_lanes!(
        lanes,
        pairs::density_terms_x8,
        pairs::density_terms_x4,
        (phys, kind, hits, out, sums)
    );
    for k in 0..hits.len {
        let j = hits.j[k] as usize;
        let w = phys.kernel.w(libm::sqrt(hits.r2(k)));
        out.w[k] = w;
        sums[k % 4] += phys.kinds.mass(kind[j]) * w;
    }
}

/// The force coefficients of the hits (and of the rest of their group of four).
///
/// # Safety
/// Every entry of `hits.j`, past `len` too, indexes the three partner arrays.
#[inline(always)]
pub(crate) unsafe fn force_terms(
    lanes: Lanes,
    phys: &Physics,
    side: &Side,
    partners: &Partners<'_>,
    hits: &Hits,
    out: &mut ForceTerms,
) {
    run_in_lanes!(
        lanes,
        pairs::force_terms_x8,
        pairs::force_terms_x4,
        (phys, side, partners, hits, out)
    );
    let kinds = &phys.kinds;
    for k in 0..hits.len {
        let j = hits.j[k] as usize;
        let kj = partners.kind[j];
        let r = libm::sqrt(hits.r2(k));
        let inv_r = 1.0 / r.max(f64::MIN_POSITIVE);
        let g = phys.kernel.dw_dr(r) * inv_r;
        let inv_rho_j = partners.inv_rho[j];
        let p_j = partners.pres[j] * inv_rho_j * inv_rho_j;
        let press = (side.p_over_rho2 + p_j) * g;
        let pair = kinds.interaction(side.kind, kj) * phys.pair.profile(r) * inv_r;
        let visc = (side.eta + kinds.viscosity(kj)) * side.inv_rho * inv_rho_j * g;
        let (m_j, inv_m_j) = (kinds.mass(kj), kinds.inv_mass(kj));
        out.ci_v[k] = m_j * visc;
        out.ci_d[k] = side.inv_m * pair - m_j * press;
        out.cj_d[k] = side.m * press - inv_m_j * pair;
        out.cj_v[k] = side.m * visc;
    }
}

/// The accelerations of the hits' pairs from their coefficients `t` (no Morris walls): adds
/// `ci_v v_ij + ci_d d` to `sums` (by axis) and stores `a_j = cj_d d - cj_v v_ij` in `t.a_j`.
///
/// # Safety
/// Every entry of `hits.j`, past `len` too, indexes `vel`.
#[inline(always)]
pub(crate) unsafe fn pair_accelerations(
    lanes: Lanes,
    hits: &Hits,
    t: &mut ForceTerms,
    v_i: DVec3,
    vel: &[DVec3],
    sums: &mut [LaneSums; 3],
) {
    run_in_lanes!(
        lanes,
        pairs::pair_accelerations_x8,
        pairs::pair_accelerations_x4,
        (hits, t, v_i, vel, sums)
    );
    for k in 0..hits.len {
        let (j, d) = (hits.j[k] as usize, hits.d(k));
        let v_ij = v_i - vel[j];
        let a = t.ci_v[k] * v_ij + t.ci_d[k] * d;
        let a_j = t.cj_d[k] * d - t.cj_v[k] * v_ij;
        for (axis, (sum, aj)) in sums.iter_mut().zip(t.a_j.iter_mut()).enumerate() {
            sum[k % 4] += a[axis];
            aj[k] = a_j[axis];
        }
    }
}

/// The groups of four candidates of a cell's forward spans after the first (the same for
/// every particle of the cell), flattened into one list so that the search of a particle is
/// one loop rather than a loop per span: a span's end, which comes after a varying number
/// of groups, is a mispredicted branch, and a particle has 12 such spans.
#[derive(Clone, Debug)]
pub(crate) struct Plan {
    len: usize,
    /// The particle count it was built for: its groups lie inside `0..n`.
    n: usize,
    /// Whether the list holds every group (else the search loops over the spans).
    whole: bool,
    /// First candidate of each group.
    k: [u32; PLAN],
    /// The group's span (low byte) and its live candidates (up to 4, second byte).
    meta: [u16; PLAN],
}

/// Groups a [`Plan`] holds: 1024 candidates.
const PLAN: usize = 256;

impl Default for Plan {
    fn default() -> Self {
        Plan {
            len: 0,
            n: 0,
            whole: false,
            k: [0; PLAN],
            meta: [0; PLAN],
        }
    }
}

impl Plan {
    /// The groups of `spans[1..]` (candidates inside `0..n`); groups that would read past
    /// `n` stop the list (the search then loops over the spans).
    fn build(&mut self, spans: &[Span], n: usize) {
        self.len = 0;
        self.n = n;
        self.whole = true;
        for (s, span) in spans.iter().enumerate().skip(1) {
            let (lo, hi) = (span.start as usize, (span.end as usize).min(n));
            let mut k = lo;
            while k < hi {
                if self.len == PLAN || k + 4 > n {
                    self.whole = false;
                    return;
                }
                self.k[self.len] = k as u32;
                self.meta[self.len] = (s as u16) | (((hi - k).min(4) as u16) << 8);
                self.len += 1;
                k += 4;
            }
        }
    }
}

/// Hit masks of the density pass's search kept for the force pass's (AVX2): four bits per
/// group of four candidates, in the order [`gather_spans`] tests them (the own span's groups,
/// then the [`Plan`]'s), so that the force pass, which visits the same pairs over the same
/// positions, copies the density pass's hits instead of testing `r²` again.
#[derive(Debug)]
pub(crate) enum Marks<'m> {
    /// Test `r²`, keep nothing.
    None,
    /// Test `r²` and write the masks here ([`mark_bytes`] long).
    Write(&'m mut [u8]),
    /// Take the hits from these masks, written for the same particle, spans and positions.
    Read(&'m [u8]),
}

/// The bytes of [`Marks`] the search of the particle whose own span starts at `first` needs,
/// or `None` where it keeps none (no plan, or groups that would reach the end of the `n`
/// particles).
#[inline(always)]
pub(crate) fn mark_bytes(
    plan: Option<&Plan>,
    spans: &[Span],
    first: usize,
    n: usize,
) -> Option<usize> {
    let plan = plan.filter(|p| p.whole && p.n <= n)?;
    let end0 = spans.first()?.end as usize;
    if end0 + 3 > n {
        return None;
    }
    Some((end0.saturating_sub(first).div_ceil(4) + plan.len).div_ceil(2))
}

/// The [`Plan`] of a cell's `spans` over `n` particles for the lanes that use one (AVX2
/// without AVX-512), built in `plan`; `None` for the others.
#[inline(always)]
pub(crate) fn plan<'p>(
    lanes: Lanes,
    spans: &[Span],
    n: usize,
    plan: &'p mut Plan,
) -> Option<&'p Plan> {
    if lanes.avx2 && !lanes.avx512 {
        plan.build(spans, n);
        Some(plan)
    } else {
        None
    }
}

/// Hands the partners of the particle at `x` among the candidates of `spans` (the first span
/// from particle `first` on) to `flush`, in order, as [`GridView::gather`] over each span
/// would find them: the same hits with the same `x - x_j` and `r²`. `hits` (empty on entry)
/// goes to `flush` whenever it fills, in whole groups of four, and once more at the end with
/// the rest; it is left empty. With the cell's `plan` ([`plan`]; AVX2 only) the search takes
/// the spans after the first in one loop, and `marks` keeps the hit masks for a second
/// search of the same pairs or takes them from the first ([`Marks`]; other lanes ignore them).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn gather_spans<F: FnMut(&Hits)>(
    lanes: Lanes,
    grid: &GridView<'_>,
    x: DVec3,
    spans: &[Span],
    plan: Option<&Plan>,
    marks: Marks<'_>,
    first: usize,
    pos: &[DVec3],
    hits: &mut Hits,
    flush: &mut F,
) {
    let support2 = grid.spec.support2();
    let _ = (plan, &marks);
    let _ = (lanes, support2);
    #[cfg(target_arch = "x86_64")]
    if lanes.avx512 {
        // SAFETY: `lanes.avx512` comes from `Lanes::detect`, so the CPU has AVX-512 F and VL,
        // and POPCNT.
        unsafe { search::gather_spans_avx512(support2, x, spans, first, pos, hits, flush) };
    } else if lanes.avx2 {
        // SAFETY: `lanes.avx2` comes from `Lanes::detect`, so the CPU has AVX2.
        unsafe {
            search::gather_spans_avx2(support2, x, spans, plan, marks, first, pos, hits, flush)
        };
    } else {
        scalar_spans(grid, x, spans, first, pos, hits, flush);
    }
    #[cfg(not(target_arch = "x86_64"))]
    scalar_spans(grid, x, spans, first, pos, hits, flush);
    flush(hits);
    hits.len = 0;
}

/// [`gather_spans`] by the scalar search.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn scalar_spans<F: FnMut(&Hits)>(
    grid: &GridView<'_>,
    x: DVec3,
    spans: &[Span],
    first: usize,
    pos: &[DVec3],
    hits: &mut Hits,
    flush: &mut F,
) {
    for (s, span) in spans.iter().enumerate() {
        let lo = if s == 0 { first } else { span.start as usize };
        grid.gather(x - span.shift, pos, lo, span.end as usize, hits, flush);
    }
}

/// The kind indices of the hits, their count rounded up to eight, masked into the kind
/// tables; and the one kind they all have, if so (then the indices are not filled in). With
/// a single kind defined, every particle has it and no index is read.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn kind_indices(
    kinds: &crate::kinds::KindTable,
    kind: &[u8],
    hits: &Hits,
) -> ([i32; BATCH], Option<usize>) {
    let mut kj = [0i32; BATCH];
    if kinds.len() <= 1 {
        return (kj, Some(0));
    }
    let n = hits.len.next_multiple_of(8);
    let mut same = true;
    for k in 0..n {
        kj[k] = (kind[hits.j[k] as usize] as usize & (MAX_KINDS - 1)) as i32;
        same &= kj[k] == kj[0];
    }
    (kj, same.then_some(kj[0] as usize))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::{Dim, Domain};
    use crate::grid::{self, GridSpec, MAX_RANGES};
    use proptest::prelude::*;

    /// Runs every search over the forward spans of every particle and checks that they find
    /// the same hits, in the same order, with the same separations, handed over in groups
    /// of four; the AVX2 search also when it takes its hits from the masks it wrote. Returns
    /// whether some particle filled its buffer, and how many took their hits from masks.
    fn compare_searches(
        domain: &Domain,
        dim: Dim,
        pos: &[DVec3],
    ) -> Result<(bool, usize), TestCaseError> {
        let spec = GridSpec::with_reach(domain, dim, 1.0, 2).unwrap();
        let mut pos = pos.to_vec();
        let mut cell_of = std::vec![0u32; pos.len()];
        grid::cell_pass(&spec, &pos, 0, &mut cell_of);
        let mut cell_start = std::vec![0u32; spec.cells() + 1];
        let mut order = std::vec![0u32; pos.len()];
        let ids: std::vec::Vec<u32> = (0..pos.len() as u32).collect();
        grid::sort_pass(&spec, &cell_of, &ids, &mut cell_start, &mut order);
        grid::permute(&mut order, &mut pos);
        grid::permute(&mut order, &mut cell_of);
        let view = GridView {
            spec,
            cell_start: &cell_start,
            cell_of: &cell_of,
        };
        let detected = Lanes::detect();
        // Say which lanes are compared, and make sure a CPU's extensions were used (else the
        // test compares the scalar search with itself).
        std::eprintln!(
            "search lanes: scalar, {}, {}",
            detected.at_most_avx2().name(),
            detected.name()
        );
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            assert!(
                detected.is_vector(),
                "the CPU has AVX2 but the lanes are scalar"
            );
        }
        let mut spans = [Span {
            start: 0,
            end: 0,
            shift: DVec3::ZERO,
        }; MAX_RANGES];
        let mut flushed = false;
        // Particles whose hits were taken from masks (on a CPU with AVX2).
        let mut marked = 0usize;
        for c in 0..spec.cells() {
            let m = view.forward_spans(c, &mut spans);
            for i in cell_start[c] as usize..cell_start[c + 1] as usize {
                let mut found = std::vec::Vec::new();
                let avx2 = detected.at_most_avx2();
                // The masks a search writes (mode 2), read back by the next (mode 3).
                let mut masks = std::vec::Vec::new();
                for (lanes, planned, mode) in [
                    (Lanes::scalar(), false, 0),
                    (avx2, false, 0),
                    (avx2, true, 0),
                    (avx2, true, 2),
                    (avx2, true, 3),
                    (detected, true, 0),
                ] {
                    let mut plan = Plan::default();
                    let plan = if planned {
                        super::plan(lanes, &spans[..m], pos.len(), &mut plan)
                    } else {
                        None
                    };
                    let need = mark_bytes(plan, &spans[..m], i + 1, pos.len());
                    if mode == 2 {
                        // Stale bytes, which the writer must overwrite.
                        masks = std::vec![0xa5u8; need.unwrap_or(0)];
                    }
                    let marks = match (mode, need) {
                        (2, Some(_)) => Marks::Write(&mut masks),
                        (3, Some(_)) => {
                            marked += 1;
                            Marks::Read(&masks)
                        }
                        _ => Marks::None,
                    };
                    let mut groups = std::vec::Vec::new();
                    let mut hits = Hits::default();
                    let mut take = |h: &Hits| {
                        let g: std::vec::Vec<(u32, [u64; 3])> = (0..h.len)
                            .map(|k| {
                                (
                                    h.j[k],
                                    [h.dx[k].to_bits(), h.dy[k].to_bits(), h.dz[k].to_bits()],
                                )
                            })
                            .collect();
                        groups.push(g);
                    };
                    gather_spans(
                        lanes,
                        &view,
                        pos[i],
                        &spans[..m],
                        plan,
                        marks,
                        i + 1,
                        &pos,
                        &mut hits,
                        &mut take,
                    );
                    prop_assert!(groups[..groups.len() - 1].iter().all(|g| g.len() % 4 == 0));
                    flushed |= groups.len() > 1;
                    found.push(groups.concat());
                }
                for other in &found[1..] {
                    prop_assert_eq!(&found[0], other);
                }
            }
        }
        Ok((flushed, marked))
    }

    proptest! {
        #[test]
        fn every_search_finds_the_same_hits(
            pts in proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0), 1..400),
            px in any::<bool>(), py in any::<bool>(), pz in any::<bool>(),
            three in any::<bool>(),
            lx in 0.5f64..6.0, ly in 0.5f64..6.0, lz in 0.5f64..5.0,
        ) {
            let dim = if three { Dim::Three } else { Dim::Two };
            let fit = |l: f64, p: bool| if p { 3.0 + 0.5 * l } else { l };
            let (lx, ly, lz) = (fit(lx, px), fit(ly, py), fit(lz, pz));
            let domain = Domain { lo: DVec3::new(0.5, -1.0, 2.0), hi: DVec3::new(0.5 + lx, -1.0 + ly, 2.0 + lz), periodic: [px, py, pz] };
            let pos: std::vec::Vec<DVec3> = pts.iter().map(|&(a, b, c)| {
                let mut p = domain.lo + DVec3::new(a, b, c) * domain.size();
                if dim == Dim::Two { p.z = 0.0; }
                p
            }).collect();
            compare_searches(&domain, dim, &pos)?;
        }
    }

    #[test]
    fn every_search_agrees_when_the_hit_buffer_fills() {
        // 1000 particles in a cube of side 1.2 (support 1): each has hundreds of partners.
        let domain = Domain {
            lo: DVec3::ZERO,
            hi: DVec3::splat(4.0),
            periodic: [true; 3],
        };
        let mut state = 7u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let pos: std::vec::Vec<DVec3> = (0..1000)
            .map(|_| DVec3::new(next(), next(), next()) * 1.2 + DVec3::splat(1.0))
            .collect();
        assert!(compare_searches(&domain, Dim::Three, &pos).unwrap().0);
    }

    #[test]
    fn hits_taken_from_masks_are_the_searched_ones() {
        // 2000 particles in a periodic box of side 6 (support 1): about 40 partners each,
        // as in a liquid, so most particles keep masks (the rest: near the end of the array).
        let domain = Domain {
            lo: DVec3::ZERO,
            hi: DVec3::splat(6.0),
            periodic: [true; 3],
        };
        let mut state = 11u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let pos: std::vec::Vec<DVec3> = (0..2000)
            .map(|_| DVec3::new(next(), next(), next()) * 6.0)
            .collect();
        let (_, marked) = compare_searches(&domain, Dim::Three, &pos).unwrap();
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            assert!(
                marked > 1500,
                "only {marked} of 2000 particles took hits from masks"
            );
        }
        let _ = marked;
    }
}
