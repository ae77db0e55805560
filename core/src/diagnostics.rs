//! Diagnostics, computed without allocation.
//!
//! * [`Summary`]: kinetic energy `Σ ½ m v²`, total momentum `Σ m v`, count per kind, largest
//!   speed and density (mobile particles for the first three and the speed).
//! * [`Simulation::mechanical_pressure`]: the mechanical pressure averaged over a region, the
//!   quantity of the Laplace law (MODEL.md, "Validation targets"): the EOS pressure \[10\] plus
//!   the virial of the pairwise forces \[11\],
//!   `P = (1/V) [Σ_{i∈R} (m_i/ρ_i) P_i + (1/d) Σ_{i∈R} ½ Σ_j r_ij · F_ij]`,
//!   with `d` the dimension and `V` the region's area or volume. The particles' own
//!   (kinetic) motion is not counted: the EOS pressure already stands for the thermal part.
//! * [`Simulation::pressure_tensor`]: the diagonal of the pressure tensor over a region from
//!   the virial of every pair force of \[8\]: the SPH pressure term
//!   `F^P_ij = -m_i m_j (P_i/ρ_i² + P_j/ρ_j²) ∇_i W_ij` and the pairwise force \[11\], plus the
//!   kinetic part `Σ m v_α v_α`. Its normal minus tangential part integrated across a planar
//!   interface gives the surface tension (Kirkwood-Buff, MODEL.md "Validation targets").

use crate::exec::Executor;
use crate::kinds::MAX_KINDS;
use crate::placement::Shape;
use crate::sim::Simulation;
use glam::DVec3;

/// Whole-system figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    /// `Σ ½ m v²` over mobile particles.
    pub kinetic_energy: f64,
    /// `Σ m v` over mobile particles.
    pub momentum: DVec3,
    /// Particles of each kind.
    pub count_per_kind: [usize; MAX_KINDS],
    /// Largest speed of a mobile particle.
    pub max_speed: f64,
    /// Largest density at the last evaluation.
    pub max_density: f64,
}

pub(crate) fn summary<S: crate::storage::Storage>(sim: &Simulation<S>) -> Summary {
    let kinds = sim.kinds();
    let mut s = Summary {
        kinetic_energy: 0.0,
        momentum: DVec3::ZERO,
        count_per_kind: [0; MAX_KINDS],
        max_speed: 0.0,
        max_density: 0.0,
    };
    let mut max_v2: f64 = 0.0;
    for ((v, &k), &rho) in sim
        .velocities()
        .iter()
        .zip(sim.kind_indices())
        .zip(sim.densities())
    {
        s.count_per_kind[k as usize & (MAX_KINDS - 1)] += 1;
        s.max_density = s.max_density.max(rho);
        if kinds.mobile(k) {
            let m = kinds.mass(k);
            let v2 = v.dot(*v);
            s.kinetic_energy += 0.5 * m * v2;
            s.momentum += m * *v;
            max_v2 = max_v2.max(v2);
        }
    }
    s.max_speed = libm::sqrt(max_v2);
    s
}

/// The mechanical pressure in a region, split into its parts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MechanicalPressure {
    /// `(1/V) Σ (m/ρ) P` over the region.
    pub eos: f64,
    /// The pairwise-force virial part.
    pub virial: f64,
    /// Particles in the region.
    pub count: usize,
}

impl MechanicalPressure {
    /// EOS plus virial.
    pub fn total(&self) -> f64 {
        self.eos + self.virial
    }
}

/// The diagonal of the pressure tensor over a region, split into its parts (per unit area
/// or volume; `z` is zero in 2D).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureTensor {
    /// Virial of the SPH pressure term's pair forces.
    pub eos_pairs: DVec3,
    /// Virial of the pairwise forces \[11\].
    pub pairwise: DVec3,
    /// `Σ m v_α v_α` of mobile particles.
    pub kinetic: DVec3,
    /// Particles in the region.
    pub count: usize,
}

impl PressureTensor {
    /// All parts.
    pub fn total(&self) -> DVec3 {
        self.eos_pairs + self.pairwise + self.kinetic
    }
}

impl<S: crate::storage::Storage> Simulation<S> {
    /// The pressure tensor's diagonal over `region`: half of each pair's virial is counted for
    /// each member inside. Rebuilds grid and densities first if particles changed.
    pub fn pressure_tensor<E: Executor>(&mut self, ex: &E, region: Shape) -> PressureTensor {
        self.ensure_fresh(ex);
        let dim = self.config().dim;
        let mut t = PressureTensor {
            eos_pairs: DVec3::ZERO,
            pairwise: DVec3::ZERO,
            kinetic: DVec3::ZERO,
            count: 0,
        };
        for i in 0..self.len() {
            if !region.contains(self.positions()[i], dim) {
                continue;
            }
            t.count += 1;
            let (eos, pair, kin) = self.particle_virial(i);
            t.eos_pairs += eos;
            t.pairwise += pair;
            t.kinetic += kin;
        }
        let v = region.measure(dim);
        t.eos_pairs /= v;
        t.pairwise /= v;
        t.kinetic /= v;
        t
    }

    /// Each particle's share of the pressure tensor's diagonal, summed over its parts, into
    /// `out[i]` (the diagonal over a region of volume `V` is `Σ_{i∈R} out[i] / V`, as
    /// [`Self::pressure_tensor`]), for an observer that bins them itself in one pass. Needs
    /// the grid and densities of the current positions (after a step, or
    /// [`Self::evaluate`]): `false`, and `out` untouched, if they are stale or `out`
    /// is shorter than [`Self::len`].
    pub fn particle_virials(&self, out: &mut [DVec3]) -> bool {
        if !self.is_fresh() || out.len() < self.len() {
            return false;
        }
        for (i, o) in out.iter_mut().enumerate().take(self.len()) {
            let (eos, pair, kin) = self.particle_virial(i);
            *o = eos + pair + kin;
        }
        true
    }

    /// Particle `i`'s half of each of its pairs' virials (SPH pressure term, pairwise
    /// force) and its kinetic part, on a fresh grid.
    fn particle_virial(&self, i: usize) -> (DVec3, DVec3, DVec3) {
        let grid = self.grid_view();
        let (vel, rho, pres, kind) = (
            self.velocities(),
            self.densities(),
            self.pressures(),
            self.kind_indices(),
        );
        let phys = self.physics();
        let kinds = &phys.kinds;
        let (ki, m_i) = (kind[i], kinds.mass(kind[i]));
        let kinetic = if kinds.mobile(ki) {
            m_i * vel[i] * vel[i]
        } else {
            DVec3::ZERO
        };
        let p_i = pres[i] / (rho[i] * rho[i]);
        let mut wp = DVec3::ZERO;
        let mut wf = DVec3::ZERO;
        grid.for_each_neighbor(i, self.pair_positions(), |j, d, r2| {
            if r2 == 0.0 {
                return;
            }
            let r = libm::sqrt(r2);
            let kj = kind[j];
            let g = phys.kernel.dw_dr(r) / r;
            let p_j = pres[j] / (rho[j] * rho[j]);
            let dd = d * d;
            wp -= (m_i * kinds.mass(kj) * (p_i + p_j) * g) * dd;
            wf += (kinds.interaction(ki, kj) * phys.pair.profile(r) / r) * dd;
        });
        (0.5 * wp, 0.5 * wf, kinetic)
    }

    /// The mechanical pressure averaged over `region` (rebuilds grid and densities first if
    /// particles changed since the last step).
    pub fn mechanical_pressure<E: Executor>(
        &mut self,
        ex: &E,
        region: Shape,
    ) -> MechanicalPressure {
        self.ensure_fresh(ex);
        let dim = self.config().dim;
        let grid = self.grid_view();
        let (pos, rho, pres, kind) = (
            self.positions(),
            self.densities(),
            self.pressures(),
            self.kind_indices(),
        );
        let phys = self.physics();
        let mut eos = 0.0;
        let mut virial = 0.0;
        let mut count = 0;
        for i in 0..pos.len() {
            if !region.contains(pos[i], dim) {
                continue;
            }
            count += 1;
            eos += phys.kinds.mass(kind[i]) / rho[i] * pres[i];
            let mut w = 0.0;
            grid.for_each_neighbor(i, self.pair_positions(), |j, _d, r2| {
                let r = libm::sqrt(r2);
                // r_ij · F_ij = s_ij cos(..) r.
                w += phys.kinds.interaction(kind[i], kind[j]) * phys.pair.profile(r) * r;
            });
            virial += 0.5 * w;
        }
        let v = region.measure(dim);
        MechanicalPressure {
            eos: eos / v,
            virial: virial / (dim.count() as f64 * v),
            count,
        }
    }
}
