//! Scenario files: one TOML file describes a whole experiment (see `examples/scenarios/`).
//!
//! This module is the file's schema, read with serde and `deny_unknown_fields` everywhere, so a
//! misspelt key is an error rather than a silent default. Vectors (`lo`, `gravity`, `center`,
//! ...) have one number per dimension. [`crate::scenario::check`] turns a [`Scenario`] into a checked
//! [`crate::scenario::check::Experiment`] before anything runs; a rejected value is named by its key,
//! its value and what is allowed.
//!
//! The physics parameters map onto MODEL.md: `eos` is the van der Waals law \[10\] by meaning
//! (`attraction` ā, `covolume` b̄; the paper's ᾱ2 and ᾱ1 under the default reading), `kinds`
//! carry mass and viscosity for \[8\]-\[9\], `interactions` are the strengths `s_ij` of \[11\],
//! `kernel.range` is the quintic kernel's support `3h` \[5\], and `walls` are the reflecting,
//! no-slip \[13\] and boundary-particle treatments of "Boundaries".
//!
//! **Two forms.** A file is either the particle format above ([`Scenario`]) or, when it has
//! an `[invasion]` table, a fracture invasion (MODEL.md experiment 3, [`InvasionScenario`]):
//! `name`, `description` and `[invasion]` holding the fields of
//! [`crate::fracture::invasion::InvasionConfig`] (with `[invasion.fracture]`,
//! `[invasion.fluid]` and, for two fluids, `[invasion.resident]`). [`ScenarioFile`] reads
//! either; `meniscus run` runs the one it finds.

pub mod builtin;
pub mod check;
pub mod setup;

use crate::error::ScenarioError;
use crate::fracture::invasion::InvasionConfig;
use serde::{Deserialize, Serialize};

/// One experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name (used for the output folder and files).
    pub name: String,
    /// One line of what it shows.
    pub description: String,
    /// 2 or 3.
    pub dim: u8,
    /// Body force per unit mass, one number per dimension (default zero).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<Vec<f64>>,
    /// The box.
    pub domain: DomainSpec,
    /// The kernel (default: range 1, the unit of length).
    #[serde(default)]
    pub kernel: KernelSpec,
    /// Equation of state \[10\].
    pub eos: EosSpec,
    /// Time step and end.
    pub time: TimeSpec,
    /// Output cadence.
    pub output: OutputSpec,
    /// An optional relaxation phase before the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relax: Option<RelaxSpec>,
    /// Particle kinds.
    pub kinds: Vec<KindSpec>,
    /// Pairwise strengths `s_ij` \[11\] by kind names (unlisted pairs: 0).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub interactions: Vec<InteractionSpec>,
    /// Initial particles.
    pub particles: Vec<FillSpec>,
    /// Walls.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub walls: Vec<WallSpec>,
}

/// The box `[lo, hi)` and its periodic axes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    /// Lower corner.
    pub lo: Vec<f64>,
    /// Upper corner.
    pub hi: Vec<f64>,
    /// Periodicity per axis.
    pub periodic: Vec<bool>,
}

/// The kernel's support `3h` \[5\].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KernelSpec {
    /// The support radius `3h` (1 in the paper's units).
    pub range: f64,
    /// The pair lists' skin, a length (0, the default: search the cells at every step):
    /// lists of the partners within `range + skin` kept until a particle has moved half of
    /// it (MODEL.md, "Neighbour search"; about `0.1 range` is a good choice). Only
    /// one-process runs keep lists, and a periodic axis shorter than `2.5 (range + skin)`
    /// gets a smaller skin, with a note; results differ from a run without in the last bits.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub skin: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl Default for KernelSpec {
    fn default() -> Self {
        KernelSpec {
            range: 1.0,
            skin: 0.0,
        }
    }
}

/// Van der Waals constants \[10\], named by meaning.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EosSpec {
    /// `k̄T`.
    pub kt: f64,
    /// The attraction `ā`.
    pub attraction: f64,
    /// The co-volume `b̄`.
    pub covolume: f64,
    /// Start of the tangent continuation as a fraction of `1/b̄` (default 0.95).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limit_fraction: Option<f64>,
}

/// Time step and end of the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// A fixed time step (give this or `auto_dt`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Morris's limits \[14\]-\[15\], scaled by `safety`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub auto_dt: Option<AutoDtSpec>,
    /// Simulated end time (give this or `steps`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_time: Option<f64>,
    /// Number of steps (give this or `end_time`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<u64>,
}

/// An automatic time step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AutoDtSpec {
    /// Fraction of the smallest Morris limit, in `(0, 1]`.
    pub safety: f64,
    /// Re-evaluate every this many steps (0: once, at the start).
    #[serde(default)]
    pub every: u64,
}

/// What is written and how often.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// A snapshot (VTU and PNG) every this many steps, and at the start and end.
    pub snapshot_every: u64,
    /// A `diagnostics.csv` row every this many steps (default: `snapshot_every`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diagnostics_every: Option<u64>,
    /// A checkpoint every this many steps (0: only at the end).
    #[serde(default)]
    pub checkpoint_every: u64,
    /// Write VTU snapshots (default true).
    #[serde(default = "yes")]
    pub vtu: bool,
    /// Write PNG pictures (default true).
    #[serde(default = "yes")]
    pub png: bool,
    /// Picture width in pixels (default 640).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub png_width: Option<u32>,
    /// The axis a 3D picture looks along: "x", "y" or "z" (default "z").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub view: Option<AxisName>,
    /// A `shape.csv` row (the condensed fluid's centre and gyration tensor) every this many
    /// steps (default: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape_every: Option<u64>,
    /// The density above which a mobile particle counts in `shape.csv` (default: half the
    /// largest density at the time).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape_density: Option<f64>,
}

fn yes() -> bool {
    true
}

/// A relaxation phase: steps with velocities zeroed now and then, after which the clock is
/// reset to zero.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RelaxSpec {
    /// Steps to relax.
    pub steps: u64,
    /// Zero every velocity every this many steps.
    pub damp_every: u64,
}

/// A particle kind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KindSpec {
    /// Its name (used by `interactions`, `particles` and `walls`).
    pub name: String,
    /// Particle mass (default 1).
    #[serde(default = "one")]
    pub mass: f64,
    /// Dynamic viscosity `η`.
    pub viscosity: f64,
    /// Fluid (true) or immobile boundary particles (false).
    pub mobile: bool,
}

fn one() -> f64 {
    1.0
}

/// `between`: exactly two names (a third is refused, not dropped).
fn two_names<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[String; 2], D::Error> {
    let names: Vec<String> = Vec::deserialize(d)?;
    <[String; 2]>::try_from(names).map_err(|names| {
        serde::de::Error::custom(format!(
            "`between` names {} kinds ({names:?}): give exactly two, e.g. [\"liquid\", \"wall\"]",
            names.len()
        ))
    })
}

/// One entry of the interaction matrix.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InteractionSpec {
    /// The two kinds (may be the same).
    #[serde(deserialize_with = "two_names")]
    pub between: [String; 2],
    /// `s_ij`.
    pub strength: f64,
}

/// An axis name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AxisName {
    /// x.
    X,
    /// y.
    Y,
    /// z.
    Z,
}

impl AxisName {
    /// 0, 1 or 2.
    pub fn index(self) -> usize {
        match self {
            AxisName::X => 0,
            AxisName::Y => 1,
            AxisName::Z => 2,
        }
    }
}

/// How a shape is filled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FillKind {
    /// A square or cubic lattice of `spacing`.
    Lattice,
    /// `count` points drawn uniformly with `seed`.
    Random,
}

/// A shape's type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShapeKind {
    /// Axis-aligned box: `lo`, `hi`.
    Box,
    /// Ball in 3D: `center`, `radius`.
    Sphere,
    /// Ball in 2D: `center`, `radius`.
    Disc,
    /// The domain between `from` and `to` along `axis`.
    Slab,
}

/// A region. Which fields are needed depends on `type`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeSpec {
    /// box, sphere, disc or slab.
    #[serde(rename = "type")]
    pub kind: ShapeKind,
    /// Box: lower corner.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lo: Option<Vec<f64>>,
    /// Box: upper corner.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hi: Option<Vec<f64>>,
    /// Sphere or disc: centre.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<Vec<f64>>,
    /// Sphere or disc: radius.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Slab: its axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<AxisName>,
    /// Slab: start along the axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<f64>,
    /// Slab: end along the axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<f64>,
}

/// A fill of a shape with particles of one kind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FillSpec {
    /// The kind's name.
    pub kind: String,
    /// lattice or random.
    pub fill: FillKind,
    /// Lattice spacing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing: Option<f64>,
    /// Random: number of particles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<u64>,
    /// Random: seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Initial velocity (default rest).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// The region.
    pub shape: ShapeSpec,
}

/// A wall's type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallKind {
    /// A reflecting plane (bounce-back): `point`, `normal` into the fluid, optional motion.
    Plane,
    /// A reflecting cylinder (a circle in 2D): `center`, `axis` (3D), `radius`, `inside`.
    Cylinder,
    /// A Morris no-slip wall \[13\]: `point`, `normal` into the fluid (boundary particles beyond
    /// it get the artificial velocity in the viscous term).
    NoSlip,
    /// A layer of boundary particles of `kind` on the solid side of the plane `point`,
    /// `normal` (axis-aligned), `thickness` deep, on a lattice of `spacing`.
    Layer,
}

/// A wall. Which fields are needed depends on `type`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// plane, cylinder, no-slip or layer.
    #[serde(rename = "type")]
    pub kind: WallKind,
    /// Plane, no-slip, layer: a point of the surface.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<Vec<f64>>,
    /// Plane, no-slip, layer: the normal towards the fluid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<Vec<f64>>,
    /// Cylinder: a point of the axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<Vec<f64>>,
    /// Cylinder: the axis direction (3D only; 2D circles lie in the plane).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<Vec<f64>>,
    /// Cylinder: radius at time 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Cylinder: fluid inside (default true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inside: Option<bool>,
    /// Plane, cylinder: speed of the motion (along the normal, or of the radius).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// Plane, cylinder: when the motion starts (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
    /// Plane, cylinder: when the motion stops (default: never).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop: Option<f64>,
    /// Plane, cylinder: removed once the time reaches this (default: never).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub until: Option<f64>,
    /// Layer: the boundary kind's name.
    #[serde(rename = "kind", default, skip_serializing_if = "Option::is_none")]
    pub kind_name: Option<String>,
    /// Layer: depth on the solid side.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness: Option<f64>,
    /// Layer: lattice spacing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing: Option<f64>,
    /// No-slip: Morris's cap β_max (default 1.5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta_max: Option<f64>,
}

impl WallSpec {
    /// A wall of `kind` with every optional field empty.
    pub fn empty(kind: WallKind) -> Self {
        WallSpec {
            kind,
            point: None,
            normal: None,
            center: None,
            axis: None,
            radius: None,
            inside: None,
            speed: None,
            start: None,
            stop: None,
            until: None,
            kind_name: None,
            thickness: None,
            spacing: None,
            beta_max: None,
        }
    }
}

/// Reads `T` from TOML text; a schema error names the dotted key (`kinds\[0\].viscosity`)
/// before toml's message, which shows the line and what was expected.
fn parse<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, ScenarioError> {
    let de = toml::Deserializer::parse(text).map_err(|e| ScenarioError::Parse(e.to_string()))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner().to_string();
        if path.is_empty() || path == "." {
            ScenarioError::Parse(inner)
        } else {
            ScenarioError::Parse(format!("at `{path}`: {inner}"))
        }
    })
}

/// Whether TOML text has a top-level `invasion` key (false for text that is not TOML).
/// Only the document's structure is read, not its values, so an out-of-range number inside
/// `[invasion]` (`relax_steps = 99999999999999999999`) still makes it an invasion, and the
/// schema error then names the key.
fn has_invasion(text: &str) -> bool {
    toml::de::DeTable::parse(text)
        .is_ok_and(|t| t.get_ref().keys().any(|k| k.get_ref() == "invasion"))
}

impl Scenario {
    /// Reads a scenario from TOML text (syntax and schema only; see [`crate::scenario::check`]).
    /// A schema error names the dotted key (`kinds\[0\].viscosity`) before toml's message,
    /// which shows the line and what was expected. Text with an `[invasion]` table is
    /// refused with a pointer to [`ScenarioFile`] (`meniscus run` runs it).
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        if has_invasion(text) {
            return Err(ScenarioError::Parse(
                "at `invasion`: this file describes a fracture invasion, not particles: run it \
                 with `meniscus run FILE` (only the particle format can be loaded here)"
                    .into(),
            ));
        }
        parse(text)
    }

    /// The scenario as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# cannot serialise: {e}\n"))
    }
}

/// A fracture invasion described by a file: the paper's experiment 3 (fill, relax, freeze
/// the walls, constant-head inlet, gravity along `+x`, outflow sink) over the fields of
/// [`InvasionConfig`]. `threads` and `out` are optional there (the command line's
/// `--threads` and `--out` win).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InvasionScenario {
    /// Short name (the output folder).
    pub name: String,
    /// One line of what it shows.
    pub description: String,
    /// The experiment's set-up.
    pub invasion: InvasionConfig,
    /// Its phases, with their operators and observers (absent: those the `[invasion]` keys
    /// expand to, [`crate::experiment::expand`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phases: Option<Vec<crate::experiment::PhaseSpec>>,
}

impl InvasionScenario {
    /// Reads an invasion scenario from TOML text (syntax and schema; see
    /// [`InvasionScenario::validate`]). An unknown top-level key says which keys the form
    /// has; an unknown key in `[invasion]` lists the allowed ones.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        parse(text).map_err(|e| match e {
            ScenarioError::Parse(m)
                if m.starts_with("at `")
                    && !m[4..].split('`').next().unwrap_or("").contains(['.', '['])
                    && m.contains("unknown field") =>
            {
                ScenarioError::Parse(format!(
                    "{m}; a file with an [invasion] table describes a fracture invasion and \
                     holds only `name`, `description`, `[invasion]` and `[[phases]]` (move the key into \
                     [invasion] or remove it)"
                ))
            }
            other => other,
        })
    }

    /// The scenario as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# cannot serialise: {e}\n"))
    }
}

/// A scenario file of either form.
#[derive(Clone, Debug, PartialEq)]
pub enum ScenarioFile {
    /// The particle format ([`Scenario`]): run by [`crate::run::run`].
    Particles(Scenario),
    /// A fracture invasion: run by [`crate::fracture::invasion::run`].
    Invasion(InvasionScenario),
}

impl ScenarioFile {
    /// Reads either form: an `[invasion]` table makes it an invasion.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        if has_invasion(text) {
            InvasionScenario::from_toml(text).map(ScenarioFile::Invasion)
        } else {
            Scenario::from_toml(text).map(ScenarioFile::Particles)
        }
    }

    /// The scenario's name.
    pub fn name(&self) -> &str {
        match self {
            ScenarioFile::Particles(s) => &s.name,
            ScenarioFile::Invasion(s) => &s.name,
        }
    }

    /// The scenario as TOML.
    pub fn to_toml(&self) -> String {
        match self {
            ScenarioFile::Particles(s) => s.to_toml(),
            ScenarioFile::Invasion(s) => s.to_toml(),
        }
    }
}

/// Applies `--set KEY=VALUE` overrides to scenario TOML `text` and returns the new text.
/// `KEY` is a dotted path as the file spells it (`invasion.g`, `time.end_time`,
/// `kinds\[0\].viscosity`); every part but the last must exist in the file, the last may be
/// new (an optional key). An entry of an array of tables is picked by its index from 0
/// (`phases\[1\].steps`) or by its `name`, or for entries without one its `type`
/// (`phases.invade.steps`, `phases.invade.operators.pool.every`,
/// `phases.invade.observers.pictures.steps`): an unknown name lists the names there are,
/// and two entries of one type ask for the index form. `VALUE` is read as a TOML value
/// (`0.01`, `true`, `[1, 2]`, `"text"`) and, failing that, as a string. The result is then
/// read and checked exactly like a file, so a wrong type or range is named by its key.
///
/// In a file with `[[phases]]`, the keys of `[invasion]` that the phases replace
/// ([`crate::experiment::REPLACED_BY_PHASES`]: `invasion.steps`, ...) are refused, the error
/// naming the phases' keys to set instead (`phases.invade.steps`).
pub fn with_overrides(text: &str, sets: &[String]) -> Result<String, ScenarioError> {
    if sets.is_empty() {
        return Ok(text.to_string());
    }
    let mut doc: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| ScenarioError::Parse(e.to_string()))?;
    for set in sets {
        let bad = |why: String| ScenarioError::Parse(format!("--set {set}: {why}"));
        let (key, value) = set
            .split_once('=')
            .ok_or_else(|| bad("give KEY=VALUE, e.g. --set invasion.g=0.0001".into()))?;
        let (key, raw) = (key.trim(), value.trim());
        if set.contains(['\n', '\r']) {
            return Err(bad(
                "the override holds a line break: give one KEY=VALUE per --set".into(),
            ));
        }
        replaced_by_phases(&doc, key, raw).map_err(bad)?;
        let value: toml::Value = match format!("v = {raw}").parse::<toml::Table>() {
            Ok(mut t) => t
                .remove("v")
                .unwrap_or(toml::Value::String(raw.to_string())),
            Err(_) => toml::Value::String(raw.to_string()),
        };
        let parts: Vec<&str> = key.split('.').collect();
        if parts.iter().any(|p| p.is_empty()) {
            return Err(bad(format!("`{key}` is not a dotted key")));
        }
        set_path(&mut doc, &parts, value).map_err(bad)?;
    }
    toml::to_string(&doc).map_err(|e| ScenarioError::Parse(format!("--set: {e}")))
}

/// Sets the value at the dotted path `parts` of `doc` (see [`with_overrides`]).
fn set_path(doc: &mut toml::Table, parts: &[&str], value: toml::Value) -> Result<(), String> {
    let mut table = doc;
    let mut path = String::new();
    let mut i = 0;
    while i < parts.len() {
        let part = parts[i];
        let (name, index) = match part.split_once('[') {
            Some((n, rest)) => {
                let idx = rest
                    .strip_suffix(']')
                    .and_then(|r| r.parse::<usize>().ok())
                    .ok_or_else(|| format!("`{part}` is not NAME[INDEX]"))?;
                (n, Some(idx))
            }
            None => (part, None),
        };
        let here = if path.is_empty() {
            part.to_string()
        } else {
            format!("{path}.{part}")
        };
        let last = i + 1 == parts.len();
        if last && index.is_none() {
            table.insert(name.to_string(), value);
            return Ok(());
        }
        let known = table.keys().cloned().collect::<Vec<_>>().join(", ");
        let entry = table.get_mut(name).ok_or_else(|| {
            format!(
                "there is no `{here}` in the scenario{}",
                if path.is_empty() {
                    format!(" (its top-level keys: {known})")
                } else {
                    format!(" (`{path}` holds: {known})")
                }
            )
        })?;
        let (entry, here) = match index {
            Some(k) => {
                let arr = entry
                    .as_array_mut()
                    .ok_or_else(|| format!("`{name}` is not an array"))?;
                let len = arr.len();
                let item = arr.get_mut(k).ok_or_else(|| {
                    format!("`{name}` has {len} entries, so `{part}` does not exist")
                })?;
                if last {
                    *item = value;
                    return Ok(());
                }
                (item, here)
            }
            None if entry
                .as_array()
                .is_some_and(|a| a.iter().all(|v| v.is_table())) =>
            {
                // An array of tables: the next part picks an entry by its name or type.
                let toml::Value::Array(arr) = entry else {
                    return Err(format!("`{here}` is not a list"));
                };
                let label = parts[i + 1];
                let k = pick(arr, &here, label)?;
                i += 1;
                let item = &mut arr[k];
                if i + 1 == parts.len() {
                    *item = value;
                    return Ok(());
                }
                (item, format!("{here}.{label}"))
            }
            None => (entry, here),
        };
        if entry.is_array() {
            return Err(format!(
                "`{here}` is a list: pick an entry by its index from 0, as `{here}[0]`"
            ));
        }
        table = entry
            .as_table_mut()
            .ok_or_else(|| format!("`{here}` is a value, not a table"))?;
        path = here;
        i += 1;
    }
    Ok(())
}

/// What an entry of an array of tables is picked by: its `name`, or failing that its `type`.
fn label_of(v: &toml::Value) -> Option<(&'static str, &str)> {
    let t = v.as_table()?;
    match t.get("name").and_then(toml::Value::as_str) {
        Some(n) => Some(("name", n)),
        None => t
            .get("type")
            .and_then(toml::Value::as_str)
            .map(|n| ("type", n)),
    }
}

/// The index of the entry of `arr` (the list at `list`) whose name or type is `label`.
fn pick(arr: &[toml::Value], list: &str, label: &str) -> Result<usize, String> {
    let hits: Vec<usize> = (0..arr.len())
        .filter(|&k| label_of(&arr[k]).is_some_and(|(_, l)| l == label))
        .collect();
    match hits.as_slice() {
        [k] => Ok(*k),
        [] => {
            if label.parse::<usize>().is_ok() {
                return Err(format!(
                    "`{list}` is a list: pick an entry by its index as `{list}[{label}]`, or by \
                     its name or type"
                ));
            }
            let labels: Vec<(&str, &str)> = arr.iter().filter_map(label_of).collect();
            if labels.is_empty() {
                return Err(format!(
                    "`{list}` is a list whose entries have no `name` or `type`: pick one by its \
                     index from 0, as `{list}[0]`"
                ));
            }
            let by = if labels.iter().all(|(by, _)| *by == "type") {
                "of type"
            } else if labels.iter().all(|(by, _)| *by == "name") {
                "named"
            } else {
                "named or of type"
            };
            let names: Vec<&str> = labels.iter().map(|(_, l)| *l).collect();
            Err(format!(
                "`{list}` has no entry {by} `{label}`: give one of {}, or an index from 0 \
                 (`{list}[0]`)",
                names
                    .iter()
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        }
        many => {
            let by = label_of(&arr[many[0]]).map_or("type", |(by, _)| by);
            let by = if by == "name" { "named" } else { "of type" };
            Err(format!(
                "`{list}` has {} entries {by} `{label}`, so `{list}.{label}` is ambiguous: pick \
                 one by its index, as {}",
                many.len(),
                many.iter()
                    .map(|k| format!("`{list}[{k}]`"))
                    .collect::<Vec<_>>()
                    .join(" or ")
            ))
        }
    }
}

/// Refuses `--set invasion.KEY=VALUE` for a `KEY` that `[[phases]]` replace when `doc` lists
/// them (set, it would change nothing), naming the phases' keys to set instead.
fn replaced_by_phases(doc: &toml::Table, key: &str, value: &str) -> Result<(), String> {
    let Some(field) = key.strip_prefix("invasion.") else {
        return Ok(());
    };
    if !crate::experiment::REPLACED_BY_PHASES.contains(&field) {
        return Ok(());
    }
    let Some(phases) = doc.get("phases").and_then(toml::Value::as_array) else {
        return Ok(());
    };
    let tables: Vec<&toml::Table> = phases.iter().filter_map(toml::Value::as_table).collect();
    let str_of =
        |t: &toml::Table, k: &str| t.get(k).and_then(toml::Value::as_str).map(String::from);
    // A phase's path: by its name where that picks it, else by its index.
    let phase_path = |i: usize| {
        let name = str_of(tables[i], "name").unwrap_or_default();
        let unique = tables
            .iter()
            .filter(|t| str_of(t, "name").as_deref() == Some(name.as_str()))
            .count()
            == 1;
        if unique && !name.is_empty() && !name.contains(['.', '[', ']', '=', ' ']) {
            format!("phases.{name}")
        } else {
            format!("phases[{i}]")
        }
    };
    // The phase that imposes the fracture: the fill is relaxed in it, the invasion follows.
    let imposed = tables
        .iter()
        .position(|t| str_of(t, "leave").as_deref() == Some("impose-fracture"));
    let relax: Vec<usize> = imposed.into_iter().collect();
    let after: Vec<usize> = (imposed.map_or(0, |k| k + 1)..tables.len()).collect();
    // The entries of a phase's `operators` or `observers` of these types, with their paths.
    let entries = |i: usize, list: &str, types: &[&str], leaf: &str| -> Vec<String> {
        let items: Vec<Option<String>> = tables[i]
            .get(list)
            .and_then(toml::Value::as_array)
            .map(|a| {
                a.iter()
                    .map(|v| v.as_table().and_then(|t| str_of(t, "type")))
                    .collect()
            })
            .unwrap_or_default();
        items
            .iter()
            .enumerate()
            .filter_map(|(j, ty)| {
                let ty = ty.as_deref()?;
                types.contains(&ty).then(|| {
                    let once = items.iter().filter(|t| t.as_deref() == Some(ty)).count() == 1;
                    if once {
                        format!("{}.{list}.{ty}.{leaf}", phase_path(i))
                    } else {
                        format!("{}.{list}[{j}].{leaf}", phase_path(i))
                    }
                })
            })
            .collect()
    };
    let (targets, all, what): (Vec<String>, bool, &str) = match field {
        "relax_steps" => (
            relax
                .iter()
                .map(|&i| format!("{}.steps", phase_path(i)))
                .collect(),
            false,
            "phase that imposes the fracture (leave = \"impose-fracture\")",
        ),
        "relax_damping" => (
            relax
                .iter()
                .flat_map(|&i| entries(i, "operators", &["damping"], "factor"))
                .collect(),
            true,
            "`damping` operator in the phase that imposes the fracture",
        ),
        "steps" => (
            after
                .iter()
                .map(|&i| format!("{}.steps", phase_path(i)))
                .collect(),
            false,
            "phase after the one that imposes the fracture",
        ),
        "record_every" => (
            after
                .iter()
                .flat_map(|&i| entries(i, "observers", &["fronts", "diagnostics"], "every"))
                .collect(),
            true,
            "`fronts` or `diagnostics` observer",
        ),
        "picture_steps" => (
            after
                .iter()
                .flat_map(|&i| entries(i, "observers", &["pictures", "snapshots"], "steps"))
                .collect(),
            true,
            "`pictures` or `snapshots` observer",
        ),
        _ => (
            after
                .iter()
                .flat_map(|&i| {
                    entries(
                        i,
                        "operators",
                        &["sink", "leaks", "pool", "balance"],
                        "every",
                    )
                })
                .collect(),
            true,
            "`sink`, `leaks`, `pool` or `balance` operator",
        ),
    };
    let head = format!(
        "`{key}` is set per phase in this scenario, whose [[phases]] replace it (set here it \
         would change nothing)"
    );
    if targets.is_empty() {
        return Err(format!(
            "{head}, and it has no {what} to set instead: add one to its [[phases]] \
             (`meniscus scenario NAME` prints them)"
        ));
    }
    let sets: Vec<String> = targets
        .iter()
        .map(|t| format!("--set {t}={value}"))
        .collect();
    Err(format!(
        "{head}: use {}",
        sets.join(if all { " " } else { " or " })
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(text: &str, s: &str) -> Result<InvasionScenario, String> {
        with_overrides(text, &[s.to_string()])
            .and_then(|t| InvasionScenario::from_toml(&t))
            .map_err(|e| e.to_string())
    }

    fn imbibition() -> &'static str {
        builtin::text("imbibition-slit").unwrap_or_default()
    }

    #[test]
    fn an_entry_of_an_array_of_tables_is_picked_by_name_or_type() {
        let text = imbibition();
        let s = set(text, "phases.imbibe.steps=10").unwrap();
        let p = s.phases.clone().unwrap();
        assert_eq!((p[0].steps, p[1].steps, p[2].steps), (1000, 10, 1200));
        let s = set(text, "phases.imbibe.operators.pool.every=5").unwrap();
        let p = s.phases.unwrap();
        assert_eq!(
            p[1].operators[3],
            crate::experiment::OperatorSpec::Pool { every: 5 }
        );
        let s = set(text, "phases.release.observers.pictures.steps=[0, 100]").unwrap();
        let p = s.phases.unwrap();
        assert_eq!(
            p[2].observers[2],
            crate::experiment::ObserverSpec::Pictures {
                steps: vec![0, 100]
            }
        );
        // The index form as before, and both mixed.
        let s = set(text, "phases[1].steps=7").unwrap();
        assert_eq!(s.phases.unwrap()[1].steps, 7);
        let s = set(text, "phases[0].operators.damping.factor=0.5").unwrap();
        assert_eq!(
            s.phases.unwrap()[0].operators[0],
            crate::experiment::OperatorSpec::Damping {
                factor: 0.5,
                every: 1
            }
        );
        // A whole entry, by name.
        let s = set(
            text,
            "phases.relax.operators.damping={ type = \"damping\", factor = 0.9 }",
        )
        .unwrap();
        assert_eq!(
            s.phases.unwrap()[0].operators[0],
            crate::experiment::OperatorSpec::Damping {
                factor: 0.9,
                every: 1
            }
        );
    }

    #[test]
    fn a_wrong_name_or_type_names_the_ones_there_are() {
        let text = imbibition();
        let e = set(text, "phases.invade.steps=10").unwrap_err();
        assert!(
            e.contains("`phases` has no entry named `invade`")
                && e.contains("`relax`, `imbibe`, `release`")
                && e.contains("`phases[0]`"),
            "{e}"
        );
        let e = set(text, "phases.imbibe.operators.damping.every=2").unwrap_err();
        assert!(
            e.contains("`phases.imbibe.operators` has no entry of type `damping`")
                && e.contains("`bounces`, `sink`, `leaks`, `pool`, `balance`"),
            "{e}"
        );
        let e = set(text, "phases.1.steps=10").unwrap_err();
        assert!(e.contains("`phases[1]`"), "{e}");
        // A list of values, not of tables: the index form.
        let e = set(text, "invasion.fracture.shift.x=1").unwrap_err();
        assert!(e.contains("`invasion.fracture.shift[0]`"), "{e}");
        // Two entries of one type: the index form, with both indices.
        let two = "[[walls]]\ntype = \"plane\"\npoint = [0.0]\n\n\
                   [[walls]]\ntype = \"plane\"\npoint = [1.0]\n\n\
                   [[walls]]\ntype = \"cylinder\"\n";
        let e = with_overrides(two, &["walls.plane.point=[2.0]".to_string()])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`walls` has 2 entries of type `plane`")
                && e.contains("`walls[0]` or `walls[1]`"),
            "{e}"
        );
        let t = with_overrides(two, &["walls.cylinder.radius=2.0".to_string()]).unwrap();
        assert!(t.contains("radius = 2.0"), "{t}");
    }

    #[test]
    fn a_key_the_phases_replace_names_the_phases_keys() {
        let text = imbibition();
        for (key, needles) in [
            (
                "invasion.steps=10",
                &[
                    "`invasion.steps` is set per phase in this scenario",
                    "use --set phases.imbibe.steps=10 or --set phases.release.steps=10",
                ][..],
            ),
            (
                "invasion.relax_steps=10",
                &["use --set phases.relax.steps=10"][..],
            ),
            (
                "invasion.relax_damping=0.9",
                &["use --set phases.relax.operators.damping.factor=0.9"][..],
            ),
            (
                "invasion.record_every=5",
                &[
                    "--set phases.imbibe.observers.fronts.every=5 \
                     --set phases.imbibe.observers.diagnostics.every=5",
                    "--set phases.release.observers.diagnostics.every=5",
                ][..],
            ),
            (
                "invasion.picture_steps=[0]",
                &[
                    "--set phases.imbibe.observers.pictures.steps=[0]",
                    "--set phases.release.observers.snapshots.steps=[0]",
                ][..],
            ),
            (
                "invasion.operate_every=5",
                &[
                    "--set phases.imbibe.operators.pool.every=5",
                    "--set phases.release.operators.balance.every=5",
                ][..],
            ),
        ] {
            let e = set(text, key).unwrap_err();
            assert!(e.contains(&format!("--set {key}: `")), "{e}");
            for n in needles {
                assert!(e.contains(n), "{key}: {e}");
            }
        }
        // No observer to set instead: said so.
        let e = with_overrides(
            text,
            &[
                "phases.imbibe.observers=[]".to_string(),
                "phases.release.observers=[]".to_string(),
                "invasion.picture_steps=[0]".to_string(),
            ],
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("it has no `pictures` or `snapshots` observer to set instead"),
            "{e}"
        );
        // Other keys of [invasion] are set as ever.
        assert_eq!(set(text, "invasion.g=0.5").unwrap().invasion.g, 0.5);
    }
}
