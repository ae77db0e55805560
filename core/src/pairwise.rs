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
            libm::cos(self.wavenumber * r)
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
