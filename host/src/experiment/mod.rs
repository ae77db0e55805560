//! An experiment composed of phases, operators and observers, as a scenario file lists them
//! (the model of LAMMPS's fixes and computes: small named pieces combined in an input file).
//!
//! A phase ([`PhaseSpec`]) has a name, its steps, its time step, the operators that act on
//! the particles after each of its steps ([`crate::ops`]), the observers that measure and
//! write ([`crate::observe`]) and what happens on leaving it ([`Leave`]). The run driver
//! walks the phases ([`crate::fracture::invasion::Invasion`] is the protocol that does so
//! for a fracture); nothing in the pieces depends on which phase they are in.
//!
//! In a scenario file the phases are `[[phases]]` tables next to `[invasion]` (its set-up:
//! the fracture, the fluids, the fill, the pool and sink regions):
//!
//! ```toml
//! [[phases]]
//! name = "relax"
//! steps = 1000
//! dt = 0.0125
//! leave = "impose-fracture"
//! operators = [{ type = "damping", factor = 0.98 }]
//! observers = [{ type = "aperture", steps = [0] }]
//!
//! [[phases]]
//! name = "invade"
//! steps = 2400
//! dt = 0.025
//! operators = [{ type = "bounces" }, { type = "sink", every = 10 }, ...]
//! observers = [{ type = "fronts", every = 20 }, ...]
//! ```
//!
//! A file without `[[phases]]` gets them from its `[invasion]` keys ([`expand`]: the
//! paper's relax and invade), the compact form, a shorthand for a file of one's own;
//! `meniscus scenario FILE --expanded` prints the phases it makes. Every built-in invasion
//! lists its `[[phases]]` (the fracture invasions exactly what their keys expand to).

pub mod state;
pub mod until;

use crate::error::ScenarioError;
use crate::fracture::aperture::Fracture;
use crate::fracture::invasion::{Fronts, InvasionConfig};
use crate::observe::{self, Observer, When};
use crate::ops::{self, Operator};
use crate::rng::SplitMix64;
use serde::{Deserialize, Serialize};

/// The experiment's geometry, what every piece reads: the fracture, the set-up's keys, the
/// fronts' bins, the open volume between the pool and the sink.
#[derive(Debug)]
pub struct Site {
    /// The set-up (`[invasion]`).
    pub c: InvasionConfig,
    /// The fracture.
    pub f: Fracture,
    /// The fronts' bins.
    pub fronts: Fronts,
    /// The open volume between the pool and the sink.
    pub open_volume: f64,
    /// Where the sink starts along `x`.
    pub sink: f64,
}

/// What the set-up made when it imposed the fracture: the operators of the next phase start
/// from it ([`Operator::begin`]). Saved in checkpoints as `setup`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Setup {
    /// The fill's random generator after the fill (the pool's draws continue it).
    #[serde(with = "rng_state")]
    pub rng: SplitMix64,
    /// Invading fluid in the pool.
    pub pool: u64,
    /// Mobile particles.
    pub mobile0: u64,
    /// Boundary particles.
    pub boundary: u64,
    /// Particles of the fill.
    pub filled: u64,
    /// All particles.
    pub particles: u64,
}

mod rng_state {
    use crate::rng::SplitMix64;
    pub fn serialize<S: serde::Serializer>(r: &SplitMix64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u64(r.state())
    }
    pub fn deserialize<'de, D: serde::Deserializer<'de>>(d: D) -> Result<SplitMix64, D::Error> {
        <u64 as serde::Deserialize>::deserialize(d).map(SplitMix64::new)
    }
}

/// What happens on leaving a phase.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Leave {
    /// The next phase continues with the same particles.
    #[default]
    Continue,
    /// The relaxed block is gathered and copied over the fracture's box, the wall layer
    /// frozen as boundary particles, everything else but the pool (and a resident fluid)
    /// removed: the paper's procedure, steps 1-2 ([`crate::fracture::invasion`]).
    ImposeFracture,
}

fn one() -> u64 {
    1
}

fn is_one(v: &u64) -> bool {
    *v == 1
}

/// An operator as a scenario file lists it (`type` and its keys; `every`: its cadence in
/// steps, default 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum OperatorSpec {
    /// Velocities multiplied by `factor` ([`ops::damping`]).
    Damping {
        /// In `[0, 1]`.
        factor: f64,
        /// Cadence.
        #[serde(default = "one", skip_serializing_if = "is_one")]
        every: u64,
    },
    /// The reflecting surfaces' bounces counted ([`ops::bounces`]; every step).
    Bounces {},
    /// The outflow sink, `x >= fracture.lx - invasion.outflow_length` ([`ops::sink`]).
    Sink {
        /// Cadence.
        #[serde(default = "one", skip_serializing_if = "is_one")]
        every: u64,
    },
    /// Leak removal beyond the wall layer ([`ops::leaks`]).
    Leaks {
        /// Cadence.
        #[serde(default = "one", skip_serializing_if = "is_one")]
        every: u64,
    },
    /// The constant-head pool, `x < invasion.pool_length` ([`ops::pool`]).
    Pool {
        /// Cadence.
        #[serde(default = "one", skip_serializing_if = "is_one")]
        every: u64,
    },
    /// The mass balance and the removal bound ([`ops::balance`]).
    Balance {
        /// Cadence.
        #[serde(default = "one", skip_serializing_if = "is_one")]
        every: u64,
    },
}

/// An observer as a scenario file lists it (`type` and its schedule: `every` N steps, with
/// the phase's start and end, or at `steps`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ObserverSpec {
    /// Rows of `invasion.csv` ([`observe::fronts`]).
    Fronts {
        /// Cadence.
        every: u64,
    },
    /// Rows of `diagnostics.csv` ([`observe::diagnostics`]).
    Diagnostics {
        /// Cadence.
        every: u64,
    },
    /// The X-Z and X-Y pictures ([`observe::pictures`]).
    Pictures {
        /// At these steps of the phase.
        steps: Vec<u64>,
    },
    /// VTU snapshots ([`observe::snapshots`]).
    Snapshots {
        /// At these steps of the phase.
        steps: Vec<u64>,
    },
    /// `aperture.png` ([`observe::aperture`]).
    Aperture {
        /// At these steps of the phase.
        steps: Vec<u64>,
    },
    /// `figure.png` at the end of the run ([`observe::figure`]; needs `pictures`).
    Figure {},
    /// Rows of `flux.csv`: the single-phase flux and hydraulic aperture ([`observe::flux`]).
    Flux {
        /// Cadence.
        every: u64,
    },
    /// `profile.csv` and `profile_fit.csv`: the velocity profile across the aperture and
    /// its parabola ([`observe::profile`]).
    Profile {
        /// At these steps of the phase.
        steps: Vec<u64>,
        /// Slab thickness (default 0.1).
        #[serde(default = "profile_bin")]
        bin: f64,
    },
    /// `capillary.csv` and `capillary_profile.csv`: the liquid's pressure along the fracture
    /// and the capillary pressure at its meniscus ([`observe::capillary`]; one process).
    Capillary {
        /// Cadence of its samples.
        every: u64,
        /// Steps of samples averaged into one row (a multiple of `every`; default `every`,
        /// each sample its own row).
        #[serde(default)]
        window: Option<u64>,
        /// Thickness of the band about the mid-plane the pressure is measured in (default 1).
        #[serde(default = "capillary_band")]
        band: f64,
    },
}

fn profile_bin() -> f64 {
    0.1
}

fn capillary_band() -> f64 {
    1.0
}

/// A phase as a scenario file lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSpec {
    /// Its name (progress lines, the run's report, checkpoint state names).
    pub name: String,
    /// Its steps (with `until`: the most it runs).
    pub steps: u64,
    /// An end condition: the phase ends early once the saturation has settled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub until: Option<Until>,
    /// Its time step.
    pub dt: f64,
    /// Gravity along `+x` in this phase (default `invasion.g`). Only after the fracture is
    /// imposed: the fill relaxes without gravity. Stepping it from phase to phase steps the
    /// hydrostatic head, so a run can drain and re-imbibe a fracture (`pc-slit`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g: Option<f64>,
    /// What happens on leaving it (default: the next phase continues with the same
    /// particles).
    #[serde(default, skip_serializing_if = "is_continue")]
    pub leave: Leave,
    /// Its operators, in order.
    #[serde(default)]
    pub operators: Vec<OperatorSpec>,
    /// Its observers, in order.
    #[serde(default)]
    pub observers: Vec<ObserverSpec>,
}

/// A phase's end condition: every `every` steps the invading fluid's saturation of the
/// fracture (its particles between the reservoir and the sink over the liquid density times
/// the open volume, the `saturation` of `invasion.csv`) is taken, and the phase ends at the
/// first check where it differs from the check before by less than `saturation_change`.
/// The phase's `steps` bound it: a phase that never settles ends there, and says so.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Until {
    /// Steps between checks.
    pub every: u64,
    /// The change of saturation between two checks below which the phase has settled.
    pub saturation_change: f64,
}

fn is_continue(l: &Leave) -> bool {
    *l == Leave::Continue
}

/// The keys of `[invasion]` that [`expand`] reads, and a `[[phases]]` list replaces: in a
/// file with `[[phases]]`, `--set invasion.KEY` of one of them is refused, naming the phases'
/// keys to set instead ([`crate::scenario::with_overrides`]).
pub const REPLACED_BY_PHASES: &[&str] = &[
    "relax_steps",
    "relax_damping",
    "steps",
    "record_every",
    "picture_steps",
    "operate_every",
];

/// The phases of an `[invasion]` table without `[[phases]]`: the paper's relax (the block at
/// `dt / 2`, damped after every step; the fracture imposed on leaving it) and invade (the
/// reflecting surfaces' bounces, then after every `operate_every` steps the sink, the leaks,
/// the constant head and the books; `invasion.csv` and `diagnostics.csv` every
/// `record_every` steps, pictures and snapshots at `picture_steps`, the figure at the end).
pub fn expand(c: &InvasionConfig) -> Vec<PhaseSpec> {
    let every = c.operate_every;
    vec![
        PhaseSpec {
            name: "relax".into(),
            steps: c.relax_steps,
            until: None,
            dt: 0.5 * c.dt,
            g: None,
            leave: Leave::ImposeFracture,
            operators: vec![OperatorSpec::Damping {
                factor: c.relax_damping,
                every: 1,
            }],
            observers: vec![ObserverSpec::Aperture { steps: vec![0] }],
        },
        PhaseSpec {
            name: "invade".into(),
            steps: c.steps,
            until: None,
            dt: c.dt,
            g: None,
            leave: Leave::Continue,
            operators: vec![
                OperatorSpec::Bounces {},
                OperatorSpec::Sink { every },
                OperatorSpec::Leaks { every },
                OperatorSpec::Pool { every },
                OperatorSpec::Balance { every },
            ],
            observers: vec![
                ObserverSpec::Fronts {
                    every: c.record_every,
                },
                ObserverSpec::Diagnostics {
                    every: c.record_every,
                },
                ObserverSpec::Pictures {
                    steps: c.picture_steps.clone(),
                },
                ObserverSpec::Snapshots {
                    steps: c.picture_steps.clone(),
                },
                ObserverSpec::Figure {},
            ],
        },
    ]
}

fn bad(key: String, why: impl std::fmt::Display) -> ScenarioError {
    ScenarioError::Parse(format!("at `{key}`: {why}"))
}

/// Checks a phase list: every error names its key (`phases[1].operators[0].every`) and the
/// fix.
pub fn check(phases: &[PhaseSpec]) -> Result<(), ScenarioError> {
    if phases.is_empty() {
        return Err(bad("phases".into(), "give at least one [[phases]] table"));
    }
    let imposed = phases.iter().position(|p| p.leave == Leave::ImposeFracture);
    match imposed {
        Some(k) if k + 1 < phases.len() => {}
        _ => {
            return Err(bad(
                "phases".into(),
                "one phase, not the last, must have leave = \"impose-fracture\" (the fill is \
                 relaxed before it and the fracture imposed on leaving it)",
            ))
        }
    }
    for (i, p) in phases.iter().enumerate() {
        let at = |k: &str| format!("phases[{i}].{k}");
        if p.name.is_empty() || phases[..i].iter().any(|q| q.name == p.name) {
            return Err(bad(at("name"), "give each phase its own, non-empty name"));
        }
        if !(p.dt.is_finite() && p.dt > 0.0) {
            return Err(bad(at("dt"), format!("{} must be > 0", p.dt)));
        }
        if p.leave == Leave::ImposeFracture && Some(i) != imposed {
            return Err(bad(
                at("leave"),
                "the fracture is imposed once: only one phase leaves with \"impose-fracture\"",
            ));
        }
        let before = Some(i) <= imposed;
        if let Some(g) = p.g {
            if before {
                return Err(bad(
                    at("g"),
                    "the fill relaxes without gravity: give `g` only in a phase after the one \
                     that imposes the fracture",
                ));
            }
            if !g.is_finite() {
                return Err(bad(at("g"), format!("{g} must be finite")));
            }
        }
        if let Some(u) = &p.until {
            let at = |k: &str| format!("phases[{i}].until.{k}");
            if before {
                return Err(bad(
                    at("every"),
                    "the saturation is of the fracture: give `until` only in a phase after the \
                     one that imposes it",
                ));
            }
            if u.every == 0 || u.every > p.steps {
                return Err(bad(
                    at("every"),
                    format!(
                        "{} must be >= 1 and at most the phase's steps ({}): the steps between \
                         checks of the saturation",
                        u.every, p.steps
                    ),
                ));
            }
            if !(u.saturation_change.is_finite() && u.saturation_change > 0.0) {
                return Err(bad(
                    at("saturation_change"),
                    format!(
                        "{} must be a positive change of saturation (for example 0.005)",
                        u.saturation_change
                    ),
                ));
            }
        }
        for (j, o) in p.operators.iter().enumerate() {
            let at = |k: &str| format!("phases[{i}].operators[{j}].{k}");
            let every = match o {
                OperatorSpec::Damping { factor, every } => {
                    if !(0.0..=1.0).contains(factor) {
                        return Err(bad(at("factor"), format!("{factor} must be in [0, 1]")));
                    }
                    *every
                }
                OperatorSpec::Bounces {} => 1,
                OperatorSpec::Sink { every }
                | OperatorSpec::Leaks { every }
                | OperatorSpec::Pool { every }
                | OperatorSpec::Balance { every } => {
                    if before {
                        return Err(bad(
                            at("type"),
                            "acts on the fracture: list it in a phase after the one that \
                             imposes it",
                        ));
                    }
                    *every
                }
            };
            if every == 0 {
                return Err(bad(at("every"), "must be >= 1 (steps)"));
            }
            if p.operators[..j]
                .iter()
                .any(|q| std::mem::discriminant(q) == std::mem::discriminant(o))
            {
                return Err(bad(at("type"), "is listed twice in this phase"));
            }
        }
        for (j, o) in p.observers.iter().enumerate() {
            let at = |k: &str| format!("phases[{i}].observers[{j}].{k}");
            match o {
                ObserverSpec::Fronts { every }
                | ObserverSpec::Diagnostics { every }
                | ObserverSpec::Flux { every } => {
                    if *every == 0 {
                        return Err(bad(at("every"), "must be >= 1 (steps)"));
                    }
                }
                ObserverSpec::Profile { bin, .. } => {
                    if !(bin.is_finite() && *bin > 0.0) {
                        return Err(bad(at("bin"), "must be a positive length"));
                    }
                }
                ObserverSpec::Capillary {
                    every,
                    window,
                    band,
                } => {
                    if *every == 0 {
                        return Err(bad(at("every"), "must be >= 1 (steps)"));
                    }
                    if let Some(w) = window {
                        if *w == 0 || !w.is_multiple_of(*every) {
                            return Err(bad(
                                at("window"),
                                format!(
                                    "must be a positive multiple of `every` ({every}): the \
                                     steps whose samples one row averages"
                                ),
                            ));
                        }
                    }
                    if !(band.is_finite() && *band > 0.0) {
                        return Err(bad(
                            at("band"),
                            "must be a positive thickness (1: the liquid more than a kernel \
                             range from the walls of an aperture of 3)",
                        ));
                    }
                }
                ObserverSpec::Pictures { .. }
                | ObserverSpec::Snapshots { .. }
                | ObserverSpec::Aperture { .. }
                | ObserverSpec::Figure {} => {}
            }
            let needs_fracture = !matches!(o, ObserverSpec::Aperture { .. });
            if before && needs_fracture {
                return Err(bad(
                    at("type"),
                    "measures the fracture's fluid: list it in a phase after the one that \
                     imposes the fracture",
                ));
            }
            if p.observers[..j]
                .iter()
                .any(|q| std::mem::discriminant(q) == std::mem::discriminant(o))
            {
                return Err(bad(at("type"), "is listed twice in this phase"));
            }
        }
    }
    Ok(())
}

/// The operators of `p`, each at its start.
pub fn operators(p: &PhaseSpec, site: &Site) -> Vec<Box<dyn Operator>> {
    let c = &site.c;
    p.operators
        .iter()
        .map(|o| -> Box<dyn Operator> {
            match *o {
                OperatorSpec::Damping { factor, every } => {
                    Box::new(ops::damping::Damping { factor, every })
                }
                OperatorSpec::Bounces {} => Box::new(ops::bounces::Bounces::default()),
                OperatorSpec::Sink { every } => Box::new(ops::sink::Sink {
                    from: site.sink,
                    every,
                    outflow: 0,
                    outflow_resident: 0,
                }),
                OperatorSpec::Leaks { every } => Box::new(ops::leaks::Leaks { every, leaked: 0 }),
                OperatorSpec::Pool { every } => Box::new(ops::pool::Pool {
                    length: c.pool_length,
                    every,
                    target: 0,
                    inflow: 0,
                    rng: SplitMix64::new(c.seed),
                }),
                OperatorSpec::Balance { every } => Box::new(ops::balance::Balance {
                    every,
                    ..Default::default()
                }),
            }
        })
        .collect()
}

/// The observers of `p` (`title` names the run's figure; `pictured`: whether any phase
/// draws pictures before its end).
pub fn observers(p: &PhaseSpec, title: &str, pictured: bool) -> Vec<Box<dyn Observer>> {
    p.observers
        .iter()
        .map(|o| -> Box<dyn Observer> {
            match o {
                ObserverSpec::Fronts { every } => Box::new(observe::fronts::Fronts {
                    when: When::Every(*every),
                }),
                ObserverSpec::Diagnostics { every } => {
                    Box::new(observe::diagnostics::Diagnostics {
                        when: When::Every(*every),
                    })
                }
                ObserverSpec::Flux { every } => Box::new(observe::flux::Flux {
                    when: When::Every(*every),
                }),
                ObserverSpec::Profile { steps, bin } => Box::new(observe::profile::Profile {
                    when: When::Steps(steps.clone()),
                    bin: *bin,
                }),
                ObserverSpec::Capillary {
                    every,
                    window,
                    band,
                } => Box::new(observe::capillary::Capillary::new(
                    *every,
                    window.unwrap_or(*every),
                    *band,
                )),
                ObserverSpec::Pictures { steps } => Box::new(observe::pictures::Pictures {
                    when: When::Steps(steps.clone()),
                }),
                ObserverSpec::Snapshots { steps } => Box::new(observe::snapshots::Snapshots {
                    when: When::Steps(steps.clone()),
                }),
                ObserverSpec::Aperture { steps } => Box::new(observe::aperture::Aperture {
                    when: When::Steps(steps.clone()),
                }),
                ObserverSpec::Figure {} => Box::new(observe::figure::Figure {
                    title: title.to_string(),
                    pictured,
                    when: When::Steps(Vec::new()),
                }),
            }
        })
        .collect()
}
