//! 2D transient plane Poiseuille flow (MODEL.md, experiment 2): a periodic channel along `x`
//! between walls of boundary particles at `y = 0` and `y = L`, body force `g` along `x`,
//! compared with MODEL.md's series solution.
//!
//! The channel is a square lattice of 7 particles per unit length (ρ ≈ 49, a stable liquid
//! for the Poiseuille set, above the 37 where it would separate), fluid in `0 < y < L`,
//! boundary particles on the same lattice in one kernel range (3h) beyond each wall. `ν`
//! is `η` over the fluid's own summed density; `Δt` is Morris's limit. The error is the
//! largest deviation of the profile, binned in slabs across the channel, from the series
//! solution, as a fraction of the steady peak velocity `g L² / (8ν)`.

use meniscus_core::exec::Executor;
use meniscus_core::params::POISEUILLE;
use meniscus_core::prelude::*;

use crate::error::Fault;
use crate::run::storage::HostStorage;

/// Which wall treatment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Walls {
    /// Morris's artificial boundary velocity \[13\] with cap `β_max`, no pairwise forces.
    MorrisNoSlip {
        /// Morris's cap.
        beta_max: f64,
    },
    /// Bounce-back planes at the walls and pairwise forces of strength `s` everywhere.
    BounceBack {
        /// The strength, fluid-fluid and fluid-boundary.
        s: f64,
    },
}

/// The channel.
#[derive(Clone, Copy, Debug)]
pub struct Channel {
    /// Width `L`.
    pub width: f64,
    /// Periodic length.
    pub length: f64,
    /// Particles across the width (the lattice spacing is `width / rows`).
    pub rows: usize,
    /// Wall thickness in kernel ranges (boundary particles fill `[-thickness, 0)` and
    /// `[L, L + thickness)`).
    pub wall_ranges: f64,
    /// Body force.
    pub g: f64,
    /// Viscosity `η`.
    pub eta: f64,
}

impl Default for Channel {
    fn default() -> Self {
        Channel {
            width: 4.0,
            length: 3.0,
            rows: 28,
            wall_ranges: 1.0,
            g: 0.008,
            eta: POISEUILLE.viscosity,
        }
    }
}

/// The series solution (MODEL.md): `v(y, t)` with `ν = η/ρ`.
pub fn series(y: f64, t: f64, g: f64, nu: f64, l: f64) -> f64 {
    let pi = std::f64::consts::PI;
    let mut v = g * y * (l - y) / (2.0 * nu);
    for n in 0..200 {
        let k = (2 * n + 1) as f64;
        v -= 4.0 * g * l * l / (nu * pi.powi(3) * k.powi(3))
            * (k * pi * y / l).sin()
            * (-(k * k) * pi * pi * nu * t / (l * l)).exp();
    }
    v
}

/// One comparison: the binned profile at a time against the series solution.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// Simulated time.
    pub time: f64,
    /// Largest `|v_sph - v_theory|` over bins, as a fraction of the steady peak velocity.
    pub max_error: f64,
    /// The bins: mean `y`, mean `v_x`, theory.
    pub bins: Vec<(f64, f64, f64)>,
}

/// What a run measured.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// One comparison per requested time.
    pub comparisons: Vec<Comparison>,
    /// The steady peak velocity `g L² / (8 ν)`.
    pub peak: f64,
    /// The viscous time `L² / (π² ν)`.
    pub tau: f64,
    /// The time step used (Morris's limits).
    pub dt: f64,
    /// Particles, fluid and boundary.
    pub particles: usize,
    /// The fluid's mean summed density.
    pub rho: f64,
}

/// Runs the channel to each of `fractions` (ascending) of the viscous time and compares the
/// profile, binned in `bins` slabs across the channel, with the series solution.
pub fn run<E: Executor>(
    ch: Channel,
    walls: Walls,
    fractions: &[f64],
    bins: usize,
    ex: &E,
) -> Result<Outcome, Fault> {
    let dx = ch.width / ch.rows as f64;
    let thick = ch.wall_ranges;
    let cols = (ch.length / dx).round() as usize;
    let wall_rows = (thick / dx).ceil() as usize;
    let total = cols * (ch.rows + 2 * wall_rows);
    let mut config = Config::periodic_box(
        Dim::Two,
        DVec3::new(0.0, -thick - dx, 0.0),
        DVec3::new(cols as f64 * dx, ch.width + thick + dx, 0.0),
    );
    config.domain.periodic = [true, false, false];
    config.h = 1.0 / 3.0;
    config.eos = POISEUILLE.eos(Default::default());
    config.gravity = DVec3::new(ch.g, 0.0, 0.0);
    let mut store = HostStorage::for_config(&config, total).expect("valid channel");
    let mut sim = Simulation::new(config, store.buffers()).expect("valid channel");
    let fluid = sim.add_kind(Kind::fluid(1.0, ch.eta)).unwrap();
    let wall = sim.add_kind(Kind::boundary(1.0, ch.eta)).unwrap();
    match walls {
        Walls::MorrisNoSlip { beta_max } => {
            sim.kinds_mut().set_all_interactions(0.0).unwrap();
            sim.walls_mut().set_beta_max(beta_max).unwrap();
            sim.walls_mut()
                .add_no_slip(NoSlipWall {
                    point: DVec3::ZERO,
                    normal: DVec3::Y,
                })
                .unwrap();
            sim.walls_mut()
                .add_no_slip(NoSlipWall {
                    point: DVec3::new(0.0, ch.width, 0.0),
                    normal: -DVec3::Y,
                })
                .unwrap();
        }
        Walls::BounceBack { s } => {
            sim.kinds_mut().set_all_interactions(s).unwrap();
            sim.walls_mut()
                .add_plane(Plane::new(DVec3::ZERO, DVec3::Y))
                .unwrap();
            sim.walls_mut()
                .add_plane(Plane::new(DVec3::new(0.0, ch.width, 0.0), -DVec3::Y))
                .unwrap();
        }
    }
    for j in 0..(ch.rows + 2 * wall_rows) {
        let y = (j as f64 - wall_rows as f64 + 0.5) * dx;
        let kind = if y > 0.0 && y < ch.width { fluid } else { wall };
        for i in 0..cols {
            let x = (i as f64 + 0.5) * dx;
            sim.add_particle(Particle::at_rest(DVec3::new(x, y, 0.0), kind))
                .unwrap();
        }
    }
    sim.evaluate(ex);
    // ν from the fluid's own summed density.
    let (mut rho_sum, mut count) = (0.0, 0usize);
    for (&k, &r) in sim.kind_indices().iter().zip(sim.densities()) {
        if k == fluid.0 {
            rho_sum += r;
            count += 1;
        }
    }
    let rho = rho_sum / count as f64;
    let nu = ch.eta / rho;
    let peak = ch.g * ch.width * ch.width / (8.0 * nu);
    let limits = sim.stable_dt();
    let dt = limits.dt();
    sim.set_dt(dt).unwrap();
    let tau = ch.width * ch.width / (std::f64::consts::PI.powi(2) * nu);
    let mut out = Vec::new();
    for &f in fractions {
        let t = f * tau;
        let steps = ((t - sim.time()) / dt).round().max(0.0) as u64;
        for _ in 0..steps {
            super::step(&mut sim, ex)?;
        }
        out.push(compare(&sim, fluid, ch, nu, peak, bins));
    }
    Ok(Outcome {
        comparisons: out,
        peak,
        tau,
        dt,
        particles: sim.len(),
        rho,
    })
}

fn compare(
    sim: &Simulation<Buffers<'_>>,
    fluid: KindId,
    ch: Channel,
    nu: f64,
    peak: f64,
    bins: usize,
) -> Comparison {
    let mut acc = vec![(0.0, 0.0, 0usize); bins];
    for ((p, v), &k) in sim
        .positions()
        .iter()
        .zip(sim.velocities())
        .zip(sim.kind_indices())
    {
        if k != fluid.0 {
            continue;
        }
        let b = ((p.y / ch.width) * bins as f64)
            .floor()
            .clamp(0.0, bins as f64 - 1.0) as usize;
        acc[b].0 += p.y;
        acc[b].1 += v.x;
        acc[b].2 += 1;
    }
    let t = sim.time();
    let mut max_error: f64 = 0.0;
    let mut rows = Vec::new();
    for (ysum, vsum, n) in acc {
        if n == 0 {
            continue;
        }
        let y = ysum / n as f64;
        let v = vsum / n as f64;
        let theory = series(y, t, ch.g, nu, ch.width);
        max_error = max_error.max((v - theory).abs() / peak);
        rows.push((y, v, theory));
    }
    Comparison {
        time: t,
        max_error,
        bins: rows,
    }
}
