//! Drops at rest (MODEL.md, experiment 1 and "Validation targets"): a lattice disc or
//! sphere of the drop parameter set relaxes in a periodic box; measured are its radius,
//! asphericity, liquid and vapour density and the mechanical pressure inside and outside.
//!
//! **Lattice spacing.** The model's own liquid density is not known beforehand. A first drop
//! is made on a lattice at the mean-field estimate (zero pressure of the EOS \[10\] plus the
//! pairwise virial of a uniform liquid: about 62 per unit area or volume for the drop set, in
//! 2D and 3D), relaxed, and its central density measured; the drop that is studied is then
//! made on a lattice at that measured density ([`liquid_density`]).
//!
//! **Relaxation.** The drop set is inviscid, so relaxation damps velocities instead: every
//! step multiplies them by `1 - damping`. The damping goes on while the static figures are
//! measured: it only removes motion (sound and shape oscillations that an inviscid drop
//! would keep), and a state at rest is a force balance with or without it.

use meniscus_core::params::{ParameterSet, DROP, FRACTURE};
use meniscus_core::placement::Shape;
use meniscus_core::prelude::*;

use crate::error::Fault;
use crate::run::storage::HostStorage;
use meniscus_core::exec::Executor;

/// One drop experiment.
#[derive(Clone, Copy, Debug)]
pub struct DropSetup {
    /// 2D or 3D.
    pub dim: Dim,
    /// Initial radius.
    pub radius: f64,
    /// Lattice density (particles per unit area or volume).
    pub density: f64,
    /// Free space between the drop and the periodic box's faces.
    pub margin: f64,
    /// Fluid-fluid strength `s`.
    pub strength: f64,
    /// The parameter set's EOS constants and viscosity (MODEL.md, "The paper's parameter
    /// sets"): the drop set, or the fracture set ([`DropSetup::fracture`]).
    pub params: ParameterSet,
    /// Random displacement of each lattice point, as a fraction of the spacing (melts the
    /// lattice: the disorder turns into thermal motion, which the damping then removes).
    pub jitter: f64,
    /// Seed of the jitter.
    pub seed: u64,
    /// Undamped time after the start, for the disorder to spread.
    pub melt_time: f64,
    /// Annealing: a Langevin thermostat whose temperature (kinetic energy per particle and
    /// axis, `k̄T_kin = m ⟨v_a²⟩`) falls linearly from this value to zero over `anneal_time`,
    /// so the packing can rearrange and shed the stresses a lattice start locks in.
    pub anneal_temperature: f64,
    /// Duration of the annealing.
    pub anneal_time: f64,
    /// Per-step velocity damping during relaxation.
    pub damping: f64,
    /// Damped relaxation time.
    pub relax_time: f64,
    /// Damped settling after the relaxation, before a squeeze or kick ([`relax`]); the
    /// static measurements ([`relax_and_measure`]) start right after the relaxation and stay
    /// damped throughout.
    pub settle_time: f64,
    /// Time over which measurements are averaged.
    pub measure_time: f64,
    /// Samples taken over `measure_time`.
    pub samples: usize,
}

impl DropSetup {
    /// A drop of `radius` with the drop set.
    pub fn new(dim: Dim, radius: f64) -> Self {
        DropSetup {
            dim,
            radius,
            density: 62.0,
            margin: 2.5,
            strength: DROP.strength,
            params: DROP,
            jitter: super::melting_jitter(dim),
            seed: 1,
            melt_time: 5.0,
            anneal_temperature: 0.0,
            anneal_time: 0.0,
            damping: 0.02,
            relax_time: 20.0,
            settle_time: 5.0,
            measure_time: 10.0,
            samples: 10,
        }
    }

    /// A 3D drop of `radius` with the fracture set (kT = 0.1, alpha1 = 0.022, alpha2 =
    /// 0.013, s = 0.01, eta = 1), at its liquid density of 38.
    pub fn fracture(radius: f64) -> Self {
        DropSetup {
            density: 38.0,
            strength: FRACTURE.strength,
            params: FRACTURE,
            ..DropSetup::new(Dim::Three, radius)
        }
    }

    /// The lattice spacing of `density`.
    pub fn spacing(&self) -> f64 {
        match self.dim {
            Dim::Two => 1.0 / self.density.sqrt(),
            Dim::Three => 1.0 / self.density.cbrt(),
        }
    }

    /// The periodic box's side.
    pub fn side(&self) -> f64 {
        2.0 * (self.radius + self.margin)
    }
}

/// What a relaxed drop measured (averages over the samples).
#[derive(Clone, Copy, Debug, Default)]
pub struct DropState {
    /// Particles in all.
    pub particles: usize,
    /// Particles in the drop (density above the midpoint of liquid and vapour).
    pub liquid_particles: usize,
    /// Radius from the drop's second moments (`√(2 ⟨r²⟩)` in 2D, `√(5/3 ⟨r²⟩)` in 3D).
    pub radius: f64,
    /// `(λ_max - λ_min) / (λ_max + λ_min)` of the drop's gyration tensor.
    pub asphericity: f64,
    /// Density in the interior (within `max(R/2, R - 1.5)` of the centre).
    pub liquid_density: f64,
    /// Number density of particles farther than `radius + 1.5` from the centre.
    pub vapour_density: f64,
    /// Mechanical pressure (EOS + pairwise virial) in the interior.
    pub inside_pressure: f64,
    /// The same from the virial of every pair force (SPH pressure term and pairwise force)
    /// plus the kinetic part: the trace of `PressureTensor` over the dimension.
    pub inside_pressure_virial: f64,
    /// The pressure tensor's diagonal in the interior (isotropic in a fluid at rest).
    pub inside_tensor: DVec3,
    /// The same outside `radius + 1.5`.
    pub outside_pressure: f64,
    /// Time step used.
    pub dt: f64,
    /// Steps taken.
    pub steps: u64,
}

impl DropState {
    /// `P_in - P_out`.
    pub fn pressure_jump(&self) -> f64 {
        self.inside_pressure - self.outside_pressure
    }
}

/// A live drop simulation and its storage.
pub struct Drop {
    /// The setup.
    pub setup: DropSetup,
    storage: Box<HostStorage>,
}

impl Drop {
    /// Storage for the drop's lattice.
    pub fn new(setup: DropSetup) -> Self {
        let side = setup.side();
        let dx = setup.spacing();
        let volume = match setup.dim {
            Dim::Two => side * side,
            Dim::Three => side * side * side,
        };
        let count = (volume / dx.powi(setup.dim.count() as i32)).ceil() as usize + 64;
        let config = Self::config(&setup);
        let storage =
            Box::new(HostStorage::for_config(&config, count).expect("drop config is valid"));
        Drop { setup, storage }
    }

    fn config(setup: &DropSetup) -> Config {
        let side = setup.side();
        let hi = match setup.dim {
            Dim::Two => DVec3::new(side, side, 0.0),
            Dim::Three => DVec3::splat(side),
        };
        let mut config = Config::periodic_box(setup.dim, DVec3::ZERO, hi);
        config.eos = setup.params.eos(Default::default());
        config
    }

    /// The box centre.
    pub fn center(&self) -> DVec3 {
        let c = 0.5 * self.setup.side();
        match self.setup.dim {
            Dim::Two => DVec3::new(c, c, 0.0),
            Dim::Three => DVec3::splat(c),
        }
    }

    /// Makes the simulation: lattice in the ball, at rest, `Δt` from Morris's limits.
    pub fn simulation(&mut self) -> Simulation<Buffers<'_>> {
        let setup = self.setup;
        let center = self.center();
        let config = Self::config(&setup);
        let mut sim = Simulation::new(config, self.storage.buffers()).expect("valid drop");
        let fluid = sim
            .add_kind(Kind::fluid(1.0, setup.params.viscosity))
            .expect("one kind");
        sim.set_interaction(fluid, fluid, setup.strength)
            .expect("finite strength");
        let shape = meniscus_core::placement::Shape::Ball {
            center,
            radius: setup.radius,
        };
        // Centre the lattice on the ball's centre.
        let dx = setup.spacing();
        let mut offset = DVec3::splat(0.0);
        for a in 0..setup.dim.count() {
            let lo = center[a] - setup.radius;
            let n = ((2.0 * setup.radius) / dx + 1e-9).floor();
            offset[a] = center[a] - (lo + 0.5 * n * dx);
        }
        let mut rng = crate::rng::SplitMix64::new(setup.seed);
        meniscus_core::placement::lattice(&shape, setup.dim, dx, |p| {
            let mut q = p + offset;
            for a in 0..setup.dim.count() {
                q[a] += setup.jitter * dx * (meniscus_core::placement::uniform(&mut rng) - 0.5);
            }
            if shape.contains(q, setup.dim) {
                sim.add_particle(Particle::at_rest(q, fluid)).is_ok()
            } else {
                true
            }
        });
        sim
    }
}

/// Relaxes and measures a drop.
pub fn relax_and_measure<E: Executor>(
    sim: &mut Simulation<Buffers<'_>>,
    setup: &DropSetup,
    ex: &E,
) -> Result<DropState, Fault> {
    let dt = prepare(sim, setup, ex)?;
    let steps_for = |t: f64| (t / dt).ceil() as u64;
    let mut acc = DropState::default();
    let every = (steps_for(setup.measure_time) / setup.samples.max(1) as u64).max(1);
    for _ in 0..setup.samples {
        super::advance_steps(sim, ex, every, setup.damping)?;
        let s = measure(sim, setup, ex);
        acc.liquid_particles += s.liquid_particles;
        acc.radius += s.radius;
        acc.asphericity += s.asphericity;
        acc.liquid_density += s.liquid_density;
        acc.vapour_density += s.vapour_density;
        acc.inside_pressure += s.inside_pressure;
        acc.inside_pressure_virial += s.inside_pressure_virial;
        acc.inside_tensor += s.inside_tensor;
        acc.outside_pressure += s.outside_pressure;
    }
    let k = setup.samples.max(1) as f64;
    Ok(DropState {
        particles: sim.len(),
        liquid_particles: (acc.liquid_particles as f64 / k).round() as usize,
        radius: acc.radius / k,
        asphericity: acc.asphericity / k,
        liquid_density: acc.liquid_density / k,
        vapour_density: acc.vapour_density / k,
        inside_pressure: acc.inside_pressure / k,
        inside_pressure_virial: acc.inside_pressure_virial / k,
        inside_tensor: acc.inside_tensor / k,
        outside_pressure: acc.outside_pressure / k,
        dt,
        steps: sim.steps(),
    })
}

/// Chooses `Δt` (Morris's limits at the start, with a safety factor of 0.8), then melts,
/// anneals (if asked) and relaxes with damping. Returns `Δt`.
fn prepare<E: Executor>(
    sim: &mut Simulation<Buffers<'_>>,
    setup: &DropSetup,
    ex: &E,
) -> Result<f64, Fault> {
    let dt = super::set_stable_dt(sim, ex);
    super::advance(sim, ex, setup.melt_time, 0.0)?;
    anneal(
        sim,
        setup.dim,
        setup.anneal_temperature,
        setup.anneal_time,
        setup.seed,
        ex,
    )?;
    super::advance(sim, ex, setup.relax_time, setup.damping)?;
    Ok(dt)
}

/// Prepares a drop (Δt, melt, anneal, damped relaxation) and lets it settle, still damped, for `settle_time` (before a
/// squeeze or a kick); returns `Δt`.
pub fn relax<E: Executor>(
    sim: &mut Simulation<Buffers<'_>>,
    setup: &DropSetup,
    ex: &E,
) -> Result<f64, Fault> {
    let dt = prepare(sim, setup, ex)?;
    super::advance(sim, ex, setup.settle_time, setup.damping)?;
    Ok(dt)
}

/// A Langevin thermostat cooling linearly from `t0` to zero over `time`: each step
/// `v <- (1 - γΔt) v + √(2 γ Δt T) ξ` per axis, `γ = 0.5` per unit time, `ξ` standard normal
/// (Box-Muller from a seeded generator).
pub fn anneal<E: Executor>(
    sim: &mut Simulation<Buffers<'_>>,
    dim: Dim,
    t0: f64,
    time: f64,
    seed: u64,
    ex: &E,
) -> Result<(), Fault> {
    if !(t0 > 0.0 && time > 0.0) {
        return Ok(());
    }
    let dt = sim.config().dt;
    let gamma = 0.5;
    let n = (time / dt).ceil() as u64;
    let mut rng = crate::rng::SplitMix64::new(seed ^ 0x005e_eda1_1ea1);
    let mut normal = move || {
        let u1 = meniscus_core::placement::uniform(&mut rng).max(1e-300);
        let u2 = meniscus_core::placement::uniform(&mut rng);
        (-2.0 * u1.ln()).sqrt() * (core::f64::consts::TAU * u2).cos()
    };
    for k in 0..n {
        super::step(sim, ex)?;
        let temp = t0 * (1.0 - k as f64 / n as f64);
        let kick = (2.0 * gamma * dt * temp).sqrt();
        let keep = 1.0 - gamma * dt;
        let mobile: Vec<bool> = sim
            .kind_indices()
            .iter()
            .map(|&kd| sim.kinds().mobile(kd))
            .collect();
        for (v, m) in sim.velocities_mut().iter_mut().zip(mobile) {
            if m {
                for a in 0..dim.count() {
                    v[a] = keep * v[a] + kick * normal();
                }
            }
        }
    }
    Ok(())
}

/// The drop's centre of mass and gyration tensor (liquid particles only), minimum-image
/// about a reference point so a drop straddling the periodic boundary is whole.
pub fn shape(sim: &Simulation<Buffers<'_>>, threshold: f64) -> (DVec3, [[f64; 3]; 3], usize) {
    let domain = sim.config().domain;
    let pos = sim.positions();
    let rho = sim.densities();
    // The centre per axis as a circular mean (a drop may straddle a periodic face).
    let size = domain.size();
    let mut cs = [(0.0f64, 0.0f64); 3];
    let mut n = 0usize;
    for (p, &r) in pos.iter().zip(rho) {
        if r > threshold {
            for a in 0..3 {
                if size[a] > 0.0 {
                    let t = core::f64::consts::TAU * (p[a] - domain.lo[a]) / size[a];
                    cs[a].0 += t.cos();
                    cs[a].1 += t.sin();
                }
            }
            n += 1;
        }
    }
    let mut center = DVec3::ZERO;
    for a in 0..3 {
        if size[a] > 0.0 {
            let t = cs[a].1.atan2(cs[a].0).rem_euclid(core::f64::consts::TAU);
            center[a] = domain.lo[a] + t / core::f64::consts::TAU * size[a];
        }
    }
    // Refine with the minimum-image mean about it.
    let mut sum = DVec3::ZERO;
    for (p, &r) in pos.iter().zip(rho) {
        if r > threshold {
            sum += domain.min_image(*p, center);
        }
    }
    let center = domain.wrap(center + sum / n.max(1) as f64);
    let mut g = [[0.0; 3]; 3];
    for (p, &r) in pos.iter().zip(rho) {
        if r > threshold {
            let d = domain.min_image(*p, center);
            for a in 0..3 {
                for b in 0..3 {
                    g[a][b] += d[a] * d[b];
                }
            }
        }
    }
    for row in &mut g {
        for x in row.iter_mut() {
            *x /= n.max(1) as f64;
        }
    }
    (center, g, n)
}

/// Eigenvalues of a symmetric 2x2 or 3x3 matrix, ascending (Jacobi rotations).
pub fn eigenvalues(m: [[f64; 3]; 3], dim: Dim) -> [f64; 3] {
    let n = dim.count();
    let mut a = m;
    for _ in 0..50 {
        let mut off = 0.0;
        for p in 0..n {
            for q in p + 1..n {
                off += a[p][q] * a[p][q];
            }
        }
        if off < 1e-30 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                let mut b = a;
                for k in 0..n {
                    b[k][p] = c * a[k][p] - s * a[k][q];
                    b[k][q] = s * a[k][p] + c * a[k][q];
                }
                let mut d = b;
                for k in 0..n {
                    d[p][k] = c * b[p][k] - s * b[q][k];
                    d[q][k] = s * b[p][k] + c * b[q][k];
                }
                a = d;
            }
        }
    }
    let mut e = [0.0; 3];
    for k in 0..n {
        e[k] = a[k][k];
    }
    e[..n].sort_by(|x, y| x.partial_cmp(y).unwrap_or(core::cmp::Ordering::Equal));
    e
}

/// One sample of the drop's state.
pub fn measure<E: Executor>(
    sim: &mut Simulation<Buffers<'_>>,
    setup: &DropSetup,
    ex: &E,
) -> DropState {
    sim.evaluate(ex);
    let dim = setup.dim;
    let threshold = 0.5 * setup.density;
    let (center, g, n_liq) = shape(sim, threshold);
    let e = eigenvalues(g, dim);
    let (lmin, lmax) = (e[0], e[dim.count() - 1]);
    let trace: f64 = e[..dim.count()].iter().sum();
    let radius = match dim {
        Dim::Two => (2.0 * trace).sqrt(),
        Dim::Three => (5.0 / 3.0 * trace).sqrt(),
    };
    // The interior: away from the interface by more than a kernel range and a half.
    let inner = Shape::Ball {
        center,
        radius: (0.5 * radius).max(radius - 1.5),
    };
    let p_in = sim.mechanical_pressure(ex, inner);
    let tensor = sim.pressure_tensor(ex, inner).total();
    let p_in_virial = (tensor.x + tensor.y + tensor.z) / dim.count() as f64;
    // Outside: the whole box minus a ball of radius + 1.5, by differences of extensive sums.
    let domain = sim.config().domain;
    let whole = Shape::Box {
        lo: domain.lo,
        hi: domain.hi,
    };
    let far = radius + 1.5;
    let near = Shape::Ball {
        center,
        radius: far,
    };
    let p_all = sim.mechanical_pressure(ex, whole);
    let p_near = sim.mechanical_pressure(ex, near);
    let (v_all, v_near) = (whole.measure(dim), near.measure(dim));
    let v_out = v_all - v_near;
    let outside = (p_all.total() * v_all - p_near.total() * v_near) / v_out;
    let vapour = (p_all.count - p_near.count) as f64 / v_out;
    // Central density: the mean over particles within half the radius.
    let (mut rho_sum, mut k) = (0.0, 0usize);
    for (p, &r) in sim.positions().iter().zip(sim.densities()) {
        if inner.contains(*p, dim) {
            rho_sum += r;
            k += 1;
        }
    }
    DropState {
        particles: sim.len(),
        liquid_particles: n_liq,
        radius,
        asphericity: (lmax - lmin) / (lmax + lmin),
        liquid_density: rho_sum / k.max(1) as f64,
        vapour_density: vapour,
        inside_pressure: p_in.total(),
        inside_pressure_virial: p_in_virial,
        inside_tensor: tensor,
        outside_pressure: outside,
        dt: sim.config().dt,
        steps: sim.steps(),
    }
}

/// The liquid density the model gives for a setup: relax a drop made at `setup.density`
/// and return its central density.
pub fn liquid_density<E: Executor>(setup: DropSetup, ex: &E) -> Result<f64, Fault> {
    let mut drop = Drop::new(setup);
    let mut sim = drop.simulation();
    Ok(relax_and_measure(&mut sim, &setup, ex)?.liquid_density)
}
