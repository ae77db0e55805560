//! The vector operations the pair arithmetic ([`super::pairs`]) is written in, for four lanes
//! (`x4`, AVX2) and eight (`x8`, AVX-512 F): the same names over `__m256d` and `__m512d`, so
//! one body serves both widths. Each is an IEEE operation of the scalar code, correctly
//! rounded, lane by lane; none is fused.
//!
//! Per width: `V` (lanes of `f64`), `I` (lanes of `i32`), `Live` (which lanes hold hits),
//! `LANES`.

/// Four lanes of AVX2.
pub(super) mod x4 {
    use core::arch::x86_64::*;

    pub type V = __m256d;
    pub type I = __m128i;
    pub type Live = __m256d;
    pub const LANES: usize = 4;

    #[inline]
    #[target_feature(enable = "avx2")]
    pub fn splat(x: f64) -> V {
        _mm256_set1_pd(x)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    pub fn add(a: V, b: V) -> V {
        _mm256_add_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    pub fn sub(a: V, b: V) -> V {
        _mm256_sub_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    pub fn mul(a: V, b: V) -> V {
        _mm256_mul_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    pub fn div(a: V, b: V) -> V {
        _mm256_div_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    pub fn sqrt(a: V) -> V {
        _mm256_sqrt_pd(a)
    }
    /// `a > b ? a : b`, the scalar `if a > b { a } else { b }` (NaN gives `b`).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub fn max(a: V, b: V) -> V {
        _mm256_max_pd(a, b)
    }
    /// `x`, or 0 where `a >= b`.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub fn zero_where_ge(a: V, b: V, x: V) -> V {
        _mm256_andnot_pd(_mm256_cmp_pd::<_CMP_GE_OQ>(a, b), x)
    }
    /// `x` where `a <= b`, else 0.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub fn keep_where_le(a: V, b: V, x: V) -> V {
        _mm256_and_pd(_mm256_cmp_pd::<_CMP_LE_OQ>(a, b), x)
    }
    /// The lanes of hits `g..g + LANES` below `m`.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub fn live(g: usize, m: usize) -> Live {
        let lane = _mm256_setr_pd(0.0, 1.0, 2.0, 3.0);
        _mm256_cmp_pd::<_CMP_LT_OQ>(
            _mm256_add_pd(_mm256_set1_pd(g as f64), lane),
            _mm256_set1_pd(m as f64),
        )
    }
    /// `sums + x` in the live lanes (hit `g + l` to lane `l`); the others add `+0`.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub fn add_live(sums: __m256d, x: V, live: Live) -> __m256d {
        _mm256_add_pd(sums, _mm256_and_pd(live, x))
    }
    /// Lanes `p..p + LANES`.
    ///
    /// # Safety
    /// They are readable.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub unsafe fn load(p: *const f64) -> V {
        // SAFETY: the caller's promise.
        unsafe { _mm256_loadu_pd(p) }
    }
    /// # Safety
    /// Lanes `p..p + LANES` are writable.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub unsafe fn store(p: *mut f64, x: V) {
        // SAFETY: the caller's promise.
        unsafe { _mm256_storeu_pd(p, x) }
    }
    /// # Safety
    /// Lanes `p..p + LANES` are readable.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub unsafe fn load_index<T>(p: *const T) -> I {
        // SAFETY: the caller's promise.
        unsafe { _mm_loadu_si128(p.cast()) }
    }
    /// `p[i]` per lane.
    ///
    /// # Safety
    /// Every `p[i]` is readable.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub unsafe fn gather(p: *const f64, i: I) -> V {
        // SAFETY: the caller's promise.
        unsafe { _mm256_i32gather_pd::<8>(p, i) }
    }
    /// `p[3 i]` per lane, with 64-bit offsets (for `DVec3` arrays as `f64`).
    ///
    /// # Safety
    /// Every `p[3 i]` is readable.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub unsafe fn gather3(p: *const f64, i: I) -> V {
        let i = _mm256_cvtepu32_epi64(i);
        let i3 = _mm256_add_epi64(_mm256_add_epi64(i, i), i);
        // SAFETY: the caller's promise.
        unsafe { _mm256_i64gather_pd::<8>(p, i3) }
    }
    /// `x` truncated toward zero and clamped into `0..=last` (as `as i32` and a clamp do for
    /// values below 2³¹).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub fn index_of(x: V, last: i32) -> I {
        let t = _mm256_cvttpd_epi32(x);
        _mm_min_epi32(_mm_max_epi32(t, _mm_setzero_si128()), _mm_set1_epi32(last))
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    pub fn times3(i: I) -> I {
        _mm_add_epi32(_mm_add_epi32(i, i), i)
    }
    #[inline]
    #[target_feature(enable = "avx2")]
    pub fn to_f64(i: I) -> V {
        _mm256_cvtepi32_pd(i)
    }
    /// `x⁴` as the scalar kernel rounds it: `(x²)²`.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub fn pow4(x: V) -> V {
        let x2 = mul(x, x);
        mul(x2, x2)
    }
    /// `x⁵` as the scalar kernel rounds it: `x⁴ x`.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub fn pow5(x: V) -> V {
        mul(pow4(x), x)
    }
}

/// Eight lanes of AVX-512 F (the partial sums stay four lanes of AVX2).
pub(super) mod x8 {
    use core::arch::x86_64::*;

    pub type V = __m512d;
    pub type I = __m256i;
    pub type Live = __mmask8;
    pub const LANES: usize = 8;

    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub fn splat(x: f64) -> V {
        _mm512_set1_pd(x)
    }
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub fn add(a: V, b: V) -> V {
        _mm512_add_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub fn sub(a: V, b: V) -> V {
        _mm512_sub_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub fn mul(a: V, b: V) -> V {
        _mm512_mul_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub fn div(a: V, b: V) -> V {
        _mm512_div_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub fn sqrt(a: V) -> V {
        _mm512_sqrt_pd(a)
    }
    /// `a > b ? a : b`, the scalar `if a > b { a } else { b }` (NaN gives `b`).
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub fn max(a: V, b: V) -> V {
        _mm512_max_pd(a, b)
    }
    /// `x`, or 0 where `a >= b`.
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub fn zero_where_ge(a: V, b: V, x: V) -> V {
        _mm512_mask_mov_pd(
            x,
            _mm512_cmp_pd_mask::<_CMP_GE_OQ>(a, b),
            _mm512_setzero_pd(),
        )
    }
    /// `x` where `a <= b`, else 0.
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub fn keep_where_le(a: V, b: V, x: V) -> V {
        _mm512_maskz_mov_pd(_mm512_cmp_pd_mask::<_CMP_LE_OQ>(a, b), x)
    }
    /// The lanes of hits `g..g + LANES` below `m`.
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub fn live(g: usize, m: usize) -> Live {
        let n = m.saturating_sub(g).min(8);
        ((1u32 << n) - 1) as u8
    }
    /// `sums + x` in the live lanes, hit `g + l` to lane `l % 4`: the lower four first, then
    /// the upper four; the others add `+0`.
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub fn add_live(sums: __m256d, x: V, live: Live) -> __m256d {
        let x = _mm512_maskz_mov_pd(live, x);
        let lower = _mm256_add_pd(sums, _mm512_castpd512_pd256(x));
        _mm256_add_pd(lower, _mm512_extractf64x4_pd::<1>(x))
    }
    /// Lanes `p..p + LANES`.
    ///
    /// # Safety
    /// They are readable.
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub unsafe fn load(p: *const f64) -> V {
        // SAFETY: the caller's promise.
        unsafe { _mm512_loadu_pd(p) }
    }
    /// # Safety
    /// Lanes `p..p + LANES` are writable.
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub unsafe fn store(p: *mut f64, x: V) {
        // SAFETY: the caller's promise.
        unsafe { _mm512_storeu_pd(p, x) }
    }
    /// # Safety
    /// Lanes `p..p + LANES` are readable.
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub unsafe fn load_index<T>(p: *const T) -> I {
        // SAFETY: the caller's promise.
        unsafe { _mm256_loadu_si256(p.cast()) }
    }
    /// `p[i]` per lane.
    ///
    /// # Safety
    /// Every `p[i]` is readable.
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub unsafe fn gather(p: *const f64, i: I) -> V {
        // SAFETY: the caller's promise.
        unsafe { _mm512_i32gather_pd::<8>(i, p) }
    }
    /// `p[3 i]` per lane, with 64-bit offsets (for `DVec3` arrays as `f64`).
    ///
    /// # Safety
    /// Every `p[3 i]` is readable.
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub unsafe fn gather3(p: *const f64, i: I) -> V {
        let i = _mm512_cvtepu32_epi64(i);
        let i3 = _mm512_add_epi64(_mm512_add_epi64(i, i), i);
        // SAFETY: the caller's promise.
        unsafe { _mm512_i64gather_pd::<8>(i3, p) }
    }
    /// `x` truncated toward zero and clamped into `0..=last` (as `as i32` and a clamp do for
    /// values below 2³¹).
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub fn index_of(x: V, last: i32) -> I {
        let t = _mm512_cvttpd_epi32(x);
        _mm256_min_epi32(
            _mm256_max_epi32(t, _mm256_setzero_si256()),
            _mm256_set1_epi32(last),
        )
    }
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub fn times3(i: I) -> I {
        _mm256_add_epi32(_mm256_add_epi32(i, i), i)
    }
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub fn to_f64(i: I) -> V {
        _mm512_cvtepi32_pd(i)
    }
    /// `x⁴` as the scalar kernel rounds it: `(x²)²`.
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub fn pow4(x: V) -> V {
        let x2 = mul(x, x);
        mul(x2, x2)
    }
    /// `x⁵` as the scalar kernel rounds it: `x⁴ x`.
    #[inline]
    #[target_feature(enable = "avx2,avx512f")]
    pub fn pow5(x: V) -> V {
        mul(pow4(x), x)
    }
}
