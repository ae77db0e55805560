//! One SPH step as passes over ranges of particles.
//!
//! Each pass reads shared state and writes only the outputs of particles
//! `start..start + out.len()`, so an [`crate::exec::Executor`] may cut it into chunks and run
//! them anywhere with bitwise the same result. Sums over neighbours run in the grid's
//! deterministic order.
//!
//! * [`density`]: `ρ_i = Σ_j m_j W_ij` over every particle in range, `i` and boundary
//!   particles included [9]; then `P_i` from the equation of state [10].
//! * [`forces`]: the acceleration [8]: Monaghan's symmetric pressure term, Morris's viscous
//!   term, the pairwise force [11]-[12] divided by the particle's mass, and gravity. Immobile
//!   particles get zero. With `NO_SLIP`, a boundary partner's velocity in the viscous term is
//!   Morris's artificial one [13]; the flag is a const generic so the usual loop carries no
//!   branch for it.
//! * [`drift`] and [`kick`]: velocity Verlet [14]-[15].
//!
//! **How `a(t+Δt)` treats viscosity.** [`drift`] stores the predicted velocity
//! `v* = v(t) + Δt a(t)`; [`forces`] evaluates the viscous term of `a(t+Δt)` with `v*`
//! (pressure and pairwise terms need only positions). The update is then
//! `v(t+Δt) = v(t) + ½Δt [a(t) + a(t+Δt)]`, written as two half kicks.

use crate::domain::Domain;
use crate::eos::VanDerWaals;
use crate::grid::GridView;
use crate::kernel::Kernel;
use crate::kinds::KindTable;
use crate::pairwise::PairForce;
use crate::walls::Walls;
use glam::DVec3;

/// The constants a step needs: kernel, pairwise force, EOS, kinds, gravity, Morris's `β_max`.
#[derive(Clone, Copy, Debug)]
pub struct Physics {
    /// The kernel [5].
    pub kernel: Kernel,
    /// The pairwise force shape [11].
    pub pair: PairForce,
    /// The equation of state [10].
    pub eos: VanDerWaals,
    /// Kinds and interaction strengths.
    pub kinds: KindTable,
    /// Body force per unit mass.
    pub gravity: DVec3,
    /// Morris's cap on the artificial relative velocity factor.
    pub beta_max: f64,
}

/// Density [9] and pressure [10] of particles `start..start + rho.len()`.
pub fn density(
    phys: &Physics,
    grid: &GridView<'_>,
    pos: &[DVec3],
    kind: &[u8],
    start: usize,
    rho: &mut [f64],
    pres: &mut [f64],
) {
    for (k, (rho_i, p_i)) in rho.iter_mut().zip(pres.iter_mut()).enumerate() {
        let i = start + k;
        let mut sum = 0.0;
        grid.for_each_neighbor(i, pos, |j, _d, r2| {
            sum += phys.kinds.mass(kind[j]) * phys.kernel.w(libm::sqrt(r2));
        });
        *rho_i = sum;
        *p_i = phys.eos.pressure(sum);
    }
}

/// Per-particle state read by [`forces`].
#[derive(Clone, Copy, Debug)]
pub struct ForceInputs<'a> {
    /// Positions.
    pub pos: &'a [DVec3],
    /// Velocities for the viscous term (the predicted `v*`).
    pub vel: &'a [DVec3],
    /// Densities.
    pub rho: &'a [f64],
    /// Pressures.
    pub pres: &'a [f64],
    /// Kind indices.
    pub kind: &'a [u8],
    /// Signed distance to the nearest no-slip wall (read only with `NO_SLIP`).
    pub wall_d: &'a [f64],
}

/// Acceleration [8] of particles `start..start + acc.len()`.
pub fn forces<const NO_SLIP: bool>(
    phys: &Physics,
    grid: &GridView<'_>,
    inp: &ForceInputs<'_>,
    start: usize,
    acc: &mut [DVec3],
) {
    let kinds = &phys.kinds;
    for (k, acc_i) in acc.iter_mut().enumerate() {
        let i = start + k;
        let ki = inp.kind[i];
        if !kinds.mobile(ki) {
            *acc_i = DVec3::ZERO;
            continue;
        }
        let inv_rho_i = 1.0 / inp.rho[i];
        let p_i = inp.pres[i] * inv_rho_i * inv_rho_i;
        let eta_i = kinds.viscosity(ki);
        let v_i = inp.vel[i];
        let d_i = if NO_SLIP { inp.wall_d[i] } else { 0.0 };
        let mut a = DVec3::ZERO;
        let mut f = DVec3::ZERO;
        // i itself is among the partners: with r = 0, d = 0 and v_ii = 0, and dW/dr(0) is
        // exactly 0, so every term below vanishes without a test.
        grid.for_each_neighbor(i, inp.pos, |j, d, r2| {
            let kj = inp.kind[j];
            let r = libm::sqrt(r2);
            let inv_r = 1.0 / r.max(f64::MIN_POSITIVE);
            // (1/r) dW/dr: ∇_i W_ij = r_ij (1/r) dW/dr.
            let g = phys.kernel.dw_dr(r) * inv_r;
            let m_j = kinds.mass(kj);
            let inv_rho_j = 1.0 / inp.rho[j];
            let p_j = inp.pres[j] * inv_rho_j * inv_rho_j;
            // Monaghan: -Σ m_j (P_i/ρ_i² + P_j/ρ_j²) ∇_i W_ij.
            a -= (m_j * (p_i + p_j) * g) * d;
            // Morris: Σ m_j (η_i + η_j)/(ρ_i ρ_j) v_ij (1/r) dW/dr.
            let v_ij = if NO_SLIP && !kinds.mobile(kj) {
                let beta = if d_i > 0.0 {
                    (1.0 + (-inp.wall_d[j]).max(0.0) / d_i).min(phys.beta_max)
                } else {
                    phys.beta_max
                };
                beta * v_i
            } else {
                v_i - inp.vel[j]
            };
            a += (m_j * (eta_i + kinds.viscosity(kj)) * inv_rho_i * inv_rho_j * g) * v_ij;
            // Pairwise force [11]: s_ij cos(1.5 π r / 3h) e_ij.
            f += (kinds.interaction(ki, kj) * phys.pair.profile(r) * inv_r) * d;
        });
        *acc_i = a + f / kinds.mass(ki) + phys.gravity;
    }
}

/// Signed distance of particles `start..` to their nearest no-slip wall.
pub fn wall_distance(walls: &Walls, pos: &[DVec3], start: usize, out: &mut [f64]) {
    for (k, d) in out.iter_mut().enumerate() {
        *d = walls.no_slip_distance(pos[start + k]);
    }
}

/// The constants of the drift half of velocity Verlet.
#[derive(Clone, Copy, Debug)]
pub struct Drift<'a> {
    /// Time step.
    pub dt: f64,
    /// The time the new positions are at (walls are placed at this time).
    pub t_new: f64,
    /// The domain (periodic wrap).
    pub domain: &'a Domain,
    /// Reflecting walls.
    pub walls: &'a Walls,
    /// Kinds (mobility).
    pub kinds: &'a KindTable,
    /// Kind indices.
    pub kind: &'a [u8],
}

/// First half of velocity Verlet for particles `start..`: `r += Δt v + ½Δt² a` [14],
/// bounce-back, periodic wrap, `v* = v + Δt a`, and the first half kick `v += ½Δt a`.
pub fn drift(
    c: &Drift<'_>,
    start: usize,
    pos: &mut [DVec3],
    vel: &mut [DVec3],
    vel_pred: &mut [DVec3],
    acc: &mut [DVec3],
) {
    let dt = c.dt;
    let reflect = c.walls.has_reflectors();
    for k in 0..pos.len() {
        if !c.kinds.mobile(c.kind[start + k]) {
            vel_pred[k] = vel[k];
            continue;
        }
        let mut v = vel[k];
        let mut a = acc[k];
        let mut x = pos[k] + dt * v + (0.5 * dt * dt) * a;
        if reflect {
            c.walls.reflect(c.t_new, &mut x, &mut v, &mut a);
        }
        pos[k] = c.domain.wrap(x);
        vel_pred[k] = v + dt * a;
        vel[k] = v + (0.5 * dt) * a;
        acc[k] = a;
    }
}

/// Second half kick for particles `start..`: `v += ½Δt a(t+Δt)` [15].
/// `acc` and `kind` are whole arrays; `vel` is the chunk.
pub fn kick(
    dt: f64,
    kinds: &KindTable,
    kind: &[u8],
    acc: &[DVec3],
    start: usize,
    vel: &mut [DVec3],
) {
    for (k, v) in vel.iter_mut().enumerate() {
        let i = start + k;
        if kinds.mobile(kind[i]) {
            *v += (0.5 * dt) * acc[i];
        }
    }
}
