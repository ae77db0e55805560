//! Checks a [`Scenario`] and resolves it into an [`Experiment`]: every value the run needs,
//! typed, in range, with kind names turned into indices. Nothing runs before this passes, and
//! every rejection names the key, the value and what is allowed ([`ScenarioError`]).
//!
//! Limits come from MODEL.md: the kernel's range `3h` [5] sets the cell size and the
//! shortest periodic axis (three ranges), the van der Waals constants [10] must be positive,
//! `s_ij` [11] finite, Morris's cap β_max [13] at least 1, and the time step either fixed or
//! a fraction of Morris's limits [14]-[15].

use crate::error::ScenarioError;
use crate::fracture::aperture::{ApertureError, Fracture};
use crate::fracture::import::ImportError;
use crate::fracture::invasion::InvasionError;
use crate::fracture::surface::SurfaceError;
use crate::scenario::*;
use meniscus_core::domain::{Dim, Domain};
use meniscus_core::eos::VanDerWaals;
use meniscus_core::error::ConfigError;
use meniscus_core::kinds::{Kind, MAX_KINDS};
use meniscus_core::placement::Shape;
use meniscus_core::walls::{Cylinder, NoSlipWall, Plane, WallMotion};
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

fn config_error(e: ConfigError) -> ScenarioError {
    match e {
        ConfigError::NonFinite { field } => {
            ScenarioError::invalid(field, "non-finite", "a finite number")
        }
        ConfigError::OutOfRange {
            field,
            value,
            allowed,
        } => ScenarioError::invalid(field, value, allowed),
        ConfigError::PeriodicAxisTooShort {
            axis,
            length,
            minimum,
        } => ScenarioError::invalid(
            format!("domain (axis {})", ["x", "y", "z"][axis]),
            format!("length {length}"),
            format!("a periodic axis needs at least {minimum} (three kernel ranges)"),
        ),
        // The host's own allocation limit binds, whatever capacity the core reported.
        ConfigError::TooManyCells { needed, .. } => ScenarioError::invalid(
            "domain",
            if needed == usize::MAX {
                "more neighbour cells than can be counted".to_string()
            } else {
                format!("{needed} neighbour cells")
            },
            format!(
                "at most {} cells (the cells scale with the domain over kernel.range): use a \
                 larger kernel.range or a smaller domain",
                crate::run::storage::MAX_CELLS
            ),
        ),
        other => ScenarioError::invalid("config", other, "a valid setting"),
    }
}

/// A fixed `dt` must not exceed `end_time`, and `end_time` must be a whole number of steps
/// (to a relative 1e-9 of the step count, so 10 / 0.025 passes); otherwise the run would
/// stop at the nearest whole step without a word.
fn check_end_time(dt: f64, end_time: f64) -> Result<(), ScenarioError> {
    if dt > end_time {
        return Err(ScenarioError::invalid(
            "time.dt",
            dt,
            format!("at most time.end_time = {end_time} (the run would take no step)"),
        ));
    }
    let steps = end_time / dt;
    if (steps - steps.round()).abs() > 1e-9 * steps {
        let (below, above) = (steps.floor(), steps.ceil());
        return Err(ScenarioError::invalid(
            "time.end_time",
            end_time,
            format!(
                "a whole multiple of time.dt = {dt}: the nearest are {} ({below} steps) and {} \
                 ({above} steps)",
                below * dt,
                above * dt
            ),
        ));
    }
    Ok(())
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
        self.invasion.check().map_err(|e| match e {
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
        })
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
    /// Checks everything and resolves names.
    pub fn validate(&self) -> Result<Experiment, ScenarioError> {
        let dim = match self.dim {
            2 => Dim::Two,
            3 => Dim::Three,
            d => return Err(ScenarioError::invalid("dim", d, "2 or 3")),
        };
        let cx = Ctx {
            dim,
            n: dim.count(),
        };
        check_name(&self.name)?;

        // Domain.
        let lo = cx.vector("domain.lo", &self.domain.lo)?;
        let hi = cx.vector("domain.hi", &self.domain.hi)?;
        for a in 0..cx.n {
            if hi[a] <= lo[a] {
                return Err(ScenarioError::invalid(
                    format!("domain.hi[{a}]"),
                    hi[a],
                    format!("greater than domain.lo[{a}] = {}", lo[a]),
                ));
            }
        }
        if self.domain.periodic.len() != cx.n {
            return Err(ScenarioError::invalid(
                "domain.periodic",
                format!("{:?}", self.domain.periodic),
                format!("exactly {} booleans in {}D", cx.n, cx.n),
            ));
        }
        let mut periodic = [false; 3];
        periodic[..cx.n].copy_from_slice(&self.domain.periodic);
        let domain = Domain { lo, hi, periodic };

        let range = positive("kernel.range", self.kernel.range)?;
        let limit_fraction = self
            .eos
            .limit_fraction
            .unwrap_or(VanDerWaals::DEFAULT_LIMIT_FRACTION);
        if !(limit_fraction > 0.0 && limit_fraction < 1.0) {
            return Err(ScenarioError::invalid(
                "eos.limit_fraction",
                limit_fraction,
                "0 < limit_fraction < 1",
            ));
        }
        let eos = VanDerWaals {
            kt: positive("eos.kt", self.eos.kt)?,
            attraction: finite("eos.attraction", self.eos.attraction)?,
            covolume: finite("eos.covolume", self.eos.covolume)?,
            limit_fraction,
        };
        if eos.attraction < 0.0 {
            return Err(ScenarioError::invalid(
                "eos.attraction",
                eos.attraction,
                "a number >= 0",
            ));
        }
        if eos.covolume < 0.0 {
            return Err(ScenarioError::invalid(
                "eos.covolume",
                eos.covolume,
                "a number >= 0",
            ));
        }
        let gravity = match &self.gravity {
            Some(g) => cx.vector("gravity", g)?,
            None => DVec3::ZERO,
        };

        // Time.
        let dt = match (&self.time.dt, &self.time.auto_dt) {
            (Some(dt), None) => DtRule::Fixed(positive("time.dt", *dt)?),
            (None, Some(a)) => {
                if !(a.safety > 0.0 && a.safety <= 1.0) {
                    return Err(ScenarioError::invalid(
                        "time.auto_dt.safety",
                        a.safety,
                        "0 < safety <= 1",
                    ));
                }
                DtRule::Auto {
                    safety: a.safety,
                    every: a.every,
                }
            }
            (Some(_), Some(_)) => {
                return Err(ScenarioError::invalid(
                    "time.dt",
                    "(set with time.auto_dt)",
                    "either time.dt or time.auto_dt, not both",
                ))
            }
            (None, None) => {
                return Err(ScenarioError::missing(
                    "time.dt",
                    "give time.dt or [time.auto_dt]",
                ))
            }
        };
        let end = match (self.time.end_time, self.time.steps) {
            (Some(t), None) => End::Time(positive("time.end_time", t)?),
            (None, Some(s)) if s >= 1 => End::Steps(s),
            (None, Some(s)) => return Err(ScenarioError::invalid("time.steps", s, "at least 1")),
            (Some(_), Some(_)) => {
                return Err(ScenarioError::invalid(
                    "time.steps",
                    "(set with time.end_time)",
                    "either time.end_time or time.steps, not both",
                ))
            }
            (None, None) => {
                return Err(ScenarioError::missing(
                    "time.end_time",
                    "give time.end_time or time.steps",
                ))
            }
        };
        if let (DtRule::Fixed(step), End::Time(t)) = (dt, end) {
            check_end_time(step, t)?;
        }

        let config = Config {
            dim,
            domain,
            h: range / 3.0,
            eos,
            gravity,
            dt: match dt {
                DtRule::Fixed(d) => d,
                DtRule::Auto { .. } => 1e-3,
            },
        };
        let spec = config.validate().map_err(config_error)?;
        if spec.cells() > crate::run::storage::MAX_CELLS {
            return Err(config_error(ConfigError::TooManyCells {
                needed: spec.cells(),
                capacity: crate::run::storage::MAX_CELLS,
            }));
        }

        // Output.
        let o = &self.output;
        if o.snapshot_every == 0 {
            return Err(ScenarioError::invalid(
                "output.snapshot_every",
                0,
                "at least 1 step",
            ));
        }
        let diagnostics_every = o.diagnostics_every.unwrap_or(o.snapshot_every);
        if diagnostics_every == 0 {
            return Err(ScenarioError::invalid(
                "output.diagnostics_every",
                0,
                "at least 1 step",
            ));
        }
        let png_width = o.png_width.unwrap_or(640);
        if !(16..=8192).contains(&png_width) {
            return Err(ScenarioError::invalid(
                "output.png_width",
                png_width,
                "16 to 8192 pixels",
            ));
        }
        let view = o.view.map_or(2, AxisName::index);
        if dim == Dim::Two && view != 2 {
            return Err(ScenarioError::invalid(
                "output.view",
                format!("{:?}", o.view),
                "\"z\" in 2D (the picture is the x-y plane)",
            ));
        }
        let output = OutputPlan {
            snapshot_every: o.snapshot_every,
            diagnostics_every,
            checkpoint_every: o.checkpoint_every,
            vtu: o.vtu,
            png: o.png,
            png_width,
            view,
        };

        if let Some(r) = &self.relax {
            if r.steps == 0 {
                return Err(ScenarioError::invalid(
                    "relax.steps",
                    0,
                    "at least 1 (or remove [relax])",
                ));
            }
            if r.damp_every == 0 {
                return Err(ScenarioError::invalid(
                    "relax.damp_every",
                    0,
                    "at least 1 step",
                ));
            }
        }

        // Kinds.
        if self.kinds.is_empty() || self.kinds.len() > MAX_KINDS {
            return Err(ScenarioError::invalid(
                "kinds",
                format!("{} kinds", self.kinds.len()),
                format!("1 to {MAX_KINDS} kinds"),
            ));
        }
        let mut kind_names: Vec<String> = Vec::new();
        let mut kinds = Vec::new();
        for (i, k) in self.kinds.iter().enumerate() {
            if k.name.is_empty() || kind_names.contains(&k.name) {
                return Err(ScenarioError::invalid(
                    format!("kinds[{i}].name"),
                    format!("{:?}", k.name),
                    "a non-empty name used by no other kind",
                ));
            }
            positive(&format!("kinds[{i}].mass"), k.mass)?;
            let eta = finite(&format!("kinds[{i}].viscosity"), k.viscosity)?;
            if eta < 0.0 {
                return Err(ScenarioError::invalid(
                    format!("kinds[{i}].viscosity"),
                    eta,
                    "a number >= 0",
                ));
            }
            kind_names.push(k.name.clone());
            kinds.push(Kind {
                mass: k.mass,
                viscosity: eta,
                mobile: k.mobile,
            });
        }
        let lookup = |key: String, name: &str| -> Result<u8, ScenarioError> {
            kind_names
                .iter()
                .position(|n| n == name)
                .map(|i| i as u8)
                .ok_or_else(|| {
                    ScenarioError::invalid(
                        key,
                        format!("{name:?}"),
                        format!("one of the kinds: {}", kind_names.join(", ")),
                    )
                })
        };
        let mut interactions: Vec<(u8, u8, f64)> = Vec::new();
        for (i, s) in self.interactions.iter().enumerate() {
            let a = lookup(format!("interactions[{i}].between[0]"), &s.between[0])?;
            let b = lookup(format!("interactions[{i}].between[1]"), &s.between[1])?;
            let st = finite(&format!("interactions[{i}].strength"), s.strength)?;
            if interactions
                .iter()
                .any(|&(x, y, _)| (x, y) == (a, b) || (x, y) == (b, a))
            {
                return Err(ScenarioError::invalid(
                    format!("interactions[{i}].between"),
                    format!("{:?}", s.between),
                    "each pair of kinds at most once",
                ));
            }
            interactions.push((a, b, st));
        }

        // Particles.
        if self.particles.is_empty() {
            return Err(ScenarioError::missing(
                "particles",
                "at least one [[particles]] fill",
            ));
        }
        let mut fills = Vec::new();
        let mut estimate: f64 = 0.0;
        for (i, f) in self.particles.iter().enumerate() {
            let key = format!("particles[{i}]");
            let kind = lookup(format!("{key}.kind"), &f.kind)?;
            let shape = shape(&cx, &domain, &format!("{key}.shape"), &f.shape)?;
            let method = match f.fill {
                FillKind::Lattice => {
                    unused(&format!("{key}.count"), &f.count, "fill = \"lattice\"")?;
                    unused(&format!("{key}.seed"), &f.seed, "fill = \"lattice\"")?;
                    let s = *cx.need(
                        &format!("{key}.spacing"),
                        &f.spacing,
                        "fill = \"lattice\" needs a spacing",
                    )?;
                    Method::Lattice(positive(&format!("{key}.spacing"), s)?)
                }
                FillKind::Random => {
                    unused(&format!("{key}.spacing"), &f.spacing, "fill = \"random\"")?;
                    let count = *cx.need(
                        &format!("{key}.count"),
                        &f.count,
                        "fill = \"random\" needs a count",
                    )?;
                    let seed = *cx.need(
                        &format!("{key}.seed"),
                        &f.seed,
                        "fill = \"random\" needs a seed (runs are reproducible)",
                    )?;
                    if count == 0 {
                        return Err(ScenarioError::invalid(
                            format!("{key}.count"),
                            0,
                            "at least 1",
                        ));
                    }
                    Method::Random { count, seed }
                }
            };
            let velocity = match &f.velocity {
                Some(v) => cx.vector(&format!("{key}.velocity"), v)?,
                None => DVec3::ZERO,
            };
            if velocity != DVec3::ZERO && !kinds[kind as usize].mobile {
                return Err(ScenarioError::invalid(
                    format!("{key}.velocity"),
                    fmt_vec(f.velocity.as_deref().unwrap_or(&[])),
                    "zero for a boundary (immobile) kind",
                ));
            }
            estimate += estimate_count(&shape, dim, &method);
            fills.push(Fill {
                kind,
                shape,
                method,
                velocity,
            });
        }

        // Walls.
        let mut walls = Vec::new();
        let mut beta_max: Option<f64> = None;
        for (i, w) in self.walls.iter().enumerate() {
            let key = format!("walls[{i}]");
            let k = |f: &str| format!("{key}.{f}");
            match w.kind {
                WallKind::Plane | WallKind::Cylinder => {
                    let what = if w.kind == WallKind::Plane {
                        "a plane"
                    } else {
                        "a cylinder"
                    };
                    unused(&k("kind"), &w.kind_name, what)?;
                    unused(&k("thickness"), &w.thickness, what)?;
                    unused(&k("spacing"), &w.spacing, what)?;
                    unused(&k("beta_max"), &w.beta_max, what)?;
                    let speed = finite(&k("speed"), w.speed.unwrap_or(0.0))?;
                    let start = finite(&k("start"), w.start.unwrap_or(0.0))?;
                    let stop = match w.stop {
                        Some(s) => finite(&k("stop"), s)?,
                        None if w.speed.is_some() => f64::MAX,
                        None => start,
                    };
                    if stop < start {
                        return Err(ScenarioError::invalid(
                            k("stop"),
                            stop,
                            format!("not before start = {start}"),
                        ));
                    }
                    if let Some(u) = w.until {
                        finite(&k("until"), u)?;
                    }
                    let motion = WallMotion { speed, start, stop };
                    if w.kind == WallKind::Plane {
                        unused(&k("center"), &w.center, what)?;
                        unused(&k("axis"), &w.axis, what)?;
                        unused(&k("radius"), &w.radius, what)?;
                        unused(&k("inside"), &w.inside, what)?;
                        let point = cx.vector(
                            &k("point"),
                            cx.need(&k("point"), &w.point, "a plane needs a point")?,
                        )?;
                        let normal = nonzero(
                            &k("normal"),
                            cx.vector(
                                &k("normal"),
                                cx.need(&k("normal"), &w.normal, "a plane needs a normal")?,
                            )?,
                        )?;
                        walls.push(WallDef::Plane {
                            plane: Plane {
                                point,
                                normal,
                                motion,
                            },
                            until: w.until,
                        });
                    } else {
                        unused(&k("point"), &w.point, what)?;
                        unused(&k("normal"), &w.normal, what)?;
                        let center = cx.vector(
                            &k("center"),
                            cx.need(&k("center"), &w.center, "a cylinder needs a center")?,
                        )?;
                        let axis = if dim == Dim::Three {
                            nonzero(
                                &k("axis"),
                                cx.vector(
                                    &k("axis"),
                                    cx.need(&k("axis"), &w.axis, "a 3D cylinder needs an axis")?,
                                )?,
                            )?
                        } else {
                            unused(&k("axis"), &w.axis, "a 2D circle (its axis is z)")?;
                            DVec3::Z
                        };
                        let radius = positive(
                            &k("radius"),
                            *cx.need(&k("radius"), &w.radius, "a cylinder needs a radius")?,
                        )?;
                        walls.push(WallDef::Cylinder {
                            cylinder: Cylinder {
                                center,
                                axis,
                                radius,
                                inside: w.inside.unwrap_or(true),
                                motion,
                            },
                            until: w.until,
                        });
                    }
                }
                WallKind::NoSlip => {
                    let what = "a no-slip wall";
                    for (f, set) in [
                        ("center", w.center.is_some()),
                        ("axis", w.axis.is_some()),
                        ("radius", w.radius.is_some()),
                        ("inside", w.inside.is_some()),
                        ("speed", w.speed.is_some()),
                        ("start", w.start.is_some()),
                        ("stop", w.stop.is_some()),
                        ("until", w.until.is_some()),
                        ("kind", w.kind_name.is_some()),
                        ("thickness", w.thickness.is_some()),
                        ("spacing", w.spacing.is_some()),
                    ] {
                        if set {
                            return Err(ScenarioError::invalid(
                                k(f),
                                "(set)",
                                format!("not used by {what}: remove it"),
                            ));
                        }
                    }
                    let point = cx.vector(
                        &k("point"),
                        cx.need(&k("point"), &w.point, "a no-slip wall needs a point")?,
                    )?;
                    let normal = nonzero(
                        &k("normal"),
                        cx.vector(
                            &k("normal"),
                            cx.need(&k("normal"), &w.normal, "a no-slip wall needs a normal")?,
                        )?,
                    )?;
                    if let Some(b) = w.beta_max {
                        if !(b.is_finite() && b >= 1.0) {
                            return Err(ScenarioError::invalid(
                                k("beta_max"),
                                b,
                                "a number >= 1 (Morris: 1.5)",
                            ));
                        }
                        if beta_max.is_some_and(|old| old != b) {
                            return Err(ScenarioError::invalid(
                                k("beta_max"),
                                b,
                                "the same on every no-slip wall",
                            ));
                        }
                        beta_max = Some(b);
                    }
                    walls.push(WallDef::NoSlip(NoSlipWall { point, normal }));
                }
                WallKind::Layer => {
                    let what = "a boundary layer";
                    for (f, set) in [
                        ("center", w.center.is_some()),
                        ("axis", w.axis.is_some()),
                        ("radius", w.radius.is_some()),
                        ("inside", w.inside.is_some()),
                        ("speed", w.speed.is_some()),
                        ("start", w.start.is_some()),
                        ("stop", w.stop.is_some()),
                        ("until", w.until.is_some()),
                        ("beta_max", w.beta_max.is_some()),
                    ] {
                        if set {
                            return Err(ScenarioError::invalid(
                                k(f),
                                "(set)",
                                format!("not used by {what}: remove it"),
                            ));
                        }
                    }
                    let name = cx.need(
                        &k("kind"),
                        &w.kind_name,
                        "a layer needs the kind of its boundary particles",
                    )?;
                    let kind = lookup(k("kind"), name)?;
                    if kinds[kind as usize].mobile {
                        return Err(ScenarioError::invalid(
                            k("kind"),
                            format!("{name:?}"),
                            "a boundary kind (mobile = false)",
                        ));
                    }
                    let point = cx.vector(
                        &k("point"),
                        cx.need(&k("point"), &w.point, "a layer needs a point")?,
                    )?;
                    let normal = cx.vector(
                        &k("normal"),
                        cx.need(&k("normal"), &w.normal, "a layer needs a normal")?,
                    )?;
                    let axes: Vec<usize> = (0..cx.n).filter(|&a| normal[a] != 0.0).collect();
                    if axes.len() != 1 {
                        return Err(ScenarioError::invalid(
                            k("normal"),
                            fmt_vec(w.normal.as_deref().unwrap_or(&[])),
                            "along one axis, e.g. [0, 1] or [0, 0, -1]",
                        ));
                    }
                    let a = axes[0];
                    let thickness = positive(
                        &k("thickness"),
                        *cx.need(
                            &k("thickness"),
                            &w.thickness,
                            "a layer needs a thickness (one kernel range fills the support)",
                        )?,
                    )?;
                    let spacing = positive(
                        &k("spacing"),
                        *cx.need(&k("spacing"), &w.spacing, "a layer needs a lattice spacing")?,
                    )?;
                    let (mut blo, mut bhi) = (domain.lo, domain.hi);
                    if normal[a] > 0.0 {
                        blo[a] = point[a] - thickness;
                        bhi[a] = point[a];
                    } else {
                        blo[a] = point[a];
                        bhi[a] = point[a] + thickness;
                    }
                    if dim == Dim::Two {
                        blo.z = 0.0;
                        bhi.z = 0.0;
                    }
                    if !periodic[a]
                        && (blo[a] < domain.lo[a] - 1e-9 || bhi[a] > domain.hi[a] + 1e-9)
                    {
                        return Err(ScenarioError::invalid(
                            k("thickness"),
                            thickness,
                            format!("a layer inside the domain: it spans [{}, {}) on axis {a}, the domain [{}, {})", blo[a], bhi[a], domain.lo[a], domain.hi[a]),
                        ));
                    }
                    let shape = Shape::Box { lo: blo, hi: bhi };
                    let method = Method::Lattice(spacing);
                    estimate += estimate_count(&shape, dim, &method);
                    fills.push(Fill {
                        kind,
                        shape,
                        method,
                        velocity: DVec3::ZERO,
                    });
                }
            }
        }
        if walls
            .iter()
            .filter(|w| matches!(w, WallDef::Plane { .. }))
            .count()
            > meniscus_core::walls::MAX_PLANES
        {
            return Err(ScenarioError::invalid(
                "walls",
                "too many planes",
                format!("at most {} planes", meniscus_core::walls::MAX_PLANES),
            ));
        }
        if walls
            .iter()
            .filter(|w| matches!(w, WallDef::Cylinder { .. }))
            .count()
            > meniscus_core::walls::MAX_CYLINDERS
        {
            return Err(ScenarioError::invalid(
                "walls",
                "too many cylinders",
                format!("at most {} cylinders", meniscus_core::walls::MAX_CYLINDERS),
            ));
        }
        if walls
            .iter()
            .filter(|w| matches!(w, WallDef::NoSlip(_)))
            .count()
            > meniscus_core::walls::MAX_NO_SLIP
        {
            return Err(ScenarioError::invalid(
                "walls",
                "too many no-slip walls",
                format!(
                    "at most {} no-slip walls",
                    meniscus_core::walls::MAX_NO_SLIP
                ),
            ));
        }
        if estimate > MAX_PARTICLES as f64 {
            return Err(ScenarioError::invalid(
                "particles",
                format!("about {estimate:.0} particles"),
                format!("at most {MAX_PARTICLES}: use a larger spacing"),
            ));
        }

        let experiment = Experiment {
            scenario: self.clone(),
            config,
            kind_names,
            kinds,
            interactions,
            walls,
            beta_max: beta_max.unwrap_or(1.5),
            fills,
            relax: self.relax.clone(),
            dt,
            end,
            output,
        };
        check_memory(&experiment, available_memory())?;
        Ok(experiment)
    }
}

/// Bytes the host's [`State`](crate::run::state::State) keeps per particle besides the core's
/// buffers: position, velocity and acceleration, kind and id.
pub const STATE_BYTES_PER_PARTICLE: usize = 3 * std::mem::size_of::<DVec3>() + 1 + 4;

/// About how many bytes a run of `exp` holds: its particles (the upper estimate of every
/// fill) times the core's buffers ([`Buffers::BYTES_PER_PARTICLE`]) and the host's state
/// ([`STATE_BYTES_PER_PARTICLE`]), plus the neighbour cells ([`Buffers::BYTES_PER_CELL`]).
///
/// [`Buffers::BYTES_PER_PARTICLE`]: meniscus_core::storage::Buffers::BYTES_PER_PARTICLE
/// [`Buffers::BYTES_PER_CELL`]: meniscus_core::storage::Buffers::BYTES_PER_CELL
pub fn memory_estimate(exp: &Experiment) -> u64 {
    use meniscus_core::storage::Buffers;
    let particles: f64 = exp
        .fills
        .iter()
        .map(|f| estimate_count(&f.shape, exp.config.dim, &f.method))
        .sum();
    let cells = exp.config.validate().map_or(0, |spec| spec.cells() + 1);
    let per_particle = (Buffers::BYTES_PER_PARTICLE + STATE_BYTES_PER_PARTICLE) as f64;
    // `as` saturates: an absurd estimate stays absurd rather than wrapping.
    (particles * per_particle + (cells * Buffers::BYTES_PER_CELL) as f64) as u64
}

/// The memory available to a new process: `MemAvailable` of `/proc/meminfo` in bytes, or
/// `None` where that cannot be read (not Linux).
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// Refuses `exp` when its [`memory_estimate`] exceeds `available` bytes (no check when
/// `available` is `None`), with both figures in GiB.
pub fn check_memory(exp: &Experiment, available: Option<u64>) -> Result<(), ScenarioError> {
    let Some(available) = available else {
        return Ok(());
    };
    let need = memory_estimate(exp);
    if need <= available {
        return Ok(());
    }
    let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
    Err(ScenarioError::invalid(
        "particles",
        format!("about {:.1} GiB of particles and cells", gib(need)),
        format!(
            "at most the {:.1} GiB of memory available: use a larger spacing, fewer particles \
             or a smaller domain",
            gib(available)
        ),
    ))
}

fn nonzero(key: &str, v: DVec3) -> Result<DVec3, ScenarioError> {
    if v.length_squared() > 0.0 {
        Ok(v)
    } else {
        Err(ScenarioError::invalid(
            key,
            "a zero vector",
            "a non-zero direction",
        ))
    }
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

fn shape(cx: &Ctx, domain: &Domain, key: &str, s: &ShapeSpec) -> Result<Shape, ScenarioError> {
    let k = |f: &str| format!("{key}.{f}");
    let shape = match s.kind {
        ShapeKind::Box => {
            let what = "type = \"box\"";
            unused(&k("center"), &s.center, what)?;
            unused(&k("radius"), &s.radius, what)?;
            unused(&k("axis"), &s.axis, what)?;
            unused(&k("from"), &s.from, what)?;
            unused(&k("to"), &s.to, what)?;
            let lo = cx.vector(&k("lo"), cx.need(&k("lo"), &s.lo, "a box needs lo")?)?;
            let hi = cx.vector(&k("hi"), cx.need(&k("hi"), &s.hi, "a box needs hi")?)?;
            for a in 0..cx.n {
                if hi[a] <= lo[a] {
                    return Err(ScenarioError::invalid(
                        format!("{key}.hi[{a}]"),
                        hi[a],
                        format!("greater than lo[{a}] = {}", lo[a]),
                    ));
                }
            }
            Shape::Box { lo, hi }
        }
        ShapeKind::Sphere | ShapeKind::Disc => {
            let what = if s.kind == ShapeKind::Sphere {
                "a sphere"
            } else {
                "a disc"
            };
            if s.kind == ShapeKind::Sphere && cx.dim == Dim::Two {
                return Err(ScenarioError::invalid(
                    k("type"),
                    "\"sphere\"",
                    "\"disc\" in 2D",
                ));
            }
            if s.kind == ShapeKind::Disc && cx.dim == Dim::Three {
                return Err(ScenarioError::invalid(
                    k("type"),
                    "\"disc\"",
                    "\"sphere\" in 3D",
                ));
            }
            unused(&k("lo"), &s.lo, what)?;
            unused(&k("hi"), &s.hi, what)?;
            unused(&k("axis"), &s.axis, what)?;
            unused(&k("from"), &s.from, what)?;
            unused(&k("to"), &s.to, what)?;
            let center = cx.vector(
                &k("center"),
                cx.need(&k("center"), &s.center, "a ball needs a center")?,
            )?;
            let radius = positive(
                &k("radius"),
                *cx.need(&k("radius"), &s.radius, "a ball needs a radius")?,
            )?;
            Shape::Ball { center, radius }
        }
        ShapeKind::Slab => {
            let what = "type = \"slab\"";
            unused(&k("lo"), &s.lo, what)?;
            unused(&k("hi"), &s.hi, what)?;
            unused(&k("center"), &s.center, what)?;
            unused(&k("radius"), &s.radius, what)?;
            let axis = cx
                .need(&k("axis"), &s.axis, "a slab needs an axis")?
                .index();
            if axis >= cx.n {
                return Err(ScenarioError::invalid(
                    k("axis"),
                    "\"z\"",
                    "\"x\" or \"y\" in 2D",
                ));
            }
            let from = finite(
                &k("from"),
                *cx.need(&k("from"), &s.from, "a slab needs from")?,
            )?;
            let to = finite(&k("to"), *cx.need(&k("to"), &s.to, "a slab needs to")?)?;
            if to <= from {
                return Err(ScenarioError::invalid(
                    k("to"),
                    to,
                    format!("greater than from = {from}"),
                ));
            }
            let (mut lo, mut hi) = (domain.lo, domain.hi);
            lo[axis] = from;
            hi[axis] = to;
            if cx.dim == Dim::Two {
                lo.z = 0.0;
                hi.z = 0.0;
            }
            Shape::Box { lo, hi }
        }
    };
    // Inside the domain on every axis: on a periodic one the points beyond it would wrap
    // onto those inside (a box to 80.5 in a 12-wide box stacks 45 copies of the fill).
    let (lo, hi) = shape.bounds();
    for a in 0..cx.n {
        let below = lo[a] < domain.lo[a] - 1e-9;
        if below || hi[a] > domain.hi[a] + 1e-9 {
            let (field, value) = match s.kind {
                ShapeKind::Box if below => ("lo", fmt_vec(s.lo.as_deref().unwrap_or(&[]))),
                ShapeKind::Box => ("hi", fmt_vec(s.hi.as_deref().unwrap_or(&[]))),
                ShapeKind::Slab if below => ("from", lo[a].to_string()),
                ShapeKind::Slab => ("to", hi[a].to_string()),
                ShapeKind::Sphere | ShapeKind::Disc => {
                    ("radius", s.radius.unwrap_or_default().to_string())
                }
            };
            return Err(ScenarioError::invalid(
                k(field),
                value,
                format!(
                    "a shape inside the domain: it spans [{}, {}] on {}, the domain [{}, {}]",
                    lo[a],
                    hi[a],
                    ["x", "y", "z"][a],
                    domain.lo[a],
                    domain.hi[a]
                ),
            ));
        }
    }
    Ok(shape)
}
