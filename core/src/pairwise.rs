//! The pairwise interaction force, MODEL.md [11]-[12]:
//!
//! `F_ij = s_ij cos(1.5 π r / (3h)) e_ij` for `r <= 3h`, zero beyond.
//!
//! Repulsive for `r < h`, attractive for `h < r < 3h` with its strongest pull at `2h`, zero and
//! continuous at the cut-off. `F_ij = -F_ji`, so it conserves momentum; `s_ij` comes from the
//! two particles' kinds ([`crate::kinds::KindTable::interaction`]).

use core::f64::consts::PI;

/// The shape of the pairwise force for a kernel support `3h`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairForce {
    /// `1.5 π / (3h)`.
    wavenumber: f64,
    support: f64,
}

impl PairForce {
    /// The force profile for support radius `support = 3h`.
    pub fn new(support: f64) -> Self {
        PairForce {
            wavenumber: 1.5 * PI / support,
            support,
        }
    }

    /// `cos(1.5 π r / 3h)` inside the support, else 0: multiply by `s_ij e_ij`.
    #[inline]
    pub fn profile(&self, r: f64) -> f64 {
        if r <= self.support {
            cos_0_to_3pi_2(self.wavenumber * r)
        } else {
            0.0
        }
    }
}

/// `cos θ` for `θ` in `[0, 3π/2]`, within 4e-16 of libm (1.1e-16 measured) and without
/// branches. The argument is reduced to a quarter period, `θ = k π/2 + v` with `k` in 0..=3
/// and `|v| <= π/4` (`π/2` split in two so `k π/2` is exact to 1e-26); then
/// `cos θ` is `cos v`, `-sin v`, `-cos v` or `sin v`, picked by multiplying with a table
/// entry. On `|v| <= π/4` the Taylor series of `cos v` to `v^16` and of `sin v` to `v^17`
/// leave less than 3e-18; the two are independent chains in `v²` that overlap in the pipeline.
#[inline(always)]
fn cos_0_to_3pi_2(theta: f64) -> f64 {
    // 1/(2n)! and 1/(2n+1)! for n = 0..=8.
    const C: [f64; 9] = [
        1.0,
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40_320.0,
        -1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        -1.0 / 87_178_291_200.0,
        1.0 / 20_922_789_888_000.0,
    ];
    const S: [f64; 9] = [
        1.0,
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5_040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        -1.0 / 1_307_674_368_000.0,
        1.0 / 355_687_428_096_000.0,
    ];
    // π/2 = HI + LO with HI of 33 significant bits, so k HI is exact for k <= 3.
    const HI: f64 = 1.570_796_326_734_125_6;
    const LO: f64 = 6.077_100_506_506_192e-11;
    const COS_PART: [f64; 4] = [1.0, 0.0, -1.0, 0.0];
    const SIN_PART: [f64; 4] = [0.0, -1.0, 0.0, 1.0];
    // Truncation of a non-negative value is floor; the clamp keeps NaN and the end in range.
    let k = ((theta * core::f64::consts::FRAC_2_PI + 0.5) as usize).min(3);
    let kf = k as f64;
    let v = (theta - kf * HI) - kf * LO;
    let v2 = v * v;
    let mut c = C[8];
    let mut s = S[8];
    let mut n = 8;
    while n > 0 {
        n -= 1;
        c = c * v2 + C[n];
        s = s * v2 + S[n];
    }
    COS_PART[k] * c + SIN_PART[k] * (s * v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomial_cosine_matches_libm() {
        let mut worst: f64 = 0.0;
        for k in 0..=100_000 {
            let t = 1.5 * PI * k as f64 / 100_000.0;
            worst = worst.max((cos_0_to_3pi_2(t) - libm::cos(t)).abs());
        }
        // Measured: 1.1e-16, one rounding of a value below 1.
        assert!(worst < 4e-16, "{worst:e}");
    }

    #[test]
    fn repulsive_then_attractive_and_zero_at_cutoff() {
        let f = PairForce::new(1.0);
        let h = 1.0 / 3.0;
        assert!(f.profile(0.5 * h) > 0.0);
        assert!(f.profile(h).abs() < 1e-12);
        assert!((f.profile(2.0 * h) + 1.0).abs() < 1e-12);
        assert!(f.profile(1.0).abs() < 1e-12);
        assert_eq!(f.profile(1.0 + 1e-9), 0.0);
    }
}
