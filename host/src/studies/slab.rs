//! Surface tension by Kirkwood-Buff on a periodic planar slab (MODEL.md, "Validation
//! targets"): a liquid layer across a periodic box has two flat interfaces, and
//! `σ = ½ ∫ (P_N - P_T) dz` over the box, with the pressure tensor of every pair force of
//! \[8\] (the SPH pressure term and the pairwise force \[11\]) plus the kinetic part.
//! Averaged over the whole box, `∫ (P_N - P_T) dz = L_N ⟨P_N - P_T⟩`.

use meniscus_core::exec::Executor;
use meniscus_core::params::{DROP, FRACTURE};
use meniscus_core::placement::Shape;
use meniscus_core::prelude::*;

use crate::error::Fault;
use crate::run::storage::HostStorage;

/// A slab experiment: the slab is normal to `y`.
#[derive(Clone, Copy, Debug)]
pub struct SlabSetup {
    /// 2D or 3D.
    pub dim: Dim,
    /// Box edge along the interfaces (`x`, and `z` in 3D).
    pub width: f64,
    /// Slab thickness.
    pub thickness: f64,
    /// Vapour gap on each side.
    pub gap: f64,
    /// Lattice density.
    pub density: f64,
    /// Fluid-fluid strength.
    pub strength: f64,
    /// Lattice jitter (fraction of the spacing).
    pub jitter: f64,
    /// Seed.
    pub seed: u64,
    /// Undamped start.
    pub melt_time: f64,
    /// Annealing after the melt, as for drops ([`super::drop::anneal`]): a Langevin
    /// thermostat cooling linearly from this temperature to zero over `anneal_time`.
    pub anneal_temperature: f64,
    /// Duration of the annealing.
    pub anneal_time: f64,
    /// Damped relaxation.
    pub relax_time: f64,
    /// Per-step damping.
    pub damping: f64,
    /// Undamped settling.
    pub settle_time: f64,
    /// Averaging time.
    pub measure_time: f64,
    /// Samples.
    pub samples: usize,
    /// Bins of the pressure profile across the slab (0: none).
    pub profile_bins: usize,
    /// The van der Waals law.
    pub eos: VanDerWaals,
    /// Viscosity of the fluid.
    pub viscosity: f64,
}

impl SlabSetup {
    /// A slab with the drop set.
    pub fn new(dim: Dim) -> Self {
        SlabSetup {
            dim,
            width: 4.0,
            thickness: 5.0,
            gap: 2.5,
            density: 62.0,
            strength: DROP.strength,
            jitter: super::melting_jitter(dim),
            seed: 2,
            melt_time: 5.0,
            anneal_temperature: 0.0,
            anneal_time: 0.0,
            relax_time: 20.0,
            damping: 0.02,
            settle_time: 5.0,
            measure_time: 10.0,
            samples: 10,
            profile_bins: 0,
            eos: DROP.eos(Default::default()),
            viscosity: 0.0,
        }
    }

    /// A 3D slab of the fracture set (liquid near 38 per unit volume, `η = 1`, `s = 0.01`).
    pub fn fracture() -> Self {
        SlabSetup {
            density: 38.0,
            strength: FRACTURE.strength,
            eos: FRACTURE.eos(Default::default()),
            viscosity: FRACTURE.viscosity,
            jitter: 0.3,
            ..SlabSetup::new(Dim::Three)
        }
    }

    fn height(&self) -> f64 {
        self.thickness + 2.0 * self.gap
    }

    fn config(&self) -> Config {
        let hi = match self.dim {
            Dim::Two => DVec3::new(self.width, self.height(), 0.0),
            Dim::Three => DVec3::new(self.width, self.height(), self.width),
        };
        let mut c = Config::periodic_box(self.dim, DVec3::ZERO, hi);
        c.eos = self.eos;
        c
    }
}

/// What the slab measured.
#[derive(Clone, Debug, Default)]
pub struct SlabResult {
    /// Particles.
    pub particles: usize,
    /// σ from all pair forces and the kinetic part.
    pub sigma: f64,
    /// σ from the pairwise forces alone (for comparison).
    pub sigma_pairwise_only: f64,
    /// Standard error of `sigma` over the samples.
    pub sigma_error: f64,
    /// Density in the middle of the slab.
    pub liquid_density: f64,
    /// The pressure profile across the slab, averaged over the samples: per bin of `y`, its
    /// centre, `P_N` (`P_yy`), `P_T` (the mean of the other diagonal components), the
    /// mechanical pressure of MODEL.md (EOS + pairwise virial) and the number density.
    pub profile: Vec<ProfileBin>,
    /// The mechanical pressure (EOS + pairwise virial) in the middle half of the slab.
    pub bulk_mechanical_pressure: f64,
    /// The pressure tensor's diagonal in the middle half of the slab.
    pub bulk_tensor: DVec3,
}

/// One bin of a slab's pressure profile.
#[derive(Clone, Copy, Debug, Default)]
pub struct ProfileBin {
    /// Centre of the bin.
    pub y: f64,
    /// Normal pressure `P_yy`.
    pub normal: f64,
    /// Tangential pressure.
    pub tangential: f64,
    /// EOS + pairwise virial.
    pub mechanical: f64,
    /// Particles per unit volume.
    pub density: f64,
}

/// Runs the slab.
pub fn run<E: Executor>(setup: SlabSetup, ex: &E) -> Result<SlabResult, Fault> {
    let config = setup.config();
    let dim = setup.dim;
    let dx = match dim {
        Dim::Two => 1.0 / setup.density.sqrt(),
        Dim::Three => 1.0 / setup.density.cbrt(),
    };
    let w = setup.width;
    let nx = (w / dx).round() as usize;
    let dxx = w / nx as f64;
    let ny = (setup.thickness / dx).round() as usize;
    let dy = setup.thickness / ny as f64;
    let nz = if dim == Dim::Three { nx } else { 1 };
    let count = nx * ny * nz;
    let mut storage = HostStorage::for_config(&config, count).expect("valid slab");
    let mut sim = Simulation::new(config, storage.buffers()).expect("valid slab");
    let fluid = sim
        .add_kind(Kind::fluid(1.0, setup.viscosity))
        .expect("one kind");
    sim.set_interaction(fluid, fluid, setup.strength)
        .expect("finite");
    let mut rng = crate::rng::SplitMix64::new(setup.seed);
    let mut jit = |s: f64| setup.jitter * s * (meniscus_core::placement::uniform(&mut rng) - 0.5);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let mut p = DVec3::new(
                    (i as f64 + 0.5) * dxx + jit(dxx),
                    setup.gap + (j as f64 + 0.5) * dy + jit(dy),
                    0.0,
                );
                if dim == Dim::Three {
                    p.z = (k as f64 + 0.5) * dxx + jit(dxx);
                }
                sim.add_particle(Particle::at_rest(p, fluid))
                    .expect("within capacity");
            }
        }
    }
    let dt = super::set_stable_dt(&mut sim, ex);
    let steps = |t: f64| (t / dt).ceil() as u64;
    super::advance(&mut sim, ex, setup.melt_time, 0.0)?;
    super::drop::anneal(
        &mut sim,
        dim,
        setup.anneal_temperature,
        setup.anneal_time,
        setup.seed,
        ex,
    )?;
    super::advance(&mut sim, ex, setup.relax_time, setup.damping)?;
    super::advance(&mut sim, ex, setup.settle_time, setup.damping)?;
    let domain = sim.config().domain;
    let whole = Shape::Box {
        lo: domain.lo,
        hi: domain.hi,
    };
    let height = setup.height();
    let every = (steps(setup.measure_time) / setup.samples.max(1) as u64).max(1);
    let mut sig = Vec::new();
    let mut sig_pf = 0.0;
    let mut rho_mid = 0.0;
    let nb = setup.profile_bins;
    let mut profile = vec![ProfileBin::default(); nb];
    let bulk = Shape::Box {
        lo: DVec3::new(domain.lo.x, setup.gap + 0.25 * setup.thickness, domain.lo.z),
        hi: DVec3::new(domain.hi.x, setup.gap + 0.75 * setup.thickness, domain.hi.z),
    };
    let mut bulk_mech = 0.0;
    let mut bulk_tensor = DVec3::ZERO;
    for _ in 0..setup.samples {
        super::advance_steps(&mut sim, ex, every, setup.damping)?;
        for (b, bin) in profile.iter_mut().enumerate() {
            let (y0, y1) = (
                height * b as f64 / nb as f64,
                height * (b + 1) as f64 / nb as f64,
            );
            let region = Shape::Box {
                lo: DVec3::new(domain.lo.x, y0, domain.lo.z),
                hi: DVec3::new(domain.hi.x, y1, domain.hi.z),
            };
            let t = sim.pressure_tensor(ex, region);
            let p = t.total();
            bin.y = 0.5 * (y0 + y1);
            bin.normal += p.y;
            bin.tangential += match dim {
                Dim::Two => p.x,
                Dim::Three => 0.5 * (p.x + p.z),
            };
            bin.mechanical += sim.mechanical_pressure(ex, region).total();
            bin.density += t.count as f64 / region.measure(dim);
        }
        bulk_mech += sim.mechanical_pressure(ex, bulk).total();
        bulk_tensor += sim.pressure_tensor(ex, bulk).total();
        let t = sim.pressure_tensor(ex, whole);
        let p = t.total();
        let tangential = match dim {
            Dim::Two => p.x,
            Dim::Three => 0.5 * (p.x + p.z),
        };
        sig.push(0.5 * height * (p.y - tangential));
        let q = t.pairwise;
        let qt = match dim {
            Dim::Two => q.x,
            Dim::Three => 0.5 * (q.x + q.z),
        };
        sig_pf += 0.5 * height * (q.y - qt);
        let mid = 0.5 * height;
        let (mut s, mut n) = (0.0, 0usize);
        for (x, &r) in sim.positions().iter().zip(sim.densities()) {
            if (x.y - mid).abs() < 0.25 * setup.thickness {
                s += r;
                n += 1;
            }
        }
        rho_mid += s / n.max(1) as f64;
    }
    let k = sig.len() as f64;
    let mean = sig.iter().sum::<f64>() / k;
    let var = sig.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (k - 1.0).max(1.0);
    for bin in &mut profile {
        bin.normal /= k;
        bin.tangential /= k;
        bin.mechanical /= k;
        bin.density /= k;
    }
    Ok(SlabResult {
        particles: sim.len(),
        profile,
        bulk_mechanical_pressure: bulk_mech / k,
        bulk_tensor: bulk_tensor / k,
        sigma: mean,
        sigma_pairwise_only: sig_pf / k,
        sigma_error: (var / k).sqrt(),
        liquid_density: rho_mid / k,
    })
}
