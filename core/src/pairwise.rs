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

/// `cos θ` for `θ` in `[0, 3π/2]`, within 2e-15 of the correctly rounded value and without
/// branches: with `u = θ - 3π/4`, `cos θ = -(cos u + sin u)/√2`, and on `|u| <= 3π/4` the
/// Taylor series of `cos u` to `u^26` and of `sin u` to `u^27` leave less than 1.3e-17.
/// The two series are independent chains in `u²`, so pairs overlap in the pipeline.
#[inline(always)]
fn cos_0_to_3pi_2(theta: f64) -> f64 {
    // 1/n! for n = 0..=27.
    const C: [f64; 14] = [
        1.0,
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40_320.0,
        -1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        -1.0 / 87_178_291_200.0,
        1.0 / 20_922_789_888_000.0,
        -1.0 / 6_402_373_705_728_000.0,
        1.0 / 2_432_902_008_176_640_000.0,
        -1.0 / 1_124_000_727_777_607_680_000.0,
        1.0 / 620_448_401_733_239_439_360_000.0,
        -1.0 / 403_291_461_126_605_635_584_000_000.0,
    ];
    const S: [f64; 14] = [
        1.0,
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5_040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        -1.0 / 1_307_674_368_000.0,
        1.0 / 355_687_428_096_000.0,
        -1.0 / 121_645_100_408_832_000.0,
        1.0 / 51_090_942_171_709_440_000.0,
        -1.0 / 25_852_016_738_884_976_640_000.0,
        1.0 / 15_511_210_043_330_985_984_000_000.0,
        -1.0 / 10_888_869_450_418_352_160_768_000_000.0,
    ];
    let u = theta - 0.75 * PI;
    let u2 = u * u;
    let mut c = C[13];
    let mut s = S[13];
    let mut k = 13;
    while k > 0 {
        k -= 1;
        c = c * u2 + C[k];
        s = s * u2 + S[k];
    }
    -(c + s * u) * core::f64::consts::FRAC_1_SQRT_2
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
        assert!(worst < 2e-15, "{worst:e}");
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
