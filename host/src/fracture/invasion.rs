//! The paper's fracture invasion experiment (MODEL.md, experiment 3; Tartakovsky & Meakin
//! 2005, "Flow in Fracture Apertures" and Figs. 8-11), as a library function over an
//! [`InvasionConfig`].
//!
//! **Procedure** (the paper's, in order):
//!
//! 1. *Fill and relax.* The box `[0, lx) x [0, ly) x [0, thickness)` is filled with particles
//!    at uniformly random, seeded positions at the liquid number density (38 per unit volume
//!    for the fracture set, MODEL.md "The paper's parameter sets") and relaxed in a periodic
//!    box without gravity: velocity Verlet [14]-[15] with the forces [8], [11]-[12], and after
//!    every step all velocities are multiplied by a damping factor, until the liquid is
//!    uniform.
//! 2. *Impose the fracture.* Particles on the solid side within `wall_layer` (one kernel range
//!    `3h = 1`) of a wall are frozen as boundary particles (immobile, in the density sum [9]
//!    and in [8] and [12]). The distance is the true distance to the wall surface, sampled
//!    laterally ([`Fracture::solid_distance`]), not the vertical one, so steep walls keep a
//!    full layer. All other particles are removed except those in the open aperture with
//!    `x < pool_length`: the fluid pool at the inlet. (The paper keeps "particles with x
//!    coordinate less than unity"; particles deep inside the solid at `x < 1` would have
//!    nothing to hold them, so only the pool inside the aperture is kept.)
//! 3. *Invade.* Gravity `g` along `+x` drives the flow; the `x` axis is not periodic, `y` is.
//!    A bounce-back plane at `x = 0` keeps particles from leaving against the flow.
//!    **Constant head:** after every step the number of fluid particles in the pool
//!    (`x < pool_length`, open aperture) is restored to its initial value: missing particles
//!    are added at seeded random positions in the pool's open space (the best of a few
//!    random candidates, the one farthest from its nearest fluid neighbour, so no two
//!    particles land on top of each other), moving with the pool's mean velocity; surplus
//!    particles, chosen at random, are removed. **Outflow:** the last `outflow_length` of the
//!    fracture (`x >= lx - outflow_length`) is a sink: fluid particles that reach it are
//!    removed after the step and counted. The walls continue through the sink, so the fluid
//!    leaves as it would into a longer fracture, with no wall or plate at the outlet.
//!    Fluid particles that get through a wall layer into the solid beyond it are removed and
//!    counted as leaked. The frozen layer is a random liquid packing, not a lattice: the
//!    non-wetting fluid almost never gets through it (45 of 97,764 particles in 3600
//!    paper-scale steps), but the wetting fluid, drawn in by
//!    `s_wb = 2 s_ww`, seeps through a little (measured: about 8% of the inflow at paper
//!    scale, g = 0.01, 1500 steps; 7% at the small scale), and more of it sits inside the
//!    layer (`in_walls` in `invasion.csv`). At the reduced scale (g = 0.01, 1200 steps) 13
//!    particles leaked and 147 sat in the walls, 11% of the inflow of 1403; a thicker layer
//!    (`wall_layer = 1.5`) stops the leak (0) but not the seepage into it (144 in the walls).
//!    **`return_from_walls`** (off by default: the paper's walls are boundary particles
//!    alone) puts every fluid particle that crosses a surface back after the step, mirrored
//!    across the surface at the same `(x, y)` with its normal velocity reversed, like the
//!    bounce-back plane at `x = 0`: no fluid in or through the walls (0 of 1533 at the
//!    reduced scale, 2877 returns). It changes the wetting front: concave early as without
//!    it (mean curvature -0.36 over steps 400-900, against -0.52), it flattens as the front
//!    advances (-0.06 over steps 700-1100, against -0.40; +0.6 at step 1200): the fluid held
//!    inside the layer had drawn more fluid along the walls. At the small scale (rough
//!    walls, g = 0.01, 2000 steps) without it 473 particles leaked (7.4% of the inflow of
//!    6417) and 610 sat in the walls (9.5%), mean curvature -0.38 over steps 700-2000; with
//!    it none (about 220,000 returns) and the front turns convex (+0.23). So the concave
//!    wetting front of this model is carried in part by fluid inside the random wall layer.
//!    Which front is the paper's is open, so the built-ins keep it off.
//!
//! **Measures** (written to `invasion.csv` by [`run`]):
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
//!   wetting);
//! * *in_walls*, *leaked*, *returned*: invading fluid particles inside the solid now,
//!   removed beyond a wall layer so far, and put back across a surface so far.
//!
//! **Two fluids.** With a [`Resident`] fluid, the open aperture beyond the pool starts full of
//! a second fluid kind (with its own strengths and `s` against the invader) and the
//! invader displaces it; saturation and fronts refer to the invader.

use super::aperture::{ApertureError, ApertureSpec, Fracture};
use super::figures::{self, Projection};
use crate::exec::{AnyExecutor, PoolError};
use crate::rng::SplitMix64;
use crate::storage::HostStorage;
use meniscus_core::domain::{Dim, Domain};
use meniscus_core::error::{AddError, ConfigError, KindError, StepError, WallError};
use meniscus_core::kinds::{Kind, KindId};
use meniscus_core::params;
use meniscus_core::placement::uniform;
use meniscus_core::walls::Plane;
use meniscus_core::{Config, DVec3, Particle, Simulation};
use rand_core::RngCore;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

/// Pairwise strengths `s_ij` of a fluid (MODEL.md [11]-[12]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wettability {
    /// Fluid-fluid `s_ff`.
    pub fluid: f64,
    /// Fluid-boundary `s_fb`.
    pub boundary: f64,
}

impl Wettability {
    /// The paper's non-wetting fluid: `s_nn = 0.01`, `s_nb = 0.001`.
    pub const NON_WETTING: Wettability = Wettability {
        fluid: 0.01,
        boundary: 0.001,
    };
    /// The paper's wetting fluid: `s_ww = 0.01`, `s_wb = 0.02`.
    pub const WETTING: Wettability = Wettability {
        fluid: 0.01,
        boundary: 0.02,
    };
}

/// A second fluid filling the fracture beyond the pool at the start.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resident {
    /// Its own strengths.
    pub wettability: Wettability,
    /// `s` between it and the invading fluid.
    pub cross: f64,
}

/// Everything an invasion run needs. It reads from and writes to TOML (serde), so a
/// scenario file can hold one: `meniscus invade --config FILE` runs it, and
/// `meniscus invade --print-config` shows the one the other options describe.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InvasionConfig {
    /// The fracture.
    pub fracture: ApertureSpec,
    /// The invading fluid.
    pub fluid: Wettability,
    /// A resident fluid to displace (none: the fracture starts empty).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resident: Option<Resident>,
    /// Gravity along `+x`.
    pub gravity: f64,
    /// Liquid number density of the random fill (fracture set: 38).
    pub density: f64,
    /// Viscosity `η` of the fluids (fracture set: 1).
    pub viscosity: f64,
    /// Time step of the invasion.
    pub dt: f64,
    /// Relaxation steps (at `dt / 2`).
    pub relax_steps: u64,
    /// Velocity damping factor applied after every relaxation step.
    pub relax_damping: f64,
    /// Invasion steps.
    pub steps: u64,
    /// Length of the inlet pool (the paper: 1).
    pub pool_length: f64,
    /// Length of the outflow sink at the far end.
    pub outflow_length: f64,
    /// Thickness of the frozen wall layer (the paper: 3h = 1).
    pub wall_layer: f64,
    /// Put fluid particles that cross a fracture surface into the solid back into the
    /// aperture after each step (mirrored across the surface, normal velocity reversed), so
    /// no fluid seeps into or through the random wall layer. Off (the paper's walls of
    /// boundary particles alone, and the default when the key is absent), the wetting fluid
    /// seeps through a little.
    #[serde(default)]
    pub return_from_walls: bool,
    /// Bin length along `x` for the fronts.
    pub bin: f64,
    /// Seed of the fill and of the pool's additions and removals.
    pub seed: u64,
    /// Threads (0: all cores; 1: the serial core). Optional in a file (default 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub threads: usize,
    /// A record every this many steps.
    pub record_every: u64,
    /// Steps at which to draw the X-Z and X-Y pictures (and VTU snapshots, collected in
    /// `invasion.pvd`); 0 draws the start.
    pub picture_steps: Vec<u64>,
    /// Output folder (none: no files). Optional in a file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub out: Option<PathBuf>,
    /// Progress lines on stderr. Optional in a file (default false).
    #[serde(default, skip_serializing_if = "is_false")]
    pub verbose: bool,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

fn is_false(b: &bool) -> bool {
    !*b
}

impl InvasionConfig {
    /// Sets the invasion steps to `n` and moves the pictures to a third, two thirds and the
    /// end (and the start, if it was drawn).
    pub fn set_steps(&mut self, n: u64) {
        let start = self.picture_steps.contains(&0);
        self.steps = n;
        self.picture_steps = vec![n / 3, 2 * n / 3, n];
        if start {
            self.picture_steps.insert(0, 0);
        }
        self.picture_steps.dedup();
    }

    /// The paper's experiment: the 32 x 32 x 16 fracture of aperture 0.5-9, `g` along x.
    pub fn paper(fluid: Wettability, gravity: f64) -> Self {
        InvasionConfig {
            fracture: ApertureSpec::paper(),
            fluid,
            resident: None,
            gravity,
            density: 38.0,
            viscosity: params::FRACTURE.viscosity,
            dt: 0.025,
            relax_steps: 200,
            relax_damping: 0.9,
            steps: 4000,
            pool_length: 1.0,
            outflow_length: 1.0,
            wall_layer: 1.0,
            return_from_walls: false,
            bin: 0.5,
            seed: 1,
            threads: 0,
            record_every: 20,
            picture_steps: vec![1000, 2000, 4000],
            out: None,
            verbose: false,
        }
    }

    /// A small self-affine fracture (H = 0.7, 16 x 8 x 8, aperture 1 to 4) that runs in a few
    /// minutes on 2 cores.
    pub fn small(fluid: Wettability, gravity: f64) -> Self {
        InvasionConfig {
            fracture: ApertureSpec {
                lx: 16.0,
                ly: 8.0,
                shift: (4.0, 2.0),
                aperture: (1.0, 4.0),
                thickness: 8.0,
                ..ApertureSpec::paper()
            },
            relax_steps: 60,
            steps: 2000,
            picture_steps: vec![700, 1400, 2000],
            ..InvasionConfig::paper(fluid, gravity)
        }
    }

    /// A reduced fracture that runs in about a minute on 2 cores: a thin slab (12 x 3 x 6)
    /// between parallel plates of aperture 3 (the front's shape across the aperture is the
    /// point; the slab is periodic across its width).
    pub fn reduced(fluid: Wettability, gravity: f64) -> Self {
        InvasionConfig {
            fracture: ApertureSpec {
                lx: 12.0,
                ly: 3.0,
                aperture: (3.0, 3.0),
                thickness: 6.0,
                ..ApertureSpec::paper()
            },
            relax_steps: 100,
            steps: 1200,
            picture_steps: vec![400, 800, 1200],
            ..InvasionConfig::paper(fluid, gravity)
        }
    }
}

/// Why an invasion cannot run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum InvasionError {
    /// The fracture cannot be made.
    #[error(transparent)]
    Aperture(#[from] ApertureError),
    /// A setting the core refuses.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A kind or strength the core refuses.
    #[error(transparent)]
    Kind(#[from] KindError),
    /// A wall the core refuses.
    #[error(transparent)]
    Wall(#[from] WallError),
    /// A step failed.
    #[error(transparent)]
    Step(#[from] StepError),
    /// A particle could not be added.
    #[error("adding a particle: {0:?}")]
    Add(AddError),
    /// No thread pool.
    #[error(transparent)]
    Pool(#[from] PoolError),
    /// Writing output.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// A bad setting of the experiment.
    #[error("{0}")]
    Invalid(String),
    /// A setting outside what is allowed, named by its key in [`InvasionConfig`].
    #[error("`{key}` = {value} is not allowed: {allowed}")]
    Setting {
        /// The dotted key (`pool_length`, `fracture.thickness`).
        key: &'static str,
        /// The value.
        value: String,
        /// What is allowed (and the fix).
        allowed: String,
    },
}

impl From<AddError> for InvasionError {
    fn from(e: AddError) -> Self {
        InvasionError::Add(e)
    }
}

/// One row of `invasion.csv`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Record {
    /// Step.
    pub step: u64,
    /// Time.
    pub time: f64,
    /// Fraction of the fracture's open volume (pool to sink) filled by the invader.
    pub saturation: f64,
    /// Leading front (largest column front).
    pub front_leading: f64,
    /// Mean front over columns.
    pub front_mean: f64,
    /// Front at mid-aperture.
    pub front_mid: f64,
    /// Front next to the walls.
    pub front_wall: f64,
    /// `front_mid - front_wall` (> 0 convex, < 0 concave).
    pub curvature: f64,
    /// Invading fluid particles in the system.
    pub fluid: usize,
    /// Particles added to the pool so far, net of removals (the inflow).
    pub inflow: i64,
    /// Particles removed in the sink so far.
    pub outflow: u64,
    /// Resident fluid particles removed in the sink so far.
    pub outflow_resident: u64,
    /// Particles leaked through a wall so far.
    pub leaked: u64,
    /// Invading fluid particles inside the solid now (across a surface, within its layer).
    pub in_walls: usize,
    /// Fluid particles put back across a surface so far ([`InvasionConfig::return_from_walls`]).
    pub returned: u64,
}

impl Record {
    /// The CSV header.
    pub const HEADER: &'static str = "step,time,saturation,front_leading,front_mean,front_mid,front_wall,curvature,fluid,inflow,outflow,outflow_resident,leaked,in_walls,returned";

    fn csv(&self) -> String {
        format!(
            "{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{},{},{},{},{},{},{}",
            self.step,
            self.time,
            self.saturation,
            self.front_leading,
            self.front_mean,
            self.front_mid,
            self.front_wall,
            self.curvature,
            self.fluid,
            self.inflow,
            self.outflow,
            self.outflow_resident,
            self.leaked,
            self.in_walls,
            self.returned
        )
    }
}

/// What a run reports.
#[derive(Clone, Debug, PartialEq)]
pub struct InvasionReport {
    /// Every record, the last one after the last step.
    pub records: Vec<Record>,
    /// Particles of the random fill.
    pub filled: usize,
    /// Boundary particles.
    pub boundary: usize,
    /// Pool particles (the constant head).
    pub pool: usize,
    /// Most particles at once during the invasion.
    pub max_particles: usize,
    /// Wall time of the relaxation, seconds.
    pub relax_seconds: f64,
    /// Wall time of the invasion, seconds.
    pub invade_seconds: f64,
}

impl InvasionReport {
    /// The last record.
    pub fn last(&self) -> Option<&Record> {
        self.records.last()
    }
}

/// The invading fluid's kind in an invasion run.
pub const FLUID: KindId = KindId(0);
/// The walls' (boundary particles') kind.
pub const WALL: KindId = KindId(1);
/// The resident fluid's kind (two-fluid runs).
pub const RESIDENT: KindId = KindId(2);

/// Per-bin open volumes and the front measures of [`Record`] (see the module docs).
#[derive(Clone, Debug)]
pub struct Fronts {
    bin: f64,
    bins: usize,
    cols: usize,
    col_w: f64,
    x0: f64,
    /// Open volume of bin `b` in column `c`: `vol[c * bins + b]`.
    vol: Vec<f64>,
    /// Open volume of bin `b` over all columns.
    vol_all: Vec<f64>,
    pool_volume: f64,
}

const MID: (f64, f64) = (0.3, 0.7);
const NEAR_WALL: f64 = 0.2;

impl Fronts {
    /// For the fracture between the pool's end `x0` and the sink `x1`, bins of `bin`.
    pub fn new(f: &Fracture, x0: f64, x1: f64, bin: f64) -> Self {
        let bins = ((x1 - x0) / bin).ceil().max(1.0) as usize;
        let ly = f.lower.ly;
        let cols = (ly.floor() as usize).max(1);
        let col_w = ly / cols as f64;
        let (dx, dy) = f.spacing();
        let mut vol = vec![0.0; cols * bins];
        let mut vol_all = vec![0.0; bins];
        for j in 0..f.lower.ny {
            for i in 0..f.lower.nx {
                let (x, y) = ((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dy);
                if x < x0 || x >= x1 {
                    continue;
                }
                let b = (((x - x0) / bin) as usize).min(bins - 1);
                let c = ((y / col_w) as usize).min(cols - 1);
                // Aperture at the cell centre (bilinear), times the cell area.
                let v = f.aperture(x, y) * dx * dy;
                vol[c * bins + b] += v;
                vol_all[b] += v;
            }
        }
        Fronts {
            bin,
            bins,
            cols,
            col_w,
            x0,
            vol,
            vol_all,
            pool_volume: f.volume_between(0.0, x0),
        }
    }

    /// The filled length of a row of bins with counts `n` and full counts `full`.
    fn filled(&self, n: &[f64], full: &[f64]) -> f64 {
        let mut len = self.x0;
        for (c, v) in n.iter().zip(full) {
            let fill = if *v > 0.0 { c / v } else { 1.0 };
            if fill < 0.1 {
                break;
            }
            len += fill.min(1.0) * self.bin;
        }
        len
    }

    /// `[leading, mean, mid-aperture, next-to-wall]` fronts of the [`FLUID`] particles;
    /// `density` is the fallback full density where the pool holds none.
    pub fn measure(&self, f: &Fracture, pos: &[DVec3], kind: &[u8], density: f64) -> [f64; 4] {
        let mut col_n = vec![0.0; self.cols * self.bins];
        let mut mid_n = vec![0.0; self.bins];
        let mut wall_n = vec![0.0; self.bins];
        let (mut pool_all, mut pool_mid, mut pool_wall) = (0.0, 0.0, 0.0);
        for (p, &k) in pos.iter().zip(kind) {
            if k != FLUID.0 {
                continue;
            }
            let z = f.across(p.x, p.y, p.z);
            let (is_mid, is_wall) = (
                z > MID.0 && z < MID.1,
                (0.0..NEAR_WALL).contains(&z) || (z > 1.0 - NEAR_WALL && z <= 1.0),
            );
            if p.x < self.x0 {
                pool_all += 1.0;
                pool_mid += f64::from(u8::from(is_mid));
                pool_wall += f64::from(u8::from(is_wall));
                continue;
            }
            let b = ((p.x - self.x0) / self.bin) as usize;
            if b >= self.bins {
                continue;
            }
            let y = p.y.rem_euclid(f.lower.ly);
            let c = ((y / self.col_w) as usize).min(self.cols - 1);
            col_n[c * self.bins + b] += 1.0;
            if is_mid {
                mid_n[b] += 1.0;
            }
            if is_wall {
                wall_n[b] += 1.0;
            }
        }
        // Full counts from the pool's measured densities (fall back to the fill density).
        let pv = self.pool_volume.max(1e-12);
        let dens = |count: f64, frac: f64| {
            let d = count / (pv * frac);
            if d > 0.0 {
                d
            } else {
                density
            }
        };
        let d_all = dens(pool_all, 1.0);
        let d_mid = dens(pool_mid, MID.1 - MID.0);
        let d_wall = dens(pool_wall, 2.0 * NEAR_WALL);
        let mut fronts = Vec::with_capacity(self.cols);
        for c in 0..self.cols {
            let n = &col_n[c * self.bins..(c + 1) * self.bins];
            let full: Vec<f64> = self.vol[c * self.bins..(c + 1) * self.bins]
                .iter()
                .map(|v| v * d_all)
                .collect();
            fronts.push(self.filled(n, &full));
        }
        let leading = fronts.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mean = fronts.iter().sum::<f64>() / fronts.len() as f64;
        let full_mid: Vec<f64> = self
            .vol_all
            .iter()
            .map(|v| v * d_mid * (MID.1 - MID.0))
            .collect();
        let full_wall: Vec<f64> = self
            .vol_all
            .iter()
            .map(|v| v * d_wall * 2.0 * NEAR_WALL)
            .collect();
        [
            leading,
            mean,
            self.filled(&mid_n, &full_mid),
            self.filled(&wall_n, &full_wall),
        ]
    }
}

fn setting(key: &'static str, value: impl std::fmt::Display, allowed: &str) -> InvasionError {
    InvasionError::Setting {
        key,
        value: value.to_string(),
        allowed: allowed.to_string(),
    }
}

fn validate(c: &InvasionConfig) -> Result<(), InvasionError> {
    let lx = c.fracture.lx;
    let pos = |v: f64| v.is_finite() && v > 0.0;
    let need = |ok: bool, key: &'static str, v: f64, allowed: &str| {
        if ok {
            Ok(())
        } else {
            Err(setting(key, v, allowed))
        }
    };
    need(
        pos(c.density) && c.density < 1.0e4,
        "density",
        c.density,
        "must be in (0, 1e4) (the fracture set's liquid: 38)",
    )?;
    need(pos(c.dt), "dt", c.dt, "must be > 0 (the paper: 0.025)")?;
    need(
        c.gravity.is_finite(),
        "gravity",
        c.gravity,
        "must be finite",
    )?;
    need(
        c.viscosity.is_finite() && c.viscosity >= 0.0,
        "viscosity",
        c.viscosity,
        "must be finite and >= 0",
    )?;
    need(
        (0.0..=1.0).contains(&c.relax_damping),
        "relax_damping",
        c.relax_damping,
        "must be in [0, 1]",
    )?;
    need(
        pos(c.pool_length),
        "pool_length",
        c.pool_length,
        "must be > 0",
    )?;
    need(
        pos(c.outflow_length),
        "outflow_length",
        c.outflow_length,
        "must be > 0",
    )?;
    need(pos(c.wall_layer), "wall_layer", c.wall_layer, "must be > 0")?;
    need(
        c.bin.is_finite() && c.bin >= 0.05,
        "bin",
        c.bin,
        "must be >= 0.05",
    )?;
    if c.pool_length + c.outflow_length + c.bin > lx {
        return Err(setting(
            "pool_length",
            c.pool_length,
            &format!(
                "the pool and the outflow ({}) leave no fracture in fracture.lx = {lx}: \
                 shorten them or lengthen the fracture",
                c.outflow_length
            ),
        ));
    }
    if c.threads > 1024 {
        return Err(setting("threads", c.threads, "must be at most 1024"));
    }
    if c.record_every == 0 {
        return Err(setting("record_every", 0, "must be >= 1"));
    }
    if let Some(r) = &c.resident {
        for (key, v) in [
            ("resident.wettability.fluid", r.wettability.fluid),
            ("resident.wettability.boundary", r.wettability.boundary),
            ("resident.cross", r.cross),
        ] {
            need(v.is_finite(), key, v, "must be finite")?;
        }
    }
    need(
        c.fluid.fluid.is_finite(),
        "fluid.fluid",
        c.fluid.fluid,
        "must be finite",
    )?;
    need(
        c.fluid.boundary.is_finite(),
        "fluid.boundary",
        c.fluid.boundary,
        "must be finite",
    )?;
    let volume = c.fracture.lx * c.fracture.ly * c.fracture.thickness;
    // NaN (an infinite side times zero) is refused too.
    if volume * c.density > 5.0e7 || (volume * c.density).is_nan() {
        return Err(setting(
            "fracture",
            format!("{:.0} particles", volume * c.density),
            "the fill (lx * ly * thickness * density) may hold at most 5e7 particles",
        ));
    }
    Ok(())
}

impl InvasionConfig {
    /// Checks every setting and builds the fracture, without running anything: what `run`
    /// does first. A rejected setting is named by its key ([`InvasionError::Setting`]).
    pub fn check(&self) -> Result<Fracture, InvasionError> {
        validate(self)?;
        let f = Fracture::new(&self.fracture)?;
        let st = f.stats();
        if st.lower_min < self.wall_layer
            || st.upper_max > self.fracture.thickness - self.wall_layer
        {
            return Err(setting(
                "fracture.thickness",
                self.fracture.thickness,
                &format!(
                    "the walls (z from {:.2} to {:.2}) and their layers of wall_layer = {} do \
                     not fit: use a larger thickness, a thinner wall_layer or a smaller \
                     aperture range",
                    st.lower_min, st.upper_max, self.wall_layer
                ),
            ));
        }
        Ok(f)
    }
}

fn executor(threads: usize) -> Result<AnyExecutor, InvasionError> {
    Ok(AnyExecutor::with_threads(threads)?)
}

/// Relaxes a random fill of the box; returns the positions.
fn relax(
    c: &InvasionConfig,
    ex: &AnyExecutor,
    rng: &mut SplitMix64,
) -> Result<Vec<DVec3>, InvasionError> {
    let s = &c.fracture;
    let hi = DVec3::new(s.lx, s.ly, s.thickness);
    let mut config = Config::periodic_box(Dim::Three, DVec3::ZERO, hi);
    config.domain.periodic = [true, true, true];
    config.dt = 0.5 * c.dt;
    let n = (c.density * s.lx * s.ly * s.thickness).round() as usize;
    let mut store = HostStorage::for_config(&config, n)?;
    let mut sim = Simulation::new(config, store.buffers())?;
    let t0 = Instant::now();
    let fluid = sim.add_kind(Kind::fluid(1.0, c.viscosity))?;
    sim.set_interaction(fluid, fluid, c.fluid.fluid)?;
    let mut pts: Vec<DVec3> = (0..n)
        .map(|_| DVec3::new(uniform(rng), uniform(rng), uniform(rng)) * hi)
        .collect();
    // In the grid's cell order: neighbours then sit close in memory (a random order makes
    // large fills several times slower through cache misses). The fill stays uniform.
    let spec = *sim.grid_spec();
    pts.sort_by_key(|&p| spec.cell_of(p));
    for p in pts {
        sim.add_particle(Particle::at_rest(p, fluid))?;
    }
    for k in 0..c.relax_steps {
        sim.step_with(ex)?;
        sim.damp_velocities(c.relax_damping)?;
        if c.verbose && (k + 1) % 10 == 0 {
            let vmax = sim
                .velocities()
                .iter()
                .map(|v| v.length())
                .fold(0.0, f64::max);
            eprintln!(
                "[invade] relax step {} / {}: |v|max {vmax:.4}, {:.1} s",
                k + 1,
                c.relax_steps,
                t0.elapsed().as_secs_f64()
            );
        }
    }
    Ok(sim.positions().to_vec())
}

/// Runs the experiment; writes `invasion.csv`, `aperture.png` and the pictures into
/// `config.out` if set.
pub fn run(c: &InvasionConfig) -> Result<InvasionReport, InvasionError> {
    let f = c.check()?;
    if let Some(out) = &c.out {
        std::fs::create_dir_all(out.join("pictures"))?;
        figures::aperture_map(&f).write_png(&out.join("aperture.png"))?;
    }
    let ex = executor(c.threads)?;
    let mut rng = SplitMix64::new(c.seed);
    let t0 = Instant::now();
    let filled = relax(c, &ex, &mut rng)?;
    let relax_seconds = t0.elapsed().as_secs_f64();

    // Impose the fracture.
    let (dx, _) = f.spacing();
    let sample = (0.5 * dx).min(0.125);
    let (lx, ly, lz) = (c.fracture.lx, c.fracture.ly, c.fracture.thickness);
    let sink = lx - c.outflow_length;
    let mut walls = Vec::new();
    let mut pool = Vec::new();
    let mut resident = Vec::new();
    for &p in &filled {
        if f.is_open(p.x, p.y, p.z) {
            if p.x < c.pool_length {
                pool.push(p);
            } else if c.resident.is_some() && p.x < sink {
                resident.push(p);
            }
        } else if f.solid_distance(p.x, p.y, p.z, c.wall_layer, sample) <= c.wall_layer {
            walls.push(p);
        }
    }
    let target = pool.len();
    let open_volume = f.volume_between(c.pool_length, sink);
    let capacity = walls.len()
        + resident.len()
        + ((open_volume + f.volume_between(0.0, c.pool_length)) * c.density * 1.6) as usize
        + 1024;
    let config = Config {
        dim: Dim::Three,
        domain: Domain {
            lo: DVec3::ZERO,
            hi: DVec3::new(lx, ly, lz),
            periodic: [false, true, false],
        },
        h: 1.0 / 3.0,
        eos: params::FRACTURE.eos(Default::default()),
        gravity: DVec3::new(c.gravity, 0.0, 0.0),
        dt: c.dt,
    };
    let mut store = HostStorage::for_config(&config, capacity)?;
    let mut sim = Simulation::new(config, store.buffers())?;
    let k_fluid = sim.add_kind(Kind::fluid(1.0, c.viscosity))?;
    let k_wall = sim.add_kind(Kind::boundary(1.0, c.viscosity))?;
    debug_assert_eq!((k_fluid, k_wall), (FLUID, WALL));
    sim.set_interaction(FLUID, FLUID, c.fluid.fluid)?;
    sim.set_interaction(FLUID, WALL, c.fluid.boundary)?;
    if let Some(r) = c.resident {
        let k = sim.add_kind(Kind::fluid(1.0, c.viscosity))?;
        debug_assert_eq!(k, RESIDENT);
        sim.set_interaction(RESIDENT, RESIDENT, r.wettability.fluid)?;
        sim.set_interaction(RESIDENT, WALL, r.wettability.boundary)?;
        sim.set_interaction(RESIDENT, FLUID, r.cross)?;
    }
    sim.walls_mut()
        .add_plane(Plane::new(DVec3::ZERO, DVec3::X))?;
    for &p in &walls {
        sim.add_particle(Particle::at_rest(p, WALL))?;
    }
    for &p in &pool {
        sim.add_particle(Particle::at_rest(p, FLUID))?;
    }
    for &p in &resident {
        sim.add_particle(Particle::at_rest(p, RESIDENT))?;
    }
    sim.refresh(&ex);
    let fronts = Fronts::new(&f, c.pool_length, sink, c.bin);
    if c.verbose {
        eprintln!(
            "[invade] fill {} particles relaxed in {relax_seconds:.1} s; {} boundary, pool {}, \
             resident {}; open volume {open_volume:.1}",
            filled.len(),
            walls.len(),
            target,
            resident.len()
        );
    }

    let mut csv = match &c.out {
        Some(out) => {
            let mut w = std::io::BufWriter::new(std::fs::File::create(out.join("invasion.csv"))?);
            writeln!(w, "{}", Record::HEADER)?;
            Some(w)
        }
        None => None,
    };
    let mut records = Vec::new();
    let (mut inflow, mut outflow, mut outflow_res, mut leaked) = (0i64, 0u64, 0u64, 0u64);
    let mut returned = 0u64;
    let mut max_particles = sim.len();
    let t1 = Instant::now();
    let record = |sim: &Simulation<'_>, inflow, outflow, outflow_res, leaked, returned| {
        let (pos, kind) = (sim.positions(), sim.kind_indices());
        let in_walls = pos
            .iter()
            .zip(kind)
            .filter(|(p, &k)| k == FLUID.0 && (p.z < f.bottom(p.x, p.y) || p.z > f.top(p.x, p.y)))
            .count();
        let in_fracture = pos
            .iter()
            .zip(kind)
            .filter(|(p, &k)| k == FLUID.0 && p.x >= c.pool_length && p.x < sink)
            .count();
        let fluid = kind.iter().filter(|&&k| k == FLUID.0).count();
        let [front_leading, front_mean, front_mid, front_wall] =
            fronts.measure(&f, pos, kind, c.density);
        Record {
            step: sim.steps(),
            time: sim.time(),
            saturation: in_fracture as f64 / (c.density * open_volume),
            front_leading,
            front_mean,
            front_mid,
            front_wall,
            curvature: front_mid - front_wall,
            fluid,
            inflow,
            outflow,
            outflow_resident: outflow_res,
            leaked,
            in_walls,
            returned,
        }
    };
    let first = record(&sim, 0, 0, 0, 0, 0);
    if let Some(w) = csv.as_mut() {
        writeln!(w, "{}", first.csv())?;
    }
    records.push(first);
    // The VTU snapshots drawn so far, as a ParaView collection `invasion.pvd`.
    let mut collection: Vec<(f64, String)> = Vec::new();
    if let Some(out) = &c.out {
        if c.picture_steps.contains(&0) {
            collection.push(draw(&f, &sim, out, lx, ly, lz)?);
            crate::pvd::write_file(&out.join("invasion.pvd"), &collection)?;
        }
    }
    let pool_region = |p: &DVec3| p.x < c.pool_length;
    for _ in 0..c.steps {
        sim.step_with(&ex)?;
        // Outflow sink, leaks and (with `return_from_walls`) fluid that crossed a surface.
        let (mut out_f, mut out_r, mut leak) = (0u64, 0u64, 0u64);
        let mut back: Vec<Particle> = Vec::new();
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
            let (b, t) = (f.bottom(p.pos.x, p.pos.y), f.top(p.pos.x, p.pos.y));
            if p.pos.z < b - c.wall_layer || p.pos.z > t + c.wall_layer {
                leak += 1;
                return false;
            }
            if c.return_from_walls && (p.pos.z < b || p.pos.z > t) {
                // Mirrored across the surface at the same (x, y), normal velocity reversed:
                // the bounce-back of the x = 0 plane, applied to the fracture's walls.
                let z = if p.pos.z < b {
                    2.0 * b - p.pos.z
                } else {
                    2.0 * t - p.pos.z
                };
                let z = if z > b && z < t { z } else { 0.5 * (b + t) };
                back.push(Particle {
                    pos: DVec3::new(p.pos.x, p.pos.y, z),
                    vel: DVec3::new(p.vel.x, p.vel.y, -p.vel.z),
                    kind: p.kind,
                });
                return false;
            }
            true
        });
        returned += back.len() as u64;
        for p in back {
            sim.add_particle(p)?;
        }
        outflow += out_f;
        outflow_res += out_r;
        leaked += leak;
        // Constant head.
        let pool_idx: Vec<usize> = sim
            .positions()
            .iter()
            .zip(sim.kind_indices())
            .enumerate()
            .filter(|(_, (p, &k))| k == FLUID.0 && pool_region(p))
            .map(|(i, _)| i)
            .collect();
        let count = pool_idx.len();
        if count > target {
            let mut drop = vec![false; sim.len()];
            let mut idx = pool_idx.clone();
            for k in 0..count - target {
                let r = k + (rng.next_u64() % (idx.len() - k) as u64) as usize;
                idx.swap(k, r);
                drop[idx[k]] = true;
            }
            sim.retain(|i, _| !drop[i]);
            inflow -= (count - target) as i64;
        } else if count < target {
            let pos = sim.positions();
            let mut pts: Vec<DVec3> = pool_idx.iter().map(|&i| pos[i]).collect();
            let vel = pool_idx
                .iter()
                .map(|&i| sim.velocities()[i])
                .fold(DVec3::ZERO, |a, v| a + v)
                / count.max(1) as f64;
            let mut new = Vec::new();
            for _ in 0..target - count {
                let mut best = (f64::NEG_INFINITY, DVec3::ZERO);
                let (mut tries, mut draws) = (0, 0);
                // Eight candidates in the open pool (and a bound on the draws, should the
                // pool's open space be tiny).
                while tries < 8 && draws < 100_000 {
                    draws += 1;
                    let p = DVec3::new(
                        uniform(&mut rng) * c.pool_length,
                        uniform(&mut rng) * ly,
                        uniform(&mut rng) * lz,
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
            inflow += new.len() as i64;
            for p in new {
                sim.add_particle(Particle {
                    pos: p,
                    vel,
                    kind: FLUID,
                })?;
            }
        }
        max_particles = max_particles.max(sim.len());
        let step = sim.steps();
        if step % c.record_every == 0 || step == c.steps {
            let r = record(&sim, inflow, outflow, outflow_res, leaked, returned);
            if let Some(w) = csv.as_mut() {
                writeln!(w, "{}", r.csv())?;
                // A long run can be stopped at any time and keep its records.
                w.flush()?;
            }
            if c.verbose {
                eprintln!(
                    "[invade] step {step} t {:.2}: saturation {:.3}, front {:.2} (mean {:.2}), \
                     curvature {:+.3}, fluid {}, out {}, {:.1} s",
                    r.time,
                    r.saturation,
                    r.front_leading,
                    r.front_mean,
                    r.curvature,
                    r.fluid,
                    r.outflow,
                    t1.elapsed().as_secs_f64()
                );
            }
            records.push(r);
        }
        if let Some(out) = &c.out {
            if c.picture_steps.contains(&step) {
                collection.push(draw(&f, &sim, out, lx, ly, lz)?);
                crate::pvd::write_file(&out.join("invasion.pvd"), &collection)?;
            }
        }
    }
    if let Some(w) = csv.as_mut() {
        w.flush()?;
    }
    Ok(InvasionReport {
        records,
        filled: filled.len(),
        boundary: walls.len(),
        pool: target,
        max_particles,
        relax_seconds,
        invade_seconds: t1.elapsed().as_secs_f64(),
    })
}

/// The X-Z cross-section and X-Y top view at the current step (`xz_STEP.png`, `xy_STEP.png`
/// and both in `views_STEP.png`), and a VTU snapshot; returns
/// the snapshot's time and file name (for the `.pvd` collection).
fn draw(
    f: &Fracture,
    sim: &Simulation<'_>,
    out: &std::path::Path,
    lx: f64,
    ly: f64,
    lz: f64,
) -> Result<(f64, String), InvasionError> {
    let (pos, kind) = (sim.positions(), sim.kind_indices());
    let fluid: Vec<bool> = kind.iter().map(|&k| k != WALL.0).collect();
    let second: Vec<bool> = kind.iter().map(|&k| k == RESIDENT.0).collect();
    let step = sim.steps();
    let t = sim.time();
    let half = (0.5 * ly).min(0.5);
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
    xz.write_png(&out.join("pictures").join(format!("xz_{step:06}.png")))?;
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
    xy.write_png(&out.join("pictures").join(format!("xy_{step:06}.png")))?;
    crate::picture::Canvas::stack(&[&xz, &xy])
        .write_png(&out.join("pictures").join(format!("views_{step:06}.png")))?;
    let name = format!("snapshot_{step:06}.vtu");
    crate::vtu::write_file(
        &out.join(&name),
        &crate::vtu::Snapshot {
            time: t,
            pos,
            vel: sim.velocities(),
            rho: sim.densities(),
            pres: sim.pressures(),
            kind,
            id: sim.ids(),
        },
    )?;
    Ok((t, name))
}
