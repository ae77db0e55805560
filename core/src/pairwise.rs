//! The pairwise interaction force, MODEL.md \[11\]-\[12\]:
//!
//! `F_ij = s_ij cos(1.5 π r / (3h)) e_ij` for `r <= 3h`, zero beyond.
//!
//! Repulsive for `r < h`, attractive for `h < r < 3h` with its strongest pull at `2h`, zero and
//! continuous at the cut-off. `F_ij = -F_ji`, so it conserves momentum; `s_ij` comes from the
//! two particles' kinds ([`crate::kinds::KindTable::interaction`]).

use core::f64::consts::PI;

/// Intervals of the cosine table over `θ` in `[0, 3π/2]`.
pub(crate) const TABLE: usize = 128;

/// The series coefficients of `cos v - 1` (`v²`, `v⁴`, `v⁶`) and `sin v` (`v³`, `v⁵`, `v⁷`),
/// shared with the vector lanes ([`crate::simd`]) so both round alike.
pub(crate) const COS_SERIES: [f64; 3] = [-0.5, 1.0 / 24.0, -1.0 / 720.0];
pub(crate) const SIN_SERIES: [f64; 3] = [-1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0];

/// The shape of the pairwise force for a kernel support `3h`.
///
/// `cos θ` comes from a table and a short series: `[0, 3π/2]` is cut into 128 intervals; each
/// holds its centre `a` and `cos a`, `sin a` (from libm, when the force is made). With
/// `v = θ - a`, `|v| <= 3π/512`, `cos θ = cos a + (cos a (cos v - 1) - sin a sin v)`, and the
/// series of `cos v - 1` to `v^6` and of `sin v` to `v^7` leave less than 1e-18. The result is
/// within 3e-16 of libm (1.1e-16 measured over 10⁶ points) at a third of the cost of a full-range series.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairForce {
    /// `1.5 π / (3h)`.
    wavenumber: f64,
    support: f64,
    /// Intervals per radian, and the interval width.
    per_radian: f64,
    width: f64,
    /// Per interval: centre `a`, `cos a`, `sin a`.
    table: [[f64; 3]; TABLE],
}

impl PairForce {
    /// The force profile for support radius `support = 3h`.
    pub fn new(support: f64) -> Self {
        let width = 1.5 * PI / TABLE as f64;
        let mut table = [[0.0; 3]; TABLE];
        for (k, t) in table.iter_mut().enumerate() {
            let a = (k as f64 + 0.5) * width;
            *t = [a, libm::cos(a), libm::sin(a)];
        }
        PairForce {
            wavenumber: 1.5 * PI / support,
            support,
            per_radian: 1.0 / width,
            width,
            table,
        }
    }

    /// `cos(1.5 π r / 3h)` inside the support, else 0: multiply by `s_ij e_ij`.
    #[inline]
    pub fn profile(&self, r: f64) -> f64 {
        if r <= self.support {
            self.cos(self.wavenumber * r)
        } else {
            0.0
        }
    }

    /// `cos θ` for `θ` in `[0, 3π/2]`, without branches.
    #[inline(always)]
    fn cos(&self, theta: f64) -> f64 {
        // Truncation of a non-negative value is floor; the clamp keeps NaN and the end in range.
        let k = ((theta * self.per_radian) as i32).clamp(0, TABLE as i32 - 1) as usize;
        let [a, cos_a, sin_a] = self.table[k];
        let v = theta - a;
        let v2 = v * v;
        let [c1, c2, c3] = COS_SERIES;
        let [s1, s2, s3] = SIN_SERIES;
        let cos_v_1 = v2 * (c1 + v2 * (c2 + v2 * c3));
        let sin_v = v * (1.0 + v2 * (s1 + v2 * (s2 + v2 * s3)));
        cos_a + (cos_a * cos_v_1 - sin_a * sin_v)
    }

    /// `1.5 π / 3h`: `θ = wavenumber · r`.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    #[inline(always)]
    pub(crate) fn wavenumber(&self) -> f64 {
        self.wavenumber
    }

    /// The support `3h`.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    #[inline(always)]
    pub(crate) fn support(&self) -> f64 {
        self.support
    }

    /// Table intervals per radian of `θ`.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    #[inline(always)]
    pub(crate) fn per_radian(&self) -> f64 {
        self.per_radian
    }

    /// The width of a table interval: interval `k` is centred on `(k + 0.5) width`.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    #[inline(always)]
    pub(crate) fn width(&self) -> f64 {
        self.width
    }

    /// The table: per interval its centre `a`, `cos a` and `sin a`.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    #[inline(always)]
    pub(crate) fn table(&self) -> &[[f64; 3]; TABLE] {
        &self.table
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tabled_cosine_matches_libm() {
        let f = PairForce::new(1.0);
        let mut worst: f64 = 0.0;
        for k in 0..=1_000_000 {
            let t = 1.5 * PI * k as f64 / 1_000_000.0;
            worst = worst.max((f.cos(t) - libm::cos(t)).abs());
        }
        // Measured: 1.1e-16, one rounding of a value below 1.
        assert!(worst < 3e-16, "{worst:e}");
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
