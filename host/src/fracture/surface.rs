//! Self-affine surfaces by Fourier filtering (MODEL.md, experiment 3, "Self-affine surface").
//!
//! A surface `h(x, y)` on a periodic `nx × ny` grid is the inverse discrete Fourier transform
//! of modes `c(k)` with amplitude `|k|^-(1+H)` and a uniformly random phase, where `H` is the
//! Hurst exponent (the paper: `H = 0.7`; brittle rock: about 0.75, Bouchaud 1997). The power
//! spectrum is then `|k|^-2(1+H)`, whose height differences scale as
//! `⟨|h(x+r) - h(x)|²⟩ ∝ r^{2H}`. The mode `k = 0` is zero (zero mean) and `c(-k) = c(k)*`
//! (Hermitian symmetry) so the heights are real; modes that are their own mirror image (the
//! Nyquist row and column of an even grid) get a real amplitude. The phases come from a seeded
//! [`SplitMix64`], so a seed fixes the surface on every machine.
//!
//! Wavenumbers are physical (`k = (i/Lx, j/Ly)`), so a non-square grid keeps the same
//! statistics along both axes. The grid may have any size (not only powers of two).
//!
//! The inverse transform is the `rustfft` crate's, planned by its `FftPlannerScalar`: the
//! scalar planner picks the algorithms from the length alone (no timing, no CPU features),
//! and the crate is built without its SIMD back ends, so the same seed and size give the same
//! bits on every CPU. (The twiddle factors come from the platform's `sin`/`cos`, as the phases
//! do; on the x86-64 and aarch64 builds of the standard library these are the same.)

use crate::rng::SplitMix64;
use meniscus_core::placement::uniform;
use rustfft::num_complex::Complex64 as Complex;
use rustfft::FftPlannerScalar;
use std::f64::consts::PI;

/// A height field on a periodic grid: `heights[j * nx + i]` at `x = i·dx`, `y = j·dy`.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// Grid points along x.
    pub nx: usize,
    /// Grid points along y.
    pub ny: usize,
    /// Period along x (the grid spacing is `lx / nx`).
    pub lx: f64,
    /// Period along y.
    pub ly: f64,
    /// Heights, row-major in y.
    pub heights: Vec<f64>,
}

impl Surface {
    /// Height at grid point `(i, j)`, indices wrapped periodically.
    pub fn at(&self, i: i64, j: i64) -> f64 {
        let i = i.rem_euclid(self.nx as i64) as usize;
        let j = j.rem_euclid(self.ny as i64) as usize;
        self.heights[j * self.nx + i]
    }

    /// The core's grid of this surface (`meniscus_core::surfaces`), with bounce-back rule
    /// `bounce`.
    pub fn grid(
        &self,
        bounce: meniscus_core::surfaces::Bounce,
    ) -> meniscus_core::surfaces::SurfaceGrid {
        meniscus_core::surfaces::SurfaceGrid {
            nx: self.nx,
            ny: self.ny,
            origin: [0.0, 0.0],
            spacing: [self.lx / self.nx as f64, self.ly / self.ny as f64],
            bounce,
        }
    }

    /// The height at `(x, y)` with its gradient, periodic in both directions: the core's
    /// Catmull-Rom interpolation (`meniscus_core::surfaces::interpolate`), the surface the
    /// step reflects at. A grid of fewer than 4 points along an axis (which the core
    /// refuses) is interpolated bilinearly.
    pub fn height(&self, x: f64, y: f64) -> meniscus_core::surfaces::Height {
        let g = self.grid(Default::default());
        if g.validate().is_ok() {
            return meniscus_core::surfaces::interpolate(&g, &self.heights, x, y);
        }
        let fx = x / self.lx * self.nx as f64;
        let fy = y / self.ly * self.ny as f64;
        let (i0, j0) = (fx.floor(), fy.floor());
        let (tx, ty) = (fx - i0, fy - j0);
        let (i0, j0) = (i0 as i64, j0 as i64);
        let a = self.at(i0, j0) * (1.0 - tx) + self.at(i0 + 1, j0) * tx;
        let b = self.at(i0, j0 + 1) * (1.0 - tx) + self.at(i0 + 1, j0 + 1) * tx;
        meniscus_core::surfaces::Height {
            z: a * (1.0 - ty) + b * ty,
            dzdx: 0.0,
            dzdy: 0.0,
        }
    }

    /// The grid heights moved by `d` along the surface's upward normal (a negative `d`:
    /// downwards): each height shifted vertically by `d sqrt(1 + |∇z|²)`, the shift that
    /// moves a plane of that slope by `d` along its normal.
    pub fn moved_along_normal(&self, d: f64) -> Vec<f64> {
        let (dx, dy) = (self.lx / self.nx as f64, self.ly / self.ny as f64);
        (0..self.ny)
            .flat_map(|j| (0..self.nx).map(move |i| (i, j)))
            .map(|(i, j)| {
                let h = self.height(i as f64 * dx, j as f64 * dy);
                self.heights[j * self.nx + i] + d * (1.0 + h.dzdx * h.dzdx + h.dzdy * h.dzdy).sqrt()
            })
            .collect()
    }

    /// The height at `(x, y)` ([`Surface::height`] without the gradient).
    pub fn sample(&self, x: f64, y: f64) -> f64 {
        self.height(x, y).z
    }

    /// Smallest and largest height.
    pub fn range(&self) -> (f64, f64) {
        self.heights
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &h| {
                (lo.min(h), hi.max(h))
            })
    }

    /// Root-mean-square height about the mean.
    pub fn rms(&self) -> f64 {
        let n = self.heights.len() as f64;
        let mean = self.heights.iter().sum::<f64>() / n;
        (self.heights.iter().map(|h| (h - mean).powi(2)).sum::<f64>() / n).sqrt()
    }
}

/// The parameters of a self-affine surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SelfAffine {
    /// Hurst exponent `H` in `(0, 1)`.
    pub hurst: f64,
    /// Grid points along x.
    pub nx: usize,
    /// Grid points along y.
    pub ny: usize,
    /// Period along x.
    pub lx: f64,
    /// Period along y.
    pub ly: f64,
    /// Seed of the random phases.
    pub seed: u64,
}

/// Why a surface cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SurfaceError {
    /// `H` outside `(0, 1)` or not finite.
    #[error("Hurst exponent {0} must lie in (0, 1)")]
    Hurst(f64),
    /// A grid with fewer than 2 or more than 8192 points along an axis.
    #[error("grid {nx} x {ny}: each side needs 2 to 8192 points")]
    Grid {
        /// Points along x.
        nx: usize,
        /// Points along y.
        ny: usize,
    },
    /// A period that is not finite and positive.
    #[error("period {0} must be finite and > 0")]
    Period(f64),
}

impl SelfAffine {
    /// Generates the surface, scaled to unit rms height (zero mean).
    pub fn generate(&self) -> Result<Surface, SurfaceError> {
        if !(self.hurst > 0.0 && self.hurst < 1.0) {
            return Err(SurfaceError::Hurst(self.hurst));
        }
        let (nx, ny) = (self.nx, self.ny);
        if !(2..=8192).contains(&nx) || !(2..=8192).contains(&ny) {
            return Err(SurfaceError::Grid { nx, ny });
        }
        for l in [self.lx, self.ly] {
            if !(l.is_finite() && l > 0.0) {
                return Err(SurfaceError::Period(l));
            }
        }
        let mut rng = SplitMix64::new(self.seed);
        let mut modes = vec![Complex::new(0.0, 0.0); nx * ny];
        // Signed wavenumber index of grid index i on an axis of n points.
        let signed = |i: usize, n: usize| -> i64 {
            if i <= n / 2 {
                i as i64
            } else {
                i as i64 - n as i64
            }
        };
        let mirror = |i: usize, n: usize| (n - i) % n;
        for j in 0..ny {
            for i in 0..nx {
                let (mi, mj) = (mirror(i, nx), mirror(j, ny));
                // Visit each Hermitian pair once: the first in row-major order draws.
                let here = j * nx + i;
                let there = mj * nx + mi;
                if there < here || (i == 0 && j == 0) {
                    continue;
                }
                let kx = signed(i, nx) as f64 / self.lx;
                let ky = signed(j, ny) as f64 / self.ly;
                let k = (kx * kx + ky * ky).sqrt();
                let amp = k.powf(-(1.0 + self.hurst));
                let phase = 2.0 * PI * uniform(&mut rng);
                let c = if there == here {
                    // Self-mirrored mode: real, with a random sign.
                    Complex::new(amp * phase.cos(), 0.0)
                } else {
                    Complex::new(amp * phase.cos(), amp * phase.sin())
                };
                modes[here] = c;
                modes[there] = c.conj();
            }
        }
        inverse_2d(&mut modes, nx, ny);
        let mut heights: Vec<f64> = modes.iter().map(|c| c.re).collect();
        let n = heights.len() as f64;
        let mean = heights.iter().sum::<f64>() / n;
        let rms = (heights.iter().map(|h| (h - mean).powi(2)).sum::<f64>() / n).sqrt();
        let scale = if rms > 0.0 { 1.0 / rms } else { 0.0 };
        for h in &mut heights {
            *h = (*h - mean) * scale;
        }
        Ok(Surface {
            nx,
            ny,
            lx: self.lx,
            ly: self.ly,
            heights,
        })
    }
}

/// In-place unnormalised inverse DFT of a row-major `nx × ny` grid,
/// `x_{ij} = Σ_{kl} c_{kl} e^{+2πi (ki/nx + lj/ny)}`: along x (rows), then along y (columns).
fn inverse_2d(modes: &mut [Complex], nx: usize, ny: usize) {
    let mut planner = FftPlannerScalar::<f64>::new();
    let rows = planner.plan_fft_inverse(nx);
    let cols = planner.plan_fft_inverse(ny);
    let mut scratch = vec![
        Complex::new(0.0, 0.0);
        rows.get_inplace_scratch_len()
            .max(cols.get_inplace_scratch_len())
    ];
    for row in modes.chunks_exact_mut(nx) {
        rows.process_with_scratch(row, &mut scratch[..rows.get_inplace_scratch_len()]);
    }
    let mut col = vec![Complex::new(0.0, 0.0); ny];
    for i in 0..nx {
        for (j, c) in col.iter_mut().enumerate() {
            *c = modes[j * nx + i];
        }
        cols.process_with_scratch(&mut col, &mut scratch[..cols.get_inplace_scratch_len()]);
        for (j, c) in col.iter().enumerate() {
            modes[j * nx + i] = *c;
        }
    }
}

/// The height-difference structure function along both grid axes:
/// `S(r) = ⟨|h(x + r) - h(x)|²⟩` for lags `r = 1..=max_lag` grid steps, averaged over every
/// point and both axes (periodic). Independent of how the surface was made.
pub fn structure_function(s: &Surface, max_lag: usize) -> Vec<f64> {
    (1..=max_lag)
        .map(|r| {
            let mut sum = 0.0;
            for j in 0..s.ny as i64 {
                for i in 0..s.nx as i64 {
                    let h = s.at(i, j);
                    sum +=
                        (s.at(i + r as i64, j) - h).powi(2) + (s.at(i, j + r as i64) - h).powi(2);
                }
            }
            sum / (2 * s.nx * s.ny) as f64
        })
        .collect()
}

/// Least-squares slope of `log y` against `log x`.
pub fn log_log_slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len().min(y.len()) as f64;
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = lx.iter().map(|a| (a - mx).powi(2)).sum();
    sxy / sxx
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The direct 2-D sum, `O(n⁴)`: the definition the transform must meet.
    fn direct(modes: &[Complex], nx: usize, ny: usize) -> Vec<Complex> {
        let mut out = vec![Complex::new(0.0, 0.0); nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                let mut s = Complex::new(0.0, 0.0);
                for l in 0..ny {
                    for k in 0..nx {
                        let ang = 2.0
                            * PI
                            * (((k * i) % nx) as f64 / nx as f64
                                + ((l * j) % ny) as f64 / ny as f64);
                        s += modes[l * nx + k] * Complex::new(ang.cos(), ang.sin());
                    }
                }
                out[j * nx + i] = s;
            }
        }
        out
    }

    #[test]
    fn transform_matches_the_direct_sum_for_any_size() {
        // A power of two, a prime, and mixed radices.
        for (nx, ny) in [(16, 8), (7, 5), (12, 9), (10, 6)] {
            let modes: Vec<Complex> = (0..nx * ny)
                .map(|k| Complex::new((k as f64 * 0.7).sin(), (k as f64 * 0.3).cos()))
                .collect();
            let mut fast = modes.clone();
            inverse_2d(&mut fast, nx, ny);
            let slow = direct(&modes, nx, ny);
            for (a, b) in fast.iter().zip(&slow) {
                assert!((a - b).norm() < 1e-9, "{nx} x {ny}: {a} against {b}");
            }
        }
    }
}
