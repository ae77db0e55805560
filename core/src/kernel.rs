//! The quintic spline kernel, MODEL.md \[5\].
//!
//! `W(q) = α [(3-q)^5 - 6(2-q)^5 + 15(1-q)^5]` on `[0,1)`, dropping the last and then the
//! middle term on `[1,2)` and `[2,3)`, zero from `q = 3`, with `q = r/h`. The normalisations
//! are exact: `α = 7/(478 π h²)` in 2D and `α = 1/(120 π h³)` in 3D (not the often printed
//! `3/(359 π h³)`, which is 0.28% off). `dW/dr` is the exact derivative; it vanishes at
//! `r = 0`, so `(1/r) dW/dr` stays finite and [`Kernel::grad_over_r`] returns its limit there.

use crate::domain::Dim;
use core::f64::consts::PI;

/// The quintic spline of smoothing length `h` (support `3h`) in 2D or 3D.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kernel {
    h: f64,
    inv_h: f64,
    support: f64,
    alpha: f64,
    dim: Dim,
}

impl Kernel {
    /// A kernel of smoothing length `h > 0`. The caller checks `h` (see [`crate::Config`]).
    pub fn new(dim: Dim, h: f64) -> Self {
        let alpha = match dim {
            Dim::Two => 7.0 / (478.0 * PI * h * h),
            Dim::Three => 1.0 / (120.0 * PI * h * h * h),
        };
        Kernel {
            h,
            inv_h: 1.0 / h,
            support: 3.0 * h,
            alpha,
            dim,
        }
    }

    /// The smoothing length `h`.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// The support radius `3h`: the kernel and its derivative vanish from here on.
    pub fn support(&self) -> f64 {
        self.support
    }

    /// The dimension the normalisation is for.
    pub fn dim(&self) -> Dim {
        self.dim
    }

    /// The normalisation constant `α`.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// `W(r, h)`.
    #[inline]
    pub fn w(&self, r: f64) -> f64 {
        if r >= self.support {
            return 0.0;
        }
        let q = r * self.inv_h;
        let a = pos(3.0 - q);
        let b = pos(2.0 - q);
        let c = pos(1.0 - q);
        self.alpha * (pow5(a) - 6.0 * pow5(b) + 15.0 * pow5(c))
    }

    /// `dW/dr` at distance `r` (non-positive).
    #[inline]
    pub fn dw_dr(&self, r: f64) -> f64 {
        if r >= self.support {
            return 0.0;
        }
        let q = r * self.inv_h;
        let a = pos(3.0 - q);
        let b = pos(2.0 - q);
        let c = pos(1.0 - q);
        self.dw_dr_factor() * (pow4(a) - 6.0 * pow4(b) + 15.0 * pow4(c))
    }

    /// `1/h`.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    #[inline(always)]
    pub(crate) fn inv_h(&self) -> f64 {
        self.inv_h
    }

    /// The factor `-5 α / h` of [`Self::dw_dr`], for the vector lanes ([`crate::simd`]).
    #[inline(always)]
    pub(crate) fn dw_dr_factor(&self) -> f64 {
        -5.0 * self.alpha * self.inv_h
    }

    /// `(1/r) dW/dr`, finite everywhere: at `r = 0` it is the limit `d²W/dr²(0)`.
    #[inline]
    pub fn grad_over_r(&self, r: f64) -> f64 {
        if r > 1e-12 * self.h {
            self.dw_dr(r) / r
        } else {
            // d²W/dr² at 0: 20 α/h² [(3)^3 - 6 (2)^3 + 15 (1)^3] = 20 α/h² (27 - 48 + 15).
            20.0 * self.alpha * self.inv_h * self.inv_h * (27.0 - 48.0 + 15.0)
        }
    }
}

#[inline(always)]
fn pos(x: f64) -> f64 {
    if x > 0.0 {
        x
    } else {
        0.0
    }
}

#[inline(always)]
fn pow4(x: f64) -> f64 {
    let x2 = x * x;
    x2 * x2
}

#[inline(always)]
fn pow5(x: f64) -> f64 {
    pow4(x) * x
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Gauss-Legendre, 5 points, exact for polynomials up to degree 9: the kernel times
    /// `r` or `r²` is a polynomial of degree at most 7 on each of the pieces.
    fn integrate_radial(k: &Kernel, pieces: usize) -> f64 {
        const X: [f64; 5] = [
            -0.906_179_845_938_664,
            -0.538_469_310_105_683,
            0.0,
            0.538_469_310_105_683,
            0.906_179_845_938_664,
        ];
        const WT: [f64; 5] = [
            0.236_926_885_056_189,
            0.478_628_670_499_366,
            0.568_888_888_888_889,
            0.478_628_670_499_366,
            0.236_926_885_056_189,
        ];
        let mut total = 0.0;
        let dr = k.h() / pieces as f64;
        for p in 0..3 * pieces {
            let a = p as f64 * dr;
            for (x, w) in X.iter().zip(WT) {
                let r = a + 0.5 * dr * (x + 1.0);
                let shell = match k.dim() {
                    Dim::Two => 2.0 * PI * r,
                    Dim::Three => 4.0 * PI * r * r,
                };
                total += 0.5 * dr * w * shell * k.w(r);
            }
        }
        total
    }

    #[test]
    fn printed_3d_constant_is_off_by_a_quarter_percent() {
        let k = Kernel::new(Dim::Three, 1.0 / 3.0);
        let printed = 3.0 / (359.0 * PI * k.h().powi(3));
        let ratio = printed / k.alpha();
        assert!((ratio - 1.0).abs() > 2e-3, "ratio {ratio}");
        assert!((integrate_radial(&k, 4) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn derivative_vanishes_at_origin_and_grad_over_r_is_continuous() {
        let k = Kernel::new(Dim::Three, 1.0 / 3.0);
        assert!(k.dw_dr(0.0).abs() < 1e-9 * k.alpha());
        let tiny = k.grad_over_r(1e-6);
        let zero = k.grad_over_r(0.0);
        assert!((tiny - zero).abs() < 1e-4 * zero.abs(), "{tiny} vs {zero}");
    }

    proptest! {
        #[test]
        fn integrates_to_one(h in 0.05f64..3.0, three in any::<bool>()) {
            let dim = if three { Dim::Three } else { Dim::Two };
            let k = Kernel::new(dim, h);
            let integral = integrate_radial(&k, 8);
            prop_assert!((integral - 1.0).abs() < 1e-6, "integral {integral}");
        }

        #[test]
        fn non_negative_with_compact_support(h in 0.05f64..3.0, q in 0.0f64..6.0, three in any::<bool>()) {
            let dim = if three { Dim::Three } else { Dim::Two };
            let k = Kernel::new(dim, h);
            let r = q * h;
            prop_assert!(k.w(r) >= 0.0);
            if q >= 3.0 {
                prop_assert_eq!(k.w(r), 0.0);
                prop_assert_eq!(k.dw_dr(r), 0.0);
            }
            prop_assert_eq!(k.w(3.0 * h), 0.0);
        }

        #[test]
        fn derivative_matches_finite_differences(h in 0.1f64..3.0, q in 0.01f64..2.99, three in any::<bool>()) {
            let dim = if three { Dim::Three } else { Dim::Two };
            let k = Kernel::new(dim, h);
            let r = q * h;
            let e = 1e-6 * h;
            let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
            let scale = k.alpha() / h * 100.0;
            prop_assert!((fd - k.dw_dr(r)).abs() < 1e-6 * scale, "fd {fd} vs {}", k.dw_dr(r));
        }
    }
}
