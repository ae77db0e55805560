//! The sections of the run as a whole: `dim`, `[domain]`, `[kernel]`, `[eos]`, `gravity` and
//! `[time]`, and the core [`Config`] they make.

use super::{finite, positive, Ctx, DtRule, End};
use crate::error::ScenarioError;
use crate::scenario::Scenario;
use meniscus_core::domain::{Dim, Domain};
use meniscus_core::eos::VanDerWaals;
use meniscus_core::error::ConfigError;
use meniscus_core::{Config, DVec3};

impl Scenario {
    /// `dim`: 2 or 3, the context every other section is read in.
    pub(super) fn dim(&self) -> Result<Ctx, ScenarioError> {
        let dim = match self.dim {
            2 => Dim::Two,
            3 => Dim::Three,
            d => return Err(ScenarioError::invalid("dim", d, "2 or 3")),
        };
        Ok(Ctx {
            dim,
            n: dim.count(),
        })
    }

    /// `[domain]`: `lo` and `hi` of one finite number per dimension, `hi > lo` on every axis,
    /// one `periodic` flag per dimension.
    pub(super) fn domain(&self, cx: &Ctx) -> Result<Domain, ScenarioError> {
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
        Ok(Domain { lo, hi, periodic })
    }

    /// `[kernel]`: the range `3h` \[5\], a finite number > 0 (the cells and the shortest
    /// periodic axis it sets are checked with the core [`Config`]).
    pub(super) fn kernel(&self) -> Result<f64, ScenarioError> {
        let range = positive("kernel.range", self.kernel.range)?;
        let skin = self.kernel.skin;
        if !(skin.is_finite() && (0.0..=self.kernel.range).contains(&skin)) {
            return Err(ScenarioError::invalid(
                "kernel.skin",
                skin,
                "0 (search at every step) up to kernel.range",
            ));
        }
        Ok(range)
    }

    /// `[eos]`: the van der Waals constants \[10\], `kt > 0`, `attraction` and `covolume`
    /// `>= 0`, `0 < limit_fraction < 1`.
    pub(super) fn eos(&self) -> Result<VanDerWaals, ScenarioError> {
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
        Ok(eos)
    }

    /// `gravity`: one finite number per dimension (default zero).
    pub(super) fn gravity(&self, cx: &Ctx) -> Result<DVec3, ScenarioError> {
        Ok(match &self.gravity {
            Some(g) => cx.vector("gravity", g)?,
            None => DVec3::ZERO,
        })
    }

    /// `[time]` and `[time.auto_dt]`: the time step either fixed (`dt > 0`) or a fraction
    /// `0 < safety <= 1` of Morris's limits \[14\]-\[15\]; the end either `end_time > 0` or
    /// `steps >= 1`; a fixed `dt` must divide `end_time` ([`check_end_time`]).
    pub(super) fn time(&self) -> Result<(DtRule, End), ScenarioError> {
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
        Ok((dt, end))
    }
}

/// The core's [`Config`] from the sections above (`h` a third of the kernel range \[5\]; an
/// automatic step starts provisional at 1e-3), checked by the core (a periodic axis at least
/// three kernel ranges long) and against the host's cell limit.
pub(super) fn config(
    cx: &Ctx,
    domain: Domain,
    range: f64,
    eos: VanDerWaals,
    gravity: DVec3,
    dt: DtRule,
) -> Result<Config, ScenarioError> {
    let config = Config {
        dim: cx.dim,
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
    Ok(config)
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
