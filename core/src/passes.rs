//! One SPH step as passes.
//!
//! Per-particle passes read shared state and write only the outputs of particles
//! `start..start + out.len()`, so an [`crate::exec::Executor`] may cut them into chunks and run
//! them anywhere with bitwise the same result. The pair passes visit each pair once and add
//! to both particles, block by block ([`crate::grid::Blocks`]): the blocks of one color write
//! to disjoint particles and run as independent tasks, the colors one after the other, and
//! every sum runs in an order fixed by the grid alone.
//!
//! * [`density_init`], [`density_block`], [`pressure`]: `ρ_i = Σ_j m_j W_ij` over every
//!   particle in range, `i` and boundary particles included \[9\]; then `P_i` from the equation
//!   of state \[10\] and `1/ρ_i`.
//! * [`forces_block`], [`forces_finish`]: the acceleration \[8\]: Monaghan's symmetric pressure
//!   term, Morris's viscous term, the pairwise force \[11\]-\[12\] divided by the particle's
//!   mass, and gravity. Immobile particles get zero. With `NO_SLIP`, a boundary partner's
//!   velocity in the viscous term is Morris's artificial one \[13\]; the flag is a const generic
//!   so the usual loop carries no branch for it.
//! * [`drift`] and [`kick`]: velocity Verlet \[14\]-\[15\].
//!
//! The two pair passes share one traversal (`pair_block`): the block's particles in cell
//! order, each one's forward partners from the pair list or the cells' spans, handed to the
//! pass's `PairVisit` (its per-particle state, the terms of each group of hits, the
//! particle's own share at the end). The density pass writes the hit masks the force pass
//! reads back.
//!
//! **How `a(t+Δt)` treats viscosity.** [`drift`] stores the predicted velocity
//! `v* = v(t) + Δt a(t)`; [`forces_block`] evaluates the viscous term of `a(t+Δt)` with `v*`
//! (pressure and pairwise terms need only positions). The update is then
//! `v(t+Δt) = v(t) + ½Δt [a(t) + a(t+Δt)]`, written as two half kicks.

use crate::domain::Domain;
use crate::eos::VanDerWaals;
use crate::grid::{GridView, Hits, Span, MAX_RANGES};
use crate::kernel::Kernel;
use crate::kinds::KindTable;
use crate::pairlist::PairList;
use crate::pairwise::PairForce;
use crate::scatter::Shared;
use crate::simd::{self, DensityTerms, ForceTerms, Lanes, Marks, Partners, Plan, Side};
use crate::surfaces::Surfaces;
use crate::walls::Walls;
use core::sync::atomic::{AtomicU32, Ordering};
use glam::DVec3;

/// The constants a step needs: kernel, pairwise force, EOS, kinds, gravity, Morris's `β_max`.
#[derive(Clone, Copy, Debug)]
pub struct Physics {
    /// The kernel \[5\].
    pub kernel: Kernel,
    /// The pairwise force shape \[11\].
    pub pair: PairForce,
    /// The equation of state \[10\].
    pub eos: VanDerWaals,
    /// Kinds and interaction strengths.
    pub kinds: KindTable,
    /// Body force per unit mass.
    pub gravity: DVec3,
    /// Morris's cap on the artificial relative velocity factor.
    pub beta_max: f64,
    /// Scalar or vector pair arithmetic ([`crate::simd`]); the results are the same bits.
    pub lanes: Lanes,
    /// The least pressure of an immobile particle (`-∞`: none, the plain summation \[9\]-\[10\]).
    pub boundary_floor: f64,
}

/// The self term of the density \[9\], `ρ_i = m_i W(0)`, for particles `start..`: the start of
/// the sum [`density_block`] completes.
pub fn density_init(phys: &Physics, kind: &[u8], start: usize, rho: &mut [f64]) {
    let w0 = phys.kernel.w(0.0);
    for (k, rho_i) in rho.iter_mut().enumerate() {
        *rho_i = phys.kinds.mass(kind[start + k]) * w0;
    }
}

/// [`density_init`] with a pair list: the self term plus the fixed share `fixed` of the
/// density that immobile partners give an immobile particle (zero for mobile ones), which
/// the list leaves out (`crate::pairlist`).
pub fn density_init_listed(
    phys: &Physics,
    kind: &[u8],
    fixed: &[f64],
    start: usize,
    rho: &mut [f64],
) {
    let w0 = phys.kernel.w(0.0);
    for (k, rho_i) in rho.iter_mut().enumerate() {
        *rho_i = phys.kinds.mass(kind[start + k]) * w0 + fixed[start + k];
    }
}

/// The search of cell `c`'s forward partners: its spans in `spans` (their count) and, on the
/// AVX2 path, the plan over them; nothing with a pair list (`listed`), which holds them.
fn cell_search<'p>(
    lanes: Lanes,
    grid: &GridView<'_>,
    c: usize,
    listed: bool,
    n: usize,
    spans: &mut [Span; MAX_RANGES],
    plan: &'p mut Plan,
) -> (usize, Option<&'p Plan>) {
    if listed {
        return (0, None);
    }
    let m = grid.forward_spans(c, spans);
    (m, simd::plan(lanes, &spans[..m], n, plan))
}

/// How a pair pass uses the hit masks of [`simd::Marks`]: the density pass writes them, the
/// force pass reads them back over the same grid and positions.
#[derive(Clone, Copy)]
enum MarkUse<'m, 's, 'a> {
    /// Written into the bytes of [`MarksOut`].
    Write(&'m MarksOut<'s, 'a>),
    /// Read from these bytes, this many per particle.
    Read(&'m [u8], usize),
}

impl MarkUse<'_, '_, '_> {
    fn per(&self) -> usize {
        match self {
            MarkUse::Write(m) => m.per,
            MarkUse::Read(_, per) => *per,
        }
    }
}

/// What a pair pass does with the partners [`pair_block`] finds for each particle `i`, in
/// the order of the search: `begin` makes `i`'s own running state, `partners` takes each
/// group of hits (forward partners within `3h`, each pair once), `end` adds `i`'s share.
trait PairVisit {
    /// Particle `i`'s state over its partners.
    type Own;
    fn begin(&mut self, i: usize) -> Self::Own;
    fn partners(&mut self, own: &mut Self::Own, hits: &Hits);
    fn end(&mut self, i: usize, own: Self::Own);
}

/// The one traversal of both pair passes: the particles of block `(outer, middle)` in cell
/// order, each one's forward partners from the pair list when there is one, else from the
/// cells' forward spans (with the density pass's hit masks written or read, `marks`), handed
/// to `visit`.
#[allow(unsafe_code)]
#[inline(always)]
fn pair_block<V: PairVisit>(
    lanes: Lanes,
    grid: &GridView<'_>,
    pos: &[DVec3],
    block: (usize, usize),
    list: Option<&PairList<'_>>,
    marks: MarkUse<'_, '_, '_>,
    visit: &mut V,
) {
    let n = pos.len();
    let mut spans = [EMPTY_SPAN; MAX_RANGES];
    let mut hits = Hits::default();
    let mut plan = Plan::default();
    grid.for_each_run_in_block(block.0, block.1, |run| {
        let mut cursor = MarkCursor::new(grid, &run, marks.per());
        for c in run {
            let (c0, c1) = (grid.cell_start[c] as usize, grid.cell_start[c + 1] as usize);
            if c0 == c1 {
                continue;
            }
            let (m, plan) = cell_search(lanes, grid, c, list.is_some(), n, &mut spans, &mut plan);
            for i in c0..c1 {
                let mut own = visit.begin(i);
                let mut flush = |hits: &Hits| visit.partners(&mut own, hits);
                if let Some(list) = list {
                    list.gather(i, pos[i], pos, grid.spec.support2(), &mut hits, &mut flush);
                } else {
                    let bytes = cursor.take(simd::mark_bytes(plan, &spans[..m], i + 1, n));
                    let out = match (bytes, marks) {
                        // SAFETY: the run's bytes belong to this block alone (its particles'
                        // share, `MarkCursor`), and the cursor hands each byte out once.
                        (Some(r), MarkUse::Write(w)) => Marks::Write(unsafe { w.bytes.slice(r) }),
                        (Some(r), MarkUse::Read(b, _)) => Marks::Read(&b[r]),
                        (None, _) => Marks::None,
                    };
                    simd::gather_spans(
                        lanes,
                        grid,
                        pos[i],
                        &spans[..m],
                        plan,
                        out,
                        i + 1,
                        pos,
                        &mut hits,
                        &mut flush,
                    );
                }
                visit.end(i, own);
            }
        }
    });
}

/// The density pass's part of [`pair_block`] \[9\].
struct DensityVisit<'v, 'a> {
    phys: &'v Physics,
    kind: &'v [u8],
    rho: &'v Shared<'a, f64>,
    terms: DensityTerms,
}

impl PairVisit for DensityVisit<'_, '_> {
    /// `m_i` and the lanes of `Σ_j m_j W_ij`.
    type Own = (f64, [f64; 4]);

    #[inline(always)]
    fn begin(&mut self, i: usize) -> Self::Own {
        (self.phys.kinds.mass(self.kind[i]), [0.0; 4])
    }

    #[inline(always)]
    #[allow(unsafe_code)]
    fn partners(&mut self, (m_i, sums): &mut Self::Own, hits: &Hits) {
        // SAFETY: the scans over `pos` leave indices into `pos`, and `kind` is as long
        // (checked by `density_block`).
        unsafe {
            simd::density_terms(
                self.phys.lanes,
                self.phys,
                self.kind,
                hits,
                &mut self.terms,
                sums,
            )
        };
        for k in 0..hits.len {
            // SAFETY: j is in this block or a neighbour that no other block of this color
            // touches (`Blocks`).
            unsafe { *self.rho.get(hits.j[k] as usize) += *m_i * self.terms.w[k] };
        }
    }

    #[inline(always)]
    #[allow(unsafe_code)]
    fn end(&mut self, i: usize, (_, sums): Self::Own) {
        // SAFETY: i is in this block.
        unsafe { *self.rho.get(i) += simd::total(&sums) };
    }
}

/// The pairs of block `(outer, middle)` in the density sum \[9\]: `ρ_i += m_j W_ij` and
/// `ρ_j += m_i W_ij`, each pair once. Run only blocks of one [`crate::grid::Blocks`] color at
/// a time: they write to disjoint particles.
#[allow(clippy::too_many_arguments)]
pub fn density_block(
    phys: &Physics,
    grid: &GridView<'_>,
    pos: &[DVec3],
    kind: &[u8],
    block: (usize, usize),
    rho: &Shared<'_, f64>,
    marks: &MarksOut<'_, '_>,
    list: Option<&PairList<'_>>,
) {
    assert!(
        kind.len() >= pos.len(),
        "density_block: a kind per particle"
    );
    let mut visit = DensityVisit {
        phys,
        kind,
        rho,
        terms: DensityTerms::default(),
    };
    let marks = MarkUse::Write(marks);
    pair_block(phys.lanes, grid, pos, block, list, marks, &mut visit);
}

/// Where the density pass keeps its hit masks for the force pass ([`simd::Marks`]): `per`
/// bytes per particle, shared by the particles of each run of cells
/// ([`GridView::for_each_run_in_block`]) in visiting order. A particle whose masks no longer
/// fit in its run's share is searched again by the force pass. `per = 0` keeps none.
#[derive(Debug)]
pub struct MarksOut<'s, 'a> {
    /// The masks' bytes (at least `per` per particle).
    pub bytes: &'s Shared<'a, u8>,
    /// Bytes per particle.
    pub per: usize,
}

/// The bytes of the current run of cells that the next particle's masks take, in order: the
/// same in the density pass, which writes them, and the force pass, which reads them.
struct MarkCursor {
    next: usize,
    end: usize,
}

impl MarkCursor {
    /// The share of the run `cells`: `per` bytes for each of its particles.
    fn new(grid: &GridView<'_>, cells: &core::ops::Range<usize>, per: usize) -> Self {
        let (p0, p1) = (
            grid.cell_start[cells.start] as usize,
            grid.cell_start[cells.end] as usize,
        );
        MarkCursor {
            next: p0 * per,
            end: p1 * per,
        }
    }

    /// The bytes for a particle that needs `need` (none when it needs none or they no longer
    /// fit).
    #[inline(always)]
    fn take(&mut self, need: Option<usize>) -> Option<core::ops::Range<usize>> {
        let need = need?;
        if self.next + need > self.end {
            return None;
        }
        self.next += need;
        Some(self.next - need..self.next)
    }
}

/// The pressure \[10\] and `1/ρ` of particles `start..` from their densities; an immobile
/// particle's pressure is at least `phys.boundary_floor`.
pub fn pressure(
    phys: &Physics,
    rho: &[f64],
    kind: &[u8],
    start: usize,
    pres: &mut [f64],
    inv_rho: &mut [f64],
) {
    let floor = phys.boundary_floor;
    for (k, (p, inv)) in pres.iter_mut().zip(inv_rho.iter_mut()).enumerate() {
        let r = rho[start + k];
        let eos = phys.eos.pressure(r);
        *p = if floor > f64::NEG_INFINITY && !phys.kinds.mobile(kind[start + k]) {
            eos.max(floor)
        } else {
            eos
        };
        *inv = 1.0 / r;
    }
}

/// Per-particle state read by the force passes.
#[derive(Clone, Copy, Debug)]
pub struct ForceInputs<'a> {
    /// Positions.
    pub pos: &'a [DVec3],
    /// Velocities for the viscous term (the predicted `v*`).
    pub vel: &'a [DVec3],
    /// `1/ρ` of every particle.
    pub inv_rho: &'a [f64],
    /// Pressures.
    pub pres: &'a [f64],
    /// Kind indices.
    pub kind: &'a [u8],
    /// Signed distance to the nearest no-slip wall (read only with `NO_SLIP`).
    pub wall_d: &'a [f64],
    /// The density pass's hit masks ([`MarksOut`], written over these positions and this
    /// grid) and their bytes per particle (`0`: none).
    pub marks: &'a [u8],
    /// Bytes of `marks` per particle.
    pub marks_per: usize,
}

/// Morris's factor \[13\] for a mobile particle at wall distance `d_i` and a boundary partner
/// at signed distance `d_j` (negative inside the wall).
#[inline(always)]
fn morris_beta(d_i: f64, d_j: f64, beta_max: f64) -> f64 {
    if d_i > 0.0 {
        (1.0 + (-d_j).max(0.0) / d_i).min(beta_max)
    } else {
        beta_max
    }
}

/// The pairs of block `(outer, middle)` in the acceleration \[8\], each pair once and added to
/// both (`acc` starts at zero; [`forces_finish`] adds gravity and zeroes immobile particles):
///
/// * Monaghan's pressure term: `a_i -= m_j (P_i/ρ_i² + P_j/ρ_j²) ∇_i W_ij`, and the opposite
///   with `m_i` for `j`;
/// * Morris's viscous term: `a_i += m_j (η_i + η_j)/(ρ_i ρ_j) v_ij (1/r) dW/dr`, and for `j`
///   with `m_i` and `v_ji = -v_ij`. With `NO_SLIP`, a pair of a mobile and a boundary
///   particle uses Morris's artificial velocity `β v` \[13\] of the mobile one (a const
///   generic, so the usual loop carries no branch for it);
/// * the pairwise force \[11\]: `s_ij cos(1.5 π r / 3h) e_ij`, divided by each one's mass.
///
/// Pairs of two immobile particles are skipped. Run only blocks of one color at a time.
pub fn forces_block<const NO_SLIP: bool>(
    phys: &Physics,
    grid: &GridView<'_>,
    inp: &ForceInputs<'_>,
    block: (usize, usize),
    acc: &Shared<'_, DVec3>,
    list: Option<&PairList<'_>>,
) {
    let n = inp.pos.len();
    assert!(
        inp.vel.len() >= n && inp.inv_rho.len() >= n && inp.pres.len() >= n && inp.kind.len() >= n,
        "forces_block: velocity, 1/rho, pressure and kind per particle"
    );
    assert!(
        !NO_SLIP || inp.wall_d.len() >= n,
        "forces_block: a wall distance per particle"
    );
    assert!(
        inp.marks.len() >= n * inp.marks_per,
        "forces_block: marks_per bytes of marks per particle"
    );
    let mut visit = ForceVisit::<NO_SLIP> {
        phys,
        inp,
        partners: Partners {
            pres: inp.pres,
            inv_rho: inp.inv_rho,
            kind: inp.kind,
        },
        acc,
        mobile: Hits::default(),
        t: ForceTerms::default(),
    };
    let marks = MarkUse::Read(inp.marks, inp.marks_per);
    pair_block(phys.lanes, grid, inp.pos, block, list, marks, &mut visit);
}

/// The force pass's part of [`pair_block`] \[8\], \[11\]-\[13\].
struct ForceVisit<'v, 'a, const NO_SLIP: bool> {
    phys: &'v Physics,
    inp: &'v ForceInputs<'v>,
    partners: Partners<'v>,
    acc: &'v Shared<'a, DVec3>,
    /// The mobile ones of an immobile particle's hits.
    mobile: Hits,
    t: ForceTerms,
}

/// Particle `i`'s side of its pairs in the force pass, and the lanes of its acceleration.
struct ForceOwn {
    side: Side,
    mobile: bool,
    v: DVec3,
    /// Its wall distance (with `NO_SLIP`).
    d: f64,
    sums: [[f64; 4]; 3],
}

impl<const NO_SLIP: bool> PairVisit for ForceVisit<'_, '_, NO_SLIP> {
    type Own = ForceOwn;

    #[inline(always)]
    fn begin(&mut self, i: usize) -> ForceOwn {
        let (kinds, inp) = (&self.phys.kinds, self.inp);
        let ki = inp.kind[i];
        let inv_rho_i = inp.inv_rho[i];
        ForceOwn {
            side: Side {
                kind: ki,
                m: kinds.mass(ki),
                inv_m: kinds.inv_mass(ki),
                p_over_rho2: inp.pres[i] * inv_rho_i * inv_rho_i,
                inv_rho: inv_rho_i,
                eta: kinds.viscosity(ki),
            },
            mobile: kinds.mobile(ki),
            v: inp.vel[i],
            d: if NO_SLIP { inp.wall_d[i] } else { 0.0 },
            sums: [[0.0; 4]; 3],
        }
    }

    #[inline(always)]
    #[allow(unsafe_code)]
    fn partners(&mut self, own: &mut ForceOwn, hits: &Hits) {
        let ForceVisit {
            phys,
            inp,
            partners,
            acc,
            mobile,
            t,
        } = self;
        let (kinds, mob_i, v_i, d_i) = (&phys.kinds, own.mobile, own.v, own.d);
        // An immobile particle keeps only its mobile partners: pairs of two immobile
        // particles would add to immobile particles only, which `forces_finish` sets to zero
        // (in the walls of a fracture, most pairs).
        let hits = if mob_i {
            hits
        } else {
            mobile.keep_from(hits, |j| kinds.mobile(inp.kind[j]));
            &*mobile
        };
        // SAFETY: the scans over `pos` leave indices into `pos`, and the partner arrays are
        // as long (checked by `forces_block`).
        unsafe { simd::force_terms(phys.lanes, phys, &own.side, partners, hits, t) };
        if !NO_SLIP {
            // SAFETY: as above.
            unsafe {
                let (lanes, vel) = (phys.lanes, inp.vel);
                simd::pair_accelerations(lanes, hits, t, v_i, vel, &mut own.sums)
            };
            for k in 0..hits.len {
                let a_j = DVec3::new(t.a_j[0][k], t.a_j[1][k], t.a_j[2][k]);
                // SAFETY: j is in this block or a neighbour that no other block of this color
                // touches (`Blocks`).
                unsafe { *acc.get(hits.j[k] as usize) += a_j };
            }
            return;
        }
        for k in 0..hits.len {
            let (j, d) = (hits.j[k] as usize, hits.d(k));
            let mob_j = kinds.mobile(inp.kind[j]);
            if !(mob_i || mob_j) {
                continue;
            }
            let mut a = DVec3::ZERO;
            if !(mob_i && mob_j) {
                if mob_i {
                    let beta = morris_beta(d_i, inp.wall_d[j], phys.beta_max);
                    a = (t.ci_v[k] * beta) * v_i + t.ci_d[k] * d;
                } else {
                    let beta = morris_beta(inp.wall_d[j], d_i, phys.beta_max);
                    let a_j = (t.cj_v[k] * beta) * inp.vel[j] + t.cj_d[k] * d;
                    // SAFETY: j is in this block or a neighbour that no other block of this
                    // color touches (`Blocks`).
                    unsafe { *acc.get(j) += a_j };
                }
            } else {
                let v_ij = v_i - inp.vel[j];
                a = t.ci_v[k] * v_ij + t.ci_d[k] * d;
                let a_j = t.cj_d[k] * d - t.cj_v[k] * v_ij;
                // SAFETY: as above: j is written by no other block of this color.
                unsafe { *acc.get(j) += a_j };
            }
            for (axis, sum) in own.sums.iter_mut().enumerate() {
                sum[k % 4] += a[axis];
            }
        }
    }

    #[inline(always)]
    #[allow(unsafe_code)]
    fn end(&mut self, i: usize, own: ForceOwn) {
        let a = DVec3::new(
            simd::total(&own.sums[0]),
            simd::total(&own.sums[1]),
            simd::total(&own.sums[2]),
        );
        // SAFETY: i is in this block.
        unsafe { *self.acc.get(i) += a };
    }
}

/// The end of the acceleration \[8\] for particles `start..`: gravity added to mobile
/// particles, immobile ones set to zero.
pub fn forces_finish(phys: &Physics, kind: &[u8], start: usize, acc: &mut [DVec3]) {
    for (k, a) in acc.iter_mut().enumerate() {
        *a = if phys.kinds.mobile(kind[start + k]) {
            *a + phys.gravity
        } else {
            DVec3::ZERO
        };
    }
}

const EMPTY_SPAN: Span = Span {
    start: 0,
    end: 0,
    shift: DVec3::ZERO,
};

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
    /// A fracture's reflecting surfaces, if set.
    pub surfaces: Option<Surfaces<'a>>,
    /// Bounces at the surfaces (summed over the chunks: an integer, the same for every
    /// executor).
    pub bounces: &'a AtomicU32,
    /// Kinds (mobility).
    pub kinds: &'a KindTable,
    /// Kind indices.
    pub kind: &'a [u8],
}

/// First half of velocity Verlet for particles `start..`: `r += Δt v + ½Δt² a` \[14\],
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
    let mut bounces = 0u32;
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
        if let Some(s) = &c.surfaces {
            bounces += u32::from(s.reflect(&mut x, &mut v, &mut a));
        }
        pos[k] = c.domain.wrap(x);
        vel_pred[k] = v + dt * a;
        vel[k] = v + (0.5 * dt) * a;
        acc[k] = a;
    }
    if bounces > 0 {
        add_count(c.bounces, bounces);
    }
}

/// Adds `n` to a count shared by the chunks of a pass (an integer sum: the same for every
/// executor and order). Targets without atomic read-modify-write (single-core
/// microcontrollers, where every executor is serial) load and store.
fn add_count(count: &AtomicU32, n: u32) {
    #[cfg(target_has_atomic = "32")]
    count.fetch_add(n, Ordering::Relaxed);
    #[cfg(not(target_has_atomic = "32"))]
    count.store(count.load(Ordering::Relaxed) + n, Ordering::Relaxed);
}

/// Second half kick for particles `start..`: `v += ½Δt a(t+Δt)` \[15\].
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
