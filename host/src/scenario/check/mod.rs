//! Checks a [`Scenario`] and resolves it into an [`Experiment`]: every value the run needs,
//! typed, in range, with kind names turned into indices. Nothing runs before this passes, and
//! every rejection names the key, the value and what is allowed ([`ScenarioError`]).
//!
//! Limits come from MODEL.md: the kernel's range `3h` \[5\] sets the cell size and the
//! shortest periodic axis (three ranges), the van der Waals constants \[10\] must be positive,
//! `s_ij` \[11\] finite, Morris's cap β_max \[13\] at least 1, and the time step either fixed or
//! a fraction of Morris's limits \[14\]-\[15\].
//!
//! One private function per section, in the order [`Scenario::validate`] calls them:
//! `physics.rs` (`dim`, `[domain]`, `[kernel]`, `[eos]`, `gravity`, `[time]` and the core
//! [`Config`]), `output.rs` (`[output]`, `[relax]`), `kinds.rs` (`[[kinds]]`,
//! `[[interactions]]`), `fills.rs` (`[[particles]]` and their shapes) and `walls.rs`
//! (`[[walls]]`, boundary layers included).

mod fills;
mod kinds;
mod output;
mod physics;
mod walls;

use crate::error::ScenarioError;
use crate::fracture::aperture::{ApertureError, Fracture};
use crate::fracture::import::ImportError;
use crate::fracture::invasion::InvasionError;
use crate::fracture::surface::SurfaceError;
use crate::scenario::{InvasionScenario, RelaxSpec, Scenario, ScenarioFile};
use meniscus_core::domain::Dim;
use meniscus_core::kinds::Kind;
use meniscus_core::placement::Shape;
use meniscus_core::walls::{Cylinder, NoSlipWall, Plane};
use meniscus_core::{Config, DVec3};

/// Most particles a scenario may ask for.
pub const MAX_PARTICLES: u64 = 50_000_000;

/// A checked experiment.
#[derive(Clone, Debug, PartialEq)]
pub struct Experiment {
    /// The scenario it came from.
    pub scenario: Scenario,
    /// The core settings (with the fixed or a provisional time step).
    pub config: Config,
    /// Kind names, in kind-index order.
    pub kind_names: Vec<String>,
    /// Kinds, in kind-index order.
    pub kinds: Vec<Kind>,
    /// `(a, b, s_ab)`.
    pub interactions: Vec<(u8, u8, f64)>,
    /// Reflecting and no-slip walls.
    pub walls: Vec<WallDef>,
    /// Morris's cap β_max.
    pub beta_max: f64,
    /// Particle fills, boundary layers included, in order.
    pub fills: Vec<Fill>,
    /// The relaxation phase.
    pub relax: Option<RelaxSpec>,
    /// Time step rule.
    pub dt: DtRule,
    /// When the run ends.
    pub end: End,
    /// Output cadence.
    pub output: OutputPlan,
}

/// How the time step is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DtRule {
    /// Fixed.
    Fixed(f64),
    /// `safety ×` Morris's smallest limit, re-evaluated every `every` steps (0: once).
    Auto {
        /// Fraction of the limit.
        safety: f64,
        /// Re-evaluation period.
        every: u64,
    },
}

/// The end of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum End {
    /// Simulated time.
    Time(f64),
    /// Step count.
    Steps(u64),
}

/// Output cadence, resolved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputPlan {
    /// Snapshot period in steps.
    pub snapshot_every: u64,
    /// Diagnostics period in steps.
    pub diagnostics_every: u64,
    /// Checkpoint period in steps (0: only at the end).
    pub checkpoint_every: u64,
    /// VTU on.
    pub vtu: bool,
    /// PNG on.
    pub png: bool,
    /// Picture width.
    pub png_width: u32,
    /// Axis a picture looks along.
    pub view: usize,
    /// `shape.csv` period in steps (0: none).
    pub shape_every: u64,
    /// The density threshold of `shape.csv` (none: half the largest density).
    pub shape_density: Option<f64>,
}

/// A wall the core holds (boundary layers become [`Fill`]s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WallDef {
    /// Reflecting plane, removed at `until`.
    Plane {
        /// The plane as given (the core normalises its normal).
        plane: Plane,
        /// Removal time.
        until: Option<f64>,
    },
    /// Reflecting cylinder, removed at `until`.
    Cylinder {
        /// The cylinder as given.
        cylinder: Cylinder,
        /// Removal time.
        until: Option<f64>,
    },
    /// Morris no-slip wall.
    NoSlip(NoSlipWall),
}

impl WallDef {
    /// Whether the wall is present at time `t`.
    pub fn active(&self, t: f64) -> bool {
        match self {
            WallDef::Plane { until, .. } | WallDef::Cylinder { until, .. } => {
                until.is_none_or(|u| t < u)
            }
            WallDef::NoSlip(_) => true,
        }
    }
}

/// How a fill places points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Lattice of this spacing.
    Lattice(f64),
    /// Random points.
    Random {
        /// How many.
        count: u64,
        /// Seed.
        seed: u64,
    },
}

/// One resolved fill.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fill {
    /// Kind index.
    pub kind: u8,
    /// Region.
    pub shape: Shape,
    /// Placement.
    pub method: Method,
    /// Initial velocity.
    pub velocity: DVec3,
}

struct Ctx {
    dim: Dim,
    n: usize,
}

fn finite(key: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ScenarioError::invalid(key, v, "a finite number"))
    }
}

fn positive(key: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ScenarioError::invalid(key, v, "a finite number > 0"))
    }
}

fn fmt_vec(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| x.to_string()).collect();
    format!("[{}]", items.join(", "))
}

impl Ctx {
    fn vector(&self, key: &str, v: &[f64]) -> Result<DVec3, ScenarioError> {
        if v.len() != self.n {
            return Err(ScenarioError::invalid(
                key,
                fmt_vec(v),
                format!("exactly {} numbers in {}D", self.n, self.n),
            ));
        }
        for (i, x) in v.iter().enumerate() {
            finite(&format!("{key}[{i}]"), *x)?;
        }
        let z = if self.n == 3 { v[2] } else { 0.0 };
        Ok(DVec3::new(v[0], v[1], z))
    }

    fn need<'a, T>(&self, key: &str, v: &'a Option<T>, why: &str) -> Result<&'a T, ScenarioError> {
        v.as_ref().ok_or_else(|| ScenarioError::missing(key, why))
    }
}

fn unused<T>(key: &str, v: &Option<T>, what: &str) -> Result<(), ScenarioError> {
    if v.is_some() {
        Err(ScenarioError::invalid(
            key,
            "(set)",
            format!("not used by {what}: remove it"),
        ))
    } else {
        Ok(())
    }
}

fn check_name(name: &str) -> Result<(), ScenarioError> {
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        return Err(ScenarioError::invalid(
            "name",
            format!("{name:?}"),
            "a non-empty name of letters, digits, '-' and '_' (it names the output files)",
        ));
    }
    Ok(())
}

impl InvasionScenario {
    /// Checks every setting of the invasion and builds its fracture, without running
    /// anything; a rejection names the key (`invasion.pool_length`,
    /// `invasion.fracture.hurst`), its value and what is allowed.
    pub fn validate(&self) -> Result<Fracture, ScenarioError> {
        check_name(&self.name)?;
        let fracture = self.invasion.check().map_err(|e| match e {
            InvasionError::Setting {
                key,
                value,
                allowed,
            } => ScenarioError::invalid(format!("invasion.{key}"), value, allowed),
            InvasionError::Aperture(ApertureError::Invalid {
                field,
                value,
                allowed,
            }) => ScenarioError::invalid(format!("invasion.fracture.{field}"), value, allowed),
            InvasionError::Aperture(ApertureError::Surface(SurfaceError::Hurst(h))) => {
                ScenarioError::invalid("invasion.fracture.hurst", h, "must lie in (0, 1)")
            }
            InvasionError::Aperture(e @ ApertureError::Footprint { key, given, .. }) => {
                ScenarioError::invalid(format!("invasion.fracture.{key}"), given, e.to_string())
            }
            InvasionError::Aperture(ApertureError::Import(ImportError::Setting { key, what })) => {
                ScenarioError::invalid(format!("invasion.fracture.measured.{key}"), "", what)
            }
            InvasionError::Aperture(ApertureError::Import(e)) => {
                ScenarioError::invalid("invasion.fracture.measured", "(the files)", e.to_string())
            }
            other => ScenarioError::invalid(
                "invasion.fracture",
                "(the fracture)",
                format!("{other}: change lx, ly or resolution"),
            ),
        })?;
        if let Some(phases) = &self.phases {
            crate::experiment::check(phases)?;
            // Each phase against Morris's limit with its own gravity.
            for (i, p) in phases.iter().enumerate() {
                let mut c = self.invasion.clone();
                c.g = p.g.unwrap_or(c.g);
                if let Some(why) = c.dt_beyond_limit(p.dt) {
                    return Err(ScenarioError::invalid(format!("phases[{i}].dt"), p.dt, why));
                }
            }
        }
        Ok(fracture)
    }
}

impl ScenarioFile {
    /// Checks either form (an invasion without running it, a particle scenario down to
    /// its [`Experiment`]).
    pub fn check(&self) -> Result<(), ScenarioError> {
        match self {
            ScenarioFile::Particles(s) => s.validate().map(|_| ()),
            ScenarioFile::Invasion(s) => s.validate().map(|_| ()),
        }
    }
}

impl Scenario {
    /// Checks everything and resolves names, section by section in this order (the first
    /// rejection is the one reported).
    pub fn validate(&self) -> Result<Experiment, ScenarioError> {
        self.validate_with(true)
    }

    /// [`Scenario::validate`] for a front that brings its own particles (the Python
    /// package's `Simulation.from_arrays`): an empty `particles` list is allowed, everything
    /// else is checked the same way.
    pub fn validate_setup(&self) -> Result<Experiment, ScenarioError> {
        self.validate_with(false)
    }

    fn validate_with(&self, need_particles: bool) -> Result<Experiment, ScenarioError> {
        let cx = self.dim()?;
        check_name(&self.name)?;
        let domain = self.domain(&cx)?;
        let range = self.kernel()?;
        let eos = self.eos()?;
        let gravity = self.gravity(&cx)?;
        let (dt, end) = self.time()?;
        let config = physics::config(&cx, domain, range, eos, gravity, dt)?;
        let output = self.output(&cx)?;
        self.relax()?;
        let kinds = self.kinds()?;
        let interactions = self.interactions(&kinds)?;
        if need_particles && self.particles.is_empty() {
            return Err(ScenarioError::missing(
                "particles",
                "at least one [[particles]] fill",
            ));
        }
        let mut fills = self.fills(&cx, &domain, &kinds)?;
        let walls = self.walls(&cx, &domain, &kinds)?;
        fills.extend(walls.layers);
        check_particles(&fills, cx.dim)?;

        let experiment = Experiment {
            scenario: self.clone(),
            config,
            kind_names: kinds.names,
            kinds: kinds.kinds,
            interactions,
            walls: walls.walls,
            beta_max: walls.beta_max.unwrap_or(1.5),
            fills,
            relax: self.relax.clone(),
            dt,
            end,
            output,
        };
        check_memory(&experiment, available_memory())?;
        check_covolume(&experiment)?;
        Ok(experiment)
    }
}

/// Every lattice fill's density (its kind's mass over the lattice cell) below the EOS's
/// pole `1 / covolume` \[10\]: a fill past it is crushed at the first step.
fn check_covolume(exp: &Experiment) -> Result<(), ScenarioError> {
    let b = exp.config.eos.covolume;
    if b <= 0.0 {
        return Ok(());
    }
    for (i, f) in exp.fills.iter().enumerate() {
        let Method::Lattice(dx) = f.method else {
            continue;
        };
        let Some(kind) = exp.kinds.get(f.kind as usize) else {
            continue;
        };
        let density = kind.mass / dx.powi(exp.config.dim.count() as i32);
        if density * b >= 1.0 {
            return Err(ScenarioError::invalid(
                "eos.covolume",
                b,
                format!(
                    "the fill particles[{i}] starts at density {density:.4} (mass over the \
                     lattice cell of spacing {dx}), at or past the EOS's pole 1/covolume = \
                     {:.4}: give a covolume below {:.4e} or a larger spacing",
                    1.0 / b,
                    1.0 / density
                ),
            ));
        }
    }
    Ok(())
}

/// All fills together, boundary layers included: at most [`MAX_PARTICLES`] particles by
/// the upper estimate of each fill.
fn check_particles(fills: &[Fill], dim: Dim) -> Result<(), ScenarioError> {
    let mut estimate: f64 = 0.0;
    for f in fills {
        estimate += estimate_count(&f.shape, dim, &f.method);
    }
    if estimate > MAX_PARTICLES as f64 {
        return Err(ScenarioError::invalid(
            "particles",
            format!("about {estimate:.0} particles"),
            format!("at most {MAX_PARTICLES}: use a larger spacing"),
        ));
    }
    Ok(())
}

/// Bytes the host's [`State`](crate::run::state::State) keeps per particle besides the core's
/// buffers: position, velocity and acceleration, kind and id.
pub const STATE_BYTES_PER_PARTICLE: usize = 3 * std::mem::size_of::<DVec3>() + 1 + 4;

/// Bytes a VTU snapshot (and `fault.vtu`) assembles per particle before it is written: the
/// point arrays (positions, velocities, densities, pressures, kinds, ids) and the cells
/// (connectivity, offsets, types), with room for their growth.
pub const SNAPSHOT_BYTES_PER_PARTICLE: usize = 130;

/// About how many bytes a run of `exp` holds resident: its particles (the upper estimate
/// of every fill) times the core's buffers ([`Buffers::BYTES_PER_PARTICLE`]), the hit-mask
/// scratch the host lends ([`Buffers::PAIR_MARKS_PER_PARTICLE`]), the host's state
/// ([`STATE_BYTES_PER_PARTICLE`], held twice while the simulation is built from it) and a
/// snapshot being assembled ([`SNAPSHOT_BYTES_PER_PARTICLE`]), plus the neighbour cells
/// ([`Buffers::BYTES_PER_CELL`]) and, with pair lists (`kernel.skin > 0`), their positions
/// and densities at the last build.
///
/// [`Buffers::BYTES_PER_PARTICLE`]: meniscus_core::storage::Buffers::BYTES_PER_PARTICLE
/// [`Buffers::PAIR_MARKS_PER_PARTICLE`]: meniscus_core::storage::Buffers::PAIR_MARKS_PER_PARTICLE
/// [`Buffers::BYTES_PER_CELL`]: meniscus_core::storage::Buffers::BYTES_PER_CELL
pub fn memory_estimate(exp: &Experiment) -> u64 {
    memory_parts(exp).0 as u64
}

/// The resident bytes of [`memory_estimate`] and the bytes lent to the pair lists' entries
/// (resident only as far as the lists fill them).
fn memory_parts(exp: &Experiment) -> (f64, f64) {
    use meniscus_core::storage::Buffers;
    let particles: f64 = exp
        .fills
        .iter()
        .map(|f| estimate_count(&f.shape, exp.config.dim, &f.method))
        .sum();
    let cells = exp.config.validate().map_or(0, |spec| spec.cells() + 1);
    let mut per_particle = (Buffers::BYTES_PER_PARTICLE
        + Buffers::PAIR_MARKS_PER_PARTICLE
        + 2 * STATE_BYTES_PER_PARTICLE
        + SNAPSHOT_BYTES_PER_PARTICLE) as f64;
    let mut lent = 0.0;
    let skin = exp.scenario.kernel.skin;
    if skin > 0.0 {
        per_particle += (2 * std::mem::size_of::<DVec3>() + 8) as f64;
        let words = Buffers::pair_list_words_per_particle(
            exp.config.dim,
            crate::run::state::LIST_NEIGHBOURS,
            skin,
            3.0 * exp.config.h,
        );
        lent = particles * (words * 4) as f64;
    }
    (
        particles * per_particle + (cells * Buffers::BYTES_PER_CELL) as f64,
        lent,
    )
}

/// The memory available to a new process: `MemAvailable` of `/proc/meminfo` in bytes, or
/// `None` where that cannot be read (not Linux); see [`crate::memory`].
pub fn available_memory() -> Option<u64> {
    crate::memory::available()
}

/// Refuses `exp` when its [`memory_estimate`] exceeds `available` bytes (no check when
/// `available` is `None`), or its pair lists' lent storage what the machine can address
/// ([`crate::memory::addressable`]), with the figures in GiB.
pub fn check_memory(exp: &Experiment, available: Option<u64>) -> Result<(), ScenarioError> {
    let (need, lent) = memory_parts(exp);
    let gib = crate::memory::gib;
    let refuse = |what: String| {
        Err(ScenarioError::invalid(
            "particles",
            format!("about {:.1} GiB of particles and cells", gib(need)),
            format!(
                "{what}: use a larger spacing, fewer particles or a smaller domain{}",
                if lent > 0.0 {
                    " (or kernel.skin = 0: no pair lists)"
                } else {
                    ""
                }
            ),
        ))
    };
    if let Some(available) = available {
        if need as u64 > available {
            return refuse(format!(
                "at most the {:.1} GiB of memory available",
                gib(available as f64)
            ));
        }
    }
    if lent > 0.0 {
        if let Some(a) = crate::memory::addressable() {
            if need + lent > a as f64 {
                return refuse(format!(
                    "with {:.1} GiB lent to the pair lists, more than the {:.1} GiB of memory \
                     and swap of this machine",
                    gib(lent),
                    gib(a as f64)
                ));
            }
        }
    }
    Ok(())
}

fn estimate_count(shape: &Shape, dim: Dim, method: &Method) -> f64 {
    match *method {
        Method::Random { count, .. } => count as f64,
        Method::Lattice(dx) => {
            let (lo, hi) = shape.bounds();
            (0..dim.count())
                .map(|a| ((hi[a] - lo[a]) / dx).max(0.0) + 1.0)
                .product()
        }
    }
}
