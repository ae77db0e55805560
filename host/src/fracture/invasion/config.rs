//! The invasion's scenario schema, `[invasion]` of a scenario file: the fracture, the
//! fluids, gravity, the time step, the phases' lengths, the pool, the sink, the wall layer
//! and the records' cadence; the paper's presets; and the checks that name the key.
//! Run options (threads, the output folder, the progress display) are not part of it: they
//! are the command line's ([`crate::run::RunOptions`]).

use super::super::aperture::{ApertureError, ApertureSpec, Fracture};
use crate::exec::PoolError;
use meniscus_core::error::{AddError, ConfigError, KindError, StepError, WallError};
use meniscus_core::params;

/// The smoothing length of the fracture set: a kernel range `3h` of one unit.
pub const H: f64 = 1.0 / 3.0;

/// Pairwise strengths `s_ij` of a fluid (MODEL.md \[11\]-\[12\]).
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

/// A second fluid filling the fracture beyond the pool at the start, or, periodic along the
/// flow (`periodic_x`) with `below`, the open aperture below a height (a stratified start).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resident {
    /// Its own strengths.
    pub wettability: Wettability,
    /// `s` between it and the invading fluid.
    pub cross: f64,
    /// Its viscosity η (default: the invader's, `viscosity`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity: Option<f64>,
    /// With `periodic_x`: it fills the open aperture below this height `z`, the invader the
    /// rest (two layers for the relative permeabilities, docs/CURVES.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub below: Option<f64>,
}

impl Resident {
    /// Its viscosity, given the invader's `invader`.
    pub fn viscosity_or(&self, invader: f64) -> f64 {
        self.viscosity.unwrap_or(invader)
    }
}

/// The invasion experiment, as the `[invasion]` table of a scenario file holds it (serde,
/// unknown keys refused). Only the experiment: how it is run (threads, the output folder,
/// progress) is given to the driver ([`crate::run::RunOptions`]).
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
    /// Periodic along the flow (`x`), for the single-phase flow of a permeability
    /// experiment: when the fracture is imposed the whole open aperture keeps the invading
    /// fluid (no pool, no empty fracture), and there is no bounce-back plane at `x = 0`; the
    /// body force `g` drives it round (the `flux` observer measures it). Default `false`:
    /// the paper's invasion.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub periodic_x: bool,
    /// Gravity `g` along `+x` (the paper: 0.01 and 0.0001 non-wetting, 0.01 and 0.001
    /// wetting).
    pub g: f64,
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
    /// Relax a periodic block of about this edge (units of 3h) instead of the whole box,
    /// then fill the box with copies of the relaxed block (each side of the box is cut into
    /// `floor(side / relax_block)` equal parts, at least one, so no edge is shorter than
    /// `relax_block` unless the side is). Absent: the whole box is
    /// filled at random and relaxed, as before. A small block can be relaxed for thousands
    /// of steps at the cost of a few of the whole box, so the walls are frozen from a
    /// relaxed liquid at its density rather than a barely moved random packing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relax_block: Option<f64>,
    /// Invasion steps.
    pub steps: u64,
    /// Length of the inlet pool (the paper: 1).
    pub pool_length: f64,
    /// Length of the outflow sink at the far end.
    pub outflow_length: f64,
    /// Thickness of the frozen wall layer (the paper: 3h = 1).
    pub wall_layer: f64,
    /// Bounce-back at the fracture's two surfaces, applied inside every step
    /// (`meniscus_core::surfaces`): `"specular"` (the default: the normal velocity
    /// reversed), `"no-slip"` (the whole velocity reversed) or `"none"` (the walls of
    /// boundary particles alone, through which the wetting fluid seeps).
    #[serde(default)]
    pub bounce: BounceRule,
    /// How far inside the solid the reflecting surfaces lie, behind the front of the frozen
    /// layer (the fracture surface, from which the layer is frozen as the paper does): a
    /// normal distance, default 0 (the surfaces at the fracture's own, so no fluid is ever
    /// among the boundary particles; `docs/PAPER.md` measures 0, 0.15 and 0.3). The fluid
    /// meets the boundary particles' repulsion first, and the reflection only catches the
    /// occasional particle that gets through it.
    #[serde(default = "default_bounce_depth")]
    pub bounce_depth: f64,
    /// The boundary particles' pressure: `"floor"` (the default: their summed density's
    /// pressure \[10\], raised to 0 where it is negative, so a wall never pulls fluid in
    /// through the pressure term of \[8\]) or `"summation"` (the paper's plain summation
    /// \[9\]-\[10\]).
    #[serde(default)]
    pub wall_pressure: WallPressure,
    /// Superseded by `bounce` (the old post-step return at the same `(x, y)`): `false` is
    /// accepted and ignored, `true` refused with the replacement named.
    #[serde(default, skip_serializing)]
    pub return_from_walls: Option<bool>,
    /// Bin length along `x` for the fronts.
    pub bin: f64,
    /// Seed of the fill and of the pool's additions and removals.
    pub seed: u64,
    /// A record every this many steps.
    pub record_every: u64,
    /// Steps at which to draw the X-Z and X-Y pictures (and VTU snapshots, collected in
    /// `NAME.pvd`); 0 draws the start. Expanded into the invade phase's `pictures` and
    /// `snapshots` observers ([`crate::experiment::expand`]), as are the other phase keys.
    pub picture_steps: Vec<u64>,
    /// Checkpoint every this many invasion steps (0: only at the end and on a stop).
    /// Optional in a file (default 200).
    #[serde(default = "default_checkpoint_every")]
    pub checkpoint_every: u64,
    /// The pair lists' skin, a length as `kernel.skin` and `meniscus bench --skin-length`
    /// (0: search the cells at every step; the kernel range 3h is 1 here): lists of the
    /// partners within `1 + skin` kept until a particle has moved half of it (MODEL.md,
    /// "Neighbour search"). Only one-process runs keep lists; a periodic axis too short for
    /// the skin gets a smaller one, with a note (`Simulation::pair_list_skin_limit`: a
    /// periodic y of 3, as in the quickstart, allows less than 0.2, so the built-ins of that
    /// size set 0.19). Optional in a file (default 0.3).
    #[serde(default = "default_skin")]
    pub skin: f64,
    /// The sink, the leaks, `return_from_walls` and the constant head act after every this
    /// many invasion steps (default 10). Each changes the particle set, which rebuilds the
    /// pair lists: acting every step would rebuild them at every step. Between two actions
    /// the pool loses a few particles of its thousands and a particle moves about 0.05.
    #[serde(default = "default_operate_every")]
    pub operate_every: u64,
}

/// Bounce-back at the fracture surfaces (`[invasion] bounce`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BounceRule {
    /// The normal velocity reversed.
    #[default]
    Specular,
    /// The whole velocity reversed.
    NoSlip,
    /// No reflecting surfaces.
    None,
}

impl BounceRule {
    /// The core's rule (`None` for no surfaces).
    pub fn core(self) -> Option<meniscus_core::surfaces::Bounce> {
        match self {
            BounceRule::Specular => Some(meniscus_core::surfaces::Bounce::Specular),
            BounceRule::NoSlip => Some(meniscus_core::surfaces::Bounce::NoSlip),
            BounceRule::None => None,
        }
    }
}

/// The boundary particles' pressure (`[invasion] wall_pressure`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallPressure {
    /// The summed density's pressure, at least 0.
    #[default]
    Floor,
    /// The plain summation.
    Summation,
}

impl WallPressure {
    /// The floor the core applies (`None`: the plain summation).
    pub fn floor(self) -> Option<f64> {
        match self {
            WallPressure::Floor => Some(0.0),
            WallPressure::Summation => None,
        }
    }
}

/// The default depth of the reflecting surfaces inside the solid: 0, at the fracture
/// surfaces (measured in `docs/PAPER.md`: at half the particle spacing, 0.15, the bounces
/// halve but about 7% of the fluid sits among the boundary particles).
pub fn default_bounce_depth() -> f64 {
    0.0
}

impl InvasionConfig {
    /// For a checkpoint written before pair lists (format 3 or 4): the settings that run had
    /// where the defaults have changed since (no lists, operators at every step), unless the
    /// scenario text (`toml`) names them. Returns whether any was changed.
    pub fn keep_pre_list_defaults(&mut self, toml: &str) -> bool {
        let named = |key: &str| {
            toml.parse::<toml::Table>().ok().is_some_and(|t| {
                t.get("invasion")
                    .and_then(|v| v.as_table())
                    .is_some_and(|t| t.contains_key(key))
            })
        };
        let mut changed = false;
        if !named("skin") && self.skin != 0.0 {
            self.skin = 0.0;
            changed = true;
        }
        if !named("operate_every") && self.operate_every != 1 {
            self.operate_every = 1;
            changed = true;
        }
        changed
    }
}

/// The invasion's default operator cadence: every 10 steps.
pub fn default_operate_every() -> u64 {
    10
}

fn default_checkpoint_every() -> u64 {
    200
}

/// The invasion's default skin: 0.3, a length (0.9 h). Measured over the first 800 steps of Fig. 8 at
/// the paper's scale (docs/PERFORMANCE.md): 42.8 s without lists, 38.0, 33.7 and 31.0 s with
/// skins 0.1, 0.2 and 0.3 (200, 127 and 83 lists built; the operators' cadence rebuilds at
/// least every 10 steps).
pub fn default_skin() -> f64 {
    0.3
}

/// Picture steps for a phase of `n` steps: a third, two thirds and the end, and the start if
/// `steps` (the old ones) drew it (`meniscus invade --steps`, [`InvasionConfig::set_steps`]).
pub fn spread_pictures(steps: &[u64], n: u64) -> Vec<u64> {
    let mut v = vec![n / 3, 2 * n / 3, n];
    if steps.contains(&0) {
        v.insert(0, 0);
    }
    v.dedup();
    v
}

impl InvasionConfig {
    /// Sets the invasion steps to `n` and moves the pictures to a third, two thirds and the
    /// end (and the start, if it was drawn).
    pub fn set_steps(&mut self, n: u64) {
        self.steps = n;
        self.picture_steps = spread_pictures(&self.picture_steps, n);
    }

    /// The paper's experiment: the 32 x 32 x 16 fracture of aperture 0.5-9, `g` along x.
    pub fn paper(fluid: Wettability, g: f64) -> Self {
        InvasionConfig {
            fracture: ApertureSpec::paper(),
            fluid,
            resident: None,
            periodic_x: false,
            g,
            density: 38.0,
            viscosity: params::FRACTURE.viscosity,
            dt: 0.025,
            relax_steps: 1000,
            relax_damping: 0.98,
            relax_block: Some(4.0),
            steps: 4000,
            pool_length: 1.0,
            outflow_length: 1.0,
            wall_layer: 1.0,
            bounce: BounceRule::Specular,
            bounce_depth: default_bounce_depth(),
            wall_pressure: WallPressure::Floor,
            return_from_walls: None,
            bin: 0.5,
            seed: 1,
            record_every: 20,
            picture_steps: vec![1000, 2000, 4000],
            checkpoint_every: default_checkpoint_every(),
            skin: default_skin(),
            operate_every: default_operate_every(),
        }
    }

    /// A small self-affine fracture (H = 0.7, 16 x 8 x 8, aperture 1 to 4) that runs in a few
    /// minutes on 2 cores.
    pub fn small(fluid: Wettability, g: f64) -> Self {
        InvasionConfig {
            fracture: ApertureSpec {
                lx: 16.0,
                ly: 8.0,
                shift: (4.0, 2.0),
                aperture: (1.0, 4.0),
                thickness: 8.0,
                ..ApertureSpec::paper()
            },
            steps: 2000,
            picture_steps: vec![700, 1400, 2000],
            ..InvasionConfig::paper(fluid, g)
        }
    }

    /// A reduced fracture that runs in about a minute on 2 cores: a thin slab (12 x 3 x 6)
    /// between parallel plates of aperture 3 (the front's shape across the aperture is the
    /// point; the slab is periodic across its width).
    pub fn reduced(fluid: Wettability, g: f64) -> Self {
        InvasionConfig {
            fracture: ApertureSpec {
                lx: 12.0,
                ly: 3.0,
                aperture: (3.0, 3.0),
                thickness: 6.0,
                ..ApertureSpec::paper()
            },
            steps: 1200,
            picture_steps: vec![400, 800, 1200],
            ..InvasionConfig::paper(fluid, g)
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
    need(c.g.is_finite(), "g", c.g, "must be finite")?;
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
        c.bounce_depth.is_finite() && c.bounce_depth >= 0.0 && c.bounce_depth < c.wall_layer,
        "bounce_depth",
        c.bounce_depth,
        "must be >= 0 and less than wall_layer (a normal distance inside the solid; 0.15 is \
         half the particle spacing)",
    )?;
    if c.return_from_walls == Some(true) {
        return Err(setting(
            "return_from_walls",
            true,
            "is replaced by `bounce` (\"specular\", the default, \"no-slip\" or \"none\"), \
             applied inside every step: remove the key",
        ));
    }
    if let Some(b) = c.relax_block {
        need(
            b.is_finite() && b >= 3.0,
            "relax_block",
            b,
            "must be >= 3 (the periodic block needs three cells of 3h along each side; \
             4 is a good choice) or absent (the whole box is relaxed)",
        )?;
    }
    need(
        c.bin.is_finite() && c.bin >= 0.05,
        "bin",
        c.bin,
        "must be >= 0.05",
    )?;
    need(pos(lx), "fracture.lx", lx, "must be > 0")?;
    if c.pool_length + c.outflow_length >= lx {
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
    let between = lx - c.pool_length - c.outflow_length;
    if c.bin > between {
        return Err(setting(
            "bin",
            c.bin,
            &format!(
                "must be at most the fracture between the pool and the sink ({between}): \
                 the paper's fronts use 0.5"
            ),
        ));
    }
    if let Some(why) = c.dt_beyond_limit(c.dt) {
        return Err(setting("dt", c.dt, &why));
    }
    if c.checkpoint_every > 0 && c.checkpoint_every > c.steps.max(1) * 1000 {
        return Err(setting(
            "checkpoint_every",
            c.checkpoint_every,
            "must be 0 (only at the end) or at most 1000 times the steps",
        ));
    }
    if !(c.skin.is_finite() && (0.0..=1.0).contains(&c.skin)) {
        return Err(setting(
            "skin",
            c.skin,
            "must be 0 (search at every step) to 1 (a kernel range)",
        ));
    }
    if c.operate_every == 0 || c.operate_every > 1000 {
        return Err(setting(
            "operate_every",
            c.operate_every,
            "must be 1 (every step) to 1000",
        ));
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
        if let Some(eta) = r.viscosity {
            need(
                eta.is_finite() && eta >= 0.0,
                "resident.viscosity",
                eta,
                "must be finite and >= 0 (leave it out for the invader's)",
            )?;
        }
        if let Some(z) = r.below {
            need(
                c.periodic_x,
                "resident.below",
                z,
                "needs periodic_x = true (a stratified start of a periodic run)",
            )?;
            need(
                z.is_finite() && z > 0.0 && z < c.fracture.thickness,
                "resident.below",
                z,
                "must be a height inside the slab (0 to fracture.thickness)",
            )?;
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
    /// The relaxed block's edges and how many copies of it fill the box along each axis:
    /// the whole box and one copy without [`InvasionConfig::relax_block`].
    pub fn fill_block(&self) -> ([f64; 3], [usize; 3]) {
        let f = &self.fracture;
        let sides = [f.lx, f.ly, f.thickness];
        match self.relax_block {
            None => (sides, [1, 1, 1]),
            Some(b) => {
                let n = sides.map(|l| ((l / b).floor() as usize).max(1));
                (
                    [
                        sides[0] / n[0] as f64,
                        sides[1] / n[1] as f64,
                        sides[2] / n[2] as f64,
                    ],
                    n,
                )
            }
        }
    }

    /// Morris's three limits on the time step (MODEL.md \[14\]-\[15\]) at the fill density:
    /// the sound speed of the fracture set's van der Waals equation \[10\] there, the
    /// kinematic viscosity `η / ρ`, and gravity as the least acceleration.
    pub fn stable_dt(&self) -> meniscus_core::timestep::TimeStepLimits {
        let eos = params::FRACTURE.eos(Default::default());
        let c2 = eos.slope(self.density).max(eos.kt);
        let eta = self.resident.map_or(self.viscosity, |r| {
            r.viscosity_or(self.viscosity).max(self.viscosity)
        });
        let nu = if self.density > 0.0 {
            eta / self.density
        } else {
            0.0
        };
        meniscus_core::timestep::TimeStepLimits::morris(H, c2.sqrt(), nu, self.g.abs())
    }

    /// What is wrong with a time step `dt` against [`InvasionConfig::stable_dt`]: the binding
    /// limit and its value, or `None` if `dt` is within them.
    pub fn dt_beyond_limit(&self, dt: f64) -> Option<String> {
        let limits = self.stable_dt();
        if dt <= limits.dt() {
            return None;
        }
        let (which, value) = [
            ("sound speed, 0.25 h / c", limits.sound),
            ("viscosity, 0.125 h^2 / nu", limits.viscous),
            ("gravity, 0.25 (h / g)^(1/2)", limits.force),
        ]
        .into_iter()
        .fold(("", f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
        Some(format!(
            "must be at most {value:.4e}, Morris's limit of {which} at the fill density {} \
             (MODEL.md [14]-[15]): use a smaller dt{}",
            self.density,
            if which.starts_with("gravity") {
                " or a smaller g"
            } else {
                ""
            }
        ))
    }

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_checkpoint_before_lists_keeps_the_cadence_it_ran_with() {
        let base = InvasionConfig::paper(Wettability::WETTING, 0.05);
        let mut c = base.clone();
        assert!(c.keep_pre_list_defaults("[invasion]\nseed = 3\n"));
        assert_eq!((c.skin, c.operate_every), (0.0, 1));
        // Named in the scenario: kept as named.
        let mut c = InvasionConfig {
            skin: 0.2,
            operate_every: 5,
            ..base.clone()
        };
        assert!(!c.keep_pre_list_defaults("[invasion]\nskin = 0.2\noperate_every = 5\n"));
        assert_eq!((c.skin, c.operate_every), (0.2, 5));
        let mut c = base;
        assert!(c.keep_pre_list_defaults("[invasion]\nskin = 0.3\n"));
        assert_eq!((c.skin, c.operate_every), (0.3, 1));
    }
}
