//! The pair arithmetic of the density [9] and force [8] passes, four pairs at a time.
//!
//! The pair passes ([`crate::passes::density_block`], [`crate::passes::forces_block`]) work on
//! batches of hits ([`crate::grid::Hits`]). For each batch this module computes every pair's
//! scalar factors: the kernel `W(r)` [5] and `m_j W` for the density; for the forces the four
//! coefficients of the two accelerations (below), from `r = √r²`, `(1/r) dW/dr`, the
//! pressures [10], the viscosities and the pairwise force's `s_ij cos(1.5 π r/3h)/r` [11].
//! The passes then add them up pair by pair, in order, as before.
//!
//! With AVX2 (found at run time, [`Lanes::detect`]) four pairs share each instruction. The
//! vector code performs the same IEEE operations in the same order as the scalar code
//! ([`crate::kernel::Kernel`], [`crate::pairwise::PairForce`]): `+ - × ÷ √` are correctly
//! rounded in both, no operation is fused (no FMA), and `max(x, 0)` is the scalar `x > 0 ? x :
//! 0`. So the lanes are bitwise equal to the scalar code (tested here on random batches, and
//! end to end by the golden hash of `host/tests/determinism.rs`), and results do not depend on
//! the machine. Without AVX2, or off x86-64, the scalar code runs.
//!
//! The force coefficients of a pair `i, j` (`d = x_i - x_j`, `v_ij = v_i - v_j`, `g = (1/r)
//! dW/dr`, `press = (P_i/ρ_i² + P_j/ρ_j²) g`, `visc = (η_i + η_j)/(ρ_i ρ_j) g`, `pair = s_ij
//! cos(..)/r`):
//!
//! * `a_i += ci_v v_ij + ci_d d` with `ci_v = m_j visc`, `ci_d = pair/m_i - m_j press`;
//! * `a_j += cj_d d - cj_v v_ij` with `cj_d = m_i press - pair/m_j`, `cj_v = m_i visc`.
#![allow(unsafe_code)]

use crate::grid::{GridView, Hits, Span, HIT_CAPACITY as BATCH};
use glam::DVec3;
use crate::kinds::MAX_KINDS;
use crate::passes::Physics;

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
    // cpuid exists on every x86-64 CPU.
    #[allow(unused_unsafe)]
    let (max_leaf, l1) = unsafe { (__cpuid_count(0, 0).eax, __cpuid_count(1, 0)) };
    let (osxsave, avx) = (l1.ecx & (1 << 27) != 0, l1.ecx & (1 << 28) != 0);
    if max_leaf < 7 || !osxsave || !avx {
        return (false, false);
    }
    // SAFETY: OSXSAVE is set, so `xgetbv` exists.
    let xcr0 = unsafe { xcr0() };
    #[allow(unused_unsafe)]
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

/// `W` of the hits (and of the rest of their group of four); adds `m_j W` to `sums`.
///
/// # Safety
/// Every entry of `hits.j`, past `len` too, indexes `kind` (as [`crate::grid::GridView::gather`] leaves
/// them when it scans particles of `kind`'s length).
#[inline(always)]
pub(crate) unsafe fn density_terms(
    lanes: Lanes,
    phys: &Physics,
    kind: &[u8],
    hits: &Hits,
    out: &mut DensityTerms,
    sums: &mut LaneSums,
) {
    #[cfg(target_arch = "x86_64")]
    if lanes.avx2 {
        // SAFETY: `lanes.avx2` comes from `Lanes::detect`, so the CPU has AVX2; the hits
        // index `kind` (the caller's promise).
        unsafe { density_terms_avx2(phys, kind, hits, out, sums) };
        return;
    }
    let _ = lanes;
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
    #[cfg(target_arch = "x86_64")]
    if lanes.avx512 {
        // SAFETY: `lanes.avx512` comes from `Lanes::detect`, so the CPU has AVX-512 F; the
        // hits index the partner arrays (the caller's promise).
        unsafe { force_terms_avx512(phys, side, partners, hits, out) };
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if lanes.avx2 {
        // SAFETY: `lanes.avx2` comes from `Lanes::detect`, so the CPU has AVX2; the hits
        // index the partner arrays (the caller's promise).
        unsafe { force_terms_avx2(phys, side, partners, hits, out) };
        return;
    }
    let _ = lanes;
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
    #[cfg(target_arch = "x86_64")]
    if lanes.avx2 {
        // SAFETY: `lanes.avx2` comes from `Lanes::detect`, so the CPU has AVX2; the hits
        // index `vel` (the caller's promise).
        unsafe { pair_accelerations_avx2(hits, t, v_i, vel, sums) };
        return;
    }
    let _ = lanes;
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

/// # Safety
/// The CPU has AVX2; every `hits.j` indexes `vel`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn pair_accelerations_avx2(
    hits: &Hits,
    t: &mut ForceTerms,
    v_i: DVec3,
    vel: &[DVec3],
    sums: &mut [LaneSums; 3],
) {
    use core::arch::x86_64::*;
    let m = hits.len;
    let v = vel.as_ptr().cast::<f64>();
    let (lane, count) = (_mm256_setr_pd(0.0, 1.0, 2.0, 3.0), _mm256_set1_pd(m as f64));
    let vi = [v_i.x, v_i.y, v_i.z].map(|x| _mm256_set1_pd(x));
    // SAFETY: four f64 each.
    let mut sum = sums.map(|s| unsafe { _mm256_loadu_pd(s.as_ptr()) });
    let mut g = 0;
    while g < m {
        // SAFETY: g + 4 <= HIT_CAPACITY (m <= HIT_CAPACITY, a multiple of 4); the hits index
        // `vel`, three f64 per particle, with 64-bit offsets.
        unsafe {
            let j = _mm256_cvtepu32_epi64(_mm_loadu_si128(hits.j.as_ptr().add(g).cast()));
            let j3 = _mm256_add_epi64(_mm256_add_epi64(j, j), j);
            let vj = [
                _mm256_i64gather_pd::<8>(v, j3),
                _mm256_i64gather_pd::<8>(v.add(1), j3),
                _mm256_i64gather_pd::<8>(v.add(2), j3),
            ];
            let d = [
                _mm256_loadu_pd(hits.dx.as_ptr().add(g)),
                _mm256_loadu_pd(hits.dy.as_ptr().add(g)),
                _mm256_loadu_pd(hits.dz.as_ptr().add(g)),
            ];
            let ci_v = _mm256_loadu_pd(t.ci_v.as_ptr().add(g));
            let ci_d = _mm256_loadu_pd(t.ci_d.as_ptr().add(g));
            let cj_d = _mm256_loadu_pd(t.cj_d.as_ptr().add(g));
            let cj_v = _mm256_loadu_pd(t.cj_v.as_ptr().add(g));
            // Only hits below m add to their lanes; the others add +0, which changes no sum
            // (each starts at +0 and so is never -0).
            let live =
                _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_add_pd(_mm256_set1_pd(g as f64), lane), count);
            for axis in 0..3 {
                let v_ij = _mm256_sub_pd(vi[axis], vj[axis]);
                let a = _mm256_add_pd(_mm256_mul_pd(ci_v, v_ij), _mm256_mul_pd(ci_d, d[axis]));
                sum[axis] = _mm256_add_pd(sum[axis], _mm256_and_pd(live, a));
                let a_j = _mm256_sub_pd(_mm256_mul_pd(cj_d, d[axis]), _mm256_mul_pd(cj_v, v_ij));
                _mm256_storeu_pd(t.a_j[axis].as_mut_ptr().add(g), a_j);
            }
        }
        g += 4;
    }
    for (s, v) in sums.iter_mut().zip(sum) {
        // SAFETY: four f64.
        unsafe { _mm256_storeu_pd(s.as_mut_ptr(), v) };
    }
}

/// Appends to `hits` the partners of the particle at `x` among the candidates of `spans`
/// (the first span from particle `first` on), in order, as [`GridView::gather`] over each
/// span would: the same hits with the same `x - x_j` and `r²`. When `hits` is full it goes to
/// `flush` first.
#[inline(always)]
pub(crate) fn gather_spans<F: FnMut(&Hits)>(
    lanes: Lanes,
    grid: &GridView<'_>,
    x: DVec3,
    spans: &[Span],
    first: usize,
    pos: &[DVec3],
    hits: &mut Hits,
    flush: &mut F,
) {
    #[cfg(target_arch = "x86_64")]
    if lanes.avx512 {
        let support2 = grid.spec.support2();
        // SAFETY: `lanes.avx512` comes from `Lanes::detect`, so the CPU has AVX-512 F and VL,
        // and POPCNT.
        unsafe { gather_spans_avx512(support2, x, spans, first, pos, hits, flush) };
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if lanes.avx2 {
        let support2 = grid.spec.support2();
        // SAFETY: `lanes.avx2` comes from `Lanes::detect`, so the CPU has AVX2.
        unsafe { gather_spans_avx2(support2, x, spans, first, pos, hits, flush) };
        return;
    }
    let _ = lanes;
    for (s, span) in spans.iter().enumerate() {
        let lo = if s == 0 { first } else { span.start as usize };
        grid.gather(x - span.shift, pos, lo, span.end as usize, hits, flush);
    }
}

/// Per 4-bit hit mask: the `f64` lanes of the hits first, as pairs of `f32` lane indices for
/// `vpermps`, and the same for `u32` lanes; and the number of hits.
#[cfg(target_arch = "x86_64")]
const COMPRESS: ([[i32; 8]; 16], [[i32; 8]; 16], [usize; 16]) = {
    let mut wide = [[0i32; 8]; 16];
    let mut narrow = [[0i32; 8]; 16];
    let mut count = [0usize; 16];
    let mut bits = 0;
    while bits < 16 {
        let mut n = 0;
        let mut lane = 0;
        while lane < 4 {
            if bits & (1 << lane) != 0 {
                wide[bits][2 * n] = 2 * lane as i32;
                wide[bits][2 * n + 1] = 2 * lane as i32 + 1;
                narrow[bits][n] = lane as i32;
                n += 1;
            }
            lane += 1;
        }
        count[bits] = n;
        bits += 1;
    }
    (wide, narrow, count)
};

/// # Safety
/// The CPU has AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn gather_spans_avx2<F: FnMut(&Hits)>(
    support2: f64,
    x: DVec3,
    spans: &[Span],
    first: usize,
    pos: &[DVec3],
    hits: &mut Hits,
    flush: &mut F,
) {
    use core::arch::x86_64::*;
    let s2 = _mm256_set1_pd(support2);
    let step = _mm_setr_epi32(0, 1, 2, 3);
    let (wide, narrow, count) = &COMPRESS;
    for (s, span) in spans.iter().enumerate() {
        let lo = if s == 0 { first } else { span.start as usize };
        let hi = (span.end as usize).min(pos.len());
        let xs = x - span.shift;
        let (xv, yv, zv) = (
            _mm256_set1_pd(xs.x),
            _mm256_set1_pd(xs.y),
            _mm256_set1_pd(xs.z),
        );
        let mut k = lo;
        while k < hi {
            if hits.len + 4 > BATCH {
                hits.flush_groups(flush);
            }
            let m = hits.len;
            if k + 4 <= hi {
                // SAFETY: candidates k..k + 4 are in `pos` (hi <= pos.len()), a `DVec3` is
                // three `f64`, and hits m..m + 4 fit (checked above).
                unsafe {
                    let p = pos.as_ptr().add(k).cast::<f64>();
                    // x0 y0 z0 x1 | y1 z1 x2 y2 | z2 x3 y3 z3
                    let (a, b, c) = (
                        _mm256_loadu_pd(p),
                        _mm256_loadu_pd(p.add(4)),
                        _mm256_loadu_pd(p.add(8)),
                    );
                    let u = _mm256_permute2f128_pd::<0x30>(a, b); // x0 y0 x2 y2
                    let v = _mm256_permute2f128_pd::<0x21>(a, c); // z0 x1 z2 x3
                    let w = _mm256_permute2f128_pd::<0x30>(b, c); // y1 z1 y3 z3
                    let dx = _mm256_sub_pd(xv, _mm256_shuffle_pd::<0b1010>(u, v));
                    let dy = _mm256_sub_pd(yv, _mm256_shuffle_pd::<0b0101>(u, w));
                    let dz = _mm256_sub_pd(zv, _mm256_shuffle_pd::<0b1010>(v, w));
                    // r² as `DVec3::dot` rounds it: (dx² + dy²) + dz².
                    let r2 = _mm256_add_pd(
                        _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                        _mm256_mul_pd(dz, dz),
                    );
                    let bits = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(r2, s2)) as usize;
                    let perm = _mm256_loadu_si256(wide[bits].as_ptr().cast());
                    let pack = |v: __m256d| {
                        _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(v), perm))
                    };
                    _mm256_storeu_pd(hits.dx.as_mut_ptr().add(m), pack(dx));
                    _mm256_storeu_pd(hits.dy.as_mut_ptr().add(m), pack(dy));
                    _mm256_storeu_pd(hits.dz.as_mut_ptr().add(m), pack(dz));
                    let j = _mm_add_epi32(_mm_set1_epi32(k as i32), step);
                    let jperm = _mm256_loadu_si256(narrow[bits].as_ptr().cast());
                    let j = _mm256_permutevar8x32_epi32(_mm256_castsi128_si256(j), jperm);
                    _mm_storeu_si128(hits.j.as_mut_ptr().add(m).cast(), _mm256_castsi256_si128(j));
                    hits.len = m + count[bits];
                }
                k += 4;
            } else {
                let d = xs - pos[k];
                let r2 = d.dot(d);
                hits.j[m] = k as u32;
                (hits.dx[m], hits.dy[m], hits.dz[m]) = (d.x, d.y, d.z);
                hits.len = m + (r2 < support2) as usize;
                k += 1;
            }
        }
    }
}

/// [`gather_spans`] eight candidates at a time: the positions deinterleaved by two
/// permutes per axis, the hits packed by `vcompresspd`, and a span's last few candidates
/// read by masked loads, which never touch memory past the span.
///
/// # Safety
/// The CPU has AVX-512 F and VL, and POPCNT.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,popcnt")]
#[allow(clippy::too_many_arguments)]
unsafe fn gather_spans_avx512<F: FnMut(&Hits)>(
    support2: f64,
    x: DVec3,
    spans: &[Span],
    first: usize,
    pos: &[DVec3],
    hits: &mut Hits,
    flush: &mut F,
) {
    use core::arch::x86_64::*;
    let s2 = _mm512_set1_pd(support2);
    let step = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    // Candidates k..k + 8 are 24 f64: a = x0 y0 z0 x1 y1 z1 x2 y2, b = z2 x3 y3 z3 x4 y4 z4 x5,
    // c = y5 z5 x6 y6 z6 x7 y7 z7. Per axis, the first permute takes what a and b hold, the
    // second the rest from c.
    let ab = [
        _mm512_setr_epi64(0, 3, 6, 9, 12, 15, 0, 0),
        _mm512_setr_epi64(1, 4, 7, 10, 13, 0, 0, 0),
        _mm512_setr_epi64(2, 5, 8, 11, 14, 0, 0, 0),
    ];
    let tc = [
        _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 10, 13),
        _mm512_setr_epi64(0, 1, 2, 3, 4, 8, 11, 14),
        _mm512_setr_epi64(0, 1, 2, 3, 4, 9, 12, 15),
    ];
    for (s, span) in spans.iter().enumerate() {
        let lo = if s == 0 { first } else { span.start as usize };
        let hi = (span.end as usize).min(pos.len());
        let xs = x - span.shift;
        let xi = [xs.x, xs.y, xs.z].map(|v| _mm512_set1_pd(v));
        let mut k = lo;
        while k < hi {
            if hits.len + 8 > BATCH {
                hits.flush_groups(flush);
            }
            let m = hits.len;
            // SAFETY: the loads read candidates k..min(k + 8, hi), inside `pos` (hi <=
            // pos.len()), a `DVec3` being three `f64`; masked-off lanes are not read. Hits
            // m..m + 8 fit (checked above).
            unsafe {
                let p = pos.as_ptr().add(k).cast::<f64>();
                let rest = hi - k;
                let (a, b, c, live) = if rest >= 8 {
                    let a = _mm512_loadu_pd(p);
                    (a, _mm512_loadu_pd(p.add(8)), _mm512_loadu_pd(p.add(16)), 0xff)
                } else {
                    let n = 3 * rest as u32;
                    let mask = |skip: u32| ((1u32 << n.saturating_sub(skip).min(8)) - 1) as u8;
                    (
                        _mm512_maskz_loadu_pd(mask(0), p),
                        _mm512_maskz_loadu_pd(mask(8), p.add(8)),
                        _mm512_maskz_loadu_pd(mask(16), p.add(16)),
                        ((1u32 << rest) - 1) as u8,
                    )
                };
                let mut d = [_mm512_setzero_pd(); 3];
                for axis in 0..3 {
                    let t = _mm512_permutex2var_pd(a, ab[axis], b);
                    d[axis] = _mm512_sub_pd(xi[axis], _mm512_permutex2var_pd(t, tc[axis], c));
                }
                // r² as `DVec3::dot` rounds it: (dx² + dy²) + dz².
                let r2 = _mm512_add_pd(
                    _mm512_add_pd(_mm512_mul_pd(d[0], d[0]), _mm512_mul_pd(d[1], d[1])),
                    _mm512_mul_pd(d[2], d[2]),
                );
                let hit = _mm512_mask_cmp_pd_mask::<_CMP_LT_OQ>(live, r2, s2);
                _mm512_storeu_pd(hits.dx.as_mut_ptr().add(m), _mm512_maskz_compress_pd(hit, d[0]));
                _mm512_storeu_pd(hits.dy.as_mut_ptr().add(m), _mm512_maskz_compress_pd(hit, d[1]));
                _mm512_storeu_pd(hits.dz.as_mut_ptr().add(m), _mm512_maskz_compress_pd(hit, d[2]));
                let j = _mm256_add_epi32(_mm256_set1_epi32(k as i32), step);
                _mm256_storeu_si256(
                    hits.j.as_mut_ptr().add(m).cast(),
                    _mm256_maskz_compress_epi32(hit, j),
                );
                hits.len = m + hit.count_ones() as usize;
            }
            k += 8;
        }
    }
}

/// The kind indices of the hits, their count rounded up to eight, masked into the kind
/// tables; and the one kind they all have, if so (then the indices are not filled in). With
/// a single kind defined, every particle has it and no index is read.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn kind_indices(kinds: &crate::kinds::KindTable, kind: &[u8], hits: &Hits) -> ([i32; BATCH], Option<usize>) {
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

/// # Safety
/// The CPU has AVX2; every `hits.j` indexes `kind`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn density_terms_avx2(
    phys: &Physics,
    kind: &[u8],
    hits: &Hits,
    out: &mut DensityTerms,
    sums: &mut LaneSums,
) {
    use core::arch::x86_64::*;
    let m = hits.len;
    let (kj, one_kind) = kind_indices(&phys.kinds, kind, hits);
    let k = &phys.kernel;
    let (inv_h, support, alpha) = (
        _mm256_set1_pd(k.inv_h()),
        _mm256_set1_pd(k.support()),
        _mm256_set1_pd(k.alpha()),
    );
    let (zero, one, two, three) = (
        _mm256_setzero_pd(),
        _mm256_set1_pd(1.0),
        _mm256_set1_pd(2.0),
        _mm256_set1_pd(3.0),
    );
    let (six, fifteen) = (_mm256_set1_pd(6.0), _mm256_set1_pd(15.0));
    let mass = phys.kinds.masses().as_ptr();
    // Partners of one kind (the usual case) take its mass without a gather.
    let k0 = one_kind.unwrap_or(0);
    let m_one = _mm256_set1_pd(phys.kinds.masses()[k0]);
    let one_kind = one_kind.is_some();
    let (lane, count) = (_mm256_setr_pd(0.0, 1.0, 2.0, 3.0), _mm256_set1_pd(m as f64));
    // SAFETY: four f64.
    let mut acc = unsafe { _mm256_loadu_pd(sums.as_ptr()) };
    let mut g = 0;
    while g < m {
        // SAFETY: g + 4 <= BATCH (m <= HIT_CAPACITY, a multiple of 4); kind indices are below
        // MAX_KINDS, the length of the mass table.
        unsafe {
            let r = _mm256_sqrt_pd(r2_of(hits, g));
            let q = _mm256_mul_pd(r, inv_h);
            let a = _mm256_max_pd(_mm256_sub_pd(three, q), zero);
            let b = _mm256_max_pd(_mm256_sub_pd(two, q), zero);
            let c = _mm256_max_pd(_mm256_sub_pd(one, q), zero);
            let sum = _mm256_add_pd(
                _mm256_sub_pd(pow5(a), _mm256_mul_pd(six, pow5(b))),
                _mm256_mul_pd(fifteen, pow5(c)),
            );
            let w = _mm256_mul_pd(alpha, sum);
            // W = 0 from r = 3h on.
            let w = _mm256_andnot_pd(_mm256_cmp_pd::<_CMP_GE_OQ>(r, support), w);
            let m_j = if one_kind {
                m_one
            } else {
                _mm256_i32gather_pd::<8>(mass, _mm_loadu_si128(kj.as_ptr().add(g).cast()))
            };
            _mm256_storeu_pd(out.w.as_mut_ptr().add(g), w);
            // Only hits below m add to their lanes; the others add +0, which changes no sum
            // (each starts at +0 and so is never -0).
            let live = _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_add_pd(_mm256_set1_pd(g as f64), lane), count);
            acc = _mm256_add_pd(acc, _mm256_and_pd(live, _mm256_mul_pd(m_j, w)));
        }
        g += 4;
    }
    // SAFETY: four f64.
    unsafe { _mm256_storeu_pd(sums.as_mut_ptr(), acc) };
}

/// # Safety
/// The CPU has AVX2; every `hits.j` indexes the partner arrays.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn force_terms_avx2(
    phys: &Physics,
    side: &Side,
    partners: &Partners<'_>,
    hits: &Hits,
    out: &mut ForceTerms,
) {
    use core::arch::x86_64::*;
    let m = hits.len;
    let (kj, one_kind) = kind_indices(&phys.kinds, partners.kind, hits);
    let kern = &phys.kernel;
    let pf = &phys.pair;
    let set = |x: f64| _mm256_set1_pd(x);
    let (inv_h, support, dw_factor) = (
        set(kern.inv_h()),
        set(kern.support()),
        set(kern.dw_dr_factor()),
    );
    let (pair_support, wavenumber, per_radian) =
        (set(pf.support()), set(pf.wavenumber()), set(pf.per_radian()));
    let (zero, one, two, three) = (_mm256_setzero_pd(), set(1.0), set(2.0), set(3.0));
    let (six, fifteen, tiny) = (set(6.0), set(15.0), set(f64::MIN_POSITIVE));
    let [c1, c2, c3] = crate::pairwise::COS_SERIES.map(set);
    let [s1, s2, s3] = crate::pairwise::SIN_SERIES.map(set);
    let (p_i, eta_i, inv_rho_i) = (set(side.p_over_rho2), set(side.eta), set(side.inv_rho));
    let (m_i, inv_m_i) = (set(side.m), set(side.inv_m));
    let kinds = &phys.kinds;
    let (mass, inv_mass, visc_of, strength) = (
        kinds.masses().as_ptr(),
        kinds.inv_masses().as_ptr(),
        kinds.viscosities().as_ptr(),
        kinds.strengths(side.kind).as_ptr(),
    );
    // Partners of one kind (the usual case) take its constants without gathers.
    let k0 = one_kind.unwrap_or(0);
    let one_kind = one_kind.is_some();
    let (m_one, inv_m_one, eta_one, s_one) = (
        set(kinds.masses()[k0]),
        set(kinds.inv_masses()[k0]),
        set(kinds.viscosities()[k0]),
        set(kinds.strengths(side.kind)[k0]),
    );
    let table = pf.table().as_ptr().cast::<f64>();
    let width = set(pf.width());
    let (half, last) = (set(0.5), _mm_set1_epi32(crate::pairwise::TABLE as i32 - 1));
    let (pres, inv_rho) = (partners.pres.as_ptr(), partners.inv_rho.as_ptr());
    let mut g = 0;
    while g < m {
        // SAFETY: g + 4 <= HIT_CAPACITY (m <= HIT_CAPACITY, a multiple of 4); the hits index
        // the partner arrays, kind indices are below MAX_KINDS (the kind tables' length), and
        // table indices are clamped to the table.
        unsafe {
            let r = _mm256_sqrt_pd(r2_of(hits, g));
            let inv_r = _mm256_div_pd(one, _mm256_max_pd(r, tiny));
            // (1/r) dW/dr [5].
            let q = _mm256_mul_pd(r, inv_h);
            let a = _mm256_max_pd(_mm256_sub_pd(three, q), zero);
            let b = _mm256_max_pd(_mm256_sub_pd(two, q), zero);
            let c = _mm256_max_pd(_mm256_sub_pd(one, q), zero);
            let sum = _mm256_add_pd(
                _mm256_sub_pd(pow4(a), _mm256_mul_pd(six, pow4(b))),
                _mm256_mul_pd(fifteen, pow4(c)),
            );
            let dw = _mm256_mul_pd(dw_factor, sum);
            let dw = _mm256_andnot_pd(_mm256_cmp_pd::<_CMP_GE_OQ>(r, support), dw);
            let gr = _mm256_mul_pd(dw, inv_r);
            // Pressure [8], [10].
            let j = _mm_loadu_si128(hits.j.as_ptr().add(g).cast());
            let inv_rho_j = _mm256_i32gather_pd::<8>(inv_rho, j);
            let p_j = _mm256_mul_pd(
                _mm256_mul_pd(_mm256_i32gather_pd::<8>(pres, j), inv_rho_j),
                inv_rho_j,
            );
            let press = _mm256_mul_pd(_mm256_add_pd(p_i, p_j), gr);
            // The pairwise force [11]: cos θ from the table and its series. The interval's
            // centre is computed as the table computed it.
            let theta = _mm256_mul_pd(wavenumber, r);
            let t = _mm256_cvttpd_epi32(_mm256_mul_pd(theta, per_radian));
            let t = _mm_min_epi32(_mm_max_epi32(t, _mm_setzero_si128()), last);
            let t3 = _mm_add_epi32(_mm_add_epi32(t, t), t);
            let centre = _mm256_mul_pd(_mm256_add_pd(_mm256_cvtepi32_pd(t), half), width);
            let cos_a = _mm256_i32gather_pd::<8>(table.add(1), t3);
            let sin_a = _mm256_i32gather_pd::<8>(table.add(2), t3);
            let v = _mm256_sub_pd(theta, centre);
            let v2 = _mm256_mul_pd(v, v);
            let cos_v_1 = _mm256_mul_pd(
                v2,
                _mm256_add_pd(c1, _mm256_mul_pd(v2, _mm256_add_pd(c2, _mm256_mul_pd(v2, c3)))),
            );
            let sin_v = _mm256_mul_pd(
                v,
                _mm256_add_pd(
                    one,
                    _mm256_mul_pd(
                        v2,
                        _mm256_add_pd(s1, _mm256_mul_pd(v2, _mm256_add_pd(s2, _mm256_mul_pd(v2, s3)))),
                    ),
                ),
            );
            let cos = _mm256_add_pd(
                cos_a,
                _mm256_sub_pd(_mm256_mul_pd(cos_a, cos_v_1), _mm256_mul_pd(sin_a, sin_v)),
            );
            let profile = _mm256_and_pd(_mm256_cmp_pd::<_CMP_LE_OQ>(r, pair_support), cos);
            let (m_j, inv_m_j, eta_j, s_ij) = if one_kind {
                (m_one, inv_m_one, eta_one, s_one)
            } else {
                let ki = _mm_loadu_si128(kj.as_ptr().add(g).cast());
                (
                    _mm256_i32gather_pd::<8>(mass, ki),
                    _mm256_i32gather_pd::<8>(inv_mass, ki),
                    _mm256_i32gather_pd::<8>(visc_of, ki),
                    _mm256_i32gather_pd::<8>(strength, ki),
                )
            };
            let pair = _mm256_mul_pd(_mm256_mul_pd(s_ij, profile), inv_r);
            // Morris viscosity [8].
            let visc = _mm256_mul_pd(
                _mm256_mul_pd(_mm256_mul_pd(_mm256_add_pd(eta_i, eta_j), inv_rho_i), inv_rho_j),
                gr,
            );
            let ci_d = _mm256_sub_pd(_mm256_mul_pd(inv_m_i, pair), _mm256_mul_pd(m_j, press));
            let cj_d = _mm256_sub_pd(_mm256_mul_pd(m_i, press), _mm256_mul_pd(inv_m_j, pair));
            _mm256_storeu_pd(out.ci_v.as_mut_ptr().add(g), _mm256_mul_pd(m_j, visc));
            _mm256_storeu_pd(out.ci_d.as_mut_ptr().add(g), ci_d);
            _mm256_storeu_pd(out.cj_d.as_mut_ptr().add(g), cj_d);
            _mm256_storeu_pd(out.cj_v.as_mut_ptr().add(g), _mm256_mul_pd(m_i, visc));
        }
        g += 4;
    }
}

/// [`force_terms`] eight hits at a time: the AVX2 code's operations on AVX-512 registers.
///
/// # Safety
/// The CPU has AVX-512 F; every `hits.j` indexes the partner arrays.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn force_terms_avx512(
    phys: &Physics,
    side: &Side,
    partners: &Partners<'_>,
    hits: &Hits,
    out: &mut ForceTerms,
) {
    use core::arch::x86_64::*;
    let m = hits.len;
    let (kj, one_kind) = kind_indices(&phys.kinds, partners.kind, hits);
    let kern = &phys.kernel;
    let pf = &phys.pair;
    let set = |x: f64| _mm512_set1_pd(x);
    let (inv_h, support, dw_factor) = (
        set(kern.inv_h()),
        set(kern.support()),
        set(kern.dw_dr_factor()),
    );
    let (pair_support, wavenumber, per_radian) =
        (set(pf.support()), set(pf.wavenumber()), set(pf.per_radian()));
    let (zero, one, two, three) = (_mm512_setzero_pd(), set(1.0), set(2.0), set(3.0));
    let (six, fifteen, tiny) = (set(6.0), set(15.0), set(f64::MIN_POSITIVE));
    let [c1, c2, c3] = crate::pairwise::COS_SERIES.map(set);
    let [s1, s2, s3] = crate::pairwise::SIN_SERIES.map(set);
    let (p_i, eta_i, inv_rho_i) = (set(side.p_over_rho2), set(side.eta), set(side.inv_rho));
    let (m_i, inv_m_i) = (set(side.m), set(side.inv_m));
    let kinds = &phys.kinds;
    let (mass, inv_mass, visc_of, strength) = (
        kinds.masses().as_ptr(),
        kinds.inv_masses().as_ptr(),
        kinds.viscosities().as_ptr(),
        kinds.strengths(side.kind).as_ptr(),
    );
    // Partners of one kind (the usual case) take its constants without gathers.
    let k0 = one_kind.unwrap_or(0);
    let one_kind = one_kind.is_some();
    let (m_one, inv_m_one, eta_one, s_one) = (
        set(kinds.masses()[k0]),
        set(kinds.inv_masses()[k0]),
        set(kinds.viscosities()[k0]),
        set(kinds.strengths(side.kind)[k0]),
    );
    let table = pf.table().as_ptr().cast::<f64>();
    let width = set(pf.width());
    let (half, last) = (set(0.5), _mm256_set1_epi32(crate::pairwise::TABLE as i32 - 1));
    let (pres, inv_rho) = (partners.pres.as_ptr(), partners.inv_rho.as_ptr());
    let mut g = 0;
    while g < m {
        // SAFETY: g + 8 <= HIT_CAPACITY (m <= HIT_CAPACITY, a multiple of 8); the hits index
        // the partner arrays, kind indices are below MAX_KINDS (the kind tables' length), and
        // table indices are clamped to the table.
        unsafe {
            let r = _mm512_sqrt_pd(r2_of8(hits, g));
            let inv_r = _mm512_div_pd(one, _mm512_max_pd(r, tiny));
            // (1/r) dW/dr [5].
            let q = _mm512_mul_pd(r, inv_h);
            let a = _mm512_max_pd(_mm512_sub_pd(three, q), zero);
            let b = _mm512_max_pd(_mm512_sub_pd(two, q), zero);
            let c = _mm512_max_pd(_mm512_sub_pd(one, q), zero);
            let sum = _mm512_add_pd(
                _mm512_sub_pd(pow4_8(a), _mm512_mul_pd(six, pow4_8(b))),
                _mm512_mul_pd(fifteen, pow4_8(c)),
            );
            let dw = _mm512_mul_pd(dw_factor, sum);
            let dw = _mm512_maskz_mov_pd(_mm512_cmp_pd_mask::<_CMP_LT_OQ>(r, support), dw);
            let gr = _mm512_mul_pd(dw, inv_r);
            // Pressure [8], [10].
            let j = _mm256_loadu_si256(hits.j.as_ptr().add(g).cast());
            let inv_rho_j = _mm512_i32gather_pd::<8>(j, inv_rho);
            let p_j = _mm512_mul_pd(
                _mm512_mul_pd(_mm512_i32gather_pd::<8>(j, pres), inv_rho_j),
                inv_rho_j,
            );
            let press = _mm512_mul_pd(_mm512_add_pd(p_i, p_j), gr);
            // The pairwise force [11]: cos θ from the table and its series. The interval's
            // centre is computed as the table computed it.
            let theta = _mm512_mul_pd(wavenumber, r);
            let t = _mm512_cvttpd_epi32(_mm512_mul_pd(theta, per_radian));
            let t = _mm256_min_epi32(_mm256_max_epi32(t, _mm256_setzero_si256()), last);
            let t3 = _mm256_add_epi32(_mm256_add_epi32(t, t), t);
            let centre = _mm512_mul_pd(_mm512_add_pd(_mm512_cvtepi32_pd(t), half), width);
            let cos_a = _mm512_i32gather_pd::<8>(t3, table.add(1));
            let sin_a = _mm512_i32gather_pd::<8>(t3, table.add(2));
            let v = _mm512_sub_pd(theta, centre);
            let v2 = _mm512_mul_pd(v, v);
            let cos_v_1 = _mm512_mul_pd(
                v2,
                _mm512_add_pd(c1, _mm512_mul_pd(v2, _mm512_add_pd(c2, _mm512_mul_pd(v2, c3)))),
            );
            let sin_v = _mm512_mul_pd(
                v,
                _mm512_add_pd(
                    one,
                    _mm512_mul_pd(
                        v2,
                        _mm512_add_pd(s1, _mm512_mul_pd(v2, _mm512_add_pd(s2, _mm512_mul_pd(v2, s3)))),
                    ),
                ),
            );
            let cos = _mm512_add_pd(
                cos_a,
                _mm512_sub_pd(_mm512_mul_pd(cos_a, cos_v_1), _mm512_mul_pd(sin_a, sin_v)),
            );
            let profile = _mm512_maskz_mov_pd(_mm512_cmp_pd_mask::<_CMP_LE_OQ>(r, pair_support), cos);
            let (m_j, inv_m_j, eta_j, s_ij) = if one_kind {
                (m_one, inv_m_one, eta_one, s_one)
            } else {
                let ki = _mm256_loadu_si256(kj.as_ptr().add(g).cast());
                (
                    _mm512_i32gather_pd::<8>(ki, mass),
                    _mm512_i32gather_pd::<8>(ki, inv_mass),
                    _mm512_i32gather_pd::<8>(ki, visc_of),
                    _mm512_i32gather_pd::<8>(ki, strength),
                )
            };
            let pair = _mm512_mul_pd(_mm512_mul_pd(s_ij, profile), inv_r);
            // Morris viscosity [8].
            let visc = _mm512_mul_pd(
                _mm512_mul_pd(_mm512_mul_pd(_mm512_add_pd(eta_i, eta_j), inv_rho_i), inv_rho_j),
                gr,
            );
            let ci_d = _mm512_sub_pd(_mm512_mul_pd(inv_m_i, pair), _mm512_mul_pd(m_j, press));
            let cj_d = _mm512_sub_pd(_mm512_mul_pd(m_i, press), _mm512_mul_pd(inv_m_j, pair));
            _mm512_storeu_pd(out.ci_v.as_mut_ptr().add(g), _mm512_mul_pd(m_j, visc));
            _mm512_storeu_pd(out.ci_d.as_mut_ptr().add(g), ci_d);
            _mm512_storeu_pd(out.cj_d.as_mut_ptr().add(g), cj_d);
            _mm512_storeu_pd(out.cj_v.as_mut_ptr().add(g), _mm512_mul_pd(m_i, visc));
        }
        g += 8;
    }
}

/// `r²` of hits `g..g + 8` as the search rounds it: `(dx² + dy²) + dz²`.
///
/// # Safety
/// `g + 8 <= HIT_CAPACITY`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn r2_of8(hits: &Hits, g: usize) -> core::arch::x86_64::__m512d {
    use core::arch::x86_64::*;
    // SAFETY: the caller's promise.
    let (dx, dy, dz) = unsafe {
        (
            _mm512_loadu_pd(hits.dx.as_ptr().add(g)),
            _mm512_loadu_pd(hits.dy.as_ptr().add(g)),
            _mm512_loadu_pd(hits.dz.as_ptr().add(g)),
        )
    };
    _mm512_add_pd(
        _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
        _mm512_mul_pd(dz, dz),
    )
}

/// `x⁴` as the scalar kernel rounds it: `(x²)²`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
fn pow4_8(x: core::arch::x86_64::__m512d) -> core::arch::x86_64::__m512d {
    use core::arch::x86_64::_mm512_mul_pd;
    let x2 = _mm512_mul_pd(x, x);
    _mm512_mul_pd(x2, x2)
}

/// `r²` of hits `g..g + 4` as the search rounds it: `(dx² + dy²) + dz²`.
///
/// # Safety
/// `g + 4 <= HIT_CAPACITY`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn r2_of(hits: &Hits, g: usize) -> core::arch::x86_64::__m256d {
    use core::arch::x86_64::*;
    // SAFETY: the caller's promise.
    let (dx, dy, dz) = unsafe {
        (
            _mm256_loadu_pd(hits.dx.as_ptr().add(g)),
            _mm256_loadu_pd(hits.dy.as_ptr().add(g)),
            _mm256_loadu_pd(hits.dz.as_ptr().add(g)),
        )
    };
    _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
        _mm256_mul_pd(dz, dz),
    )
}

/// `x⁴` as the scalar kernel rounds it: `(x²)²`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn pow4(x: core::arch::x86_64::__m256d) -> core::arch::x86_64::__m256d {
    use core::arch::x86_64::_mm256_mul_pd;
    let x2 = _mm256_mul_pd(x, x);
    _mm256_mul_pd(x2, x2)
}

/// `x⁵` as the scalar kernel rounds it: `x⁴ x`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn pow5(x: core::arch::x86_64::__m256d) -> core::arch::x86_64::__m256d {
    core::arch::x86_64::_mm256_mul_pd(pow4(x), x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::{Dim, Domain};
    use crate::grid::{self, GridSpec, MAX_RANGES};
    use proptest::prelude::*;

    /// Runs every search over the forward spans of every particle and checks that they find
    /// the same hits, in the same order, with the same separations, handed over in groups
    /// of four. Returns whether some particle filled its buffer.
    fn compare_searches(domain: &Domain, dim: Dim, pos: &[DVec3]) -> Result<bool, TestCaseError> {
        let spec = GridSpec::with_reach(domain, dim, 1.0, 2).unwrap();
        let mut pos = pos.to_vec();
        let mut cell_of = std::vec![0u32; pos.len()];
        grid::cell_pass(&spec, &pos, 0, &mut cell_of);
        let mut cell_start = std::vec![0u32; spec.cells() + 1];
        let mut order = std::vec![0u32; pos.len()];
        grid::sort_pass(&spec, &cell_of, &mut cell_start, &mut order);
        grid::permute(&mut order, &mut pos);
        grid::permute(&mut order, &mut cell_of);
        let view = GridView { spec, cell_start: &cell_start, cell_of: &cell_of };
        let detected = Lanes::detect();
        let mut spans = [Span { start: 0, end: 0, shift: DVec3::ZERO }; MAX_RANGES];
        let mut flushed = false;
        for c in 0..spec.cells() {
            let m = view.forward_spans(c, &mut spans);
            for i in cell_start[c] as usize..cell_start[c + 1] as usize {
                let mut found = std::vec::Vec::new();
                for lanes in [Lanes::scalar(), detected.at_most_avx2(), detected] {
                    let mut groups = std::vec::Vec::new();
                    let mut hits = Hits::default();
                    let mut take = |h: &Hits| {
                        let g: std::vec::Vec<(u32, [u64; 3])> = (0..h.len)
                            .map(|k| (h.j[k], [h.dx[k].to_bits(), h.dy[k].to_bits(), h.dz[k].to_bits()]))
                            .collect();
                        groups.push(g);
                    };
                    gather_spans(lanes, &view, pos[i], &spans[..m], i + 1, &pos, &mut hits, &mut take);
                    take(&hits);
                    prop_assert!(groups[..groups.len() - 1].iter().all(|g| g.len() % 4 == 0));
                    flushed |= groups.len() > 1;
                    found.push(groups.concat());
                }
                prop_assert_eq!(&found[0], &found[1]);
                prop_assert_eq!(&found[0], &found[2]);
            }
        }
        Ok(flushed)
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
        let domain = Domain { lo: DVec3::ZERO, hi: DVec3::splat(4.0), periodic: [true; 3] };
        let mut state = 7u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let pos: std::vec::Vec<DVec3> =
            (0..1000).map(|_| DVec3::new(next(), next(), next()) * 1.2 + DVec3::splat(1.0)).collect();
        assert!(compare_searches(&domain, Dim::Three, &pos).unwrap());
    }
}
