//! The paper's fracture invasion experiment (MODEL.md, experiment 3; Tartakovsky & Meakin
//! 2005, "Flow in Fracture Apertures" and Figs. 8-11), as a [`Protocol`] of the one run
//! driver ([`crate::run::drive`]): the schema is [`InvasionConfig`] (`[invasion]` of a
//! scenario file), the phases are *relax* and *invade*, the operators are the constant-head
//! pool, the outflow sink and leak removal (the reflecting surfaces act inside the step), and
//! the observers write
//! `invasion.csv`, `diagnostics.csv`, the pictures and the VTU snapshots. Checkpoints hold the
//! phase, the particles, the random generator and every counter, so a run stopped at any
//! step and resumed ends bitwise equal to one never stopped.
//!
//! **Procedure** (the paper's, in order):
//!
//! 1. *Fill and relax.* A periodic box is filled with particles at uniformly random, seeded
//!    positions at the liquid number density (38 per unit volume for the fracture set,
//!    MODEL.md "The paper's parameter sets") and relaxed without gravity: velocity Verlet
//!    \[14\]-\[15\] with the forces \[8\], \[11\]-\[12\], and after every step all velocities are
//!    multiplied by a damping factor, until the liquid is uniform. With `relax_block` (the
//!    built-ins: 4) the periodic box is a block of about that edge (`fill_block`: each side of
//!    the fracture's box cut into equal parts) relaxed for `relax_steps` (the built-ins: 1000
//!    at damping 0.98) and then copied over the box `[0, lx) x [0, ly) x [0, thickness)`;
//!    without it the whole box is filled and relaxed. The block costs a few thousand particles
//!    per step, so it can be relaxed to a liquid: the SPH density's spread (rms over mean,
//!    `InvasionReport::fill_spread`) is 0.2% after 1000 steps of the block, against 4.2% for
//!    the whole box filled at random and relaxed 60 steps (the small scale's old setting;
//!    200 steps at the paper's scale moved the particles little more, the damping of 0.9 per
//!    step stopping them within a few steps). The walls are then frozen from a relaxed liquid
//!    at its density, as the paper's procedure says, not from a barely moved random packing.
//! 2. *Impose the fracture.* Particles on the solid side within `wall_layer` (one kernel range
//!    `3h = 1`) of a wall are frozen as boundary particles (immobile, in the density sum \[9\]
//!    and in \[8\] and \[12\]). The distance is the true distance to the wall surface, sampled
//!    laterally ([`Fracture::solid_distance`]), not the vertical one, so steep walls keep a
//!    full layer. All other particles are removed except those in the open aperture with
//!    `x < pool_length`: the fluid pool at the inlet. (The paper keeps "particles with x
//!    coordinate less than unity"; particles deep inside the solid at `x < 1` would have
//!    nothing to hold them, so only the pool inside the aperture is kept.)
//! 3. *Invade.* Gravity `g` along `+x` drives the flow; the `x` axis is not periodic, `y` is.
//!    A bounce-back plane at `x = 0` keeps particles from leaving against the flow.
//!    **Walls that hold** (`docs/MODEL.md`, "Bounce-back at the fracture surfaces"): the
//!    fracture's two surfaces are the core's reflecting height fields
//!    ([`Simulation::set_surfaces`]; `bounce`, `bounce_depth`), applied inside every step to
//!    every fluid particle that gets through the boundary particles, and the boundary
//!    particles' pressures are floored at 0 (`wall_pressure`), so a wall of half a support
//!    never pulls fluid in. Without them (`bounce = "none"`, `wall_pressure = "summation"`)
//!    the wetting fluid, drawn in by `s_wb = 2 s_ww`, seeps into the random layer and through
//!    it; `docs/PAPER.md` measures both.
//!    **Constant head:** after every `operate_every` steps the number of fluid particles in
//!    the pool (`x < pool_length`, open aperture) is restored to its initial value: missing
//!    particles are added at seeded random positions in the pool's open space (the best of a
//!    few random candidates, the one farthest from its nearest fluid neighbour, so no two
//!    particles land on top of each other), moving with the pool's mean velocity; surplus
//!    particles, chosen at random, are removed. **Outflow:** the last `outflow_length` of the
//!    fracture (`x >= lx - outflow_length`) is a sink: fluid particles that reach it are
//!    removed and counted. The walls continue through the sink, so the fluid leaves as it
//!    would into a longer fracture, with no wall or plate at the outlet. **Leaks:** a fluid
//!    particle beyond the back of the wall layer (by the same normal distance the layer is
//!    built with) is removed and counted as leaked; with the reflecting surfaces none is.
//!
//! **Measures** (written to `invasion.csv`, one row every `record_every` steps):
//!
//! * *saturation*: fluid particles in the fracture between the pool and the sink divided by
//!   the liquid density times the open volume there (`n / (ρ₀ V)`);
//! * *front*: the fracture is cut into bins of `bin` along `x` and, across `y`, into columns
//!   of width 1 (or one column if narrower). A bin's fill is its particle count over the
//!   count of a full bin (the pool's measured density times the bin's open volume). A
//!   column's front is `pool_length + Σ min(fill, 1) · bin` over the bins from the inlet up to
//!   the first nearly empty one (fill < 0.1): a filled length that ignores stray vapour
//!   particles ahead. *Leading* is the largest column front, *mean* their mean;
//! * *front curvature* across the aperture: the same filled length computed separately for
//!   particles at mid-aperture (`0.3 < ζ < 0.7`, `ζ = (z - lower)/(upper - lower)`) and next
//!   to the walls (`ζ < 0.2` or `ζ > 0.8`), each normalised by its own density in the pool
//!   (non-wetting fluid is depleted next to the walls, wetting fluid enriched). `curvature =
//!   front_mid - front_wall`: positive for a front convex in the flow direction (middle
//!   ahead, non-wetting), negative for a concave one (fluid creeping ahead along the walls,
//!   wetting); *curvature_sections* is the same difference taken in each column across `y`
//!   (its own mid-aperture and near-wall filled lengths against its open volume) and averaged
//!   over the columns whose front is more than a bin past the pool: a front that is concave
//!   in every X-Z section but lies at different depths in different columns reads the same
//!   sign either way, except where a band's fill is capped or breaks off;
//! * *in_walls*, *leaked*, *bounced*, *in_layer*: invading fluid particles inside the solid
//!   now (beyond the reflecting surfaces, or the fracture's without them), removed beyond a
//!   wall layer so far, bounces at the reflecting surfaces so far, and fluid among the
//!   boundary particles now (beyond the fracture surfaces; 0 with `bounce_depth = 0`).
//!
//! **Two fluids.** With a [`Resident`] fluid, the open aperture beyond the pool starts full of
//! a second fluid kind (with its own strengths and `s` against the invader) and the
//! invader displaces it; saturation and fronts refer to the invader.
//!
//! **Faults.** Besides the driver's checks after every step (non-finite values, a particle
//! escaped from the box, a density past the EOS limit), the invasion checks its own books
//! after every step: the mobile particles must equal those at the start of the invasion plus
//! the inflow, minus the outflow and the leaks (a mass balance that no correct step can
//! break), and no step may remove more particles than a slab one kernel range thick across
//! the whole box holds (by Morris's limits no particle moves that far in a stable step). A
//! time step beyond Morris's limits at the fill density is refused before anything runs
//! ([`InvasionConfig::stable_dt`]).
//!
//! **On ranks** (a decomposed run: [`crate::run::run_on`], `meniscus run` under `mpirun`;
//! [`crate::decomp`]). Both phases are cut into bricks in the `x`-`y` plane, and the run
//! ends in the same bits for every rank count (1, 2 and 4 tested, and resumed across rank
//! counts): every rank holds the same random generator and books, so `save()` is the same
//! on all, and every decision that spans particles is the whole set's, taken through the
//! [`Engine`]:
//!
//! * *leaving the relaxation*: the relaxed fill is gathered in id order on every rank
//!   ([`Engine::gather_particles`]); its density statistics and the copies over the box are
//!   taken from that list, and every rank builds the same invasion state, which the driver
//!   splits among the bricks;
//! * *sink, leaks*: each particle's own decision, taken by the rank that owns it; the counts
//!   are summed. The reflecting surfaces act inside each rank's step, particle by particle,
//!   and their bounces are summed after every step;
//! * *constant head*: the pool's count is summed; when it is off its target the pool is
//!   gathered from every rank in id order, and the surplus to remove or the new positions
//!   are drawn from the protocol's generator identically on every rank. Each rank removes
//!   the chosen ids it holds; new particles get global ids from the whole set's next id
//!   (the largest `next_id` over the ranks, [`Engine::max_u64`]), and only the rank whose
//!   brick holds a new particle adds it ([`Engine::owns`]);
//! * *books and records*: the mass balance, the removal bound and every column of
//!   `invasion.csv` come from counts summed over the ranks (the fronts from
//!   [`Fronts::counts`], integers, so the sums are exact and the file is byte for byte that
//!   of one process);
//! * *files*: `aperture.png`, `invasion.csv`, the pictures (drawn from the whole set in id
//!   order), `invasion.pvd` and `figure.png` are written by rank 0; a snapshot is one
//!   `snapshot_STEP_rK.vtu` piece per rank and rank 0's `snapshot_STEP.pvtu`, which the
//!   `.pvd` lists (a one-process run writes `snapshot_STEP.vtu` as before).
//!
//! The operators take the same path in one process (the pool in id order, the draws from
//! it), so one process and any rank count agree; only
//! `diagnostics.csv`'s energies and momenta, summed in rank order, may differ in the last
//! bits.

mod config;
mod fronts;

pub use config::{
    BounceRule, InvasionConfig, InvasionError, Resident, WallPressure, Wettability, H,
};
pub use fronts::{Fronts, Record, FLUID, RESIDENT, WALL};

use super::aperture::Fracture;
use super::figures::{self, Projection};
use crate::error::{CheckpointError, Fault, HostError};
use crate::output::Outputs;
use crate::rng::SplitMix64;
use crate::run::checkpoint::{In, Out};
use crate::run::engine::Engine;
use crate::run::state::State;
use crate::run::{Next, Protocol, RunOptions, RunReport};
use crate::scenario::check::{OutputPlan, WallDef};
use crate::scenario::InvasionScenario;
use meniscus_core::domain::{Dim, Domain};
use meniscus_core::halo::Moved;
use meniscus_core::kinds::{Kind, KindTable};
use meniscus_core::params;
use meniscus_core::placement::uniform;
use meniscus_core::storage::Buffers;
use meniscus_core::walls::Plane;
use meniscus_core::{Config, DVec3, Particle, Simulation};
use rand_core::RngCore;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

/// What a run reports.
#[derive(Clone, Debug, PartialEq)]
pub struct InvasionReport {
    /// The records of this invocation (a resumed run: those after its checkpoint).
    pub records: Vec<Record>,
    /// Particles of the random fill.
    pub filled: usize,
    /// Boundary particles.
    pub boundary: usize,
    /// Pool particles (the constant head).
    pub pool: usize,
    /// Most particles at once during the invasion.
    pub max_particles: usize,
    /// Wall time of the relaxation in this invocation, seconds.
    pub relax_seconds: f64,
    /// The relaxed fill's (or block's) density spread, rms over mean, when this invocation
    /// relaxed it (0 for a run resumed in the invasion): how uniform the liquid is that the
    /// walls are frozen from (a random fill relaxed a few steps: 3-4%).
    pub fill_spread: f64,
    /// Wall time of the invasion in this invocation, seconds.
    pub invade_seconds: f64,
}

impl InvasionReport {
    /// The last record.
    pub fn last(&self) -> Option<&Record> {
        self.records.last()
    }
}

const RELAX: usize = 0;
const INVADE: usize = 1;
const PHASES: &[&str] = &["relax", "invade"];
const CSV: &str = "invasion.csv";
const PVD: &str = "invasion.pvd";

/// The operators' counters: everything after a step depends on, saved in checkpoints.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Books {
    /// Pool particles to keep (the constant head).
    target: u64,
    /// Mobile particles at the start of the invasion.
    mobile0: u64,
    /// Boundary particles.
    boundary: u64,
    /// Particles of the fill.
    filled: u64,
    /// Added to the pool, net of removals.
    inflow: i64,
    /// Invading fluid removed in the sink.
    outflow: u64,
    /// Resident fluid removed in the sink.
    outflow_resident: u64,
    /// Removed beyond a wall layer.
    leaked: u64,
    /// Bounces at the reflecting surfaces.
    bounced: u64,
    /// Most particles at once.
    max_particles: u64,
}

/// The fracture invasion experiment as a driver protocol.
#[derive(Debug)]
pub struct Invasion {
    s: InvasionScenario,
    f: Fracture,
    /// The reflecting surfaces' heights, lower and upper: the fracture's surfaces moved
    /// `bounce_depth` into the solid along their normals.
    reflect: (Vec<f64>, Vec<f64>),
    fronts: Fronts,
    open_volume: f64,
    sink: f64,
    walls: Vec<WallDef>,
    rng: SplitMix64,
    books: Books,
    /// VTU snapshots so far, `(time, file)`, for `invasion.pvd`.
    collection: Vec<(f64, String)>,
    records: Vec<Record>,
    csv: Option<std::io::BufWriter<std::fs::File>>,
    dir: std::path::PathBuf,
    started: Instant,
    relax_seconds: f64,
    fill_spread: f64,
    invade_started: Option<Instant>,
}

/// The core settings of the invasion phase: the slab `lx x ly x thickness`, periodic along
/// `y` only, the fracture set's EOS, gravity `g` along `+x`.
fn run_config(c: &InvasionConfig) -> Config {
    Config {
        dim: Dim::Three,
        domain: Domain {
            lo: DVec3::ZERO,
            hi: DVec3::new(c.fracture.lx, c.fracture.ly, c.fracture.thickness),
            periodic: [false, true, false],
        },
        h: H,
        eos: params::FRACTURE.eos(Default::default()),
        gravity: DVec3::new(c.g, 0.0, 0.0),
        dt: c.dt,
    }
}

fn op_fault(step: u64, what: impl std::fmt::Display) -> Fault {
    Fault::Operator {
        step,
        message: what.to_string(),
    }
}

fn out_err(path: &Path) -> impl FnOnce(std::io::Error) -> HostError + '_ {
    move |source| HostError::Output {
        path: path.to_path_buf(),
        source,
    }
}

impl Invasion {
    /// The protocol of a checked invasion scenario (the fracture is built here).
    pub fn new(s: InvasionScenario) -> Result<Self, HostError> {
        let f = s.validate()?;
        let c = &s.invasion;
        let sink = c.fracture.lx - c.outflow_length;
        let fronts = Fronts::new(&f, c.pool_length, sink, c.bin);
        let open_volume = f.volume_between(c.pool_length, sink);
        let reflect = (
            f.lower.moved_along_normal(-c.bounce_depth),
            f.upper.moved_along_normal(c.bounce_depth),
        );
        Ok(Invasion {
            reflect,
            rng: SplitMix64::new(c.seed),
            walls: vec![WallDef::Plane {
                plane: Plane::new(DVec3::ZERO, DVec3::X),
                until: None,
            }],
            f,
            fronts,
            open_volume,
            sink,
            s,
            books: Books::default(),
            collection: Vec::new(),
            records: Vec::new(),
            csv: None,
            dir: std::path::PathBuf::new(),
            started: Instant::now(),
            relax_seconds: 0.0,
            fill_spread: 0.0,
            invade_started: None,
        })
    }

    fn c(&self) -> &InvasionConfig {
        &self.s.invasion
    }

    /// The title of the run's figure: name, fluid strengths and gravity.
    pub fn title(&self) -> String {
        let c = self.c();
        format!(
            "{}: s_ff = {}, s_fb = {}, g = {}",
            self.s.name, c.fluid.fluid, c.fluid.boundary, c.g
        )
    }

    /// What the run did, for this invocation.
    pub fn report(&self) -> InvasionReport {
        InvasionReport {
            records: self.records.clone(),
            filled: self.books.filled as usize,
            boundary: self.books.boundary as usize,
            pool: self.books.target as usize,
            max_particles: self.books.max_particles as usize,
            relax_seconds: self.relax_seconds,
            fill_spread: self.fill_spread,
            invade_seconds: self
                .invade_started
                .map_or(0.0, |t| t.elapsed().as_secs_f64()),
        }
    }

    /// The row of `invasion.csv` now: counts of the whole set (summed over the ranks, exact).
    fn record(
        &self,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
    ) -> Result<Record, HostError> {
        let (c, f, b) = (self.c(), &self.f, &self.books);
        let (pos, kind) = (sim.positions(), sim.kind_indices());
        let surfaces = sim.surfaces();
        let (mut in_walls, mut in_layer, mut in_fracture, mut fluid) = (0u64, 0u64, 0u64, 0u64);
        for (p, &k) in pos.iter().zip(kind) {
            if k != FLUID.0 {
                continue;
            }
            fluid += 1;
            let among = p.z < f.bottom(p.x, p.y) || p.z > f.top(p.x, p.y);
            in_layer += u64::from(among);
            // Beyond the solid's face: the reflecting surfaces where the step has them.
            in_walls += u64::from(match &surfaces {
                Some(s) => s.outside(*p),
                None => among,
            });
            in_fracture += u64::from(p.x >= c.pool_length && p.x < self.sink);
        }
        let mut counts = self.fronts.counts(f, pos, kind);
        counts.extend([in_walls, in_layer, in_fracture, fluid]);
        eng.sum_u64(&mut counts)?;
        let m = self.fronts.count_len();
        let (in_walls, in_layer, in_fracture, fluid) =
            (counts[m], counts[m + 1], counts[m + 2], counts[m + 3]);
        let [front_leading, front_mean, front_mid, front_wall] =
            self.fronts.from_counts(&counts[..m], c.density);
        Ok(Record {
            step: sim.steps(),
            time: sim.time(),
            saturation: in_fracture as f64 / (c.density * self.open_volume),
            front_leading,
            front_mean,
            front_mid,
            front_wall,
            curvature: front_mid - front_wall,
            curvature_sections: self.fronts.sections(&counts[..m], c.density),
            fluid: fluid as usize,
            inflow: b.inflow,
            outflow: b.outflow,
            outflow_resident: b.outflow_resident,
            leaked: b.leaked,
            in_walls: in_walls as usize,
            in_layer: in_layer as usize,
            bounced: b.bounced,
        })
    }

    fn write_record(&mut self, r: Record) -> Result<(), HostError> {
        let path = self.dir.join(CSV);
        if let Some(w) = self.csv.as_mut() {
            writeln!(w, "{}", r.csv())
                .and_then(|_| w.flush())
                .map_err(out_err(&path))?;
        }
        self.records.push(r);
        Ok(())
    }

    /// The pictures and the VTU snapshot of this step, and the collection rewritten (a
    /// collective call: every rank writes its piece, rank 0 the rest).
    fn picture(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
    ) -> Result<(), HostError> {
        let entry = draw(&self.f, sim, eng, &self.dir, self.c())?;
        self.collection.retain(|(_, n)| *n != entry.1);
        self.collection.push(entry);
        if !eng.is_root() {
            return Ok(());
        }
        let path = self.dir.join(PVD);
        crate::output::pvd::write_file(&path, &self.collection).map_err(out_err(&path))
    }

    /// The relaxed block copied over the whole box (the fill itself without
    /// `relax_block`), in the box's cell order.
    fn tiled(&self, block: &[DVec3]) -> Result<Vec<DVec3>, HostError> {
        let c = self.c();
        let (edges, n) = c.fill_block();
        if n == [1, 1, 1] {
            return Ok(block.to_vec());
        }
        let s = &c.fracture;
        let spec =
            Config::periodic_box(Dim::Three, DVec3::ZERO, DVec3::new(s.lx, s.ly, s.thickness))
                .validate()
                .map_err(|e| HostError::Core(format!("the fill's box: {e}")))?;
        let mut all = Vec::with_capacity(block.len() * n[0] * n[1] * n[2]);
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    let o = DVec3::new(
                        i as f64 * edges[0],
                        j as f64 * edges[1],
                        k as f64 * edges[2],
                    );
                    all.extend(block.iter().map(|&p| p + o));
                }
            }
        }
        all.sort_by_key(|&p| spec.cell_of(p));
        Ok(all)
    }

    /// The state of the fracture imposed on the relaxed fill `filled` (the whole set, so
    /// every rank makes the same state; `root` prints what it made).
    fn impose(&mut self, filled: &[DVec3], root: bool) -> Result<State, HostError> {
        let c = self.s.invasion.clone();
        let f = &self.f;
        let (dx, _) = f.spacing();
        let sample = (0.5 * dx).min(0.125);
        let (lx, ly, lz) = (c.fracture.lx, c.fracture.ly, c.fracture.thickness);
        let (mut walls, mut pool, mut resident) = (Vec::new(), Vec::new(), Vec::new());
        for &p in filled {
            if f.is_open(p.x, p.y, p.z) {
                if p.x < c.pool_length {
                    pool.push(p);
                } else if c.resident.is_some() && p.x < self.sink {
                    resident.push(p);
                }
            } else if f.solid_distance(p.x, p.y, p.z, c.wall_layer, sample) <= c.wall_layer {
                walls.push(p);
            }
        }
        let config = run_config(&c);
        let core = |e: &dyn std::fmt::Display| HostError::Core(format!("invasion kinds: {e}"));
        let mut kinds = KindTable::new();
        kinds
            .add(Kind::fluid(1.0, c.viscosity))
            .map_err(|e| core(&e))?;
        kinds
            .add(Kind::boundary(1.0, c.viscosity))
            .map_err(|e| core(&e))?;
        kinds
            .set_interaction(FLUID, FLUID, c.fluid.fluid)
            .map_err(|e| core(&e))?;
        kinds
            .set_interaction(FLUID, WALL, c.fluid.boundary)
            .map_err(|e| core(&e))?;
        if let Some(r) = c.resident {
            kinds
                .add(Kind::fluid(1.0, c.viscosity))
                .map_err(|e| core(&e))?;
            kinds
                .set_interaction(RESIDENT, RESIDENT, r.wettability.fluid)
                .map_err(|e| core(&e))?;
            kinds
                .set_interaction(RESIDENT, WALL, r.wettability.boundary)
                .map_err(|e| core(&e))?;
            kinds
                .set_interaction(RESIDENT, FLUID, r.cross)
                .map_err(|e| core(&e))?;
        }
        let n = walls.len() + pool.len() + resident.len();
        let mut kind = vec![WALL.0; walls.len()];
        kind.extend(std::iter::repeat_n(FLUID.0, pool.len()));
        kind.extend(std::iter::repeat_n(RESIDENT.0, resident.len()));
        self.books = Books {
            target: pool.len() as u64,
            mobile0: (pool.len() + resident.len()) as u64,
            boundary: walls.len() as u64,
            filled: filled.len() as u64,
            max_particles: n as u64,
            ..Books::default()
        };
        if root {
            crate::note!(
                "fill of {} particles relaxed in {:.1} s; {} boundary, pool {}, resident {}; \
                 open volume {:.1}",
                filled.len(),
                self.relax_seconds,
                walls.len(),
                pool.len(),
                resident.len(),
                self.open_volume
            );
        }
        let mut pos = walls;
        pos.extend(pool);
        pos.extend(resident);
        // Partners within the kernel range (the box padded by one range along its closed axes,
        // so the count's periodic binning finds no pair across them): what `meniscus bench
        // --neighbors` compares with.
        let padded = Domain {
            lo: DVec3::ZERO,
            hi: DVec3::new(lx + 1.0, ly, lz + 1.0),
            periodic: [true, true, true],
        };
        if root {
            crate::note!(
                "{} particles at the start of the invasion, {:.1} neighbours each on average",
                pos.len(),
                crate::bench::count_neighbors(&pos, &padded, Dim::Three)
            );
        }
        Ok(State {
            config,
            kinds,
            walls: self.walls.clone(),
            beta_max: 1.5,
            vel: vec![DVec3::ZERO; n],
            acc: None,
            kind,
            id: (0..n as u32).collect(),
            next_id: n as u32,
            pos,
            time: 0.0,
            steps: 0,
            skin: 0.0,
            list_origin: None,
            lists_overflowed: false,
        })
    }

    /// The sink and the leaks, then the constant head: the operators
    /// after an invasion step (collective: every rank calls it; the decisions are the whole
    /// set's, the same for every rank count). Returns the particles removed over all ranks,
    /// and a failure of this rank alone (an addition refused), reported after the
    /// collective calls so that no rank waits for another.
    fn operate(
        &mut self,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
    ) -> Result<(u64, Option<Fault>), Fault> {
        let step = sim.steps();
        let comm = |e: HostError| op_fault(step, format!("the ranks' exchange failed: {e}"));
        let c = &self.s.invasion;
        let f = &self.f;
        let sink = self.sink;
        let (ly, lz) = (c.fracture.ly, c.fracture.thickness);
        let gravity = sim.config().gravity;
        let mut mine: Option<Fault> = None;
        // Outflow sink and leaks: decisions of each particle alone, taken by its owner.
        let (mut out_f, mut out_r, mut leak) = (0u64, 0u64, 0u64);
        let sample = (0.5 * f.spacing().0).min(0.125);
        sim.retain(|_, p| {
            if p.kind == WALL {
                return true;
            }
            if p.pos.x >= sink {
                if p.kind == FLUID {
                    out_f += 1;
                } else {
                    out_r += 1;
                }
                return false;
            }
            // Beyond the back of the wall layer, by the normal distance the layer is built
            // with: removed and counted (with the reflecting surfaces, never).
            let reach = c.wall_layer;
            if !f.is_open(p.pos.x, p.pos.y, p.pos.z)
                && f.solid_distance(p.pos.x, p.pos.y, p.pos.z, reach, sample) > reach
            {
                leak += 1;
                return false;
            }
            true
        });
        let in_pool = |p: DVec3, k: u8| k == FLUID.0 && p.x < c.pool_length;
        let local_pool = sim
            .positions()
            .iter()
            .zip(sim.kind_indices())
            .filter(|(p, &k)| in_pool(**p, k))
            .count() as u64;
        let mut counts = [out_f, out_r, leak, local_pool];
        eng.sum_u64(&mut counts).map_err(comm)?;
        let [out_f, out_r, leak, count] = counts;
        let b = &mut self.books;
        b.outflow += out_f;
        b.outflow_resident += out_r;
        b.leaked += leak;
        let mut removed = out_f + out_r + leak;
        // Constant head, from the whole pool in id order: the same draws on every rank.
        let target = b.target;
        if count == target {
            return Ok((removed, mine));
        }
        let pool = {
            let (pos, kind) = (sim.positions(), sim.kind_indices());
            eng.gather_particles(sim, |i| in_pool(pos[i], kind[i]))
                .map_err(comm)?
        };
        let rng = &mut self.rng;
        if count > target {
            let surplus = (count - target) as usize;
            let mut idx = pool.id.clone();
            for k in 0..surplus {
                let r = k + (rng.next_u64() % (idx.len() - k) as u64) as usize;
                idx.swap(k, r);
            }
            let mut drop = idx[..surplus].to_vec();
            drop.sort_unstable();
            let ids = sim.ids().to_vec();
            sim.retain(|i, _| drop.binary_search(&ids[i]).is_err());
            b.inflow -= surplus as i64;
            removed += surplus as u64;
        } else {
            let mut pts = pool.pos.clone();
            let vel = pool.vel.iter().fold(DVec3::ZERO, |a, &v| a + v) / count.max(1) as f64;
            let mut new = Vec::new();
            for _ in 0..target - count {
                let mut best = (f64::NEG_INFINITY, DVec3::ZERO);
                let (mut tries, mut draws) = (0, 0);
                // Eight candidates in the open pool (and a bound on the draws, should the
                // pool's open space be tiny).
                while tries < 8 && draws < 100_000 {
                    draws += 1;
                    let p = DVec3::new(
                        uniform(rng) * c.pool_length,
                        uniform(rng) * ly,
                        uniform(rng) * lz,
                    );
                    if !f.is_open(p.x, p.y, p.z) {
                        continue;
                    }
                    tries += 1;
                    let d2 = pts
                        .iter()
                        .map(|q| {
                            let mut d = *q - p;
                            d.y -= ly * (d.y / ly).round();
                            d.length_squared()
                        })
                        .fold(f64::INFINITY, f64::min);
                    if d2 > best.0 {
                        best = (d2, p);
                    }
                }
                if tries == 0 {
                    break;
                }
                pts.push(best.1);
                new.push(best.1);
            }
            b.inflow += new.len() as i64;
            // Global ids from the whole set's next one; each new particle is added by the
            // rank whose brick holds it.
            let next = eng.max_u64(u64::from(sim.next_id())).map_err(comm)?;
            for (k, p) in new.into_iter().enumerate() {
                if mine.is_some() || !eng.owns(p) {
                    continue;
                }
                let id = (next + k as u64) as u32;
                let added = sim.add_moved(Moved {
                    particle: Particle {
                        pos: p,
                        vel,
                        kind: FLUID,
                    },
                    vel_pred: vel,
                    acc: gravity,
                    id,
                });
                if let Err(e) = added {
                    mine = Some(op_fault(
                        step,
                        format!(
                            "adding to the pool: {:?} ({} particles, capacity {})",
                            e.kind,
                            sim.len(),
                            sim.capacity()
                        ),
                    ));
                }
            }
        }
        Ok((removed, mine))
    }

    /// The invasion's books after a step: the mass balance and the bound on removals (over
    /// the whole set: a collective call).
    fn check_books(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        removed: u64,
    ) -> Result<(), Fault> {
        let step = sim.steps();
        let mobile = sim.kind_indices().iter().filter(|&&k| k != WALL.0).count() as u64;
        let mut n = [mobile, sim.len() as u64];
        eng.sum_u64(&mut n)
            .map_err(|e| op_fault(step, format!("the ranks' exchange failed: {e}")))?;
        let [mobile, len] = n;
        let b = &mut self.books;
        b.max_particles = b.max_particles.max(len);
        let mobile = mobile as i64;
        let expected = b.mobile0 as i64 + b.inflow
            - b.outflow as i64
            - b.outflow_resident as i64
            - b.leaked as i64;
        if mobile != expected {
            return Err(op_fault(
                step,
                format!(
                    "the mass balance does not close: {mobile} fluid particles, but the start's \
                     {} + inflow {} - outflow {} - resident outflow {} - leaked {} = {expected}",
                    b.mobile0, b.inflow, b.outflow, b.outflow_resident, b.leaked
                ),
            ));
        }
        let c = self.c();
        let bound = (c.density * c.fracture.ly * c.fracture.thickness * 3.0 * H).ceil() as u64;
        if removed > bound {
            return Err(op_fault(
                step,
                format!(
                    "{removed} particles were removed in one step (sink, leaks and pool), more \
                     than the {bound} of a slab one kernel range thick across the box: the flow \
                     is unstable; use a smaller dt or g"
                ),
            ));
        }
        Ok(())
    }
}

impl Protocol for Invasion {
    fn name(&self) -> &str {
        &self.s.name
    }

    fn scenario_toml(&self) -> String {
        self.s.to_toml()
    }

    fn phases(&self) -> &'static [&'static str] {
        PHASES
    }

    fn kind_names(&self, phase: usize) -> Vec<String> {
        let mut names = vec!["fluid".to_string()];
        if phase == INVADE {
            names.push("wall".to_string());
            if self.c().resident.is_some() {
                names.push("resident".to_string());
            }
        }
        names
    }

    fn output_plan(&self) -> OutputPlan {
        let c = self.c();
        OutputPlan {
            snapshot_every: u64::MAX,
            diagnostics_every: c.record_every,
            checkpoint_every: c.checkpoint_every,
            vtu: false,
            png: false,
            png_width: 0,
            view: 1,
        }
    }

    fn initial(&mut self) -> Result<State, HostError> {
        let c = self.s.invasion.clone();
        // The whole box, or the block that will be copied over it.
        let (edges, _) = c.fill_block();
        let hi = DVec3::from_array(edges);
        let mut config = Config::periodic_box(Dim::Three, DVec3::ZERO, hi);
        config.domain.periodic = [true, true, true];
        config.dt = 0.5 * c.dt;
        let spec = config
            .validate()
            .map_err(|e| HostError::Core(format!("the relaxation box: {e}")))?;
        let n = (c.density * edges[0] * edges[1] * edges[2]).round() as usize;
        let rng = &mut self.rng;
        let mut pos: Vec<DVec3> = (0..n)
            .map(|_| DVec3::new(uniform(rng), uniform(rng), uniform(rng)) * hi)
            .collect();
        // In the grid's cell order: neighbours then sit close in memory (a random order makes
        // large fills several times slower through cache misses). The fill stays uniform.
        pos.sort_by_key(|&p| spec.cell_of(p));
        let mut kinds = KindTable::new();
        let core = |e: &dyn std::fmt::Display| HostError::Core(format!("the fill's kind: {e}"));
        let fluid = kinds
            .add(Kind::fluid(1.0, c.viscosity))
            .map_err(|e| core(&e))?;
        kinds
            .set_interaction(fluid, fluid, c.fluid.fluid)
            .map_err(|e| core(&e))?;
        Ok(State {
            config,
            kinds,
            walls: Vec::new(),
            beta_max: 1.5,
            vel: vec![DVec3::ZERO; n],
            acc: None,
            kind: vec![fluid.0; n],
            id: (0..n as u32).collect(),
            next_id: n as u32,
            pos,
            time: 0.0,
            steps: 0,
            skin: 0.0,
            list_origin: None,
            lists_overflowed: false,
        })
    }

    fn spare(&self, phase: usize, state: &State) -> usize {
        if phase == RELAX {
            return 0;
        }
        let c = self.c();
        // Room for the pool's fluid filling the whole open fracture, with a margin.
        let capacity = self.books.boundary as usize
            + ((self.open_volume + self.f.volume_between(0.0, c.pool_length)) * c.density * 1.6)
                as usize
            + 1024
            + if c.resident.is_some() {
                (self.books.mobile0 - self.books.target) as usize
            } else {
                0
            };
        capacity.saturating_sub(state.len())
    }

    fn walls(&self, phase: usize) -> (&[WallDef], f64) {
        if phase == RELAX {
            (&[], 1.5)
        } else {
            (&self.walls, 1.5)
        }
    }

    fn enter(
        &mut self,
        phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
    ) -> Result<(), HostError> {
        self.dir = out.dir().to_path_buf();
        let root = eng.is_root();
        if phase == RELAX {
            if root {
                let path = self.dir.join("aperture.png");
                figures::aperture_map(&self.f)
                    .write_png(&path)
                    .map_err(out_err(&path))?;
            }
            return Ok(());
        }
        eng.evaluate(sim)?;
        if root {
            let path = self.dir.join(CSV);
            let mut w =
                std::io::BufWriter::new(std::fs::File::create(&path).map_err(out_err(&path))?);
            writeln!(w, "{}", Record::HEADER).map_err(out_err(&path))?;
            self.csv = Some(w);
        }
        let first = self.record(sim, eng)?;
        self.write_record(first)?;
        out.diagnostics(sim, eng)?;
        if self.c().picture_steps.contains(&0) {
            self.picture(sim, eng)?;
        }
        Ok(())
    }

    fn done(&self, phase: usize, sim: &Simulation<Buffers<'_>>) -> bool {
        let c = self.c();
        sim.steps()
            >= if phase == RELAX {
                c.relax_steps
            } else {
                c.steps
            }
    }

    fn fraction(&self, phase: usize, sim: &Simulation<Buffers<'_>>) -> f64 {
        let c = self.c();
        let n = if phase == RELAX {
            c.relax_steps
        } else {
            c.steps
        };
        sim.steps() as f64 / n.max(1) as f64
    }

    fn after_step(
        &mut self,
        phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
    ) -> Result<(), Fault> {
        if phase == RELAX {
            let step = sim.steps();
            return sim
                .damp_velocities(self.c().relax_damping)
                .map_err(|e| op_fault(step, e));
        }
        if self.invade_started.is_none() {
            self.invade_started = Some(Instant::now());
        }
        // The surfaces' bounces of this step, over all ranks.
        let mut bounced = [sim.surface_bounces()];
        let step = sim.steps();
        eng.sum_u64(&mut bounced)
            .map_err(|e| op_fault(step, format!("the ranks' exchange failed: {e}")))?;
        self.books.bounced += bounced[0];
        if !sim.steps().is_multiple_of(self.c().operate_every) {
            return Ok(());
        }
        let (removed, mine) = self.operate(sim, eng)?;
        // The books are checked on every rank before this rank's own failure is reported.
        let books = self.check_books(sim, eng, removed);
        match mine {
            Some(f) => Err(f),
            None => books,
        }
    }

    fn observe(
        &mut self,
        phase: usize,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
    ) -> Result<(), HostError> {
        if phase == RELAX {
            return Ok(());
        }
        // A rank other than 0 of a resumed run learns its folder here.
        self.dir = out.dir().to_path_buf();
        let (step, c) = (sim.steps(), self.c());
        let (record_every, steps) = (c.record_every, c.steps);
        let picture = c.picture_steps.contains(&step);
        if step % record_every == 0 || step == steps {
            let r = self.record(sim, eng)?;
            self.write_record(r)?;
            out.diagnostics(sim, eng)?;
        }
        if picture {
            self.picture(sim, eng)?;
        }
        Ok(())
    }

    fn leave(
        &mut self,
        _phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
    ) -> Result<Next, HostError> {
        self.relax_seconds = self.started.elapsed().as_secs_f64();
        // The whole relaxed fill in id order, on every rank: its statistics and the copies
        // over the box are the same for every rank count.
        let all = eng.gather_particles(sim, |_| true)?;
        let rho = &all.rho;
        let mean = rho.iter().sum::<f64>() / rho.len().max(1) as f64;
        let spread =
            (rho.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / rho.len().max(1) as f64).sqrt();
        self.fill_spread = spread / mean;
        let root = eng.is_root();
        if root {
            crate::note!(
                "relaxed fill: density {mean:.2}, spread (rms) {spread:.2} ({:.1}%)",
                100.0 * self.fill_spread
            );
        }
        let filled = self.tiled(&all.pos)?;
        Ok(Next::Rebuild(Box::new(self.impose(&filled, root)?)))
    }

    fn finish(
        &mut self,
        _sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
        interrupted: bool,
    ) -> Result<(), HostError> {
        self.dir = out.dir().to_path_buf();
        let path = self.dir.join(CSV);
        if let Some(w) = self.csv.as_mut() {
            w.flush().map_err(out_err(&path))?;
        }
        // The figure needs a picture: a run that ends before its first picture step has none.
        let pictured = self.c().picture_steps.iter().any(|&s| s <= self.c().steps);
        if eng.is_root() && !interrupted && pictured {
            let path = self.dir.join("figure.png");
            super::paper::figure(&self.dir, &self.title())
                .and_then(|c| c.write_png(&path))
                .map_err(out_err(&path))?;
        }
        Ok(())
    }

    fn save(&self) -> Vec<u8> {
        let mut o = Out::default();
        let b = &self.books;
        o.u64(self.rng.state());
        for v in [
            b.target,
            b.mobile0,
            b.boundary,
            b.filled,
            b.inflow as u64,
            b.outflow,
            b.outflow_resident,
            b.leaked,
            b.bounced,
            b.max_particles,
        ] {
            o.u64(v);
        }
        o.u64(self.collection.len() as u64);
        for (t, name) in &self.collection {
            o.f64(*t);
            o.bytes(name.as_bytes());
        }
        o.0
    }

    fn restore(&mut self, bytes: &[u8], path: &Path) -> Result<(), CheckpointError> {
        let mut r = In::new(bytes, path);
        self.rng = SplitMix64::new(r.u64("random generator")?);
        let mut v = [0u64; 10];
        for x in &mut v {
            *x = r.u64("invasion counters")?;
        }
        self.books = Books {
            target: v[0],
            mobile0: v[1],
            boundary: v[2],
            filled: v[3],
            inflow: v[4] as i64,
            outflow: v[5],
            outflow_resident: v[6],
            leaked: v[7],
            bounced: v[8],
            max_particles: v[9],
        };
        let n = r.count("snapshot list", 16)?;
        self.collection.clear();
        for _ in 0..n {
            let t = r.f64("snapshot time")?;
            let len = r.count("snapshot name", 1)?;
            let name = String::from_utf8(r.take(len, "snapshot name")?.to_vec())
                .map_err(|_| r.bad("a snapshot name is not UTF-8"))?;
            self.collection.push((t, name));
        }
        r.finish("invasion state")
    }

    fn surfaces(
        &self,
        phase: usize,
    ) -> Option<(meniscus_core::surfaces::SurfaceGrid, &[f64], &[f64])> {
        let bounce = self.c().bounce.core()?;
        (phase == INVADE).then(|| {
            (
                self.f.lower.grid(bounce),
                self.reflect.0.as_slice(),
                self.reflect.1.as_slice(),
            )
        })
    }

    fn boundary_pressure_floor(&self, phase: usize) -> Option<f64> {
        if phase == INVADE {
            self.c().wall_pressure.floor()
        } else {
            None
        }
    }

    fn check_restored(&self, phase: usize, state: &State) -> Result<(), String> {
        if phase != INVADE {
            return Ok(());
        }
        let b = &self.books;
        let c = self.c();
        let len = state.len() as u64;
        let walls = state.kind.iter().filter(|&&k| k == WALL.0).count() as u64;
        // The most the pool can hold: its open volume at the fill density, with a margin.
        let pool_room = (self.f.volume_between(0.0, c.pool_length) * c.density * 1.6) as u64 + 1024;
        let bad = [
            (
                b.boundary != walls,
                format!("{} boundary particles, the state holds {walls}", b.boundary),
            ),
            (
                b.target > pool_room,
                format!(
                    "a pool of {} particles, more than the {pool_room} its open volume holds",
                    b.target
                ),
            ),
            (
                b.target > b.mobile0,
                format!(
                    "a pool of {} particles of {} mobile ones",
                    b.target, b.mobile0
                ),
            ),
            (
                b.max_particles < len,
                format!(
                    "at most {} particles at once, the state holds {len}",
                    b.max_particles
                ),
            ),
        ];
        match bad.into_iter().find(|(b, _)| *b) {
            Some((_, what)) => Err(format!("the invasion's counts: {what}")),
            None => Ok(()),
        }
    }

    fn skin(&self, _phase: usize) -> f64 {
        // A length (the kernel range 3h is 1).
        self.s.invasion.skin
    }

    fn density_checked(&self, phase: usize, pos: DVec3) -> bool {
        // The random fill overlaps until the relaxation parts it, and the constant head puts
        // particles into the pool wherever it has most room, which may still overlap: the
        // EOS continues its tangent there, and the fluid parts within a few steps.
        phase == INVADE && pos.x >= self.c().pool_length + 3.0 * H
    }

    fn summary(&self) -> String {
        let b = &self.books;
        let Some(r) = self.records.last() else {
            return "still relaxing the fill: the invasion has not started".to_string();
        };
        format!(
            "invasion at step {} (t = {:.1}): saturation {:.3}, front leading {:.2} mean {:.2}, \
             mid {:.2} wall {:.2}, curvature {:+.3} (per section {:+.3}); inflow {}, outflow {}, \
             leaked {}; {} \
             boundary particles, pool {}, at most {} particles; files: invasion.csv, \
             diagnostics.csv, invasion.pvd, snapshot_*.vtu, pictures/*.png, figure.png, aperture.png",
            r.step,
            r.time,
            r.saturation,
            r.front_leading,
            r.front_mean,
            r.front_mid,
            r.front_wall,
            r.curvature,
            r.curvature_sections,
            r.inflow,
            r.outflow,
            r.leaked,
            b.boundary,
            b.target,
            b.max_particles
        )
    }

    fn resume_files(&mut self, dir: &Path, phase: usize, step: u64) -> Result<(), HostError> {
        self.dir = dir.to_path_buf();
        if phase == RELAX {
            // Nothing of the invasion is valid yet: its files start when it does.
            return Ok(());
        }
        // Records of later steps (a killed run's) are dropped; a missing file starts anew.
        let path = dir.join(CSV);
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        let mut keep = format!("{}\n", Record::HEADER);
        let columns = Record::HEADER.split(',').count();
        for line in text.lines().skip(1) {
            let s: Option<u64> = line.split(',').next().and_then(|s| s.parse().ok());
            if s.is_some_and(|s| s <= step) {
                keep.push_str(line);
                // A row of an older build lacks the later columns: they stay empty.
                for _ in line.split(',').count()..columns {
                    keep.push(',');
                }
                keep.push('\n');
            }
        }
        crate::output::atomic::write(&path, |w| w.write_all(keep.as_bytes()))
            .map_err(out_err(&path))?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(out_err(&path))?;
        self.csv = Some(std::io::BufWriter::new(file));
        // Resumed into another folder, the collection lists only the snapshots there.
        self.collection.retain(|(_, n)| dir.join(n).is_file());
        let pvd = dir.join(PVD);
        crate::output::pvd::write_file(&pvd, &self.collection).map_err(out_err(&pvd))
    }
}

/// Runs the invasion of `s` through the driver and returns the driver's report and the
/// invasion's own.
pub fn run(
    s: InvasionScenario,
    opts: &RunOptions<'_>,
) -> Result<(RunReport, InvasionReport), HostError> {
    let mut p = Invasion::new(s)?;
    let r = crate::run::drive(&mut p, None, opts)?;
    Ok((r, p.report()))
}

/// The X-Z cross-section and X-Y top view at the current step (`xz_STEP.png`, `xy_STEP.png`
/// and both in `views_STEP.png`, drawn by rank 0 from the whole set in id order), and a VTU
/// snapshot (one process: `snapshot_STEP.vtu`; decomposed: every rank's piece
/// `snapshot_STEP_rK.vtu` and rank 0's `snapshot_STEP.pvtu` naming them); returns the
/// snapshot's time and file name (for the `.pvd` collection). A collective call.
fn draw(
    f: &Fracture,
    sim: &Simulation<Buffers<'_>>,
    eng: &mut Engine<'_>,
    out: &Path,
    c: &InvasionConfig,
) -> Result<(f64, String), HostError> {
    let (lx, ly, lz) = (c.fracture.lx, c.fracture.ly, c.fracture.thickness);
    let step = sim.steps();
    let t = sim.time();
    let root = eng.is_root();
    let all = eng.gather_particles(sim, |_| true)?;
    if root {
        let (pos, kind) = (&all.pos, &all.kind);
        let fluid: Vec<bool> = kind.iter().map(|&k| k != WALL.0).collect();
        let second: Vec<bool> = kind.iter().map(|&k| k == RESIDENT.0).collect();
        let half = (0.5 * ly).min(0.5);
        let pictures = out.join("pictures");
        std::fs::create_dir_all(&pictures).map_err(out_err(&pictures))?;
        let xz = figures::particles(
            f,
            Projection::CrossSection {
                y0: 0.5 * ly,
                half_width: half,
            },
            pos,
            &fluid,
            &second,
            lx,
            ly,
            lz,
            &format!("x-z section, t = {t:.1}"),
        );
        let write = |canvas: &crate::output::picture::Canvas, name: String| {
            let path = pictures.join(name);
            canvas.write_png(&path).map_err(out_err(&path))
        };
        write(&xz, format!("xz_{step:06}.png"))?;
        let xy = figures::particles(
            f,
            Projection::TopView,
            pos,
            &fluid,
            &second,
            lx,
            ly,
            lz,
            &format!("x-y top view, t = {t:.1}"),
        );
        write(&xy, format!("xy_{step:06}.png"))?;
        write(
            &crate::output::picture::Canvas::stack(&[&xz, &xy]),
            format!("views_{step:06}.png"),
        )?;
    }
    drop(all);
    let snapshot = crate::output::vtu::Snapshot {
        time: t,
        pos: sim.positions(),
        vel: sim.velocities(),
        rho: sim.densities(),
        pres: sim.pressures(),
        kind: sim.kind_indices(),
        id: sim.ids(),
    };
    let ranks = eng.ranks();
    if ranks == 1 {
        let name = format!("snapshot_{step:06}.vtu");
        let path = out.join(&name);
        crate::output::vtu::write_file(&path, &snapshot).map_err(out_err(&path))?;
        return Ok((t, name));
    }
    let piece = |r: usize| format!("snapshot_{step:06}_r{r}.vtu");
    let path = out.join(piece(eng.rank()));
    let written = crate::output::vtu::write_file(&path, &snapshot).map_err(out_err(&path));
    // Every piece is on disk before the file that names them (a failed piece fails all).
    if let Some((r, m)) = eng.agree(written.as_ref().err().map(ToString::to_string))? {
        written?;
        return Err(HostError::Core(format!("rank {r}: {m}")));
    }
    let name = format!("snapshot_{step:06}.pvtu");
    if root {
        let pieces: Vec<String> = (0..ranks).map(piece).collect();
        let path = out.join(&name);
        crate::output::vtu::write_parallel_file(&path, &pieces).map_err(out_err(&path))?;
    }
    Ok((t, name))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::ScenarioFile;

    fn quickstart() -> Invasion {
        let text = crate::scenario::builtin::text("quickstart").unwrap();
        match ScenarioFile::from_toml(text).unwrap() {
            ScenarioFile::Invasion(s) => Invasion::new(s).unwrap(),
            ScenarioFile::Particles(_) => unreachable!("the quickstart is an invasion"),
        }
    }

    /// The skin note the run would print for `p`'s skin in the phase of `config` (`None`:
    /// the skin fits).
    fn skin_note(p: &Invasion, phase: usize, config: Config) -> Option<String> {
        let mut store = crate::run::storage::HostStorage::for_config(&config, 0).unwrap();
        let sim = Simulation::new(config, store.buffers()).unwrap();
        crate::run::state::fit_skin(p.skin(phase), &sim).1
    }

    /// Every built-in invasion (the default `meniscus run` among them) sets a skin its
    /// periodic axes take, in the relaxation's block and in the slab: it prints no note about
    /// its own configuration. A skin set too large for the box still gets the note.
    #[test]
    fn the_built_in_invasions_fit_their_skins_without_a_note() {
        let mut seen = 0;
        for (name, _, text) in crate::scenario::builtin::BUILTINS {
            let ScenarioFile::Invasion(s) = ScenarioFile::from_toml(text).unwrap() else {
                continue;
            };
            let mut p = Invasion::new(s).unwrap();
            assert!(p.skin(1) > 0.0, "{name} keeps pair lists");
            let relax = p.initial().unwrap().config;
            assert_eq!(skin_note(&p, 0, relax), None, "{name}, relaxation");
            let slab = run_config(&p.s.invasion);
            assert_eq!(skin_note(&p, 1, slab), None, "{name}, invasion");
            seen += 1;
        }
        assert!(seen >= 4, "{seen} built-in invasions");
        let mut p = quickstart();
        assert_eq!(p.s.invasion.skin, 0.19);
        p.s.invasion.skin = 0.3;
        let note = skin_note(&p, 1, run_config(&p.s.invasion)).expect("0.3 does not fit y = 3");
        assert!(
            note.contains("skin of 0.3") && note.contains("0.198 is used"),
            "{note}"
        );
    }

    /// The books' checks on a state of the fill: a balance that closes passes; one particle
    /// unaccounted for, or more removals in a step than a kernel-range slab holds, is a fault.
    #[test]
    fn books_that_do_not_balance_are_a_fault() {
        let mut p = quickstart();
        let st = p.initial().unwrap();
        let mut store = st.storage(0).unwrap();
        let sim = st.instantiate(&mut store).unwrap();
        let mut eng = Engine::single(crate::exec::AnyExecutor::with_threads(1).unwrap());
        p.books.mobile0 = sim.len() as u64;
        p.check_books(&sim, &mut eng, 0).unwrap();
        assert_eq!(p.books.max_particles, sim.len() as u64);
        p.books.inflow = 1;
        let e = p.check_books(&sim, &mut eng, 0).unwrap_err().to_string();
        assert!(e.contains("mass balance"), "{e}");
        p.books.inflow = 0;
        let e = p
            .check_books(&sim, &mut eng, 1_000_000)
            .unwrap_err()
            .to_string();
        assert!(e.contains("removed in one step"), "{e}");
    }

    /// A resumed run cuts `invasion.csv` back to its step; rows of an older build, without
    /// the later columns, get them empty, so every row has the header's columns.
    #[test]
    fn a_resume_cuts_the_records_back_and_pads_older_rows() {
        let mut p = quickstart();
        let dir = std::env::temp_dir().join(format!("meniscus-resume-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let old_header = Record::HEADER.rsplit_once(',').unwrap().0;
        let old_row = |step: u64| format!("{step},0.5,0.1,1,1,1,1,0,10,0,0,0,0,0,0");
        std::fs::write(
            dir.join(CSV),
            format!(
                "{old_header}\n{}\n{}\n{}\n",
                old_row(20),
                old_row(40),
                old_row(60)
            ),
        )
        .unwrap();
        p.resume_files(&dir, RELAX + 1, 40).unwrap();
        drop(p);
        let text = std::fs::read_to_string(dir.join(CSV)).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3, "{text}");
        assert_eq!(lines[0], Record::HEADER);
        let columns = Record::HEADER.split(',').count();
        for l in &lines[1..] {
            assert_eq!(l.split(',').count(), columns, "{l}");
            assert!(l.ends_with(','), "{l}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The protocol's own state survives a save and a restore, and a truncated one is an
    /// error, not a panic.
    #[test]
    fn protocol_state_round_trips() {
        let mut p = quickstart();
        p.books.inflow = -3;
        p.books.leaked = 7;
        p.collection.push((1.5, "snapshot_000060.vtu".into()));
        let _ = p.rng.next_u64();
        let bytes = p.save();
        let mut q = quickstart();
        q.restore(&bytes, Path::new("x")).unwrap();
        assert_eq!(q.books, p.books);
        assert_eq!(q.collection, p.collection);
        assert_eq!(q.rng, p.rng);
        assert!(q
            .restore(&bytes[..bytes.len() - 1], Path::new("x"))
            .is_err());
    }
}
