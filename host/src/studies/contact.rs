//! Contact angles (MODEL.md, "Validation targets"): a sessile drop on a flat wall of
//! boundary particles, no gravity. The wall is a layer one kernel range (3h) thick of
//! immobile particles on the lattice of the liquid below `y = 0` (`z = 0` in 3D), with a
//! bounce-back plane at its surface. The fluid-boundary strength `s_fb` relative to the
//! fluid-fluid `s_ff` sets the angle (Young's law, `cos θ = (σ_bv - σ_bl)/σ`).
//!
//! **Walls built the fracture's way** ([`ContactSetup::fracture`]): the fracture parameter
//! set (`k̄T = 0.1`, co-volume 0.022, attraction 0.013, `η = 1`, `s_ff = 0.01`, liquid 38 per
//! unit volume), and a wall frozen as the invasion freezes its walls: a periodic block of the
//! liquid filled at random and relaxed (1000 steps at damping 0.98, as `relax_block`), copied
//! over the footprint, and the particles of the copy's top unit frozen below `z = 0`. With
//! [`WallKind::FractureNew`] the surface `z = 0` reflects (a flat pair of the core's
//! surfaces steps bit for bit as this plane) and boundary pressures are floored at 0, as the
//! invasion's walls do; [`WallKind::FractureOld`] is the walls of boundary particles alone
//! with the plain summation, the invasion's walls before the reflecting surfaces.
//!
//! **The angle.** The drop's surface points (the farthest fluid particle from the centroid in
//! each direction bin) farther than `fit_clearance` from the wall are fitted with a circle
//! (2D) or sphere (3D) by algebraic least squares; the cap meets the wall plane `y = 0` at
//! `θ = acos(-(y_c - 0)/R_c)`. A drop that wets the wall completely becomes a film whose fit
//! is flat: its angle comes out small, and [`ContactResult::spread`] says so.

use meniscus_core::exec::Executor;
use meniscus_core::params::{DROP, FRACTURE};
use meniscus_core::prelude::*;

use crate::error::Fault;
use crate::run::storage::HostStorage;

/// How the wall is built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WallKind {
    /// Lattice rows of the drop set's liquid with a reflecting plane at the surface.
    Lattice,
    /// Frozen from the relaxed fracture-set liquid; the surface reflects and boundary
    /// pressures are floored at 0 (the invasion's walls).
    FractureNew,
    /// Frozen from the relaxed fracture-set liquid; no reflection, the plain summation.
    FractureOld,
}

/// A sessile-drop experiment.
#[derive(Clone, Copy, Debug)]
pub struct ContactSetup {
    /// The wall.
    pub wall: WallKind,
    /// Viscosity of the fluid and wall kinds.
    pub viscosity: f64,
    /// The van der Waals law.
    pub eos: VanDerWaals,
    /// 2D or 3D.
    pub dim: Dim,
    /// Radius of the initial disc or sphere.
    pub radius: f64,
    /// `s_fb / s_ff`.
    pub ratio: f64,
    /// `s_ff`.
    pub strength: f64,
    /// Lattice density.
    pub density: f64,
    /// Lattice jitter (fraction of the spacing).
    pub jitter: f64,
    /// Seed.
    pub seed: u64,
    /// Undamped start.
    pub melt_time: f64,
    /// Damped relaxation.
    pub relax_time: f64,
    /// Per-step damping.
    pub damping: f64,
    /// Interface points closer than this to the wall are left out of the fit.
    pub fit_clearance: f64,
}

impl ContactSetup {
    /// A drop of `radius` with the drop set and fluid-boundary ratio `ratio`.
    pub fn new(dim: Dim, radius: f64, ratio: f64) -> Self {
        ContactSetup {
            wall: WallKind::Lattice,
            viscosity: 0.0,
            eos: DROP.eos(Default::default()),
            dim,
            radius,
            ratio,
            strength: DROP.strength,
            density: 62.0,
            jitter: super::melting_jitter(dim),
            seed: 3,
            melt_time: 5.0,
            relax_time: 160.0,
            damping: 0.005,
            fit_clearance: 0.75,
        }
    }
}

impl ContactSetup {
    /// A 3D drop of `radius` of the fracture set on a wall built the fracture's way
    /// (`wall`: [`WallKind::FractureNew`] or [`WallKind::FractureOld`]).
    pub fn fracture(radius: f64, ratio: f64, wall: WallKind) -> Self {
        ContactSetup {
            wall,
            viscosity: FRACTURE.viscosity,
            eos: FRACTURE.eos(Default::default()),
            strength: FRACTURE.strength,
            density: 38.0,
            jitter: 0.3,
            relax_time: 100.0,
            damping: 0.002,
            ..ContactSetup::new(Dim::Three, radius, ratio)
        }
    }
}

/// A periodic block `edges` of liquid at `density` filled at random (seed `seed`) and relaxed
/// as the invasion relaxes its block: 1000 steps of `Δt = 0.0125`, velocities times 0.98
/// after each.
fn relaxed_block<E: Executor>(
    edges: DVec3,
    setup: &ContactSetup,
    ex: &E,
) -> Result<Vec<DVec3>, Fault> {
    let mut config = Config::periodic_box(Dim::Three, DVec3::ZERO, edges);
    config.domain.periodic = [true; 3];
    config.eos = setup.eos;
    config.dt = 0.0125;
    let n = (setup.density * edges.x * edges.y * edges.z).round() as usize;
    let mut storage = HostStorage::for_config(&config, n).expect("valid block");
    let mut sim = Simulation::new(config, storage.buffers()).expect("valid block");
    let fluid = sim
        .add_kind(Kind::fluid(1.0, setup.viscosity))
        .expect("kind");
    sim.set_interaction(fluid, fluid, setup.strength)
        .expect("finite");
    let mut rng = crate::rng::SplitMix64::new(setup.seed ^ 0x5eed);
    for _ in 0..n {
        let u = |r: &mut crate::rng::SplitMix64| meniscus_core::placement::uniform(r);
        let p = DVec3::new(u(&mut rng), u(&mut rng), u(&mut rng)) * edges;
        sim.add_particle(Particle::at_rest(p, fluid))
            .expect("capacity");
    }
    super::advance_steps(&mut sim, ex, 1000, 0.02)?;
    Ok(sim.positions().to_vec())
}

/// What a sessile drop measured.
#[derive(Clone, Copy, Debug, Default)]
pub struct ContactResult {
    /// `s_fb / s_ff`.
    pub ratio: f64,
    /// Contact angle, degrees.
    pub angle_deg: f64,
    /// Fitted circle or sphere radius.
    pub fit_radius: f64,
    /// Fitted centre height above the wall.
    pub fit_center_height: f64,
    /// Interface points used.
    pub fit_points: usize,
    /// The fitted cap's base is wider than 90% of the periodic box (or the liquid reaches
    /// across it): the drop spread over the wall, and its angle is reported as 0.
    pub spread: bool,
    /// Particles (fluid + wall).
    pub particles: usize,
}

/// Runs one sessile drop.
pub fn run<E: Executor>(setup: ContactSetup, ex: &E) -> Result<ContactResult, Fault> {
    let dim = setup.dim;
    let dx = match dim {
        Dim::Two => 1.0 / setup.density.sqrt(),
        Dim::Three => 1.0 / setup.density.cbrt(),
    };
    let up = dim.count() - 1; // the wall normal: y in 2D, z in 3D
                              // Lateral extent: room for a spreading drop; vertical: wall below, room above.
    let lateral = 5.0 * setup.radius;
    let n_lat = (lateral / dx).round() as usize;
    let lateral = n_lat as f64 * dx;
    let height = 2.0 * setup.radius + 3.0;
    let mut lo = DVec3::ZERO;
    let mut hi = DVec3::ZERO;
    for a in 0..dim.count() {
        if a == up {
            lo[a] = -1.0 - dx;
            hi[a] = height;
        } else {
            hi[a] = lateral;
        }
    }
    let fracture = setup.wall != WallKind::Lattice;
    // The fracture's way: the footprint a whole number of relaxed blocks of about 4.
    let block = if fracture {
        let n = (lateral / 4.0).ceil().max(1.0);
        let edge = (5.0 * setup.radius / n).max(3.0);
        for a in 0..2 {
            hi[a] = n * edge;
        }
        Some((n as usize, edge))
    } else {
        None
    };
    let lateral = if let Some((n, edge)) = block {
        n as f64 * edge
    } else {
        lateral
    };
    let mut config = Config::periodic_box(dim, lo, hi);
    config.domain.periodic = [true, true, true];
    config.domain.periodic[up] = false;
    config.eos = setup.eos;
    let wall_rows = (1.0 / dx).ceil() as usize;
    let n_cols = if dim == Dim::Three {
        n_lat * n_lat
    } else {
        n_lat
    };
    let drop_count = match dim {
        Dim::Two => (core::f64::consts::PI * setup.radius.powi(2) * setup.density) as usize,
        Dim::Three => {
            (4.0 / 3.0 * core::f64::consts::PI * setup.radius.powi(3) * setup.density) as usize
        }
    };
    // The fracture's wall: the top unit of a relaxed block, copied over the footprint.
    let frozen: Vec<DVec3> = match block {
        Some((n, edge)) => {
            let depth = 3.0;
            let b = relaxed_block(DVec3::new(edge, edge, depth), &setup, ex)?;
            let mut out = Vec::new();
            for j in 0..n {
                for i in 0..n {
                    let o = DVec3::new(i as f64 * edge, j as f64 * edge, -depth);
                    out.extend(b.iter().map(|p| *p + o).filter(|p| p.z >= -1.0));
                }
            }
            out
        }
        None => Vec::new(),
    };
    let capacity = n_cols * wall_rows + frozen.len() + drop_count * 11 / 10 + 64;
    let mut storage = HostStorage::for_config(&config, capacity).expect("valid contact box");
    let mut sim = Simulation::new(config, storage.buffers()).expect("valid contact box");
    let fluid = sim
        .add_kind(Kind::fluid(1.0, setup.viscosity))
        .expect("kind");
    let wall = sim
        .add_kind(Kind::boundary(1.0, setup.viscosity))
        .expect("kind");
    sim.set_interaction(fluid, fluid, setup.strength)
        .expect("finite");
    sim.set_interaction(fluid, wall, setup.ratio * setup.strength)
        .expect("finite");
    let mut normal = DVec3::ZERO;
    normal[up] = 1.0;
    if setup.wall != WallKind::FractureOld {
        sim.walls_mut()
            .add_plane(Plane::new(DVec3::ZERO, normal))
            .expect("a plane");
    }
    if setup.wall == WallKind::FractureNew {
        sim.set_boundary_pressure_floor(Some(0.0)).expect("finite");
    }
    for p in &frozen {
        sim.add_particle(Particle::at_rest(*p, wall))
            .expect("capacity");
    }
    // The lattice wall: rows below y = 0.
    for r in 0..if fracture { 0 } else { wall_rows } {
        for c in 0..n_cols {
            let (i, k) = (c % n_lat, c / n_lat);
            let mut p = DVec3::ZERO;
            p[0] = (i as f64 + 0.5) * dx;
            if dim == Dim::Three {
                p[1] = (k as f64 + 0.5) * dx;
            }
            p[up] = -(r as f64 + 0.5) * dx;
            sim.add_particle(Particle::at_rest(p, wall))
                .expect("capacity");
        }
    }
    // The drop: a jittered lattice ball resting just above the wall.
    let mut center = DVec3::splat(0.5 * lateral);
    center[up] = setup.radius + 0.5 * dx;
    if dim == Dim::Two {
        center.z = 0.0;
    }
    let shape = meniscus_core::placement::Shape::Ball {
        center,
        radius: setup.radius,
    };
    let mut rng = crate::rng::SplitMix64::new(setup.seed);
    meniscus_core::placement::lattice(&shape, dim, dx, |p| {
        let mut q = p;
        for a in 0..dim.count() {
            q[a] += setup.jitter * dx * (meniscus_core::placement::uniform(&mut rng) - 0.5);
        }
        if q[up] > 0.0 {
            sim.add_particle(Particle::at_rest(q, fluid)).is_ok()
        } else {
            true
        }
    });
    super::set_stable_dt(&mut sim, ex);
    super::advance(&mut sim, ex, setup.melt_time, 0.0)?;
    if fracture {
        // The melt's first steps set the step; the settled drop allows a longer one
        // (Morris's limits again, at most the invasion's 0.025).
        let dt = super::set_stable_dt(&mut sim, ex).min(0.025);
        sim.set_dt(dt).expect("a positive step");
    }
    super::advance(&mut sim, ex, setup.relax_time, setup.damping)?;
    sim.evaluate(ex);
    // Surface points: around the drop's centroid, the farthest fluid particle in each
    // direction bin (density does not mark the surface: the outer layer is dense).
    let domain = sim.config().domain;
    let fluid_pos: Vec<DVec3> = sim
        .positions()
        .iter()
        .zip(sim.kind_indices())
        .filter(|(_, k)| **k == fluid.0)
        .map(|(p, _)| {
            let mut q = domain.min_image(*p, center);
            q[up] = p[up];
            q
        })
        .collect();
    let centroid = fluid_pos.iter().copied().sum::<DVec3>() / fluid_pos.len().max(1) as f64;
    // Bins wide enough that each holds several surface particles (a bin with none would
    // give an interior particle and pull the fit inward): 72 around a 2D drop, 12 x 6
    // equal-area bins over a 3D one (about 800 surface particles at R = 2).
    let (bins_a, bins_b) = match dim {
        Dim::Two => (72usize, 1usize),
        Dim::Three => (12, 6),
    };
    let mut best = vec![(0.0f64, DVec3::ZERO); bins_a * bins_b];
    let mut lat_min = f64::MAX;
    let mut lat_max = f64::MIN;
    for q in &fluid_pos {
        lat_min = lat_min.min(q.x);
        lat_max = lat_max.max(q.x);
        let d = *q - centroid;
        let r = d.length();
        let t = d.y.atan2(d.x).rem_euclid(core::f64::consts::TAU);
        let bin = match dim {
            Dim::Two => ((t / core::f64::consts::TAU * bins_a as f64) as usize).min(bins_a - 1),
            Dim::Three => {
                let ia = ((t / core::f64::consts::TAU * bins_a as f64) as usize).min(bins_a - 1);
                let c = if r > 0.0 {
                    (d.z / r).clamp(-1.0, 1.0)
                } else {
                    0.0
                };
                let ib = (((c + 1.0) * 0.5 * bins_b as f64) as usize).min(bins_b - 1);
                ib * bins_a + ia
            }
        };
        if r > best[bin].0 {
            best[bin] = (r, *q);
        }
    }
    let pts: Vec<DVec3> = best
        .iter()
        .filter(|(r, q)| *r > 0.0 && q[up] > setup.fit_clearance)
        .map(|(_, q)| *q)
        .collect();
    let (c, rad) = fit_sphere(&pts, dim);
    let h = c[up];
    let cos_theta = (-h / rad).clamp(-1.0, 1.0);
    Ok(ContactResult {
        ratio: setup.ratio,
        angle_deg: cos_theta.acos().to_degrees(),
        fit_radius: rad,
        fit_center_height: h,
        fit_points: pts.len(),
        spread: footprint(rad, h) >= 0.9 * lateral || lat_max - lat_min >= 0.98 * lateral,
        particles: sim.len(),
    })
}

/// The width of the cap's base: the chord the wall cuts from the fitted circle.
fn footprint(radius: f64, center_height: f64) -> f64 {
    2.0 * (radius * radius - center_height * center_height)
        .max(0.0)
        .sqrt()
}

/// Algebraic (Kåsa) least-squares circle or sphere: minimises `Σ (|p - c|² - R²)²` in the
/// linear form `|p|² = 2 c·p + (R² - |c|²)`. Returns centre and radius.
pub fn fit_sphere(pts: &[DVec3], dim: Dim) -> (DVec3, f64) {
    let n = dim.count();
    let m = n + 1;
    let mut ata = [[0.0f64; 4]; 4];
    let mut atb = [0.0f64; 4];
    for p in pts {
        let mut row = [0.0; 4];
        for a in 0..n {
            row[a] = 2.0 * p[a];
        }
        row[n] = 1.0;
        let b = (0..n).map(|a| p[a] * p[a]).sum::<f64>();
        for i in 0..m {
            for j in 0..m {
                ata[i][j] += row[i] * row[j];
            }
            atb[i] += row[i] * b;
        }
    }
    let x = solve(ata, atb, m);
    let mut c = DVec3::ZERO;
    for a in 0..n {
        c[a] = x[a];
    }
    let r2 = x[n] + (0..n).map(|a| c[a] * c[a]).sum::<f64>();
    (c, r2.max(0.0).sqrt())
}

/// Gaussian elimination with partial pivoting on an `m x m` system (m <= 4).
fn solve(mut a: [[f64; 4]; 4], mut b: [f64; 4], m: usize) -> [f64; 4] {
    for col in 0..m {
        let piv = (col..m)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        a.swap(col, piv);
        b.swap(col, piv);
        let d = a[col][col];
        if d.abs() < 1e-300 {
            continue;
        }
        for row in col + 1..m {
            let f = a[row][col] / d;
            for k in col..m {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 4];
    for i in (0..m).rev() {
        let mut s = b[i];
        for k in i + 1..m {
            s -= a[i][k] * x[k];
        }
        x[i] = if a[i][i].abs() > 1e-300 {
            s / a[i][i]
        } else {
            0.0
        };
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_a_circle_exactly() {
        let pts: Vec<DVec3> = (0..20)
            .map(|k| {
                let t = 0.2 + 0.1 * k as f64;
                DVec3::new(1.0 + 2.0 * t.cos(), -0.5 + 2.0 * t.sin(), 0.0)
            })
            .collect();
        let (c, r) = fit_sphere(&pts, Dim::Two);
        assert!((c - DVec3::new(1.0, -0.5, 0.0)).length() < 1e-9);
        assert!((r - 2.0).abs() < 1e-9);
    }
}
