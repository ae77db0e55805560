//! Drop oscillations (MODEL.md, experiment 1): a relaxed drop of the inviscid drop set is
//! squeezed between two reflecting plates (oblate) or inside a reflecting cylinder of
//! shrinking radius (prolate), released, and left to oscillate. The mode-2 period is read
//! from the principal axes over time and compared with Lamb's inviscid frequency,
//! `ω² = 8σ/(ρR³)` in 3D and `ω² = 6σ/(ρR³)` in 2D.
//!
//! The walls move over `squeeze_time` and vanish at once; the inviscid drop is squeezed
//! freely, without damping (the default, and what `meniscus validate oscillation` runs). A
//! damped squeeze that holds (`squeeze_damping`, `hold_time`) is quasi-static, but measured
//! (docs/VALIDATION.md) the drop then comes back slowly and strongly damped: the damping lets
//! the packing yield, so part of the deformation is a plastic set, not a free mode.
//! [`Squeeze::Kick`] starts the mode from the relaxed, round drop by its velocity field
//! instead, with no walls.

use meniscus_core::exec::Executor;
use meniscus_core::prelude::*;
use meniscus_core::walls::Cylinder;

use super::drop::{relax, shape, Drop, DropSetup};
use crate::error::Fault;

/// How the drop is deformed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Squeeze {
    /// Between two plates normal to the last axis (`y` in 2D, `z` in 3D): oblate.
    Plates,
    /// Inside a cylinder along the last axis whose radius shrinks: prolate (3D only).
    Cylinder,
    /// No walls: the relaxed drop is given the mode-2 velocity field
    /// `v = ε (x_a - c_a)` along the other axes and `-(d-1) ε (x_last - c_last)` along the
    /// last (incompressible), with `ε = strain / squeeze_time`.
    Kick,
}

/// An oscillation experiment.
#[derive(Clone, Copy, Debug)]
pub struct OscillationSetup {
    /// The drop.
    pub drop: DropSetup,
    /// How it is deformed.
    pub squeeze: Squeeze,
    /// The walls end at `(1 - strain) R` from the centre.
    pub strain: f64,
    /// Time the walls take to move.
    pub squeeze_time: f64,
    /// Time the walls hold before the release.
    pub hold_time: f64,
    /// Per-step velocity damping while the walls move and hold (0 by default: the inviscid
    /// drop is squeezed freely; the drop's relaxation damping, 0.02, makes it quasi-static).
    pub squeeze_damping: f64,
    /// Time recorded after the release.
    pub record_time: f64,
    /// Samples of the shape per unit time.
    pub sample_rate: f64,
}

impl OscillationSetup {
    /// Plates squeezing a drop of `radius` by 20% in 10 time units, freely, and letting go at
    /// once; recording `record_time`.
    pub fn new(dim: Dim, radius: f64, record_time: f64) -> Self {
        OscillationSetup {
            drop: DropSetup::new(dim, radius),
            squeeze: Squeeze::Plates,
            strain: 0.2,
            squeeze_time: 10.0,
            hold_time: 0.0,
            squeeze_damping: 0.0,
            record_time,
            sample_rate: 2.0,
        }
    }
}

/// What the oscillation measured.
#[derive(Clone, Debug, Default)]
pub struct OscillationResult {
    /// Particles.
    pub particles: usize,
    /// Equivalent radius of the drop: `√(N/(πρ))` (2D) or `∛(3N/(4πρ))` (3D).
    pub radius: f64,
    /// Liquid density at the centre before the squeeze.
    pub liquid_density: f64,
    /// Mode-2 period from the zero crossings of the deformation signal.
    pub period: f64,
    /// Half-periods found (crossings - 1).
    pub half_periods: usize,
    /// Decay rate of the amplitude, `γ` in `exp(-γ t)`, from successive extrema.
    pub damping_rate: f64,
    /// `(time, deformation)` samples after the release: the difference of the gyration
    /// tensor's component along the squeeze axis and the mean of the others.
    pub signal: Vec<(f64, f64)>,
}

impl OscillationResult {
    /// The undamped period `2π/ω₀` with `ω₀² = ω_d² + γ²` from the measured (damped)
    /// period and decay rate.
    pub fn natural_period(&self) -> f64 {
        let wd = core::f64::consts::TAU / self.period;
        let g = if self.damping_rate.is_finite() {
            self.damping_rate
        } else {
            0.0
        };
        core::f64::consts::TAU / (wd * wd + g * g).sqrt()
    }

    /// Lamb's period for surface tension `sigma`.
    pub fn lamb_period(&self, sigma: f64, dim: Dim) -> f64 {
        let c = match dim {
            Dim::Two => 6.0,
            Dim::Three => 8.0,
        };
        let omega = (c * sigma / (self.liquid_density * self.radius.powi(3))).sqrt();
        core::f64::consts::TAU / omega
    }
}

/// Runs the experiment.
pub fn run<E: Executor>(setup: OscillationSetup, ex: &E) -> Result<OscillationResult, Fault> {
    let dim = setup.drop.dim;
    let axis = dim.count() - 1;
    let mut drop = Drop::new(setup.drop);
    let center = drop.center();
    let mut sim = drop.simulation();
    let dt = relax(&mut sim, &setup.drop, ex)?;
    let steps = |t: f64| (t / dt).ceil() as u64;
    let threshold = 0.5 * setup.drop.density;
    sim.evaluate(ex);
    let (_, _, n_liquid) = shape(&sim, threshold);
    let mut rho_sum = 0.0;
    let mut k = 0usize;
    let (c0, _, _) = shape(&sim, threshold);
    for (p, &r) in sim.positions().iter().zip(sim.densities()) {
        if sim.config().domain.min_image(*p, c0).length() < 0.5 * setup.drop.radius {
            rho_sum += r;
            k += 1;
        }
    }
    let rho = rho_sum / k.max(1) as f64;
    let radius = match dim {
        Dim::Two => (n_liquid as f64 / (core::f64::consts::PI * rho)).sqrt(),
        Dim::Three => (3.0 * n_liquid as f64 / (4.0 * core::f64::consts::PI * rho)).cbrt(),
    };
    // Walls start just outside the drop and end at (1 - strain) R.
    let start_gap = radius + 0.3;
    let end_gap = (1.0 - setup.strain) * radius;
    let speed = (start_gap - end_gap) / setup.squeeze_time;
    let t0 = sim.time();
    let motion = meniscus_core::walls::WallMotion {
        speed,
        start: t0,
        stop: t0 + setup.squeeze_time,
    };
    let mut unit = DVec3::ZERO;
    unit[axis] = 1.0;
    match setup.squeeze {
        Squeeze::Kick => {}
        Squeeze::Plates => {
            let mut lower = Plane::new(center - start_gap * unit, unit);
            lower.motion = motion;
            let mut upper = Plane::new(center + start_gap * unit, -unit);
            upper.motion = motion;
            sim.walls_mut().add_plane(lower).expect("room for planes");
            sim.walls_mut().add_plane(upper).expect("room for planes");
        }
        Squeeze::Cylinder => {
            let cyl = Cylinder {
                center,
                axis: unit,
                radius: start_gap,
                inside: true,
                motion: meniscus_core::walls::WallMotion {
                    speed: -speed,
                    ..motion
                },
            };
            sim.walls_mut()
                .add_cylinder(cyl)
                .expect("room for a cylinder");
        }
    }
    if setup.squeeze == Squeeze::Kick {
        let eps = setup.strain / setup.squeeze_time;
        let domain = sim.config().domain;
        let pos: Vec<DVec3> = sim.positions().to_vec();
        for (v, p) in sim.velocities_mut().iter_mut().zip(pos) {
            let d = domain.min_image(p, center);
            let mut u = DVec3::ZERO;
            for a in 0..dim.count() {
                u[a] = if a == axis {
                    -((dim.count() - 1) as f64) * eps * d[a]
                } else {
                    eps * d[a]
                };
            }
            *v = u;
        }
    } else {
        super::advance(
            &mut sim,
            ex,
            setup.squeeze_time + setup.hold_time,
            setup.squeeze_damping,
        )?;
    }
    sim.walls_mut().clear_planes();
    sim.walls_mut().clear_cylinders();
    let release = sim.time();
    let every = ((1.0 / setup.sample_rate) / dt).round().max(1.0) as u64;
    let mut signal = Vec::new();
    let total = steps(setup.record_time);
    let mut done = 0;
    while done < total {
        sim.evaluate(ex);
        let (_, g, _) = shape(&sim, threshold);
        let others = (0..dim.count())
            .filter(|&a| a != axis)
            .map(|a| g[a][a])
            .sum::<f64>()
            / (dim.count() - 1) as f64;
        signal.push((sim.time() - release, g[axis][axis] - others));
        for _ in 0..every {
            super::step(&mut sim, ex)?;
        }
        done += every;
    }
    let (period, half_periods) = period_from_crossings(&signal);
    Ok(OscillationResult {
        particles: sim.len(),
        radius,
        liquid_density: rho,
        period,
        half_periods,
        damping_rate: decay_rate(&signal),
        signal,
    })
}

/// The period from the zero crossings of the signal minus its mean (linear interpolation
/// between samples): twice the mean spacing of successive crossings.
pub fn period_from_crossings(signal: &[(f64, f64)]) -> (f64, usize) {
    if signal.len() < 3 {
        return (f64::NAN, 0);
    }
    let mean = signal.iter().map(|s| s.1).sum::<f64>() / signal.len() as f64;
    let mut crossings = Vec::new();
    for w in signal.windows(2) {
        let (t0, a) = (w[0].0, w[0].1 - mean);
        let (t1, b) = (w[1].0, w[1].1 - mean);
        if (a < 0.0) != (b < 0.0) {
            crossings.push(t0 + (t1 - t0) * a / (a - b));
        }
    }
    if crossings.len() < 2 {
        return (f64::NAN, 0);
    }
    let n = crossings.len() - 1;
    (2.0 * (crossings[n] - crossings[0]) / n as f64, n)
}

/// The decay rate from the extrema of the signal minus its mean: the slope of
/// `ln |extremum|` against time, least squares.
pub fn decay_rate(signal: &[(f64, f64)]) -> f64 {
    if signal.len() < 3 {
        return f64::NAN;
    }
    let mean = signal.iter().map(|s| s.1).sum::<f64>() / signal.len() as f64;
    let mut pts = Vec::new();
    for w in signal.windows(3) {
        let (a, b, c) = (w[0].1 - mean, w[1].1 - mean, w[2].1 - mean);
        if (b.abs() > a.abs() && b.abs() >= c.abs()) && (a * b > 0.0 && b * c > 0.0) && b != 0.0 {
            pts.push((w[1].0, b.abs().ln()));
        }
    }
    if pts.len() < 2 {
        return f64::NAN;
    }
    let n = pts.len() as f64;
    let mt = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let ml = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let num: f64 = pts.iter().map(|p| (p.0 - mt) * (p.1 - ml)).sum();
    let den: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
    -num / den
}
