//! `meniscus retention DIR`: the capillary pressure-saturation curve of a fracture from the
//! columns at rest of a `capillary` run (`pc-slit`, `pc-rough`; docs/CURVES.md), with its
//! van Genuchten and Brooks-Corey fits.
//!
//! **The hanging column.** A wetting liquid held above a reservoir under gravity `g` along
//! the fracture is at rest when its pressure falls hydrostatically with height; the gas is at
//! zero pressure, so at height `x` the capillary pressure is `Pc(x) = -p(x)`, and the slice of
//! the fracture at `x` holds the liquid saturation `S(x)` that the slice's apertures keep at
//! that `Pc`. One window of the `capillary` observer at rest therefore gives a whole curve of
//! `(S, Pc)` pairs, one per bin (`capillary_profile.csv`'s `fill` and `capillary_pressure`).
//!
//! **Stages and branches.** Consecutive windows with the same `g` (`capillary.csv`) are one
//! stage: a phase of the scenario. The first stage is imbibition (the liquid rises into the
//! empty fracture); a stage whose `|g|` is larger than the one before drains the column
//! (drainage), a smaller one lets it rise again (imbibition). A stage is **settled** when its
//! last two windows' saturations differ by less than `settle` (an absolute saturation); each
//! stage's last window gives its points. Bins within `margin` of the reservoir or of the far
//! end are left out.
//!
//! **The fits**, each by least squares in `S` over one branch's points (Levenberg-Marquardt
//! on three parameters, bounded by a change of variables, started from a small grid):
//!
//! * van Genuchten (1980): `S = Sr + (1 - Sr) [1 + (α Pc)^n]^-(1 - 1/n)`;
//! * Brooks and Corey (1964): `S = Sr + (1 - Sr) (Pc / Pe)^-λ` above the entry pressure
//!   `Pe`, `S = 1` below it.
//!
//! Each parameter's standard error is the square root of the diagonal of
//! `s² (JᵀJ)⁻¹` at the optimum, `J` the residuals' Jacobian in the parameters themselves and
//! `s²` the residual variance over `N - 3` degrees of freedom: the uncertainty of the fit to
//! these points, not of the rock.
//!
//! Writes `DIR/retention.csv` (the points) and `DIR/retention_fit.csv` (one row per branch);
//! both are all numbers, so `meniscus.table` reads them (`drainage` is 0 for imbibition, 1
//! for drainage).

use std::fmt::Write as _;
use std::path::Path;

/// The points' table.
pub const CSV: &str = "retention.csv";
/// Its header.
pub const HEADER: &str = "stage,drainage,g,step,settled,x,saturation,capillary_pressure";
/// The fits' table.
pub const FIT_CSV: &str = "retention_fit.csv";
/// Its header.
pub const FIT_HEADER: &str = "drainage,points,vg_alpha,vg_alpha_err,vg_n,vg_n_err,vg_sr,\
vg_sr_err,vg_rms,bc_entry,bc_entry_err,bc_lambda,bc_lambda_err,bc_sr,bc_sr_err,bc_rms";

/// A retention model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// `[α, n, Sr]`.
    VanGenuchten,
    /// `[Pe, λ, Sr]`.
    BrooksCorey,
}

impl Model {
    /// The model's saturation at capillary pressure `pc`.
    pub fn saturation(self, p: [f64; 3], pc: f64) -> f64 {
        let sr = p[2];
        let se = match self {
            Model::VanGenuchten => {
                if pc <= 0.0 {
                    1.0
                } else {
                    let (alpha, n) = (p[0], p[1]);
                    (1.0 + (alpha * pc).powf(n)).powf(-(1.0 - 1.0 / n))
                }
            }
            Model::BrooksCorey => {
                let (pe, lambda) = (p[0], p[1]);
                if pc <= pe {
                    1.0
                } else {
                    (pc / pe).powf(-lambda)
                }
            }
        };
        sr + (1.0 - sr) * se
    }

    /// The parameters from the unbounded variables the search moves: the first two
    /// positive (`n > 1` for van Genuchten), `Sr` in (0, 1).
    fn params_of(self, q: [f64; 3]) -> [f64; 3] {
        let sr = 1.0 / (1.0 + (-q[2]).exp());
        match self {
            Model::VanGenuchten => [q[0].exp(), 1.0 + q[1].exp(), sr],
            Model::BrooksCorey => [q[0].exp(), q[1].exp(), sr],
        }
    }

    /// The inverse of [`Self::params_of`].
    fn free_of(self, p: [f64; 3]) -> [f64; 3] {
        let sr = p[2].clamp(1e-6, 1.0 - 1e-6);
        let q2 = (sr / (1.0 - sr)).ln();
        match self {
            Model::VanGenuchten => [p[0].ln(), (p[1] - 1.0).max(1e-9).ln(), q2],
            Model::BrooksCorey => [p[0].ln(), p[1].ln(), q2],
        }
    }
}

/// A model fitted to `(Pc, S)` points.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    /// The model.
    pub model: Model,
    /// Its parameters.
    pub params: [f64; 3],
    /// Their standard errors (infinite where the points do not determine one).
    pub stderr: [f64; 3],
    /// The root-mean-square residual in saturation.
    pub rms: f64,
}

/// Sum of squared residuals of the model with parameters `p`.
fn rss(model: Model, p: [f64; 3], pts: &[(f64, f64)]) -> f64 {
    pts.iter()
        .map(|&(pc, s)| (model.saturation(p, pc) - s).powi(2))
        .sum()
}

/// Residuals and their central-difference Jacobian with respect to `vars` mapped to the
/// parameters by `map`.
fn jacobian(
    model: Model,
    vars: [f64; 3],
    map: impl Fn([f64; 3]) -> [f64; 3],
    pts: &[(f64, f64)],
) -> (Vec<f64>, Vec<[f64; 3]>) {
    let p = map(vars);
    let r: Vec<f64> = pts
        .iter()
        .map(|&(pc, s)| model.saturation(p, pc) - s)
        .collect();
    let mut j = vec![[0.0; 3]; pts.len()];
    for k in 0..3 {
        let h = 1e-6 * vars[k].abs().max(1e-3);
        let (mut up, mut dn) = (vars, vars);
        up[k] += h;
        dn[k] -= h;
        let (pu, pd) = (map(up), map(dn));
        for (i, &(pc, _)) in pts.iter().enumerate() {
            j[i][k] = (model.saturation(pu, pc) - model.saturation(pd, pc)) / (2.0 * h);
        }
    }
    (r, j)
}

/// Solves the 3 x 3 system `a x = b` by Gaussian elimination with partial pivoting; `None`
/// if it is singular.
fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> Option<[f64; 3]> {
    for c in 0..3 {
        let piv = (c..3).max_by(|&i, &k| a[i][c].abs().total_cmp(&a[k][c].abs()))?;
        if a[piv][c].abs() < 1e-300 || !a[piv][c].is_finite() {
            return None;
        }
        a.swap(c, piv);
        b.swap(c, piv);
        for r in c + 1..3 {
            let f = a[r][c] / a[c][c];
            let pivot = a[c];
            for (ark, ack) in a[r].iter_mut().zip(pivot).skip(c) {
                *ark -= f * ack;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; 3];
    for c in (0..3).rev() {
        let s: f64 = (c + 1..3).map(|k| a[c][k] * x[k]).sum();
        x[c] = (b[c] - s) / a[c][c];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// `JᵀJ` and `Jᵀr`.
fn normal(j: &[[f64; 3]], r: &[f64]) -> ([[f64; 3]; 3], [f64; 3]) {
    let mut a = [[0.0; 3]; 3];
    let mut b = [0.0; 3];
    for (row, &ri) in j.iter().zip(r) {
        for u in 0..3 {
            b[u] += row[u] * ri;
            for v in 0..3 {
                a[u][v] += row[u] * row[v];
            }
        }
    }
    (a, b)
}

/// Levenberg-Marquardt from the free variables `q`: the best free variables and their sum
/// of squares.
fn descend(model: Model, mut q: [f64; 3], pts: &[(f64, f64)]) -> ([f64; 3], f64) {
    let mut cost = rss(model, model.params_of(q), pts);
    let mut lambda = 1e-3;
    for _ in 0..300 {
        let (r, j) = jacobian(model, q, |v| model.params_of(v), pts);
        let (a, g) = normal(&j, &r);
        let mut stepped = false;
        while lambda < 1e12 {
            let mut d = a;
            for k in 0..3 {
                d[k][k] += lambda * a[k][k].max(1e-12);
            }
            let Some(dq) = solve3(d, [-g[0], -g[1], -g[2]]) else {
                lambda *= 10.0;
                continue;
            };
            let trial = [q[0] + dq[0], q[1] + dq[1], q[2] + dq[2]];
            let c = rss(model, model.params_of(trial), pts);
            if c.is_finite() && c < cost {
                let gain = (cost - c) / cost.max(f64::MIN_POSITIVE);
                q = trial;
                cost = c;
                lambda = (lambda / 3.0).max(1e-12);
                stepped = gain > 1e-12;
                break;
            }
            lambda *= 10.0;
        }
        if !stepped {
            break;
        }
    }
    (q, cost)
}

/// Fits `model` to `(Pc, S)` points (at least four). `None` if there are too few or no
/// start converges to a finite fit.
pub fn fit(model: Model, pts: &[(f64, f64)]) -> Option<Fit> {
    if pts.len() < 4 || pts.iter().any(|&(pc, s)| !pc.is_finite() || !s.is_finite()) {
        return None;
    }
    // A scale of the pressures: the median of the positive ones.
    let mut pos: Vec<f64> = pts.iter().map(|p| p.0).filter(|&p| p > 0.0).collect();
    if pos.is_empty() {
        return None;
    }
    pos.sort_by(f64::total_cmp);
    let scale = pos[pos.len() / 2];
    let smin = pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let sr0 = (0.5 * smin).clamp(0.01, 0.9);
    let mut best: Option<([f64; 3], f64)> = None;
    for f in [0.5, 1.0, 2.0] {
        for shape in [1.5, 3.0, 6.0] {
            let p0 = match model {
                Model::VanGenuchten => [1.0 / (f * scale), shape, sr0],
                Model::BrooksCorey => [0.5 * f * scale, shape / 3.0, sr0],
            };
            let (q, c) = descend(model, model.free_of(p0), pts);
            if c.is_finite() && best.is_none_or(|(_, b)| c < b) {
                best = Some((q, c));
            }
        }
    }
    let (q, cost) = best?;
    let params = model.params_of(q);
    // Standard errors in the parameters themselves.
    let dof = pts.len().saturating_sub(3).max(1) as f64;
    let s2 = cost / dof;
    let (_, j) = jacobian(model, params, |p| p, pts);
    let (a, _) = normal(&j, &vec![0.0; pts.len()]);
    let mut stderr = [f64::INFINITY; 3];
    for (k, e) in stderr.iter_mut().enumerate() {
        let mut unit = [0.0; 3];
        unit[k] = 1.0;
        if let Some(col) = solve3(a, unit) {
            if col[k] >= 0.0 {
                *e = (s2 * col[k]).sqrt();
            }
        }
    }
    Some(Fit {
        model,
        params,
        stderr,
        rms: (cost / pts.len() as f64).sqrt(),
    })
}

/// One stage of a run: consecutive windows with the same gravity.
#[derive(Clone, Debug, PartialEq)]
pub struct Stage {
    /// The gravity along the fracture.
    pub g: f64,
    /// Whether it drains the column (its `|g|` above the stage before).
    pub drainage: bool,
    /// The step of its last window.
    pub step: u64,
    /// Its windows.
    pub windows: usize,
    /// The change of saturation over its last two windows (NaN with one window).
    pub change: f64,
    /// Whether that change is below the criterion.
    pub settled: bool,
}

/// One slice's point of the curve.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// Its stage.
    pub stage: usize,
    /// Its bin centre.
    pub x: f64,
    /// The slice's saturation.
    pub saturation: f64,
    /// Its capillary pressure.
    pub capillary_pressure: f64,
}

/// What `meniscus retention` reads from a run's folder.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// The stages.
    pub stages: Vec<Stage>,
    /// The points of each stage's last window.
    pub points: Vec<Point>,
}

/// Reads a CSV table of numbers: its header's names and rows (`NaN` allowed).
pub(crate) fn read_table(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<String> = lines
        .next()
        .ok_or_else(|| format!("{}: empty, no header line", path.display()))?
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        let row: Result<Vec<f64>, _> = line.split(',').map(|v| v.trim().parse::<f64>()).collect();
        let row = row.map_err(|e| format!("{}: row {}: {e}", path.display(), i + 1))?;
        if row.len() != header.len() {
            return Err(format!(
                "{}: row {} has {} values for {} columns",
                path.display(),
                i + 1,
                row.len(),
                header.len()
            ));
        }
        rows.push(row);
    }
    Ok((header, rows))
}

/// The index of column `name`.
fn column(path: &Path, header: &[String], name: &str) -> Result<usize, String> {
    header.iter().position(|h| h == name).ok_or_else(|| {
        format!(
            "{}: no `{name}` column (a `capillary` observer's table of this build is needed)",
            path.display()
        )
    })
}

/// Reads the stages and points of the `capillary` observer's tables in `dir`: stages
/// settled when their last two windows' saturations differ by less than `settle`, bins
/// within `margin` of either end left out.
pub fn read(dir: &Path, settle: f64, margin: f64) -> Result<Curve, String> {
    let path = dir.join(crate::observe::capillary::CSV);
    let (h, rows) = read_table(&path)?;
    let (cs, cg, csat) = (
        column(&path, &h, "step")?,
        column(&path, &h, "g")?,
        column(&path, &h, "saturation")?,
    );
    if rows.is_empty() {
        return Err(format!("{}: no windows yet", path.display()));
    }
    let mut stages: Vec<Stage> = Vec::new();
    let mut sats: Vec<Vec<f64>> = Vec::new();
    for r in &rows {
        let (step, g, s) = (r[cs] as u64, r[cg], r[csat]);
        match stages.last_mut() {
            Some(st) if st.g == g => {
                st.step = step;
                st.windows += 1;
                if let Some(v) = sats.last_mut() {
                    v.push(s);
                }
            }
            _ => {
                let drainage = match stages.last() {
                    None => false,
                    Some(prev) if g.abs() > prev.g.abs() => true,
                    Some(prev) if g.abs() < prev.g.abs() => false,
                    Some(prev) => prev.drainage,
                };
                stages.push(Stage {
                    g,
                    drainage,
                    step,
                    windows: 1,
                    change: f64::NAN,
                    settled: false,
                });
                sats.push(vec![s]);
            }
        }
    }
    for (st, s) in stages.iter_mut().zip(&sats) {
        if s.len() >= 2 {
            st.change = (s[s.len() - 1] - s[s.len() - 2]).abs();
            st.settled = st.change < settle;
        }
    }
    let path = dir.join(crate::observe::capillary::PROFILE_CSV);
    let (h, rows) = read_table(&path)?;
    let (ps, px, pf, pc) = (
        column(&path, &h, "step")?,
        column(&path, &h, "x")?,
        column(&path, &h, "fill")?,
        column(&path, &h, "capillary_pressure")?,
    );
    let (lo, hi) = rows
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
            (a.min(r[px]), b.max(r[px]))
        });
    let mut points = Vec::new();
    for (k, st) in stages.iter().enumerate() {
        for r in rows.iter().filter(|r| r[ps] as u64 == st.step) {
            let x = r[px];
            if x - lo < margin || hi - x < margin || !r[pc].is_finite() {
                continue;
            }
            points.push(Point {
                stage: k,
                x,
                saturation: r[pf],
                capillary_pressure: r[pc],
            });
        }
    }
    Ok(Curve { stages, points })
}

/// The `(Pc, S)` pairs of one branch's settled stages.
pub fn branch(curve: &Curve, drainage: bool) -> Vec<(f64, f64)> {
    curve
        .points
        .iter()
        .filter(|p| {
            let st = &curve.stages[p.stage];
            st.drainage == drainage && st.settled
        })
        .map(|p| (p.capillary_pressure, p.saturation))
        .collect()
}

/// The points' table.
pub fn points_csv(curve: &Curve) -> String {
    let mut s = format!("{HEADER}\n");
    for p in &curve.points {
        let st = &curve.stages[p.stage];
        let _ = writeln!(
            s,
            "{},{},{},{},{},{:.4},{:.5},{:.6e}",
            p.stage,
            u8::from(st.drainage),
            st.g,
            st.step,
            u8::from(st.settled),
            p.x,
            p.saturation,
            p.capillary_pressure
        );
    }
    s
}

/// One row of the fits' table.
pub fn fit_row(drainage: bool, points: usize, vg: Option<&Fit>, bc: Option<&Fit>) -> String {
    let part = |f: Option<&Fit>| match f {
        Some(f) => format!(
            "{:.6e},{:.3e},{:.6e},{:.3e},{:.6e},{:.3e},{:.4e}",
            f.params[0], f.stderr[0], f.params[1], f.stderr[1], f.params[2], f.stderr[2], f.rms
        ),
        None => ["NaN"; 7].join(","),
    };
    format!("{},{points},{},{}", u8::from(drainage), part(vg), part(bc))
}

/// One branch's fits.
#[derive(Clone, Debug, PartialEq)]
pub struct BranchFit {
    /// Drainage (or imbibition).
    pub drainage: bool,
    /// Its points.
    pub points: usize,
    /// Van Genuchten's `[α, n, Sr]`, if the points give a fit.
    pub van_genuchten: Option<Fit>,
    /// Brooks and Corey's `[Pe, λ, Sr]`.
    pub brooks_corey: Option<Fit>,
}

/// What `meniscus retention` finds in a run's folder.
#[derive(Clone, Debug, PartialEq)]
pub struct Analysis {
    /// The stages and points.
    pub curve: Curve,
    /// The fits of each branch with points, imbibition first.
    pub fits: Vec<BranchFit>,
}

/// Reads `dir`'s `capillary` tables ([`read`]), fits each branch of settled stages, and
/// writes `retention.csv` and `retention_fit.csv` there.
pub fn analyse(dir: &Path, settle: f64, margin: f64) -> Result<Analysis, String> {
    if !(settle.is_finite() && settle > 0.0) {
        return Err(format!(
            "settle must be a positive change of saturation (for example 0.01), got {settle}"
        ));
    }
    if !(margin.is_finite() && margin >= 0.0) {
        return Err(format!("margin must be a length >= 0, got {margin}"));
    }
    let curve = read(dir, settle, margin)?;
    let mut fits = Vec::new();
    let mut table = format!("{FIT_HEADER}\n");
    for drainage in [false, true] {
        let pts = branch(&curve, drainage);
        if pts.is_empty() {
            continue;
        }
        let f = BranchFit {
            drainage,
            points: pts.len(),
            van_genuchten: fit(Model::VanGenuchten, &pts),
            brooks_corey: fit(Model::BrooksCorey, &pts),
        };
        table.push_str(&fit_row(
            drainage,
            f.points,
            f.van_genuchten.as_ref(),
            f.brooks_corey.as_ref(),
        ));
        table.push('\n');
        fits.push(f);
    }
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        crate::output::atomic::write(&path, |w| {
            use std::io::Write as _;
            w.write_all(text.as_bytes())
        })
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
    };
    write(CSV, &points_csv(&curve))?;
    write(FIT_CSV, &table)?;
    Ok(Analysis { curve, fits })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points of `model` with parameters `p` at 40 pressures, with a deterministic
    /// scatter of ±`noise` in saturation.
    fn synthetic(model: Model, p: [f64; 3], noise: f64) -> Vec<(f64, f64)> {
        (0..40)
            .map(|i| {
                let pc = 0.05 + 0.04 * i as f64;
                let wiggle = noise * ((i * 7919 % 13) as f64 / 6.0 - 1.0);
                (pc, model.saturation(p, pc) + wiggle)
            })
            .collect()
    }

    #[test]
    fn van_genuchten_parameters_are_recovered_with_their_errors() {
        let truth = [2.0, 3.0, 0.1];
        let f = fit(
            Model::VanGenuchten,
            &synthetic(Model::VanGenuchten, truth, 0.01),
        )
        .unwrap();
        for (k, ((p, e), t)) in f.params.iter().zip(f.stderr).zip(truth).enumerate() {
            let off = (p - t).abs();
            assert!(off < 0.05 * t.max(0.1), "{k}: {:?}", f.params);
            // The truth lies within three standard errors, which are small but not zero.
            assert!(off < 3.0 * e + 1e-3, "{k}: {:?} ± {:?}", f.params, f.stderr);
            assert!(e > 0.0 && e < 0.1 * t.max(0.1));
        }
        assert!(f.rms < 0.01);
        // Exact points fit to round-off.
        let e = fit(
            Model::VanGenuchten,
            &synthetic(Model::VanGenuchten, truth, 0.0),
        )
        .unwrap();
        assert!((e.params[0] - 2.0).abs() < 1e-4 && (e.params[1] - 3.0).abs() < 1e-4);
        // A different curve gives different parameters: the fit reads the points.
        let other = fit(
            Model::VanGenuchten,
            &synthetic(Model::VanGenuchten, [2.6, 3.0, 0.1], 0.0),
        )
        .unwrap();
        assert!((other.params[0] - 2.6).abs() < 1e-3, "{:?}", other.params);
    }

    #[test]
    fn brooks_corey_finds_the_entry_pressure() {
        let truth = [0.4, 1.5, 0.05];
        let f = fit(
            Model::BrooksCorey,
            &synthetic(Model::BrooksCorey, truth, 0.005),
        )
        .unwrap();
        assert!((f.params[0] - 0.4).abs() < 0.02, "{:?}", f.params);
        assert!((f.params[1] - 1.5).abs() < 0.15, "{:?}", f.params);
        assert!((f.params[2] - 0.05).abs() < 0.02, "{:?}", f.params);
        // Below the entry pressure the model is saturated.
        assert_eq!(Model::BrooksCorey.saturation(f.params, 0.2), 1.0);
    }

    #[test]
    fn too_few_or_bad_points_give_no_fit() {
        assert!(fit(Model::VanGenuchten, &[(0.1, 1.0), (0.2, 0.5), (0.3, 0.2)]).is_none());
        let mut pts = synthetic(Model::VanGenuchten, [2.0, 3.0, 0.1], 0.0);
        pts[3].1 = f64::NAN;
        assert!(fit(Model::VanGenuchten, &pts).is_none());
    }
}
