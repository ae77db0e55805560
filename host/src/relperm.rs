//! Relative permeabilities from `relperm-slit` runs (`meniscus relperm SINGLE RUN...`).
//!
//! Each two-fluid run's `flux.csv` (the `flux` observer, `docs/CURVES.md`) holds the flux per
//! width of the invader and of the resident. Averaged over the last quarter of the run's
//! time and divided by the single-phase flux of the same fracture (a `permeability-slit`
//! run's folder, whose fluid has the viscosity of the phase it is divided into), they are the
//! two phases' relative permeabilities at the resident's saturation `S` (its share of the
//! fluid particles at the end). The resident fills the aperture below the height
//! `invasion.resident.below`: a stratified distribution. Its reference is the local cubic
//! law's layered share ([`crate::fracture::reynolds::stratified_share`]) on the run's own
//! fracture, read from the scenario in the run's checkpoint; for two fluids of equal
//! viscosity it is the lubrication answer (between plates, two-layer Poiseuille flow).
//!
//! The curves are also fitted with Corey's power laws `kr_resident = S^n_r` and
//! `kr_invader = (1 - S)^n_i`, each exponent by least squares (Newton on the one parameter,
//! its standard error from the residual variance and the curvature).

use crate::fracture::aperture::Fracture;
use crate::fracture::reynolds::stratified_share;
use crate::retention::read_table;
use crate::scenario::ScenarioFile;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One run's point of the curves.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// The run's folder.
    pub run: PathBuf,
    /// The resident's saturation of the fluid (its share of the fluid particles).
    pub saturation: f64,
    /// The resident's (lower layer's) relative permeability.
    pub kr_resident: f64,
    /// The invader's (upper layer's).
    pub kr_invader: f64,
    /// The height below which the resident was placed.
    pub below: f64,
    /// The local cubic law's layered share below it (the resident's reference; the
    /// invader's is one minus it).
    pub reference: f64,
    /// The resident's viscosity over the invader's (the reference holds for 1).
    pub viscosity_ratio: f64,
}

/// A Corey exponent and its standard error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corey {
    /// The exponent `n`.
    pub n: f64,
    /// Its standard error (`NaN` with a single point).
    pub stderr: f64,
    /// The fit's rms residual.
    pub rms: f64,
}

/// The curves of a set of runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Curves {
    /// The single-phase flux per width the fluxes are divided by.
    pub single_flux: f64,
    /// The points, in increasing saturation.
    pub points: Vec<Point>,
    /// Corey's exponent for the resident, `S^n`.
    pub corey_resident: Option<Corey>,
    /// Corey's exponent for the invader, `(1 - S)^n`.
    pub corey_invader: Option<Corey>,
}

/// The file `meniscus relperm` writes by default.
pub const CSV: &str = "relperm.csv";

/// Means of the invader's and the resident's flux per width over the last quarter of the
/// run's time, and the counts of both at the end, from `dir/flux.csv`.
fn mean_fluxes(dir: &Path) -> Result<(f64, f64, f64, f64), String> {
    let path = dir.join("flux.csv");
    let (header, rows) = read_table(&path)?;
    let col = |name: &str| {
        header.iter().position(|h| h == name).ok_or_else(|| {
            format!(
                "{}: no `{name}` column (the `flux` observer's table of this build is needed)",
                path.display()
            )
        })
    };
    let (time, q, fluid) = (col("time")?, col("flux_per_width")?, col("fluid")?);
    let resident = col("resident").ok();
    let q_res = col("resident_flux_per_width").ok();
    let last = rows
        .last()
        .ok_or_else(|| format!("{}: no rows", path.display()))?;
    let t_end = last[time];
    let late: Vec<&Vec<f64>> = rows.iter().filter(|r| r[time] >= 0.75 * t_end).collect();
    let mean = |k: usize| late.iter().map(|r| r[k]).sum::<f64>() / late.len() as f64;
    let res_flux = q_res.map_or(0.0, mean);
    let res_count = resident.map_or(0.0, |k| last[k]);
    Ok((mean(q), res_flux, last[fluid], res_count))
}

/// The fracture and the resident of the invasion scenario in `dir/checkpoint.bin`: the
/// fracture, the height below which the resident was placed (if any), and the viscosities
/// of the invader and the resident.
fn set_up(dir: &Path) -> Result<(Fracture, Option<f64>, f64, f64), String> {
    let path = dir.join("checkpoint.bin");
    let (_, s) = crate::run::load_checkpoint(&path).map_err(|e| e.to_string())?;
    let ScenarioFile::Invasion(s) = s else {
        return Err(format!(
            "{}: a particle scenario's checkpoint; relperm reads permeability-slit and \
             relperm-slit runs",
            path.display()
        ));
    };
    let c = &s.invasion;
    if !c.periodic_x {
        return Err(format!(
            "{}: the run `{}` is not periodic along the flow (invasion.periodic_x): its fluxes \
             are not a steady Darcy flux",
            path.display(),
            s.name
        ));
    }
    let f = Fracture::new(&c.fracture).map_err(|e| format!("{}: {e}", path.display()))?;
    let below = c.resident.as_ref().and_then(|r| r.below);
    let eta_res = c
        .resident
        .as_ref()
        .and_then(|r| r.viscosity)
        .unwrap_or(c.viscosity);
    Ok((f, below, c.viscosity, eta_res))
}

/// Corey's exponent of `kr = x^n` through `(x, kr)` by least squares.
pub fn corey(pts: &[(f64, f64)]) -> Option<Corey> {
    let pts: Vec<(f64, f64)> = pts
        .iter()
        .copied()
        .filter(|&(x, _)| x > 0.0 && x < 1.0)
        .collect();
    if pts.is_empty() {
        return None;
    }
    let rss = |n: f64| {
        pts.iter()
            .map(|&(x, y)| (x.powf(n) - y).powi(2))
            .sum::<f64>()
    };
    // The first and second derivatives of the residual sum in n.
    let derivs = |n: f64| {
        pts.iter().fold((0.0, 0.0), |(d1, d2), &(x, y)| {
            let (p, l) = (x.powf(n), x.ln());
            (
                d1 + 2.0 * (p - y) * p * l,
                d2 + 2.0 * (p * l).powi(2) + 2.0 * (p - y) * p * l * l,
            )
        })
    };
    // A coarse scan for the basin, then Newton.
    let mut n = (1..=80)
        .map(|k| 0.1 * k as f64)
        .min_by(|a, b| rss(*a).total_cmp(&rss(*b)))?;
    for _ in 0..50 {
        let (d1, d2) = derivs(n);
        if d2 <= 0.0 {
            break;
        }
        let step = d1 / d2;
        n = (n - step).max(1e-3);
        if step.abs() < 1e-12 {
            break;
        }
    }
    let (_, d2) = derivs(n);
    let dof = pts.len() as f64 - 1.0;
    let stderr = if dof > 0.0 && d2 > 0.0 {
        (2.0 * rss(n) / dof / d2).sqrt()
    } else {
        f64::NAN
    };
    Some(Corey {
        n,
        stderr,
        rms: (rss(n) / pts.len() as f64).sqrt(),
    })
}

/// The curves of the two-fluid runs `runs` against the single-phase run `single`.
pub fn analyse(single: &Path, runs: &[PathBuf]) -> Result<Curves, String> {
    if runs.is_empty() {
        return Err("no two-fluid run given: name one or more relperm-slit folders".into());
    }
    let (q1, _, _, _) = mean_fluxes(single)?;
    if !(q1.is_finite() && q1 > 0.0) {
        return Err(format!(
            "{}: the single-phase flux is {q1}, not positive: the run did not flow",
            single.display()
        ));
    }
    let (f1, below1, _, _) = set_up(single)?;
    if below1.is_some() {
        return Err(format!(
            "{}: a two-fluid run (invasion.resident.below is set); the single-phase run is a \
             permeability-slit folder",
            single.display()
        ));
    }
    let mut points = Vec::new();
    for run in runs {
        let (f, below, eta_inv, eta_res) = set_up(run)?;
        if f != f1 {
            return Err(format!(
                "{}: its fracture is not the single-phase run's ({}): give both the same \
                 invasion.fracture",
                run.display(),
                single.display()
            ));
        }
        let below = below.ok_or_else(|| {
            format!(
                "{}: no invasion.resident.below: not a stratified two-fluid run",
                run.display()
            )
        })?;
        let (q_inv, q_res, n_inv, n_res) = mean_fluxes(run)?;
        if n_inv + n_res <= 0.0 {
            return Err(format!("{}: no fluid particles at the end", run.display()));
        }
        let reference = stratified_share(&f, below).map_err(|e| e.to_string())?;
        points.push(Point {
            run: run.clone(),
            saturation: n_res / (n_inv + n_res),
            kr_resident: q_res / q1,
            kr_invader: q_inv / q1,
            below,
            reference,
            viscosity_ratio: eta_res / eta_inv,
        });
    }
    points.sort_by(|a, b| a.saturation.total_cmp(&b.saturation));
    let res: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (p.saturation, p.kr_resident))
        .collect();
    let inv: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (1.0 - p.saturation, p.kr_invader))
        .collect();
    Ok(Curves {
        single_flux: q1,
        corey_resident: corey(&res),
        corey_invader: corey(&inv),
        points,
    })
}

/// The points as CSV.
pub fn csv(c: &Curves) -> String {
    let mut s = String::from(
        "run,below,saturation,kr_resident,kr_invader,sum,reference_resident,reference_invader,viscosity_ratio\n",
    );
    for p in &c.points {
        let _ = writeln!(
            s,
            "{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{}",
            p.run.display(),
            p.below,
            p.saturation,
            p.kr_resident,
            p.kr_invader,
            p.kr_resident + p.kr_invader,
            p.reference,
            1.0 - p.reference,
            p.viscosity_ratio
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Corey's exponent of exact power-law points comes back, with no error; noisy points
    /// give it within their noise, and a perturbed exponent is told apart.
    #[test]
    fn corey_fits_recover_their_exponent() {
        for n in [0.7, 1.0, 2.5, 4.0] {
            let pts: Vec<(f64, f64)> = (1..10)
                .map(|k| {
                    let x = 0.1 * k as f64;
                    (x, x.powf(n))
                })
                .collect();
            let c = corey(&pts).unwrap();
            assert!((c.n - n).abs() < 1e-9, "{n}: {c:?}");
            assert!(c.rms < 1e-9 && c.stderr < 1e-6, "{c:?}");
        }
        let noisy: Vec<(f64, f64)> = (1..10)
            .map(|k| {
                let x = 0.1 * k as f64;
                (x, x.powf(2.0) + if k % 2 == 0 { 0.01 } else { -0.01 })
            })
            .collect();
        let c = corey(&noisy).unwrap();
        assert!((c.n - 2.0).abs() < 3.0 * c.stderr + 0.05, "{c:?}");
        assert!((c.n - 2.3).abs() > 3.0 * c.stderr, "{c:?}");
        assert!(corey(&[(0.0, 0.0), (1.0, 1.0)]).is_none());
    }
}
