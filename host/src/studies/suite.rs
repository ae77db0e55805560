//! `meniscus validate NAME`: each study run end to end, its CSV and PNG written, its figures
//! checked against the project's tolerances and MODEL.md's targets.
//!
//! * `poiseuille`: [`super::poiseuille`], Morris no-slip (3% steady, 5% transient) and
//!   bounce-back with pairwise walls (10% steady).
//! * `laplace`: drops of several radii ([`super::drop`]): `ΔP` against `1/R` must be a straight
//!   line (R² >= 0.98); σ from its slope agrees with Kirkwood-Buff on a slab
//!   ([`super::slab`]) within 10%. Also reports asphericity and vapour density.
//! * `oscillation`: [`super::oscillation`] against Lamb with σ from a slab, 10% (2D) and 15% (3D),
//!   for a drop set oscillating by a mode-2 velocity field; the paper's squeezes are run and
//!   reported too.
//! * `contact-angle`: [`super::contact`]: the angle falls as `s_fb/s_ff` rises, is above 90° at
//!   0.1 and below 45° (or the drop spreads) at 2.0. 2D.
//! * `contact-angle-3d`: the same checks for 3D sessile drops (R = 2); a study of its own
//!   because it takes hours on a small machine.
//! * `contact-angle-fracture`: 3D sessile drops (R = 2) of the fracture set on a flat wall
//!   frozen from its relaxed liquid, as the invasion's walls are, at `s_fb/s_ff` = 0.1, 0.5,
//!   1 and 2, on the new walls (reflecting surface, boundary pressures floored at 0) and the
//!   old (boundary particles alone, the plain summation): the angle falls as the ratio
//!   rises, above 90° at 0.1 and below 60° (or spread) at 2, on both. Quick: the new walls
//!   only, the ratios 0.1, 1 and 2, a shorter relaxation.
//! * `surface-tension-fracture`: the fracture set's surface tension by Kirkwood-Buff on a 3D
//!   periodic slab ([`super::slab`]), which turns contact angles into capillary pressures;
//!   checked to be positive with a standard error under 10% of it.
//! * `laplace-fracture`: the Laplace law for 3D drops of the fracture set (R = 3 to 5, two
//!   seeds each, made, melted and annealed as the `laplace` study's 3D drops): R² >= 0.99 and
//!   σ within 10% of Kirkwood-Buff on a slab made the same way. Quick: R = 3, 4, 5, one seed.
//! * `slit-dynamic-angle`, `slit-entry`: the invasion between parallel plates
//!   ([`super::slit`]): the wetting front's apparent angle against the capillary number
//!   (rising, on a Cox-Voinov line), and the non-wetting fluid's entry threshold against
//!   `2σ/(ρ a L_pool)` (within 35%).
//!
//! `--quick` runs smaller variants (2D only for `laplace` and `oscillation`) with the same
//! tolerances.

use meniscus_core::exec::Executor;
use meniscus_core::prelude::*;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::report::{Check, Verdict};
use super::{contact, drop, oscillation, poiseuille, slab};
use crate::output::plot::{self, Plot, Series, Style};

/// The studies by name, with a line each.
pub const STUDIES: [(&str, &str); 10] = [
    (
        "poiseuille",
        "2D transient plane Poiseuille flow against the series solution",
    ),
    (
        "laplace",
        "drop pressure against 1/R, and σ against Kirkwood-Buff on a slab",
    ),
    (
        "oscillation",
        "mode-2 period of a squeezed drop against Lamb's frequency",
    ),
    (
        "contact-angle",
        "sessile-drop contact angle against the fluid-wall strength (2D)",
    ),
    (
        "contact-angle-3d",
        "the same for 3D sessile drops (about two hours on 2 cores)",
    ),
    (
        "contact-angle-fracture",
        "3D sessile drops of the fracture set on walls frozen the fracture's way, old and new",
    ),
    (
        "surface-tension-fracture",
        "the fracture set's surface tension by Kirkwood-Buff on a 3D slab",
    ),
    (
        "laplace-fracture",
        "3D drops of the fracture set: pressure against 1/R, and sigma against Kirkwood-Buff",
    ),
    (
        "slit-dynamic-angle",
        "the wetting front's apparent angle in a slit against Ca, Cox-Voinov and Hoffman-Kistler",
    ),
    (
        "slit-entry",
        "the gravity head at which a non-wetting fluid enters a slit, against 2 sigma / a",
    ),
];

/// Why a study could not run.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// Not a study.
    #[error("unknown study `{0}`: choose one of {names}", names = study_names())]
    Unknown(String),
    /// A study's step failed (a blow-up: a non-finite position, velocity or acceleration),
    /// as [`super::step`] reports it.
    #[error("the study's run failed: {0}")]
    Fault(#[from] crate::error::Fault),
    /// A study's invasion run failed (its scenario, its output, a fault).
    #[error("the study's invasion failed: {0}")]
    Invasion(#[from] crate::error::HostError),
    /// A study's fracture could not be made.
    #[error("the study's fracture: {0}")]
    Fracture(#[from] crate::fracture::aperture::ApertureError),
    /// An output file could not be written.
    #[error("could not write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// The names of [`STUDIES`], comma-separated.
fn study_names() -> String {
    let names: Vec<&str> = STUDIES.iter().map(|(n, _)| *n).collect();
    names.join(", ")
}

pub(super) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> StudyError + '_ {
    move |source| StudyError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes a CSV with a header row.
pub(super) fn write_csv(path: &Path, header: &str, rows: &[Vec<f64>]) -> Result<(), StudyError> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).map_err(io_err(path))?);
    writeln!(f, "{header}").map_err(io_err(path))?;
    for r in rows {
        let line: Vec<String> = r.iter().map(|x| format!("{x}")).collect();
        writeln!(f, "{}", line.join(",")).map_err(io_err(path))?;
    }
    f.flush().map_err(io_err(path))
}

/// Runs study `name` into `out` (created only once the name is known to be a study).
pub fn run<E: Executor + Sync>(
    name: &str,
    quick: bool,
    out: &Path,
    ex: &E,
) -> Result<Verdict, StudyError> {
    if !STUDIES.iter().any(|(n, _)| *n == name) {
        return Err(StudyError::Unknown(name.to_string()));
    }
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let start = Instant::now();
    let mut v = match name {
        "poiseuille" => poiseuille_study(quick, out, ex)?,
        "laplace" => laplace_study(quick, out, ex)?,
        "oscillation" => oscillation_study(quick, out, ex)?,
        "contact-angle" => contact_study(quick, Dim::Two, out, ex)?,
        "contact-angle-3d" => contact_study(quick, Dim::Three, out, ex)?,
        "contact-angle-fracture" => fracture_contact_study(quick, out, ex)?,
        "surface-tension-fracture" => fracture_tension_study(quick, out, ex)?,
        "laplace-fracture" => fracture_laplace_study(quick, out, ex)?,
        "slit-dynamic-angle" => super::slit::dynamic_angle_study(quick, out, ex.threads())?,
        "slit-entry" => super::slit::entry_study(quick, out, ex.threads())?,
        other => return Err(StudyError::Unknown(other.to_string())),
    };
    v.seconds = start.elapsed().as_secs_f64();
    Ok(v)
}

const FRACTIONS: [f64; 4] = [0.2, 0.5, 1.0, 7.0];

fn poiseuille_study<E: Executor>(quick: bool, out: &Path, ex: &E) -> Result<Verdict, StudyError> {
    let mut v = Verdict::new("poiseuille", quick);
    let narrow = poiseuille::Channel::default();
    let wide = poiseuille::Channel {
        width: 8.0,
        rows: 56,
        g: 0.002,
        ..narrow
    };
    let mut cases = vec![
        (
            "morris_beta10_L4",
            narrow,
            poiseuille::Walls::MorrisNoSlip { beta_max: 10.0 },
            true,
        ),
        (
            "bounceback_L8",
            wide,
            poiseuille::Walls::BounceBack { s: 0.001 },
            false,
        ),
    ];
    if !quick {
        cases.push((
            "morris_beta1.5_L4",
            narrow,
            poiseuille::Walls::MorrisNoSlip { beta_max: 1.5 },
            false,
        ));
        cases.push((
            "morris_beta1.5_L8",
            wide,
            poiseuille::Walls::MorrisNoSlip { beta_max: 1.5 },
            false,
        ));
    }
    for (label, ch, walls, strict) in cases {
        let o = poiseuille::run(ch, walls, &FRACTIONS, 14, ex)?;
        let mut rows = Vec::new();
        let mut plot = Plot {
            title: format!("Poiseuille {label}"),
            x_label: "y".into(),
            y_label: "v_x".into(),
            ..Plot::default()
        };
        for (k, c) in o.comparisons.iter().enumerate() {
            for &(y, vs, th) in &c.bins {
                rows.push(vec![c.time, y, vs, th]);
            }
            let colour = [
                [31, 119, 180],
                [44, 160, 44],
                [148, 103, 189],
                [214, 39, 40],
            ][k % 4];
            let mut theory: Vec<(f64, f64)> = (0..=100)
                .map(|i| {
                    let y = ch.width * i as f64 / 100.0;
                    (
                        y,
                        poiseuille::series(y, c.time, ch.g, ch.eta / o.rho, ch.width),
                    )
                })
                .collect();
            let tol = if k == 3 || !strict { 0.03 } else { 0.05 } * o.peak;
            let tol = if strict { tol } else { 0.10 * o.peak };
            if k == 3 {
                plot.series.push(Series {
                    label: "tolerance".into(),
                    colour: plot::BAND,
                    style: Style::BandLower,
                    points: theory.iter().map(|&(y, t)| (y, t - tol)).collect(),
                });
                plot.series.push(Series {
                    label: String::new(),
                    colour: plot::BAND,
                    style: Style::BandUpper,
                    points: theory.iter().map(|&(y, t)| (y, t + tol)).collect(),
                });
            }
            plot.series.push(Series {
                label: format!("theory t={:.1}", c.time),
                colour: plot::THEORY,
                style: Style::Line,
                points: std::mem::take(&mut theory),
            });
            plot.series.push(Series {
                label: format!("SPH t={:.1}", c.time),
                colour,
                style: Style::Points,
                points: c.bins.iter().map(|b| (b.0, b.1)).collect(),
            });
            v.figure(format!("{label}.error_t{:.1}", c.time), c.max_error);
        }
        let csv = out.join(format!("poiseuille_{label}.csv"));
        write_csv(&csv, "time,y,v_sph,v_theory", &rows)?;
        let png = out.join(format!("poiseuille_{label}.png"));
        plot.write_png(&png).map_err(io_err(&png))?;
        v.files.push(csv);
        v.files.push(png);
        let steady = o.comparisons[3].max_error;
        if strict {
            let transient = o.comparisons[..3]
                .iter()
                .map(|c| c.max_error)
                .fold(0.0, f64::max);
            v.check(Check::at_most(
                format!("{label} transient error / peak"),
                transient,
                0.05,
            ));
            v.check(Check::at_most(
                format!("{label} steady error / peak"),
                steady,
                0.03,
            ));
        } else if label.starts_with("bounceback") {
            v.check(Check::at_most(
                format!("{label} steady error / peak"),
                steady,
                0.10,
            ));
        }
    }
    Ok(v)
}

/// Drop timings and annealing ([`super::laplace_anneal`]): the quick variant keeps the full relaxation (shorter ones leave the
/// packing, and so the pressure, unsettled) and samples less.
fn timing(quick: bool, d: &mut drop::DropSetup) {
    if quick {
        d.measure_time = 6.0;
        d.samples = 6;
    }
    (d.anneal_temperature, d.anneal_time) = super::laplace_anneal(d.dim);
}

/// The model's liquid density for the drop set in `dim`: a first drop at the mean-field
/// estimate, relaxed, its central density measured (see [`drop()`]).
pub fn measured_liquid_density<E: Executor>(
    dim: Dim,
    quick: bool,
    ex: &E,
) -> Result<f64, crate::error::Fault> {
    let mut d = drop::DropSetup::new(dim, 3.0);
    timing(quick, &mut d);
    drop::liquid_density(d, ex)
}

/// The Kirkwood-Buff slab of the Laplace study at `density` (annealed in 3D).
pub fn slab_sigma<E: Executor>(
    dim: Dim,
    density: f64,
    quick: bool,
    ex: &E,
) -> Result<slab::SlabResult, crate::error::Fault> {
    let mut s = slab::SlabSetup::new(dim);
    s.density = density;
    (s.anneal_temperature, s.anneal_time) = super::laplace_anneal(dim);
    if quick {
        s.measure_time = 6.0;
        s.samples = 6;
    }
    slab::run(s, ex)
}

/// The jitter seeds of each drop radius in the Laplace study: one in 2D; two in 3D, whose
/// melted and annealed drops still freeze in a random packing: single drops of one radius
/// differ by up to 5% in `ΔP` (docs/VALIDATION.md), and the slope of four or five radii
/// magnifies that, so each point is the mean of two drops.
fn laplace_seeds(dim: Dim) -> &'static [u64] {
    match dim {
        Dim::Two => &[1],
        Dim::Three => &[1, 2],
    }
}

fn laplace_study<E: Executor>(quick: bool, out: &Path, ex: &E) -> Result<Verdict, StudyError> {
    let mut v = Verdict::new("laplace", quick);
    let dims: Vec<(Dim, Vec<f64>)> = if quick {
        vec![(Dim::Two, vec![3.0, 4.0, 5.0])]
    } else {
        vec![
            (Dim::Two, vec![3.0, 4.0, 5.0, 6.0]),
            (Dim::Three, vec![3.0, 3.5, 4.0, 4.5, 5.0]),
        ]
    };
    let mut rows = Vec::new();
    for (dim, radii) in dims {
        let tag = if dim == Dim::Two { "2d" } else { "3d" };
        let rho_l = measured_liquid_density(dim, quick, ex)?;
        v.figure(format!("{tag}.liquid_density_measured"), rho_l);
        let mut pts = Vec::new();
        let mut worst_asph: f64 = 0.0;
        let mut vapour: f64 = 0.0;
        for &r in &radii {
            // Each radius is the mean over its seeds (see `laplace_seeds`).
            let seeds = laplace_seeds(dim);
            let (mut inv_r, mut dp) = (0.0, 0.0);
            for &seed in seeds {
                let mut d = drop::DropSetup::new(dim, r);
                d.density = rho_l;
                d.seed = seed;
                timing(quick, &mut d);
                let mut dr = drop::Drop::new(d);
                let mut sim = dr.simulation();
                let s = drop::relax_and_measure(&mut sim, &d, ex)?;
                worst_asph = worst_asph.max(s.asphericity);
                vapour = vapour.max(s.vapour_density);
                inv_r += 1.0 / s.radius / seeds.len() as f64;
                dp += s.pressure_jump() / seeds.len() as f64;
                eprintln!(
                    "laplace {tag} R0 = {r} seed {seed}: R = {:.3}, dP = {:.4} (virial {:.4}), liquid density {:.3}, {} particles",
                    s.radius,
                    s.pressure_jump(),
                    s.inside_pressure_virial - s.outside_pressure,
                    s.liquid_density,
                    s.particles
                );
                rows.push(vec![
                    dim.count() as f64,
                    r,
                    seed as f64,
                    s.radius,
                    1.0 / s.radius,
                    s.inside_pressure,
                    s.outside_pressure,
                    s.pressure_jump(),
                    s.asphericity,
                    s.liquid_density,
                    s.vapour_density,
                    s.particles as f64,
                    s.inside_pressure_virial,
                ]);
            }
            pts.push((inv_r, dp));
        }
        let (a_fit, b, r2) = linear_fit(&pts);
        // ΔP = σ/R (2D), 2σ/R (3D).
        let sigma_l = if dim == Dim::Two { b } else { 0.5 * b };
        let kb = slab_sigma(dim, rho_l, quick, ex)?;
        v.figure(format!("{tag}.sigma_laplace"), sigma_l);
        v.figure(format!("{tag}.laplace_intercept"), a_fit);
        v.figure(format!("{tag}.laplace_r2"), r2);
        v.figure(format!("{tag}.sigma_kirkwood_buff"), kb.sigma);
        v.figure(format!("{tag}.sigma_kirkwood_buff_stderr"), kb.sigma_error);
        v.figure(format!("{tag}.max_asphericity"), worst_asph);
        v.figure(format!("{tag}.max_vapour_density"), vapour);
        v.check(Check::at_least(format!("{tag} Laplace line R^2"), r2, 0.98));
        let rel = (sigma_l - kb.sigma).abs() / kb.sigma.abs();
        v.check(Check::at_most(
            format!("{tag} |sigma_Laplace - sigma_KB| / sigma_KB"),
            rel,
            0.10,
        ));
        let plot = laplace_plot(dim, &pts, sigma_l, r2, kb.sigma);
        let png = out.join(format!("laplace_{tag}.png"));
        plot.write_png(&png).map_err(io_err(&png))?;
        v.files.push(png);
    }
    let csv = out.join("laplace.csv");
    write_csv(
        &csv,
        "dim,radius_initial,seed,radius,inv_radius,p_in,p_out,dp,asphericity,liquid_density,vapour_density,particles,p_in_virial",
        &rows,
    )?;
    v.files.push(csv);
    Ok(v)
}

/// The Laplace figure: the drops' `ΔP` against `1/R`, and the slope Kirkwood-Buff's σ gives
/// (drawn through the points' mean) with its ±10% band.
pub fn laplace_plot(dim: Dim, pts: &[(f64, f64)], sigma_l: f64, r2: f64, kb_sigma: f64) -> Plot {
    let tag = if dim == Dim::Two { "2d" } else { "3d" };
    let xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let (x0, x1) = (
        xs.iter().cloned().fold(f64::MAX, f64::min) * 0.9,
        xs.iter().cloned().fold(f64::MIN, f64::max) * 1.1,
    );
    let k = if dim == Dim::Two { 1.0 } else { 2.0 };
    // The KB slope drawn through the points' mean.
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / pts.len() as f64,
        pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64,
    );
    let a = my - k * kb_sigma * mx;
    let kb_line = |x: f64| a + k * kb_sigma * x;
    // One edge of the tolerance band: the KB line with its slope times `factor`.
    let band = |label: &str, style: Style, factor: f64| Series {
        label: label.into(),
        colour: plot::BAND,
        style,
        points: vec![
            (x0, a + factor * k * kb_sigma * x0),
            (x1, a + factor * k * kb_sigma * x1),
        ],
    };
    Plot {
        title: format!("Laplace law, {tag}: dP against 1/R"),
        x_label: "1/R".into(),
        y_label: "P_in - P_out".into(),
        notes: vec![
            format!("sigma: Laplace {sigma_l:.4}, Kirkwood-Buff {:.4}", kb_sigma),
            format!("r2 of the line {r2:.4}, band: KB slope +-10 pct"),
        ],
        series: vec![
            band("KB +-10 pct", Style::BandLower, 0.9),
            band("", Style::BandUpper, 1.1),
            Series {
                label: "slope from KB".into(),
                colour: plot::THEORY,
                style: Style::Line,
                points: vec![(x0, kb_line(x0)), (x1, kb_line(x1))],
            },
            Series {
                label: "drops".into(),
                colour: plot::MEASURED,
                style: Style::Points,
                points: pts.to_vec(),
            },
        ],
    }
}

/// Least squares `y = a + b x`; returns `(a, b, R²)`.
pub fn linear_fit(pts: &[(f64, f64)]) -> (f64, f64, f64) {
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    let b = sxy / sxx;
    let a = my - b * mx;
    let r2 = if syy > 0.0 {
        sxy * sxy / (sxx * syy)
    } else {
        1.0
    };
    (a, b, r2)
}

fn oscillation_study<E: Executor>(quick: bool, out: &Path, ex: &E) -> Result<Verdict, StudyError> {
    let mut v = Verdict::new("oscillation", quick);
    use oscillation::Squeeze::{Cylinder, Kick, Plates};
    // (dim, radius, how, recorded time, tolerance; NaN: reported, not checked). The walls
    // squeeze the inviscid drop freely (no damping) and let go at once: the paper's
    // procedure. A damped squeeze that holds lets the packing yield, and the drop keeps part
    // of the deformation as a set (docs/VALIDATION.md).
    let cases: Vec<(Dim, f64, oscillation::Squeeze, f64, f64)> = if quick {
        vec![(Dim::Two, 3.0, Kick, 220.0, 0.10)]
    } else {
        vec![
            (Dim::Two, 3.0, Kick, 250.0, 0.10),
            (Dim::Two, 3.0, Plates, 250.0, 0.10),
            (Dim::Three, 3.0, Kick, 200.0, 0.15),
            (Dim::Three, 3.0, Plates, 200.0, 0.15),
            (Dim::Three, 3.0, Cylinder, 200.0, 0.15),
        ]
    };
    let mut rows = Vec::new();
    for (dim, r, squeeze, record, tol) in cases {
        let tag = format!(
            "{}_{}",
            if dim == Dim::Two { "2d" } else { "3d" },
            match squeeze {
                oscillation::Squeeze::Plates => "plates",
                oscillation::Squeeze::Cylinder => "cylinder",
                oscillation::Squeeze::Kick => "kick",
            }
        );
        let rho_l = measured_liquid_density(dim, quick, ex)?;
        let kb = slab_sigma(dim, rho_l, quick, ex)?;
        let mut setup = oscillation::OscillationSetup::new(dim, r, record);
        setup.squeeze = squeeze;
        // Walls: 10% strain in 10 time units, undamped, released at once; the kick:
        // ε = 0.1/10 per unit time.
        setup.strain = 0.1;
        setup.drop.density = rho_l;
        let res = oscillation::run(setup, ex)?;
        let lamb = res.lamb_period(kb.sigma, dim);
        let damped = res.natural_period();
        v.figure(format!("{tag}.sigma_kirkwood_buff"), kb.sigma);
        v.figure(format!("{tag}.radius"), res.radius);
        v.figure(format!("{tag}.period_measured"), res.period);
        v.figure(format!("{tag}.period_undamped"), damped);
        v.figure(format!("{tag}.period_lamb"), lamb);
        v.figure(format!("{tag}.damping_rate"), res.damping_rate);
        v.figure(format!("{tag}.half_periods"), res.half_periods as f64);
        if tol.is_finite() {
            v.check(Check::at_most(
                format!("{tag} |T - T_Lamb| / T_Lamb"),
                (res.period - lamb).abs() / lamb,
                tol,
            ));
            v.check(Check::at_least(
                format!("{tag} half periods seen"),
                res.half_periods as f64,
                3.0,
            ));
        }
        for &(t, s) in &res.signal {
            rows.push(vec![dim.count() as f64, t, s]);
        }
        let plot = Plot {
            title: format!("Drop oscillation {tag}"),
            x_label: "time after release".into(),
            y_label: "deformation".into(),
            notes: vec![format!(
                "period {:.1}, Lamb {:.1}, tolerance {} pct",
                res.period,
                lamb,
                if tol.is_finite() {
                    format!("{:.0}", 100.0 * tol)
                } else {
                    "none".into()
                }
            )],
            series: vec![Series {
                label: "G_aa - mean(G_bb)".into(),
                colour: plot::MEASURED,
                style: Style::Line,
                points: res.signal.clone(),
            }],
        };
        let png = out.join(format!("oscillation_{tag}.png"));
        plot.write_png(&png).map_err(io_err(&png))?;
        v.files.push(png);
    }
    let csv = out.join("oscillation.csv");
    write_csv(&csv, "dim,time,deformation", &rows)?;
    v.files.push(csv);
    Ok(v)
}

/// Sessile drops of R = 2 for seven ratios (the paper's pairs are 0.1 and
/// 2.0), in 2D (`contact-angle`; quick: four ratios) or in 3D (`contact-angle-3d`; quick: the
/// paper's two pairs only).
fn contact_study<E: Executor>(
    quick: bool,
    dim: Dim,
    out: &Path,
    ex: &E,
) -> Result<Verdict, StudyError> {
    let name = if dim == Dim::Two {
        "contact-angle"
    } else {
        "contact-angle-3d"
    };
    let mut v = Verdict::new(name, quick);
    let ratios: Vec<f64> = match (quick, dim) {
        (true, Dim::Two) => vec![0.1, 0.5, 1.0, 2.0],
        (true, Dim::Three) => vec![0.1, 2.0],
        (false, _) => vec![0.1, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0],
    };
    let radius = 2.0;
    let mut rows = Vec::new();
    {
        let tag = if dim == Dim::Two { "2d" } else { "3d" };
        let mut pts = Vec::new();
        for &ratio in &ratios {
            let setup = contact::ContactSetup::new(dim, radius, ratio);
            let r = contact::run(setup, ex)?;
            let angle = if r.spread { 0.0 } else { r.angle_deg };
            eprintln!(
                "contact-angle {tag} R = {radius} ratio {ratio}: {:.1} deg{}",
                r.angle_deg,
                if r.spread { " (spread)" } else { "" }
            );
            v.figure(format!("{tag}.angle_deg_ratio_{ratio}"), angle);
            pts.push((ratio, angle));
            rows.push(vec![
                dim.count() as f64,
                ratio,
                r.angle_deg,
                r.fit_radius,
                r.fit_center_height,
                if r.spread { 1.0 } else { 0.0 },
            ]);
        }
        let monotonic = pts.windows(2).all(|w| w[1].1 <= w[0].1 + 1.0);
        v.check(Check::holds(
            format!("{tag} angle falls as s_fb/s_ff rises"),
            monotonic,
        ));
        v.check(Check::at_least(
            format!("{tag} angle at 0.1 (deg)"),
            pts[0].1,
            90.0,
        ));
        v.check(Check::at_most(
            format!("{tag} angle at 2.0 (deg; 0 = spread)"),
            pts.last().map(|p| p.1).unwrap_or(f64::NAN),
            45.0,
        ));
        let plot = Plot {
            title: format!("Contact angle, {tag}"),
            x_label: "s_fb / s_ff".into(),
            y_label: "angle (deg)".into(),
            notes: vec![
                "0 deg means the drop spread".into(),
                "limits: above 90 at 0.1, below 45 at 2.0".into(),
            ],
            series: vec![
                Series {
                    label: "90 deg".into(),
                    colour: plot::THEORY,
                    style: Style::Line,
                    points: vec![(0.0, 90.0), (2.1, 90.0)],
                },
                Series {
                    label: "sessile drops".into(),
                    colour: plot::MEASURED,
                    style: Style::Points,
                    points: pts.clone(),
                },
            ],
        };
        let png = out.join(format!("contact_angle_{tag}.png"));
        plot.write_png(&png).map_err(io_err(&png))?;
        v.files.push(png);
    }
    let csv = out.join(if dim == Dim::Two {
        "contact_angle.csv"
    } else {
        "contact_angle_3d.csv"
    });
    write_csv(
        &csv,
        "dim,ratio,angle_deg,fit_radius,fit_center_height,spread",
        &rows,
    )?;
    v.files.push(csv);
    Ok(v)
}

/// Sessile drops of the fracture set on walls built the fracture's way
/// (`contact-angle-fracture`): four ratios, on the new walls and (not quick) the old.
fn fracture_contact_study<E: Executor>(
    quick: bool,
    out: &Path,
    ex: &E,
) -> Result<Verdict, StudyError> {
    let mut v = Verdict::new("contact-angle-fracture", quick);
    let ratios: &[f64] = if quick {
        &[0.1, 1.0, 2.0]
    } else {
        &[0.1, 0.5, 1.0, 2.0]
    };
    let walls: &[(contact::WallKind, &str)] = if quick {
        &[(contact::WallKind::FractureNew, "new")]
    } else {
        &[
            (contact::WallKind::FractureNew, "new"),
            (contact::WallKind::FractureOld, "old"),
        ]
    };
    let radius = 2.0;
    let mut rows = Vec::new();
    let mut series = vec![Series {
        label: "90 deg".into(),
        colour: plot::THEORY,
        style: Style::Line,
        points: vec![(0.0, 90.0), (2.1, 90.0)],
    }];
    for (k, &(wall, tag)) in walls.iter().enumerate() {
        let mut pts = Vec::new();
        for &ratio in ratios {
            let mut setup = contact::ContactSetup::fracture(radius, ratio, wall);
            if quick {
                setup.relax_time = 60.0;
            }
            let t = Instant::now();
            let r = contact::run(setup, ex)?;
            let angle = if r.spread { 0.0 } else { r.angle_deg };
            eprintln!(
                "contact-angle-fracture {tag} walls, ratio {ratio}: {:.1} deg{} ({} particles, \
                 {:.1} s)",
                r.angle_deg,
                if r.spread { " (spread)" } else { "" },
                r.particles,
                t.elapsed().as_secs_f64()
            );
            v.figure(format!("{tag}.angle_deg_ratio_{ratio}"), angle);
            pts.push((ratio, angle));
            rows.push(vec![
                k as f64,
                ratio,
                r.angle_deg,
                r.fit_radius,
                r.fit_center_height,
                if r.spread { 1.0 } else { 0.0 },
            ]);
        }
        let monotonic = pts.windows(2).all(|w| w[1].1 <= w[0].1 + 2.0);
        v.check(Check::holds(
            format!("{tag} walls: angle falls as s_fb/s_ff rises"),
            monotonic,
        ));
        v.check(Check::at_least(
            format!("{tag} walls: angle at 0.1 (deg)"),
            pts[0].1,
            90.0,
        ));
        v.check(Check::at_most(
            format!("{tag} walls: angle at 2.0 (deg; 0 = spread)"),
            pts[pts.len() - 1].1,
            60.0,
        ));
        series.push(Series {
            label: format!("{tag} walls"),
            colour: if k == 0 { plot::MEASURED } else { plot::THEORY },
            style: Style::Points,
            points: pts,
        });
    }
    let plot = Plot {
        title: "Contact angle on the fracture's walls (fracture set, 3D)".into(),
        x_label: "s_fb / s_ff".into(),
        y_label: "angle (deg)".into(),
        notes: vec![
            "0 deg means the drop spread".into(),
            "new: reflecting surface, pressures floored at 0; old: particles alone".into(),
        ],
        series,
    };
    let png = out.join("contact_angle_fracture.png");
    plot.write_png(&png).map_err(io_err(&png))?;
    v.files.push(png);
    let csv = out.join("contact_angle_fracture.csv");
    write_csv(
        &csv,
        "walls_old,ratio,angle_deg,fit_radius,fit_center_height,spread",
        &rows,
    )?;
    v.files.push(csv);
    Ok(v)
}

/// The Laplace law for 3D drops of the fracture set (`laplace-fracture`): the drops and the
/// Kirkwood-Buff slab made alike (the melting jitter, the 3D anneal), at the liquid density a
/// first drop measures.
fn fracture_laplace_study<E: Executor>(
    quick: bool,
    out: &Path,
    ex: &E,
) -> Result<Verdict, StudyError> {
    let mut v = Verdict::new("laplace-fracture", quick);
    let (radii, seeds): (&[f64], &[u64]) = if quick {
        (&[3.0, 4.0, 5.0], &[1])
    } else {
        (&[3.0, 3.5, 4.0, 4.5, 5.0], &[1, 2])
    };
    let mut first = drop::DropSetup::fracture(3.0);
    timing(quick, &mut first);
    let rho_l = drop::liquid_density(first, ex)?;
    v.figure("liquid_density_measured", rho_l);
    let mut pts = Vec::new();
    let mut rows = Vec::new();
    for &r in radii {
        let (mut inv_r, mut dp) = (0.0, 0.0);
        for &seed in seeds {
            let mut d = drop::DropSetup::fracture(r);
            d.density = rho_l;
            d.seed = seed;
            timing(quick, &mut d);
            let t = Instant::now();
            let mut dr = drop::Drop::new(d);
            let mut sim = dr.simulation();
            let m = drop::relax_and_measure(&mut sim, &d, ex)?;
            inv_r += 1.0 / m.radius / seeds.len() as f64;
            dp += m.pressure_jump() / seeds.len() as f64;
            eprintln!(
                "laplace-fracture R0 = {r} seed {seed}: R = {:.3}, dP = {:.4}, liquid density \
                 {:.3}, asphericity {:.4}, {} particles ({:.1} s)",
                m.radius,
                m.pressure_jump(),
                m.liquid_density,
                m.asphericity,
                m.particles,
                t.elapsed().as_secs_f64()
            );
            rows.push(vec![
                r,
                seed as f64,
                m.radius,
                1.0 / m.radius,
                m.inside_pressure,
                m.outside_pressure,
                m.pressure_jump(),
                m.asphericity,
                m.liquid_density,
                m.vapour_density,
                m.particles as f64,
            ]);
        }
        pts.push((inv_r, dp));
    }
    let (a_fit, b, r2) = linear_fit(&pts);
    let sigma_l = 0.5 * b;
    let mut slab_setup = slab::SlabSetup::fracture();
    slab_setup.density = rho_l;
    slab_setup.jitter = super::melting_jitter(Dim::Three);
    (slab_setup.anneal_temperature, slab_setup.anneal_time) = super::laplace_anneal(Dim::Three);
    if quick {
        slab_setup.measure_time *= 0.5;
    }
    let kb = slab::run(slab_setup, ex)?;
    let rel = (sigma_l - kb.sigma).abs() / kb.sigma.abs().max(1e-300);
    eprintln!(
        "laplace-fracture: sigma (Laplace) {sigma_l:.4}, intercept {a_fit:.4}, R^2 {r2:.4}; \
         Kirkwood-Buff {:.4} +- {:.4}; {:.1}% apart",
        kb.sigma,
        kb.sigma_error,
        100.0 * rel
    );
    v.figure("sigma_laplace", sigma_l);
    v.figure("laplace_intercept", a_fit);
    v.figure("laplace_r2", r2);
    v.figure("sigma_kirkwood_buff", kb.sigma);
    v.figure("sigma_kirkwood_buff_stderr", kb.sigma_error);
    v.figure("relative_difference", rel);
    v.check(Check::at_least("Laplace line R^2", r2, 0.99));
    v.check(Check::at_most(
        "|sigma_Laplace - sigma_KB| / sigma_KB",
        rel,
        0.10,
    ));
    let plot = laplace_plot(Dim::Three, &pts, sigma_l, r2, kb.sigma);
    let png = out.join("laplace_fracture.png");
    plot.write_png(&png).map_err(io_err(&png))?;
    v.files.push(png);
    let csv = out.join("laplace_fracture.csv");
    write_csv(
        &csv,
        "r0,seed,radius,inv_radius,inside_pressure,outside_pressure,pressure_jump,asphericity,liquid_density,vapour_density,particles",
        &rows,
    )?;
    v.files.push(csv);
    Ok(v)
}

/// The fracture set's surface tension by Kirkwood-Buff on a 3D slab
/// (`surface-tension-fracture`; quick: half the averaging).
fn fracture_tension_study<E: Executor>(
    quick: bool,
    out: &Path,
    ex: &E,
) -> Result<Verdict, StudyError> {
    let mut v = Verdict::new("surface-tension-fracture", quick);
    let mut setup = slab::SlabSetup::fracture();
    if quick {
        setup.measure_time *= 0.5;
    }
    let r = slab::run(setup, ex)?;
    v.figure("sigma_kirkwood_buff", r.sigma);
    v.figure("sigma_error", r.sigma_error);
    v.figure("sigma_pairwise_only", r.sigma_pairwise_only);
    v.figure("liquid_density", r.liquid_density);
    v.figure("bulk_mechanical_pressure", r.bulk_mechanical_pressure);
    v.check(Check::holds("sigma > 0".to_string(), r.sigma > 0.0));
    v.check(Check::at_most(
        "standard error over sigma".to_string(),
        r.sigma_error / r.sigma.abs().max(1e-300),
        0.1,
    ));
    let csv = out.join("surface_tension_fracture.csv");
    write_csv(
        &csv,
        "sigma,sigma_error,sigma_pairwise_only,liquid_density,bulk_mechanical_pressure",
        &[vec![
            r.sigma,
            r.sigma_error,
            r.sigma_pairwise_only,
            r.liquid_density,
            r.bulk_mechanical_pressure,
        ]],
    )?;
    v.files.push(csv);
    Ok(v)
}
