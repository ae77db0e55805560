//! The vector pair arithmetic, written once over the operations of [`super::ops`] and made
//! for four lanes (AVX2) and eight (AVX-512). Each body performs, lane by lane, the scalar
//! code's operations in its order ([`super::density_terms`], [`super::force_terms`],
//! [`super::pair_accelerations`]), so every width gives the same bits.

use super::Hits;
use super::{kind_indices, DensityTerms, ForceTerms, LaneSums, Partners, Side};
use crate::passes::Physics;
use glam::DVec3;

/// `r²` of hits `g..g + LANES` as the search rounds it: `(dx² + dy²) + dz²`.
macro_rules! r2_at {
    ($hits:expr, $g:expr) => {{
        let (dx, dy, dz) = (
            load($hits.dx.as_ptr().add($g)),
            load($hits.dy.as_ptr().add($g)),
            load($hits.dz.as_ptr().add($g)),
        );
        add(add(mul(dx, dx), mul(dy, dy)), mul(dz, dz))
    }};
}

macro_rules! density_terms_fn {
    ($name:ident, $x:ident, $features:literal) => {
        /// [`super::density_terms`] in vector lanes.
        ///
        /// # Safety
        /// The CPU has the target features; every `hits.j` indexes `kind`.
        #[target_feature(enable = $features)]
        pub(super) unsafe fn $name(
            phys: &Physics,
            kind: &[u8],
            hits: &Hits,
            out: &mut DensityTerms,
            sums: &mut LaneSums,
        ) {
            use super::ops::$x::*;
            use core::arch::x86_64::{_mm256_loadu_pd, _mm256_storeu_pd};
            let m = hits.len;
            let (kj, one_kind) = kind_indices(&phys.kinds, kind, hits);
            let k = &phys.kernel;
            let (inv_h, support, alpha) = (splat(k.inv_h()), splat(k.support()), splat(k.alpha()));
            let (zero, one, two, three) = (splat(0.0), splat(1.0), splat(2.0), splat(3.0));
            let (six, fifteen) = (splat(6.0), splat(15.0));
            let mass = phys.kinds.masses().as_ptr();
            // Partners of one kind (the usual case) take its mass without a gather.
            let m_one = splat(phys.kinds.masses()[one_kind.unwrap_or(0)]);
            // SAFETY: four f64.
            let mut acc = unsafe { _mm256_loadu_pd(sums.as_ptr()) };
            let mut g = 0;
            while g < m {
                // SAFETY: g + LANES <= HIT_CAPACITY (m <= HIT_CAPACITY, a multiple of LANES);
                // kind indices are below MAX_KINDS, the length of the mass table.
                unsafe {
                    let r = sqrt(r2_at!(hits, g));
                    let q = mul(r, inv_h);
                    let a = max(sub(three, q), zero);
                    let b = max(sub(two, q), zero);
                    let c = max(sub(one, q), zero);
                    let sum = add(sub(pow5(a), mul(six, pow5(b))), mul(fifteen, pow5(c)));
                    // W [5]; zero from r = 3h on.
                    let w = zero_where_ge(r, support, mul(alpha, sum));
                    let m_j = if one_kind.is_some() {
                        m_one
                    } else {
                        gather(mass, load_index(kj.as_ptr().add(g)))
                    };
                    store(out.w.as_mut_ptr().add(g), w);
                    acc = add_live(acc, mul(m_j, w), live(g, m));
                }
                g += LANES;
            }
            // SAFETY: four f64.
            unsafe { _mm256_storeu_pd(sums.as_mut_ptr(), acc) };
        }
    };
}

macro_rules! force_terms_fn {
    ($name:ident, $x:ident, $features:literal) => {
        /// [`super::force_terms`] in vector lanes.
        ///
        /// # Safety
        /// The CPU has the target features; every `hits.j` indexes the partner arrays.
        #[target_feature(enable = $features)]
        pub(super) unsafe fn $name(
            phys: &Physics,
            side: &Side,
            partners: &Partners<'_>,
            hits: &Hits,
            out: &mut ForceTerms,
        ) {
            use super::ops::$x::*;
            let m = hits.len;
            let (kj, one_kind) = kind_indices(&phys.kinds, partners.kind, hits);
            let (kern, pf, kinds) = (&phys.kernel, &phys.pair, &phys.kinds);
            let (inv_h, support, dw_factor) = (
                splat(kern.inv_h()),
                splat(kern.support()),
                splat(kern.dw_dr_factor()),
            );
            let (pair_support, wavenumber, per_radian) = (
                splat(pf.support()),
                splat(pf.wavenumber()),
                splat(pf.per_radian()),
            );
            let (zero, one, two, three) = (splat(0.0), splat(1.0), splat(2.0), splat(3.0));
            let (six, fifteen, tiny) = (splat(6.0), splat(15.0), splat(f64::MIN_POSITIVE));
            let [c1, c2, c3] = crate::pairwise::COS_SERIES.map(|c| splat(c));
            let [s1, s2, s3] = crate::pairwise::SIN_SERIES.map(|c| splat(c));
            let (p_i, eta_i, inv_rho_i) = (
                splat(side.p_over_rho2),
                splat(side.eta),
                splat(side.inv_rho),
            );
            let (m_i, inv_m_i) = (splat(side.m), splat(side.inv_m));
            let (mass, inv_mass, visc_of, strength) = (
                kinds.masses().as_ptr(),
                kinds.inv_masses().as_ptr(),
                kinds.viscosities().as_ptr(),
                kinds.strengths(side.kind).as_ptr(),
            );
            // Partners of one kind (the usual case) take its constants without gathers.
            let k0 = one_kind.unwrap_or(0);
            let (m_one, inv_m_one, eta_one, s_one) = (
                splat(kinds.masses()[k0]),
                splat(kinds.inv_masses()[k0]),
                splat(kinds.viscosities()[k0]),
                splat(kinds.strengths(side.kind)[k0]),
            );
            let table = pf.table().as_ptr().cast::<f64>();
            let (width, half) = (splat(pf.width()), splat(0.5));
            let last = crate::pairwise::TABLE as i32 - 1;
            let (pres, inv_rho) = (partners.pres.as_ptr(), partners.inv_rho.as_ptr());
            let mut g = 0;
            while g < m {
                // SAFETY: g + LANES <= HIT_CAPACITY (m <= HIT_CAPACITY, a multiple of LANES);
                // the hits index the partner arrays, kind indices are below MAX_KINDS (the
                // kind tables' length), and table indices are clamped to the table.
                unsafe {
                    let r = sqrt(r2_at!(hits, g));
                    let inv_r = div(one, max(r, tiny));
                    // (1/r) dW/dr [5].
                    let q = mul(r, inv_h);
                    let a = max(sub(three, q), zero);
                    let b = max(sub(two, q), zero);
                    let c = max(sub(one, q), zero);
                    let sum = add(sub(pow4(a), mul(six, pow4(b))), mul(fifteen, pow4(c)));
                    let dw = zero_where_ge(r, support, mul(dw_factor, sum));
                    let gr = mul(dw, inv_r);
                    // Pressure [8], [10].
                    let j = load_index(hits.j.as_ptr().add(g));
                    let inv_rho_j = gather(inv_rho, j);
                    let p_j = mul(mul(gather(pres, j), inv_rho_j), inv_rho_j);
                    let press = mul(add(p_i, p_j), gr);
                    // The pairwise force [11]: cos θ from the table and its series. The
                    // interval's centre is computed as the table computed it.
                    let theta = mul(wavenumber, r);
                    let t = index_of(mul(theta, per_radian), last);
                    let t3 = times3(t);
                    let centre = mul(add(to_f64(t), half), width);
                    let (cos_a, sin_a) = (gather(table.add(1), t3), gather(table.add(2), t3));
                    let v = sub(theta, centre);
                    let v2 = mul(v, v);
                    let cos_v_1 = mul(v2, add(c1, mul(v2, add(c2, mul(v2, c3)))));
                    let sin_v = mul(v, add(one, mul(v2, add(s1, mul(v2, add(s2, mul(v2, s3)))))));
                    let cos = add(cos_a, sub(mul(cos_a, cos_v_1), mul(sin_a, sin_v)));
                    let profile = keep_where_le(r, pair_support, cos);
                    let (m_j, inv_m_j, eta_j, s_ij) = if one_kind.is_some() {
                        (m_one, inv_m_one, eta_one, s_one)
                    } else {
                        let ki = load_index(kj.as_ptr().add(g));
                        (
                            gather(mass, ki),
                            gather(inv_mass, ki),
                            gather(visc_of, ki),
                            gather(strength, ki),
                        )
                    };
                    let pair = mul(mul(s_ij, profile), inv_r);
                    // Morris viscosity [8].
                    let visc = mul(mul(mul(add(eta_i, eta_j), inv_rho_i), inv_rho_j), gr);
                    let ci_d = sub(mul(inv_m_i, pair), mul(m_j, press));
                    let cj_d = sub(mul(m_i, press), mul(inv_m_j, pair));
                    store(out.ci_v.as_mut_ptr().add(g), mul(m_j, visc));
                    store(out.ci_d.as_mut_ptr().add(g), ci_d);
                    store(out.cj_d.as_mut_ptr().add(g), cj_d);
                    store(out.cj_v.as_mut_ptr().add(g), mul(m_i, visc));
                }
                g += LANES;
            }
        }
    };
}

macro_rules! pair_accelerations_fn {
    ($name:ident, $x:ident, $features:literal) => {
        /// [`super::pair_accelerations`] in vector lanes.
        ///
        /// # Safety
        /// The CPU has the target features; every `hits.j` indexes `vel`.
        #[target_feature(enable = $features)]
        pub(super) unsafe fn $name(
            hits: &Hits,
            t: &mut ForceTerms,
            v_i: DVec3,
            vel: &[DVec3],
            sums: &mut [LaneSums; 3],
        ) {
            use super::ops::$x::*;
            use core::arch::x86_64::{_mm256_loadu_pd, _mm256_storeu_pd};
            let m = hits.len;
            let v = vel.as_ptr().cast::<f64>();
            let vi = [splat(v_i.x), splat(v_i.y), splat(v_i.z)];
            // SAFETY: four f64 each.
            let mut acc = sums.map(|s| unsafe { _mm256_loadu_pd(s.as_ptr()) });
            let mut g = 0;
            while g < m {
                // SAFETY: g + LANES <= HIT_CAPACITY (m <= HIT_CAPACITY, a multiple of LANES);
                // the hits index `vel`, three f64 per particle.
                unsafe {
                    let j = load_index(hits.j.as_ptr().add(g));
                    let vj = [gather3(v, j), gather3(v.add(1), j), gather3(v.add(2), j)];
                    let d = [
                        load(hits.dx.as_ptr().add(g)),
                        load(hits.dy.as_ptr().add(g)),
                        load(hits.dz.as_ptr().add(g)),
                    ];
                    let ci_v = load(t.ci_v.as_ptr().add(g));
                    let ci_d = load(t.ci_d.as_ptr().add(g));
                    let cj_d = load(t.cj_d.as_ptr().add(g));
                    let cj_v = load(t.cj_v.as_ptr().add(g));
                    let live = live(g, m);
                    for axis in 0..3 {
                        let v_ij = sub(vi[axis], vj[axis]);
                        let a = add(mul(ci_v, v_ij), mul(ci_d, d[axis]));
                        acc[axis] = add_live(acc[axis], a, live);
                        let a_j = sub(mul(cj_d, d[axis]), mul(cj_v, v_ij));
                        store(t.a_j[axis].as_mut_ptr().add(g), a_j);
                    }
                }
                g += LANES;
            }
            for (s, a) in sums.iter_mut().zip(acc) {
                // SAFETY: four f64.
                unsafe { _mm256_storeu_pd(s.as_mut_ptr(), a) };
            }
        }
    };
}

density_terms_fn!(density_terms_x4, x4, "avx2");
density_terms_fn!(density_terms_x8, x8, "avx2,avx512f");
force_terms_fn!(force_terms_x4, x4, "avx2");
force_terms_fn!(force_terms_x8, x8, "avx2,avx512f");
pair_accelerations_fn!(pair_accelerations_x4, x4, "avx2");
pair_accelerations_fn!(pair_accelerations_x8, x8, "avx2,avx512f");
