//! The fracture invasion between parallel plates (a slit), where capillary theory has
//! answers: the dynamic contact angle of a wetting front against the capillary number, and
//! the gravity head at which a non-wetting fluid enters. Each run is a built-in invasion
//! scenario (`fracture-wetting-reduced`, `quickstart`) with `--set` overrides, run by the
//! one run driver on the walls that hold (reflecting surfaces, boundary pressures floored
//! at 0; docs/MODEL.md, "Bounce-back at the fracture surfaces").
//!
//! **Dynamic angle from the front.** The invasion measures the filled length of the fluid at
//! mid-aperture (`0.3 < ζ < 0.7`) and next to the walls (`ζ < 0.2` or `ζ > 0.8`), `ζ` the
//! height across the aperture `a` over `a` (host/src/fracture/invasion/mod.rs, "Measures").
//! A meniscus that is a circular arc meeting the plates at the angle `θ` (measured through
//! the invading fluid) has radius `R = (a/2)/|cos θ|`; with `t = 2u/a` the height from the
//! mid-plane in half-apertures and `r = 1/|cos θ|`, its position is
//! `x(t) = x₀ ± √(r² − t²)` (`+` for `θ > 90°`, the middle ahead), and the two bands'
//! difference is
//!
//! `d = (a/2) · ±[⟨√(r² − t²)⟩_{t<0.4} − ⟨√(r² − t²)⟩_{0.6<t<1}]`,
//!
//! `⟨·⟩` the mean over the band. [`band_difference`] computes it, [`angle_from_difference`]
//! inverts it (monotonic in `θ`; `|d| ≤ 0.207 a`, the semicircle). This is the apparent
//! angle of the arc through the front, the one the Cox-Voinov law speaks of at the scale of
//! the aperture.
//!
//! **Laws.** With `Ca = η U / σ` (`U` the front's speed, `η` the viscosity, `σ` the fracture
//! set's surface tension):
//!
//! * Cox-Voinov (Voinov 1976; Cox 1986): `θ_d³ = θ_s³ + 9 Ca ln(L/ℓ)`, `L` a macroscopic and
//!   `ℓ` a microscopic length; the study fits `θ_s³` and `9 ln(L/ℓ)` as a line in `Ca`.
//! * Hoffman-Kistler (Hoffman 1975; Kistler 1993): `θ_d = f(Ca + f⁻¹(θ_s))` with
//!   `f(x) = arccos(1 − 2 tanh(5.16 (x / (1 + 1.31 x^0.99))^0.706))`.
//!
//! **Entry.** A non-wetting fluid (`θ = 180°`) enters a slit of aperture `a` when the
//! pressure at the inlet exceeds the capillary entry pressure `2σ|cos θ|/a`; the constant-head
//! pool of length `L_pool` under gravity `g` gives `ρ g L_pool`, so the threshold is
//! `g* = 2σ|cos θ| / (ρ a L_pool)`.

use super::report::{Check, Verdict};
use super::suite::StudyError;
use crate::fracture::invasion::{self, Record};
use crate::output::plot::{self, Plot, Series, Style};
use crate::run::progress::ProgressMode;
use crate::run::RunOptions;
use crate::scenario::{builtin, with_overrides, InvasionScenario};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// The fracture set's surface tension, Kirkwood-Buff on a 3D slab (`meniscus validate
/// surface-tension-fracture`: 0.456 ± 0.002, docs/VALIDATION.md).
pub const SIGMA_FRACTURE: f64 = 0.456;

/// The mean of `√(r² − t²)` over `p < t < q` (`r ≥ q`).
fn mean_root(r: f64, p: f64, q: f64) -> f64 {
    let prim = |t: f64| 0.5 * (t * (r * r - t * t).max(0.0).sqrt() + r * r * (t / r).asin());
    (prim(q) - prim(p)) / (q - p)
}

/// The arc model's `front_mid − front_wall` over the aperture `a` for a meniscus at the angle
/// `theta` (radians, through the invading fluid): positive above 90°, negative below, 0 at
/// 90° (see the module docs).
pub fn band_difference(theta: f64) -> f64 {
    let c = theta.cos();
    if c.abs() < 1e-12 {
        return 0.0;
    }
    let r = 1.0 / c.abs();
    let sign = if c < 0.0 { 1.0 } else { -1.0 };
    0.5 * sign * (mean_root(r, 0.0, 0.4) - mean_root(r, 0.6, 1.0))
}

/// The angle (radians) whose arc gives the band difference `d_over_a` (front_mid −
/// front_wall over the aperture); clamped to 0 or π beyond the semicircle's difference.
pub fn angle_from_difference(d_over_a: f64) -> f64 {
    let (mut lo, mut hi) = (0.0_f64, std::f64::consts::PI);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if band_difference(mid) < d_over_a {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Cox-Voinov: `θ_d` (radians) for `Ca`, the static angle `theta_s` and `ln(L/ℓ)`.
pub fn cox_voinov(ca: f64, theta_s: f64, ln_ratio: f64) -> f64 {
    (theta_s.powi(3) + 9.0 * ca * ln_ratio).max(0.0).cbrt()
}

/// Hoffman's function `f(x)` (radians).
fn hoffman_f(x: f64) -> f64 {
    let x = x.max(0.0);
    (1.0 - 2.0 * (5.16 * (x / (1.0 + 1.31 * x.powf(0.99))).powf(0.706)).tanh()).acos()
}

/// Hoffman-Kistler: `θ_d` (radians) for `Ca` and the static angle `theta_s`.
pub fn hoffman_kistler(ca: f64, theta_s: f64) -> f64 {
    // f⁻¹(θ_s) by bisection: f rises from 0 to π.
    let (mut lo, mut hi) = (0.0_f64, 1e3_f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if hoffman_f(mid) < theta_s {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hoffman_f(ca + 0.5 * (lo + hi))
}

/// One slit invasion: built-in `base` with the `sets` overrides, run quietly into `out`.
fn run_slit(
    base: &str,
    sets: &[String],
    out: &Path,
    threads: usize,
) -> Result<Vec<Record>, StudyError> {
    let text = builtin::text(base).expect("a built-in scenario");
    let text = with_overrides(text, sets).map_err(crate::error::HostError::from)?;
    let s = InvasionScenario::from_toml(&text).map_err(crate::error::HostError::from)?;
    static NO_STOP: AtomicBool = AtomicBool::new(false);
    let opts = RunOptions {
        out_dir: out.to_path_buf(),
        threads,
        progress: ProgressMode::Quiet,
        stop: &NO_STOP,
        stop_at: None,
        force: true,
    };
    let (_, rep) = invasion::run(s, &opts)?;
    Ok(rep.records)
}

/// The least-squares line `y = a + b x`: `(a, b, R²)`.
fn line(pts: &[(f64, f64)]) -> (f64, f64, f64) {
    super::suite::linear_fit(pts)
}

/// The `ln(L/ℓ)` of Cox-Voinov at `θ_s = 0` that fits the windows' angles best (least squares
/// in degrees, a golden-section search over 0.05 to 50).
pub fn fit_ln_ratio(windows: &[FrontWindow]) -> f64 {
    let cost = |ln: f64| -> f64 {
        windows
            .iter()
            .map(|w| (w.angle_deg - deg(cox_voinov(w.ca, 0.0, ln))).powi(2))
            .sum()
    };
    let (mut lo, mut hi) = (0.05_f64, 50.0_f64);
    let phi = 0.5 * (5.0_f64.sqrt() - 1.0);
    for _ in 0..100 {
        let a = hi - phi * (hi - lo);
        let b = lo + phi * (hi - lo);
        if cost(a) < cost(b) {
            hi = b;
        } else {
            lo = a;
        }
    }
    0.5 * (lo + hi)
}

/// One dynamic-angle run's measures over its window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrontWindow {
    /// Gravity.
    pub g: f64,
    /// Records in the window.
    pub records: usize,
    /// The front's speed, the slope of the mean front against time.
    pub speed: f64,
    /// The mean of `front_mid − front_wall` over the window.
    pub difference: f64,
    /// The same over the window's first and second halves (by record): the front is not a
    /// steady meniscus if they differ.
    pub halves: (f64, f64),
    /// The apparent dynamic angle (degrees) from [`angle_from_difference`].
    pub angle_deg: f64,
    /// `η U / σ`.
    pub ca: f64,
}

/// The window of a wetting run: the records whose mean front lies between `from` and `to`
/// (the front formed, the sink not reached), with the speed, difference and angle there.
pub fn front_window(
    g: f64,
    records: &[Record],
    from: f64,
    to: f64,
    aperture: f64,
    viscosity: f64,
) -> Option<FrontWindow> {
    let w: Vec<&Record> = records
        .iter()
        .filter(|r| r.front_mean >= from && r.front_mean <= to)
        .collect();
    if w.len() < 4 {
        return None;
    }
    let pts: Vec<(f64, f64)> = w.iter().map(|r| (r.time, r.front_mean)).collect();
    let (_, speed, _) = line(&pts);
    let mean = |rs: &[&Record]| rs.iter().map(|r| r.curvature).sum::<f64>() / rs.len() as f64;
    let difference = mean(&w);
    let halves = (mean(&w[..w.len() / 2]), mean(&w[w.len() / 2..]));
    let angle = angle_from_difference(difference / aperture);
    Some(FrontWindow {
        g,
        records: w.len(),
        speed,
        difference,
        halves,
        angle_deg: angle.to_degrees(),
        ca: viscosity * speed / SIGMA_FRACTURE,
    })
}

fn deg(rad: f64) -> f64 {
    rad.to_degrees()
}

/// `slit-dynamic-angle`: the wetting fluid of the fracture set (`s_fb/s_ff = 2`, which
/// spreads on these walls: `θ_s = 0`) invading a slit of aperture 4 and length 16 at several
/// gravities; in each run the window where the mean front is 5 to 13 units in gives `U`,
/// `Ca` and the apparent angle. Checks: the angle rises with `Ca` (within 3°); Cox-Voinov at
/// the measured static angle (`θ_s = 0`) with `ln(L/ℓ)` fitted gives `1 ≤ ln(L/ℓ) ≤ 5` (a
/// microscopic length of order the particle spacing, the aperture being 13 spacings) and
/// fits within 15° rms. Full: g = 0.001 to 0.02 (five runs) and the old
/// walls (boundary particles alone, the plain summation) at g = 0.002 and 0.01; quick:
/// g = 0.005, 0.01, 0.02 on a slit of length 12 (window 4 to 9).
pub fn dynamic_angle_study(quick: bool, out: &Path, threads: usize) -> Result<Verdict, StudyError> {
    let mut v = Verdict::new("slit-dynamic-angle", quick);
    let aperture = 4.0;
    let viscosity = 1.0;
    let (lx, from, to) = (16.0, 5.0, 13.0);
    // Steps that take the front past the window's end at each gravity.
    let runs: &[(f64, u64)] = if quick {
        &[(0.005, 4400), (0.01, 2800), (0.02, 1600)]
    } else {
        &[
            (0.001, 14000),
            (0.002, 8000),
            (0.005, 4400),
            (0.01, 2800),
            (0.02, 1600),
        ]
    };
    let old_walls: &[f64] = if quick { &[] } else { &[0.002, 0.01] };
    let mut rows = Vec::new();
    let mut new_pts = Vec::new();
    let mut old_pts = Vec::new();
    let mut windows = Vec::new();
    let old_runs: Vec<(f64, u64)> = runs
        .iter()
        .copied()
        .filter(|(g, _)| old_walls.contains(g))
        .collect();
    for (walls, list) in [("new", runs.to_vec()), ("old", old_runs)] {
        for (g, steps) in list {
            let mut sets = vec![
                format!("invasion.g={g}"),
                format!("phases.invade.steps={steps}"),
                format!("invasion.fracture.lx={lx}"),
                format!("invasion.fracture.aperture=[{aperture}, {aperture}]"),
                format!("invasion.fracture.thickness={}", aperture + 2.0),
                format!("phases.invade.observers.pictures.steps=[{steps}]"),
                format!("phases.invade.observers.snapshots.steps=[{steps}]"),
            ];
            if walls == "old" {
                sets.push("invasion.bounce=\"none\"".into());
                sets.push("invasion.wall_pressure=\"summation\"".into());
            }
            let t = Instant::now();
            let folder = out.join(format!("{walls}_g{g}"));
            let records = run_slit("fracture-wetting-reduced", &sets, &folder, threads)?;
            let leaked = records.iter().map(|r| r.leaked).max().unwrap_or(0);
            let w = front_window(g, &records, from, to, aperture, viscosity);
            match w {
                Some(w) => {
                    eprintln!(
                        "slit-dynamic-angle {walls} walls, g = {g}: U = {:.4}, Ca = {:.3}, \
                         front_mid - front_wall = {:+.3} ({:+.3} then {:+.3}), angle {:.1} \
                         deg ({} records; {:.1} s)",
                        w.speed,
                        w.ca,
                        w.difference,
                        w.halves.0,
                        w.halves.1,
                        w.angle_deg,
                        w.records,
                        t.elapsed().as_secs_f64()
                    );
                    v.figure(format!("{walls}.ca_g{g}"), w.ca);
                    v.figure(format!("{walls}.angle_deg_g{g}"), w.angle_deg);
                    v.figure(format!("{walls}.difference_first_half_g{g}"), w.halves.0);
                    v.figure(format!("{walls}.difference_second_half_g{g}"), w.halves.1);
                    rows.push(vec![
                        if walls == "old" { 1.0 } else { 0.0 },
                        g,
                        w.speed,
                        w.ca,
                        w.difference,
                        w.halves.0,
                        w.halves.1,
                        w.angle_deg,
                        leaked as f64,
                    ]);
                    if walls == "new" {
                        new_pts.push((w.ca, w.angle_deg));
                        windows.push(w);
                    } else {
                        old_pts.push((w.ca, w.angle_deg));
                    }
                }
                None => {
                    v.check(Check::holds(
                        format!("{walls} walls, g = {g}: the front crossed {from} to {to}"),
                        false,
                    ));
                }
            }
        }
    }
    if windows.len() >= 2 {
        let mut sorted = new_pts.clone();
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        let rising = sorted.windows(2).all(|p| p[1].1 >= p[0].1 - 3.0);
        v.check(Check::holds(
            "the apparent angle rises with Ca (within 3 deg)".to_string(),
            rising,
        ));
        // Cox-Voinov at the measured static angle (θ_s = 0: the pair spreads on these walls),
        // ln(L/ℓ) the one free parameter, fitted to the angles in degrees.
        let rms = |f: &dyn Fn(f64) -> f64| {
            (windows
                .iter()
                .map(|w| (w.angle_deg - deg(f(w.ca))).powi(2))
                .sum::<f64>()
                / windows.len() as f64)
                .sqrt()
        };
        let ln_ratio = fit_ln_ratio(&windows);
        let cv_rms = rms(&|ca| cox_voinov(ca, 0.0, ln_ratio));
        let hk_rms = rms(&|ca| hoffman_kistler(ca, 0.0));
        // For comparison, θ_s free: the line θ_d³ = θ_s³ + 9 ln(L/ℓ) Ca.
        let cubes: Vec<(f64, f64)> = windows
            .iter()
            .map(|w| (w.ca, w.angle_deg.to_radians().powi(3)))
            .collect();
        let (a0, b, r2) = line(&cubes);
        let free_theta_s = deg(a0.max(0.0).cbrt());
        v.figure("cox_voinov.ln_L_over_l", ln_ratio);
        v.figure("cox_voinov.rms_deg", cv_rms);
        v.figure("cox_voinov_free.theta_s_deg", free_theta_s);
        v.figure("cox_voinov_free.ln_L_over_l", b / 9.0);
        v.figure("cox_voinov_free.r2", r2);
        v.figure("hoffman_kistler.rms_deg", hk_rms);
        v.check(Check::holds(
            "Cox-Voinov at theta_s = 0: 1 <= ln(L/l) <= 5 (l about a particle spacing)".to_string(),
            (1.0..=5.0).contains(&ln_ratio),
        ));
        v.check(Check::at_most(
            "Cox-Voinov at theta_s = 0: rms deviation (deg)",
            cv_rms,
            15.0,
        ));
        eprintln!(
            "slit-dynamic-angle: Cox-Voinov at theta_s = 0: ln(L/l) = {ln_ratio:.2} (L/l = \
             {:.1}), rms {cv_rms:.1} deg; theta_s free: theta_s = {free_theta_s:.1} deg, \
             ln(L/l) = {:.2}, R^2 = {r2:.3}; Hoffman-Kistler (theta_s = 0) rms {hk_rms:.1} deg",
            ln_ratio.exp(),
            b / 9.0
        );
        let ca_max = sorted.last().map(|p| p.0).unwrap_or(1.0) * 1.2;
        let curve = |f: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
            (0..=60)
                .map(|i| {
                    let ca = ca_max * i as f64 / 60.0;
                    (ca, deg(f(ca)))
                })
                .collect()
        };
        let mut series = vec![
            Series {
                label: format!("Cox-Voinov, theta_s = 0, ln(L/l) = {ln_ratio:.2}"),
                colour: plot::THEORY,
                style: Style::Line,
                points: curve(&|ca| cox_voinov(ca, 0.0, ln_ratio)),
            },
            Series {
                label: "Hoffman-Kistler, theta_s = 0".into(),
                colour: plot::SECOND,
                style: Style::Line,
                points: curve(&|ca| hoffman_kistler(ca, 0.0)),
            },
            Series {
                label: "new walls".into(),
                colour: plot::MEASURED,
                style: Style::Points,
                points: new_pts,
            },
        ];
        if !old_pts.is_empty() {
            series.push(Series {
                label: "old walls".into(),
                colour: plot::THEORY,
                style: Style::Points,
                points: old_pts,
            });
        }
        let plot = Plot {
            title: "Dynamic contact angle of the wetting front in a slit (aperture 4)".into(),
            x_label: "Ca = eta U / sigma".into(),
            y_label: "apparent angle (deg)".into(),
            notes: vec![
                "angle from front_mid - front_wall by the arc model".into(),
                "static angle 0: s_fb/s_ff = 2 spreads on these walls".into(),
            ],
            series,
        };
        let png = out.join("slit_dynamic_angle.png");
        plot.write_png(&png).map_err(super::suite::io_err(&png))?;
        v.files.push(png);
    }
    let csv = out.join("slit_dynamic_angle.csv");
    super::suite::write_csv(
        &csv,
        "walls_old,g,speed,ca,front_mid_minus_wall,first_half,second_half,angle_deg,leaked",
        &rows,
    )?;
    v.files.push(csv);
    Ok(v)
}

/// The speed of a non-wetting front entering: the slope of the mean front against time over
/// the records with `t ≥ 10` (the pool settled) whose front is short of `limit` (the sink
/// not near); 0 with fewer than three such records.
fn entry_speed(records: &[Record], limit: f64) -> f64 {
    let pts: Vec<(f64, f64)> = records
        .iter()
        .filter(|r| r.time >= 10.0 && r.front_mean < limit)
        .map(|r| (r.time, r.front_mean))
        .collect();
    if pts.len() < 3 {
        return 0.0;
    }
    line(&pts).1
}

/// `slit-entry`: where the non-wetting fluid's entry is decided.
///
/// *In a slit.* The non-wetting fluid of `quickstart` (`s_fb/s_ff = 0.1`, `θ = 180°` on these
/// walls) in slits of aperture 3 (and 4) from g = 0 up past the naive threshold
/// `g* = 2σ/(ρ a L_pool)` (0.0080 at a = 3, 0.0060 at a = 4), 3000 steps (t = 75) each: the
/// front's speed (`entry_speed`) and its furthest mean front against g. The pool lies
/// inside the aperture, so its meniscus is born inside the slit and never has to pass a
/// narrowing: checks that the front moves in faster at every larger g and that below `g*`
/// it still enters (its mean front more than 1 past the pool): the inlet of a uniform
/// aperture is no barrier. The pool holds a count of particles, not a pressure: against
/// gravity (g < 0, the full study at a = 3) the front stops where the pool's own pressure
/// `P0` balances the entry pressure and the adverse column, which measures `P0`.
///
/// *In the paper's fracture.* The barrier is a narrowing downstream: [`entry_gravity`] on
/// the built-in `fracture-nonwetting` fracture gives the least g at which a path to the
/// outlet opens and its bottleneck, and the pool length that would fill it at the paper's
/// g = 0.0001. Checks against the runs of docs/PAPER.md: g* lies between 0.0001 (Fig. 9,
/// the front held at the inlet) and 0.01 (Fig. 8, breakthrough).
pub fn entry_study(quick: bool, out: &Path, threads: usize) -> Result<Verdict, StudyError> {
    let mut v = Verdict::new("slit-entry", quick);
    let rho = 38.0;
    let pool_length = 1.0;
    let steps = 3000;
    let lx = 12.0;
    // The plot's height for the threshold lines: above the fastest front measured.
    let top = 0.25;
    let cases: Vec<(f64, Vec<f64>)> = if quick {
        vec![(3.0, vec![0.0, 0.002, 0.006])]
    } else {
        vec![
            (
                3.0,
                vec![
                    -0.004, -0.002, 0.0, 0.001, 0.002, 0.004, 0.006, 0.008, 0.010,
                ],
            ),
            (4.0, vec![0.0, 0.002, 0.004, 0.006, 0.008]),
        ]
    };
    let mut rows = Vec::new();
    let mut series = Vec::new();
    for (k, (aperture, gs)) in cases.iter().enumerate() {
        let predicted = 2.0 * SIGMA_FRACTURE / (rho * aperture * pool_length);
        let mut pts = Vec::new();
        for &g in gs {
            let sets = vec![
                format!("invasion.g={g}"),
                format!("phases.invade.steps={steps}"),
                format!("invasion.fracture.aperture=[{aperture}, {aperture}]"),
                format!("invasion.fracture.thickness={}", aperture + 3.0),
                format!("phases.invade.observers.pictures.steps=[{steps}]"),
                format!("phases.invade.observers.snapshots.steps=[{steps}]"),
            ];
            let t = Instant::now();
            let folder = out.join(format!("a{aperture}_g{g}"));
            let records = run_slit("quickstart", &sets, &folder, threads)?;
            let last = records.last();
            let front = last.map(|r| r.front_mean).unwrap_or(pool_length);
            let saturation = last.map(|r| r.saturation).unwrap_or(0.0);
            let reach = records
                .iter()
                .map(|r| r.front_mean)
                .fold(pool_length, f64::max);
            let speed = entry_speed(&records, 0.5 * lx);
            eprintln!(
                "slit-entry a = {aperture}, g = {g}: front speed {speed:.4} (t >= 10, front < \
                 {}), furthest mean front {reach:.2}, saturation {saturation:.3} at t = 75 \
                 ({:.1} s)",
                0.5 * lx,
                t.elapsed().as_secs_f64()
            );
            v.figure(format!("a{aperture}.speed_g{g}"), speed);
            v.figure(format!("a{aperture}.reach_g{g}"), reach);
            if g < 0.0 {
                // Against gravity the front stops where the pool's own pressure P0 balances
                // the entry pressure and the adverse column: P0 = 2σ/a + ρ|g| x.
                let p0 = 2.0 * SIGMA_FRACTURE / aperture + rho * g.abs() * front;
                eprintln!(
                    "slit-entry a = {aperture}, g = {g}: front held at {front:.2}: the pool's \
                     pressure P0 = 2 sigma / a + rho |g| x = {p0:.3} if it has stopped there"
                );
                v.figure(format!("a{aperture}.pool_pressure_g{g}"), p0);
            }
            rows.push(vec![
                *aperture, g, predicted, speed, reach, front, saturation,
            ]);
            pts.push((g, speed, reach));
        }
        let forward: Vec<&(f64, f64, f64)> = pts.iter().filter(|p| p.0 >= 0.0).collect();
        let rising = forward.windows(2).all(|p| p[1].1 > p[0].1);
        v.check(Check::holds(
            format!("a = {aperture}: the front moves in faster at every larger g >= 0"),
            rising,
        ));
        let below = pts
            .iter()
            .filter(|p| p.0 > 0.0 && p.0 < predicted)
            .map(|p| p.2)
            .fold(f64::INFINITY, f64::min);
        v.figure(format!("a{aperture}.g_naive"), predicted);
        v.check(Check::at_least(
            format!(
                "a = {aperture}: least reach below 2 sigma / (rho a L_pool) (entered past the \
                 pool + 1)"
            ),
            below,
            pool_length + 1.0,
        ));
        let pts: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1)).collect();
        let colour = if k == 0 { plot::MEASURED } else { plot::SECOND };
        series.push(Series {
            label: format!("a = {aperture}: front speed"),
            colour,
            style: Style::Points,
            points: pts,
        });
        series.push(Series {
            label: format!("a = {aperture}: 2 sigma / (rho a L_pool)"),
            colour,
            style: Style::Line,
            points: vec![(predicted, 0.0), (predicted, top)],
        });
    }
    // The paper's fracture.
    let text = builtin::text("fracture-nonwetting").expect("a built-in scenario");
    let s = InvasionScenario::from_toml(text).map_err(crate::error::HostError::from)?;
    let c = &s.invasion;
    let f = crate::fracture::aperture::Fracture::new(&c.fracture)?;
    let outlet = c.fracture.lx - c.outflow_length;
    let (g_star, xb, ab) = entry_gravity(&f, c.pool_length, 0.0, outlet, rho, SIGMA_FRACTURE);
    // The pool length that opens a path at the paper's g = 0.0001: bisection on the head.
    let g_paper = 1e-4;
    let (mut lo, mut hi) = (0.0_f64, 1e4_f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if entry_gravity(&f, c.pool_length, mid, outlet, rho, SIGMA_FRACTURE).0 <= g_paper {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let pool_needed = c.pool_length + hi;
    eprintln!(
        "slit-entry, the paper's fracture: a path to the outlet opens at g* = {g_star:.5} \
         (bottleneck at x = {xb:.2}, aperture {ab:.2}); at g = 0.0001 a pool {pool_needed:.1} \
         long"
    );
    v.figure("paper.g_star", g_star);
    v.figure("paper.bottleneck_x", xb);
    v.figure("paper.bottleneck_aperture", ab);
    v.figure("paper.pool_needed_at_g_1e-4", pool_needed);
    v.check(Check::holds(
        "paper's fracture: 0.0001 < g* < 0.01 (Fig. 9 held, Fig. 8 broke through)".to_string(),
        g_star > 1e-4 && g_star < 1e-2,
    ));
    let plot = Plot {
        title: "Entry of a non-wetting fluid into a slit under a gravity head".into(),
        x_label: "g".into(),
        y_label: "speed of the mean front (t >= 10, first half)".into(),
        notes: vec![
            "lines: the naive threshold 2 sigma / (rho a L_pool), sigma = 0.456".into(),
            format!("the paper's fracture opens at g* = {g_star:.4} (bottleneck a = {ab:.2} at x = {xb:.1})"),
        ],
        series,
    };
    let png = out.join("slit_entry.png");
    plot.write_png(&png).map_err(super::suite::io_err(&png))?;
    v.files.push(png);
    let csv = out.join("slit_entry.csv");
    super::suite::write_csv(
        &csv,
        "aperture,g,g_naive,front_speed,furthest_front_mean,final_front_mean,final_saturation",
        &rows,
    )?;
    v.files.push(csv);
    Ok(v)
}

/// The least gravity at which a non-wetting fluid (`θ = 180°`) can reach the outlet of
/// `fracture` from a pool filling `x < pool_length`, by the local entry criterion: the front
/// can occupy the grid point `(x, y)` once the gravity head there exceeds the entry pressure
/// of the aperture, `ρ g x ≥ 2σ/a(x, y)` (`x` from the pool's closed end; the pool itself
/// counts as filled). The least `g` over all paths from the pool to `x ≥ outlet` of the
/// largest `2σ / (ρ x a)` along the path: a bottleneck (minimax) path over the grid's four
/// neighbours, periodic in `y`, by Dijkstra's order. Returns `(g*, x, a)` of the bottleneck
/// point (`a = 0` at a closed contact spot is never crossed).
pub fn entry_gravity(
    fracture: &crate::fracture::aperture::Fracture,
    pool_length: f64,
    extra_head: f64,
    outlet: f64,
    rho: f64,
    sigma: f64,
) -> (f64, f64, f64) {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let (nx, ny) = (fracture.lower.nx, fracture.lower.ny);
    let (dx, _) = fracture.spacing();
    let cost = |i: usize, j: usize| -> f64 {
        let x = i as f64 * dx;
        let a = fracture.aperture_at(i, j);
        if x < pool_length {
            0.0
        } else if a <= 0.0 {
            f64::INFINITY
        } else {
            2.0 * sigma / (rho * (x + extra_head) * a)
        }
    };
    // Ordered floats: the costs are finite or +inf, never NaN.
    let key = |c: f64| Reverse(c.to_bits());
    let mut best = vec![f64::INFINITY; nx * ny];
    let mut heap = BinaryHeap::new();
    for j in 0..ny {
        best[j * nx] = cost(0, j);
        heap.push((key(best[j * nx]), 0usize, j));
    }
    let mut via = vec![usize::MAX; nx * ny];
    while let Some((Reverse(bits), i, j)) = heap.pop() {
        let c = f64::from_bits(bits);
        if c > best[j * nx + i] {
            continue;
        }
        if i as f64 * dx >= outlet {
            // The bottleneck point on the path: walk back to the largest cost.
            let (mut k, mut worst, mut at) = (j * nx + i, -1.0_f64, j * nx + i);
            while k != usize::MAX {
                let ck = cost(k % nx, k / nx);
                if ck > worst {
                    worst = ck;
                    at = k;
                }
                k = via[k];
            }
            let (bi, bj) = (at % nx, at / nx);
            return (c, bi as f64 * dx, fracture.aperture_at(bi, bj));
        }
        let mut next = |ni: usize, nj: usize| {
            let nc = c.max(cost(ni, nj));
            let k = nj * nx + ni;
            if nc < best[k] {
                best[k] = nc;
                via[k] = j * nx + i;
                heap.push((key(nc), ni, nj));
            }
        };
        if i + 1 < nx {
            next(i + 1, j);
        }
        if i > 0 {
            next(i - 1, j);
        }
        next(i, (j + 1) % ny);
        next(i, (j + ny - 1) % ny);
    }
    (f64::INFINITY, f64::NAN, f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn the_arc_model_is_odd_about_ninety_degrees_and_inverts() {
        assert_eq!(band_difference(0.5 * PI), 0.0);
        for deg in [5.0_f64, 30.0, 60.0, 89.0, 100.0, 150.0, 175.0] {
            let th = deg.to_radians();
            let d = band_difference(th);
            assert!((d + band_difference(PI - th)).abs() < 1e-12);
            assert!((angle_from_difference(d) - th).abs() < 1e-9, "{deg}");
        }
        // The semicircle: 0.207 of the aperture.
        let full = band_difference(PI);
        assert!((0.20..0.21).contains(&full), "{full}");
        assert!((angle_from_difference(1.0) - PI).abs() < 1e-9);
    }

    #[test]
    fn the_laws_reduce_to_the_static_angle_at_rest() {
        assert!((cox_voinov(0.0, 0.7, 3.0) - 0.7).abs() < 1e-12);
        assert!((hoffman_kistler(0.0, 0.7) - 0.7).abs() < 1e-6);
        assert!(hoffman_kistler(0.1, 0.0) > hoffman_kistler(0.01, 0.0));
        // Cox-Voinov at θ_s = 0: (9 Ca ln)^(1/3).
        assert!((cox_voinov(0.5, 0.0, 2.0) - 9.0_f64.cbrt()).abs() < 1e-12);
    }

    #[test]
    fn a_uniform_slit_opens_at_its_inlet_and_a_narrowing_sets_the_bottleneck() {
        let text = builtin::text("quickstart").unwrap();
        let s = InvasionScenario::from_toml(text).unwrap();
        let mut f = crate::fracture::aperture::Fracture::new(&s.invasion.fracture).unwrap();
        let (sigma, rho) = (0.456, 38.0);
        let (g, x, a) = entry_gravity(&f, 1.0, 0.0, 11.0, rho, sigma);
        // Aperture 3 everywhere: the first point past the pool is the bottleneck.
        assert!((a - 3.0).abs() < 1e-9, "{a}");
        assert!((x - 1.0).abs() < 1e-9, "{x}");
        assert!((g - 2.0 * sigma / (rho * 1.0 * 3.0)).abs() < 1e-12);
        // Narrow the slit to 0.3 over 5 <= x < 6 (all y): the bottleneck moves there.
        let (nx, ny) = (f.lower.nx, f.lower.ny);
        let (dx, _) = f.spacing();
        for j in 0..ny {
            for i in 0..nx {
                let xi = i as f64 * dx;
                if (5.0..6.0).contains(&xi) {
                    f.upper.heights[j * nx + i] = f.lower.heights[j * nx + i] + 0.3;
                }
            }
        }
        let (g2, x2, a2) = entry_gravity(&f, 1.0, 0.0, 11.0, rho, sigma);
        assert!(
            (a2 - 0.3).abs() < 1e-9 && (x2 - 5.0).abs() < 1e-9,
            "{x2} {a2}"
        );
        assert!((g2 - 2.0 * sigma / (rho * 5.0 * 0.3)).abs() < 1e-12);
        // A longer pool lowers it by the longer column.
        let (g3, _, _) = entry_gravity(&f, 1.0, 5.0, 11.0, rho, sigma);
        assert!((g3 - 2.0 * sigma / (rho * 10.0 * 0.3)).abs() < 1e-12);
        // Closed across every y: no path.
        for j in 0..ny {
            f.upper.heights[j * nx + 8 * nx / 12] = f.lower.heights[j * nx + 8 * nx / 12];
        }
        assert!(entry_gravity(&f, 1.0, 0.0, 11.0, rho, sigma)
            .0
            .is_infinite());
    }
}
