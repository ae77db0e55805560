//! The neighbour search of the pair passes in vector lanes ([`super::gather_spans`]): four
//! candidates at a time with AVX2, eight with AVX-512. Both find the hits of the scalar
//! search ([`crate::grid::GridView::gather`]) in its order, with the same separations: the
//! distance arithmetic is the same IEEE operations, and only the packing of the hits into
//! the buffer differs.

use super::{Hits, HIT_CAPACITY as BATCH};
use super::{Marks, Plan};
use crate::grid::{Span, MAX_RANGES};
#[cfg(target_arch = "x86_64")]
use core::arch::x86_64::*;
use glam::DVec3;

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
        let mut lane: i32 = 0;
        while lane < 4 {
            if bits & (1 << lane) != 0 {
                wide[bits][2 * n] = 2 * lane;
                wide[bits][2 * n + 1] = 2 * lane + 1;
                narrow[bits][n] = lane;
                n += 1;
            }
            lane += 1;
        }
        count[bits] = n;
        bits += 1;
    }
    (wide, narrow, count)
};

/// The separations `xs - x_j` of candidates `k..k + 4` by axis.
///
/// # Safety
/// The CPU has AVX2; candidates `k..k + 4` are in the array at `p` (three `f64` each).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn diff4(p: *const f64, k: usize, xs: &[__m256d; 3]) -> [__m256d; 3] {
    // SAFETY: the caller's promise.
    unsafe {
        let p = p.add(3 * k);
        // x0 y0 z0 x1 | y1 z1 x2 y2 | z2 x3 y3 z3
        let (a, b, c) = (
            _mm256_loadu_pd(p),
            _mm256_loadu_pd(p.add(4)),
            _mm256_loadu_pd(p.add(8)),
        );
        let u = _mm256_permute2f128_pd::<0x30>(a, b); // x0 y0 x2 y2
        let v = _mm256_permute2f128_pd::<0x21>(a, c); // z0 x1 z2 x3
        let w = _mm256_permute2f128_pd::<0x30>(b, c); // y1 z1 y3 z3
        [
            _mm256_sub_pd(xs[0], _mm256_shuffle_pd::<0b1010>(u, v)),
            _mm256_sub_pd(xs[1], _mm256_shuffle_pd::<0b0101>(u, w)),
            _mm256_sub_pd(xs[2], _mm256_shuffle_pd::<0b1010>(v, w)),
        ]
    }
}

/// Which of the first `live` separations `d` are within the support (`r² < support²`, with
/// `r²` rounded as `DVec3::dot` does: `(dx² + dy²) + dz²`), as bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn hit_bits(d: &[__m256d; 3], s2: __m256d, live: usize) -> usize {
    let r2 = _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(d[0], d[0]), _mm256_mul_pd(d[1], d[1])),
        _mm256_mul_pd(d[2], d[2]),
    );
    _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(r2, s2)) as usize & ((1usize << live) - 1)
}

/// Appends the candidates of `bits` among `k..k + 4` (separations `d`) to `hits`. The
/// unused entries of `hits.j` past the new length are `k`, an index into `pos`.
///
/// # Safety
/// The CPU has AVX2; `hits.len + 4 <= BATCH`; `bits < 16`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn pack4(d: &[__m256d; 3], k: usize, bits: usize, hits: &mut Hits) {
    let (wide, narrow, count) = &COMPRESS;
    let m = hits.len;
    // SAFETY: hits m..m + 4 fit (the caller's promise).
    unsafe {
        let perm = _mm256_loadu_si256(wide[bits].as_ptr().cast());
        let pack =
            |v: __m256d| _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(v), perm));
        _mm256_storeu_pd(hits.dx.as_mut_ptr().add(m), pack(d[0]));
        _mm256_storeu_pd(hits.dy.as_mut_ptr().add(m), pack(d[1]));
        _mm256_storeu_pd(hits.dz.as_mut_ptr().add(m), pack(d[2]));
        // The hits' indices: k plus the hit lanes, packed by the table (no permute).
        let lanes = _mm_loadu_si128(narrow[bits].as_ptr().cast());
        let j = _mm_add_epi32(_mm_set1_epi32(k as i32), lanes);
        _mm_storeu_si128(hits.j.as_mut_ptr().add(m).cast(), j);
    }
    hits.len = m + count[bits];
}

/// A particle's hit masks written four bits per group of candidates, in group order
/// ([`Marks`]).
struct MarkOut<'m> {
    out: &'m mut [u8],
    g: usize,
}

impl MarkOut<'_> {
    #[inline(always)]
    fn put(&mut self, bits: usize) {
        let b = self.g >> 1;
        if self.g & 1 == 0 {
            self.out[b] = bits as u8;
        } else {
            self.out[b] |= (bits as u8) << 4;
        }
        self.g += 1;
    }
}

/// The bits of group `g` in masks written by [`MarkOut`].
#[inline(always)]
fn mark_at(marks: &[u8], g: usize) -> usize {
    ((marks[g >> 1] >> ((g & 1) * 4)) & 15) as usize
}

/// The candidates `lo..hi` of one span seen from `xs`, four at a time; the last group reads
/// past `hi` (masked off) while inside `pos`, and the very end of `pos` one by one. With
/// `out`, each group's bits are also written there (the caller makes sure no candidate is
/// then taken one by one).
///
/// # Safety
/// The CPU has AVX2; `hi <= pos.len()`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
#[allow(clippy::too_many_arguments)]
unsafe fn span4<F: FnMut(&Hits)>(
    support2: f64,
    xs: DVec3,
    lo: usize,
    hi: usize,
    pos: &[DVec3],
    hits: &mut Hits,
    flush: &mut F,
    mut out: Option<&mut MarkOut<'_>>,
) {
    let s2 = _mm256_set1_pd(support2);
    let xv = [xs.x, xs.y, xs.z].map(|v| _mm256_set1_pd(v));
    let (n, p) = (pos.len(), pos.as_ptr().cast::<f64>());
    let mut k = lo;
    while k < hi {
        if hits.len + 4 > BATCH {
            hits.flush_groups(flush);
        }
        if k + 4 <= n {
            // SAFETY: k + 4 <= pos.len(), and the hits have room (flushed above).
            unsafe {
                let d = diff4(p, k, &xv);
                let bits = hit_bits(&d, s2, (hi - k).min(4));
                pack4(&d, k, bits, hits);
                if let Some(out) = out.as_deref_mut() {
                    out.put(bits);
                }
            }
            k += 4;
        } else {
            let m = hits.len;
            let d = xs - pos[k];
            let r2 = d.dot(d);
            hits.j[m] = k as u32;
            (hits.dx[m], hits.dy[m], hits.dz[m]) = (d.x, d.y, d.z);
            hits.len = m + (r2 < support2) as usize;
            k += 1;
        }
    }
}

/// [`super::gather_spans`] four candidates at a time; with a whole `plan` of `spans`, the
/// spans after the first in one loop. With [`Marks::Write`] (and a plan), each group's hit
/// bits are also written to the marks; with [`Marks::Read`] they are taken from there instead
/// of testing `r²` (the marks being those this search wrote for the same particle, spans
/// and positions), which gives the same hits with the same separations.
///
/// # Safety
/// The CPU has AVX2. (A `plan` of other spans gives wrong hits but reads only inside
/// `pos`: it is used only when built for at most `pos.len()` particles.)
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn gather_spans_avx2<F: FnMut(&Hits)>(
    support2: f64,
    x: DVec3,
    spans: &[Span],
    plan: Option<&Plan>,
    marks: Marks<'_>,
    first: usize,
    pos: &[DVec3],
    hits: &mut Hits,
    flush: &mut F,
) {
    let n = pos.len();
    let Some(span0) = spans.first() else {
        return;
    };
    let end0 = (span0.end as usize).min(n);
    let plan = match plan {
        Some(plan) if plan.whole && plan.n <= n => plan,
        _ => {
            for (s, span) in spans.iter().enumerate() {
                let lo = if s == 0 { first } else { span.start as usize };
                let hi = (span.end as usize).min(n);
                // SAFETY: the CPU has AVX2; the span's end is clamped into `pos`.
                unsafe { span4(support2, x - span.shift, lo, hi, pos, hits, flush, None) };
            }
            return;
        }
    };
    // Marks only where every group of the own span is a whole vector ([`super::mark_bytes`]).
    let marks = if end0 + 3 <= n { marks } else { Marks::None };
    let p = pos.as_ptr().cast::<f64>();
    // The point seen from each span (its image shift subtracted), as the scalar search
    // computes it.
    let mut xs = [[0.0f64; 3]; MAX_RANGES];
    for (o, span) in xs.iter_mut().zip(spans) {
        let p = x - span.shift;
        *o = [p.x, p.y, p.z];
    }
    if let Marks::Read(marks) = marks {
        let mut g = 0;
        let x0v = xs[0].map(|v| _mm256_set1_pd(v));
        let mut k = first;
        while k < end0 {
            if hits.len + 4 > BATCH {
                hits.flush_groups(flush);
            }
            // SAFETY: k + 4 <= end0 + 3 <= n; the hits have room (flushed above), and
            // `mark_at` is bounds-checked.
            unsafe { pack4(&diff4(p, k, &x0v), k, mark_at(marks, g), hits) };
            g += 1;
            k += 4;
        }
        for c in 0..plan.len {
            if hits.len + 4 > BATCH {
                hits.flush_groups(flush);
            }
            let (k, meta) = (plan.k[c] as usize, plan.meta[c] as usize);
            let xv = xs[meta & 0xff].map(|v| _mm256_set1_pd(v));
            // SAFETY: the plan's groups lie inside `pos` (`Plan::build`), and the hits have
            // room (flushed above).
            unsafe { pack4(&diff4(p, k, &xv), k, mark_at(marks, g), hits) };
            g += 1;
        }
        return;
    }
    let mut out = match marks {
        Marks::Write(out) => Some(MarkOut { out, g: 0 }),
        _ => None,
    };
    // SAFETY: the CPU has AVX2; the span's end is clamped into `pos`.
    unsafe {
        span4(
            support2,
            x - span0.shift,
            first,
            end0,
            pos,
            hits,
            flush,
            out.as_mut(),
        )
    };
    let s2 = _mm256_set1_pd(support2);
    for c in 0..plan.len {
        if hits.len + 4 > BATCH {
            hits.flush_groups(flush);
        }
        let (k, meta) = (plan.k[c] as usize, plan.meta[c] as usize);
        let xv = xs[meta & 0xff].map(|v| _mm256_set1_pd(v));
        // SAFETY: the plan's groups lie inside `pos` (`Plan::build`), and the hits have room
        // (flushed above).
        unsafe {
            let d = diff4(p, k, &xv);
            let bits = hit_bits(&d, s2, meta >> 8);
            pack4(&d, k, bits, hits);
            if let Some(out) = out.as_mut() {
                out.put(bits);
            }
        }
    }
}

/// [`super::gather_spans`] eight candidates at a time: the positions deinterleaved by two
/// blends and a permute per axis, the hits packed by `vcompresspd`, and a span's last few
/// candidates read by masked loads, which never touch memory past the span.
///
/// # Safety
/// The CPU has AVX-512 F and VL, and POPCNT.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,popcnt")]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn gather_spans_avx512<F: FnMut(&Hits)>(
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
    let (step, eight) = (
        _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
        _mm256_set1_epi32(8),
    );
    // Candidates k..k + 8 are 24 f64: a = x0 y0 z0 x1 y1 z1 x2 y2, b = z2 x3 y3 z3 x4 y4 z4 x5,
    // c = y5 z5 x6 y6 z6 x7 y7 z7. Each axis's eight values sit at distinct lanes of a, b and
    // c (x at 0 3 6 of a, 1 4 7 of b, 2 5 of c), so two blends gather them into one register
    // and one permute puts them in order: cheaper than two two-source permutes.
    let from = [(0x92u8, 0x24u8), (0x24, 0x49), (0x49, 0x92)];
    let order = [
        _mm512_setr_epi64(0, 3, 6, 1, 4, 7, 2, 5),
        _mm512_setr_epi64(1, 4, 7, 2, 5, 0, 3, 6),
        _mm512_setr_epi64(2, 5, 0, 3, 6, 1, 4, 7),
    ];
    for (s, span) in spans.iter().enumerate() {
        let lo = if s == 0 { first } else { span.start as usize };
        let hi = (span.end as usize).min(pos.len());
        let xs = x - span.shift;
        let xi = [xs.x, xs.y, xs.z].map(|v| _mm512_set1_pd(v));
        let mut k = lo;
        // The candidates' indices, stepped along (a broadcast per batch would take the
        // shuffle port the compresses need).
        let mut j = _mm256_add_epi32(_mm256_set1_epi32(k as i32), step);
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
                    (
                        a,
                        _mm512_loadu_pd(p.add(8)),
                        _mm512_loadu_pd(p.add(16)),
                        0xff,
                    )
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
                    let (kb, kc) = from[axis];
                    let mixed = _mm512_mask_blend_pd(kc, _mm512_mask_blend_pd(kb, a, b), c);
                    d[axis] = _mm512_sub_pd(xi[axis], _mm512_permutexvar_pd(order[axis], mixed));
                }
                // r² as `DVec3::dot` rounds it: (dx² + dy²) + dz².
                let r2 = _mm512_add_pd(
                    _mm512_add_pd(_mm512_mul_pd(d[0], d[0]), _mm512_mul_pd(d[1], d[1])),
                    _mm512_mul_pd(d[2], d[2]),
                );
                let hit = _mm512_mask_cmp_pd_mask::<_CMP_LT_OQ>(live, r2, s2);
                _mm512_storeu_pd(
                    hits.dx.as_mut_ptr().add(m),
                    _mm512_maskz_compress_pd(hit, d[0]),
                );
                _mm512_storeu_pd(
                    hits.dy.as_mut_ptr().add(m),
                    _mm512_maskz_compress_pd(hit, d[1]),
                );
                _mm512_storeu_pd(
                    hits.dz.as_mut_ptr().add(m),
                    _mm512_maskz_compress_pd(hit, d[2]),
                );
                _mm256_storeu_si256(
                    hits.j.as_mut_ptr().add(m).cast(),
                    _mm256_maskz_compress_epi32(hit, j),
                );
                hits.len = m + hit.count_ones() as usize;
            }
            k += 8;
            j = _mm256_add_epi32(j, eight);
        }
    }
}
