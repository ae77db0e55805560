//! The local cubic law: the fracture's permeability from the Reynolds lubrication equation
//! on its aperture field, the continuum reference the SPH flux is compared with.
//!
//! Between walls a distance `a(x, y)` apart, a slow flow has the depth-integrated flux
//! `q = −a³/(12η) ∇p` (plane Poiseuille at every point: the cubic law applied locally), and
//! mass conservation `∇·q = 0` gives the Reynolds equation
//!
//! `∇·(a³ ∇p) = 0`,
//!
//! here with `p = 1` on the inlet column (`x = 0`), `p = 0` on the outlet column
//! (`x = (nx − 1) dx`), periodic across the flow (`y`). The grid is the fracture's own
//! (`Fracture::aperture_at`); between two neighbouring points the conductance is the harmonic
//! mean of their `a³` (a finite-volume face: two segments in series), 0 where either is
//! closed. The total flux `Q` through the inlet defines the **hydraulic aperture** `a_h`, the
//! parallel-plate gap that carries the same flux under the same gradient:
//! `a_h³ = 12 η Q L / (W Δp)`, `L` the length between the two columns and `W` the width; the
//! intrinsic permeability of the open gap is `k = a_h²/12` and the transmissivity `a_h³/12`.
//! For parallel plates `a_h = a` exactly; for apertures in series along the flow `a_h³` is
//! the harmonic mean of `a³`, in parallel strips across it the arithmetic mean.
//!
//! The system is symmetric positive definite (the unknowns are the points between the two
//! columns; a point with no open face is fixed at 0), solved by conjugate gradients with a
//! Jacobi preconditioner, matrix-free on the grid: a five-point operator, a few hundred
//! iterations on the paper's 128 x 128 grid, thirty lines against a sparse-matrix crate (the
//! permissive ones bring a dense linear-algebra library with them).

use super::aperture::Fracture;

/// The local cubic law's answer for a fracture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reynolds {
    /// The hydraulic aperture `a_h` (`a_h³ = 12 η Q L / (W Δp)`).
    pub hydraulic_aperture: f64,
    /// The cubic law on the mean aperture, `⟨a⟩`, for comparison (`a_h / ⟨a⟩ < 1` for rough
    /// walls).
    pub mean_aperture: f64,
    /// Conjugate-gradient iterations taken.
    pub iterations: usize,
    /// Relative residual `|r| / |b|` at the end.
    pub residual: f64,
}

/// Why the Reynolds solve has no answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReynoldsError {
    /// Fewer than three grid points along the flow.
    #[error(
        "the aperture grid has {0} points along the flow: the Reynolds solve needs at least 3"
    )]
    TooShort(usize),
    /// No open path from the inlet to the outlet.
    #[error("no open path from the inlet to the outlet: the fracture carries no flux")]
    Closed,
    /// Conjugate gradients did not reach the tolerance.
    #[error(
        "the Reynolds solve did not converge ({iterations} iterations, residual {residual:.2e})"
    )]
    NoConvergence {
        /// Iterations taken.
        iterations: usize,
        /// Relative residual reached.
        residual: f64,
    },
}

/// Harmonic mean of two conductances (0 if either is 0).
fn face(c1: f64, c2: f64) -> f64 {
    if c1 <= 0.0 || c2 <= 0.0 {
        0.0
    } else {
        2.0 * c1 * c2 / (c1 + c2)
    }
}

/// The Reynolds equation's solution on a fracture's grid: the pressure at every point (1 on
/// the inlet column, 0 on the outlet and at closed points) and the x-faces' conductances.
struct Solution {
    p: Vec<f64>,
    tx: Vec<f64>,
    iterations: usize,
    residual: f64,
}

/// Solves the Reynolds equation on `f`'s aperture grid (see the module docs).
pub fn local_cubic_law(f: &Fracture) -> Result<Reynolds, ReynoldsError> {
    let (nx, ny) = (f.lower.nx, f.lower.ny);
    let Solution {
        p,
        tx,
        iterations,
        residual,
    } = solve(f)?;
    let (dx, dy) = f.spacing();
    let idx = |i: usize, j: usize| j * nx + i;
    // The flux through the inlet faces (per 12 η): Σ_j T_x (1 − p_1j) over dx, times dy.
    let q: f64 = (0..ny).map(|j| tx[idx(0, j)] * (1.0 - p[idx(1, j)])).sum();
    // Closed if the inlet's faces carry nothing beyond the solver's tolerance.
    let open: f64 = (0..ny).map(|j| tx[idx(0, j)]).sum();
    if q <= 1e-9 * open {
        return Err(ReynoldsError::Closed);
    }
    let length = (nx - 1) as f64 * dx;
    let width = ny as f64 * dy;
    // q is Σ a³ Δp/dx · dy with Δp = 1 over the whole length: a_h³ = q L / W.
    let hydraulic_aperture = (q * length / width).cbrt();
    let n = nx * ny;
    let mean_aperture = (0..n).map(|k| f.aperture_at(k % nx, k / nx)).sum::<f64>() / n as f64;
    Ok(Reynolds {
        hydraulic_aperture,
        mean_aperture,
        iterations,
        residual,
    })
}

/// The share of the local cubic law's flux that runs below the height `z`, for two fluids
/// of equal viscosity in layers split by the plane `z` (the stratified distribution of the
/// `relperm-slit` runs; `invasion.resident.below`). With equal viscosities the layers do not
/// change the flow: each x-face between two grid points carries its Reynolds flux with a
/// plane Poiseuille profile across its gap, and the share of a parabola below a fraction `s`
/// of the gap is `3s² - 2s³`. So the lower fluid's relative permeability is
/// `Σ q_face (3s² - 2s³) / Σ q_face` over every x-face (every cross-section carries the same
/// total), `s = (z - bottom)/(top - bottom)` at the face (the mean of its two points),
/// clamped to 0..1; the upper fluid's is one minus it. For parallel plates it is
/// `3S² - 2S³` with `S` the lower layer's share of the gap.
pub fn stratified_share(f: &Fracture, z: f64) -> Result<f64, ReynoldsError> {
    let (nx, ny) = (f.lower.nx, f.lower.ny);
    let Solution { p, tx, .. } = solve(f)?;
    let idx = |i: usize, j: usize| j * nx + i;
    let (mut total, mut below) = (0.0, 0.0);
    for j in 0..ny {
        for i in 0..nx - 1 {
            let (k, m) = (idx(i, j), idx(i + 1, j));
            let q = tx[k] * (p[k] - p[m]);
            let lo = 0.5 * (f.lower.heights[k] + f.lower.heights[m]);
            let hi = 0.5 * (f.upper.heights[k] + f.upper.heights[m]);
            let s = if hi > lo {
                ((z - lo) / (hi - lo)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            total += q;
            below += q * s * s * (3.0 - 2.0 * s);
        }
    }
    if total <= 0.0 {
        return Err(ReynoldsError::Closed);
    }
    Ok(below / total)
}

/// The conjugate-gradient solve of the Reynolds equation on `f`'s grid.
fn solve(f: &Fracture) -> Result<Solution, ReynoldsError> {
    let (nx, ny) = (f.lower.nx, f.lower.ny);
    if nx < 3 {
        return Err(ReynoldsError::TooShort(nx));
    }
    let (dx, dy) = f.spacing();
    let c: Vec<f64> = (0..nx * ny)
        .map(|k| f.aperture_at(k % nx, k / nx).powi(3))
        .collect();
    // Face conductances over the face's length (the operator's coefficients): along x
    // between (i, j) and (i+1, j), along y between (i, j) and (i, j+1 mod ny).
    let idx = |i: usize, j: usize| j * nx + i;
    let tx: Vec<f64> = (0..nx * ny)
        .map(|k| {
            let (i, j) = (k % nx, k / nx);
            if i + 1 < nx {
                face(c[k], c[idx(i + 1, j)]) * dy / dx
            } else {
                0.0
            }
        })
        .collect();
    let ty: Vec<f64> = (0..nx * ny)
        .map(|k| {
            let (i, j) = (k % nx, k / nx);
            if ny > 1 {
                face(c[k], c[idx(i, (j + 1) % ny)]) * dx / dy
            } else {
                0.0
            }
        })
        .collect();
    let interior = |k: usize| {
        let i = k % nx;
        i > 0 && i + 1 < nx
    };
    let diag: Vec<f64> = (0..nx * ny)
        .map(|k| {
            let (i, j) = (k % nx, k / nx);
            let mut d = tx[k] + ty[k];
            if i > 0 {
                d += tx[idx(i - 1, j)];
            }
            if ny > 1 {
                d += ty[idx(i, (j + ny - 1) % ny)];
            }
            d
        })
        .collect();
    // A point with no open face is fixed at 0 (its row: identity).
    let free = |k: usize| interior(k) && diag[k] > 0.0;
    // The operator on the free points, with the columns held at p = 1 (inlet) and 0 moved to
    // the right-hand side.
    let apply = |p: &[f64], out: &mut [f64]| {
        for k in 0..nx * ny {
            if !free(k) {
                out[k] = p[k];
                continue;
            }
            let (i, j) = (k % nx, k / nx);
            let mut s = diag[k] * p[k];
            let mut off = |m: usize, t: f64| {
                if free(m) {
                    s -= t * p[m];
                }
            };
            off(idx(i + 1, j), tx[k]);
            off(idx(i - 1, j), tx[idx(i - 1, j)]);
            if ny > 1 {
                off(idx(i, (j + 1) % ny), ty[k]);
                off(idx(i, (j + ny - 1) % ny), ty[idx(i, (j + ny - 1) % ny)]);
            }
            out[k] = s;
        }
    };
    // b: the inlet's p = 1 through the faces of the points next to it.
    let mut b = vec![0.0; nx * ny];
    for j in 0..ny {
        let k = idx(1, j);
        if free(k) {
            b[k] = tx[idx(0, j)];
        }
    }
    let bnorm = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    if bnorm == 0.0 {
        return Err(ReynoldsError::Closed);
    }
    // Preconditioned conjugate gradients.
    let n = nx * ny;
    let m_inv: Vec<f64> = (0..n)
        .map(|k| if free(k) { 1.0 / diag[k] } else { 1.0 })
        .collect();
    let mut p = vec![0.0; n];
    let mut r = b.clone();
    let mut z: Vec<f64> = r.iter().zip(&m_inv).map(|(r, m)| r * m).collect();
    let mut d = z.clone();
    let mut rz: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
    let mut ad = vec![0.0; n];
    let tol = 1e-11;
    let max_iter = 20 * n + 100;
    let mut iterations = 0;
    let mut residual = 1.0;
    while iterations < max_iter {
        apply(&d, &mut ad);
        let dad: f64 = d.iter().zip(&ad).map(|(a, b)| a * b).sum();
        if dad <= 0.0 {
            break;
        }
        let alpha = rz / dad;
        for k in 0..n {
            p[k] += alpha * d[k];
            r[k] -= alpha * ad[k];
        }
        iterations += 1;
        residual = r.iter().map(|v| v * v).sum::<f64>().sqrt() / bnorm;
        if residual < tol {
            break;
        }
        for k in 0..n {
            z[k] = r[k] * m_inv[k];
        }
        let rz_new: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
        let beta = rz_new / rz;
        rz = rz_new;
        for k in 0..n {
            d[k] = z[k] + beta * d[k];
        }
    }
    if residual >= tol {
        return Err(ReynoldsError::NoConvergence {
            iterations,
            residual,
        });
    }
    // The columns' own values: the inlet at 1, the outlet and closed points at 0.
    for (k, v) in p.iter_mut().enumerate() {
        if !free(k) {
            *v = if k % nx == 0 { 1.0 } else { 0.0 };
        }
    }
    Ok(Solution {
        p,
        tx,
        iterations,
        residual,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{builtin, InvasionScenario};

    fn slit() -> Fracture {
        let s = InvasionScenario::from_toml(builtin::text("quickstart").unwrap()).unwrap();
        Fracture::new(&s.invasion.fracture).unwrap()
    }

    fn set_aperture(f: &mut Fracture, a: impl Fn(usize, usize) -> f64) {
        let (nx, ny) = (f.lower.nx, f.lower.ny);
        for j in 0..ny {
            for i in 0..nx {
                let k = j * nx + i;
                f.upper.heights[k] = f.lower.heights[k] + a(i, j);
            }
        }
    }

    #[test]
    fn parallel_plates_give_their_own_aperture() {
        let f = slit();
        let r = local_cubic_law(&f).unwrap();
        assert!((r.hydraulic_aperture - 3.0).abs() < 1e-9, "{r:?}");
        assert!((r.mean_aperture - 3.0).abs() < 1e-12);
    }

    #[test]
    fn strips_across_the_flow_average_a_cubed_and_steps_along_it_take_the_harmonic_mean() {
        // Strips: half the width at 2, half at 4: a_h³ = (8 + 64) / 2.
        let mut f = slit();
        let ny = f.lower.ny;
        set_aperture(&mut f, |_, j| if j < ny / 2 { 2.0 } else { 4.0 });
        let r = local_cubic_law(&f).unwrap();
        assert!(
            (r.hydraulic_aperture - 36.0_f64.cbrt()).abs() < 1e-7,
            "{r:?}"
        );
        // Steps in series along x: the faces' harmonic means are the discrete series law.
        let mut f = slit();
        let nx = f.lower.nx;
        set_aperture(&mut f, |i, _| if i < nx / 2 { 2.0 } else { 4.0 });
        let r = local_cubic_law(&f).unwrap();
        let faces: Vec<f64> = (0..nx - 1)
            .map(|i| {
                let c = |i: usize| if i < nx / 2 { 8.0 } else { 64.0 };
                face(c(i), c(i + 1))
            })
            .collect();
        let series = (nx - 1) as f64 / faces.iter().map(|t| 1.0 / t).sum::<f64>();
        assert!((r.hydraulic_aperture - series.cbrt()).abs() < 1e-7, "{r:?}");
        assert!(r.hydraulic_aperture < r.mean_aperture);
    }

    #[test]
    fn a_closed_band_across_the_flow_carries_nothing_and_a_dead_end_changes_nothing() {
        let mut f = slit();
        let nx = f.lower.nx;
        set_aperture(&mut f, |i, _| if i == nx / 2 { 0.0 } else { 3.0 });
        assert_eq!(local_cubic_law(&f), Err(ReynoldsError::Closed));
        // One closed point inside: the flux goes round it, a_h a little below 3.
        let mut f = slit();
        set_aperture(&mut f, |i, j| if i == 10 && j == 3 { 0.0 } else { 3.0 });
        let r = local_cubic_law(&f).unwrap();
        assert!(
            r.hydraulic_aperture < 3.0 && r.hydraulic_aperture > 2.9,
            "{r:?}"
        );
    }

    #[test]
    fn the_papers_rough_fracture_carries_less_than_its_mean_aperture() {
        let s = InvasionScenario::from_toml(builtin::text("fracture-wetting").unwrap()).unwrap();
        let f = Fracture::new(&s.invasion.fracture).unwrap();
        let r = local_cubic_law(&f).unwrap();
        assert!(r.residual < 1e-11);
        assert!(
            r.hydraulic_aperture < r.mean_aperture && r.hydraulic_aperture > 0.3 * r.mean_aperture,
            "{r:?}"
        );
    }

    /// Between plates the layered share is the two-layer Poiseuille share `3S² - 2S³`
    /// exactly; on a rough fracture it runs from 0 below the lower wall to 1 above the upper
    /// one, rising with the split.
    #[test]
    fn layered_shares_are_two_layer_poiseuille_between_plates_and_rise_on_rough_walls() {
        let f = slit();
        let (lo, hi) = (f.lower.heights[0], f.upper.heights[0]);
        for s in [0.0, 0.25, 0.5, 0.8, 1.0] {
            let kr = stratified_share(&f, lo + s * (hi - lo)).unwrap();
            let want = 3.0 * s * s - 2.0 * s * s * s;
            assert!((kr - want).abs() < 1e-9, "S {s}: {kr} against {want}");
        }
        let s = InvasionScenario::from_toml(builtin::text("pc-rough").unwrap()).unwrap();
        let f = Fracture::new(&s.invasion.fracture).unwrap();
        let st = f.stats();
        assert_eq!(stratified_share(&f, st.lower_min - 0.1).unwrap(), 0.0);
        assert_eq!(stratified_share(&f, st.upper_max + 0.1).unwrap(), 1.0);
        let zs: Vec<f64> = (0..=20)
            .map(|k| st.lower_min + (st.upper_max - st.lower_min) * k as f64 / 20.0)
            .collect();
        let kr: Vec<f64> = zs
            .iter()
            .map(|&z| stratified_share(&f, z).unwrap())
            .collect();
        assert!(kr.windows(2).all(|w| w[1] >= w[0]), "{kr:?}");
    }
}
