//! The van der Waals equation of state, MODEL.md \[10\] (Nugent & Posch 2000):
//!
//! `P = ρ k̄T / (1 - b̄ρ) - ā ρ²`
//!
//! with `k̄T = k_B T / m`, the attraction `ā` and the co-volume `b̄`. The paper calls the two
//! constants ᾱ1 and ᾱ2 without saying which is which; [`VanDerWaals::from_paper`] takes a
//! [`Reading`] so either assignment can be run (the default puts `b̄ = ᾱ1`, `ā = ᾱ2`).
//!
//! **Policy beyond the co-volume limit.** The formula is singular at `b̄ρ = 1` and negative
//! beyond. Above `ρ_lim = limit_fraction / b̄` (default 0.95/b̄) the pressure continues as the
//! tangent line at `ρ_lim`: continuous, increasing, finite for every finite density. A
//! simulation that gets there is compressing the liquid far beyond anything physical; the host
//! reports it ([`VanDerWaals::beyond_limit`]) rather than the core producing a NaN.

use crate::error::ConfigError;

/// Which of the paper's constants ᾱ1, ᾱ2 is the co-volume and which the attraction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Reading {
    /// `b̄ = ᾱ1`, `ā = ᾱ2` (MODEL.md's default: liquids at `T/Tc ≈ 0.6`).
    #[default]
    CovolumeFirst,
    /// `ā = ᾱ1`, `b̄ = ᾱ2`.
    AttractionFirst,
}

/// Van der Waals constants named by meaning, per unit mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VanDerWaals {
    /// `k̄T = k_B T / m`.
    pub kt: f64,
    /// The attraction `ā`.
    pub attraction: f64,
    /// The co-volume `b̄`.
    pub covolume: f64,
    /// Where the tangent continuation starts, as a fraction of `1/b̄` (in `(0, 1)`).
    pub limit_fraction: f64,
}

impl VanDerWaals {
    /// Default start of the tangent continuation, as a fraction of `1/b̄`.
    pub const DEFAULT_LIMIT_FRACTION: f64 = 0.95;

    /// Checked constructor: `kt > 0`, `attraction >= 0`, `covolume >= 0`, all finite.
    pub fn new(kt: f64, attraction: f64, covolume: f64) -> Result<Self, ConfigError> {
        let eos = VanDerWaals {
            kt,
            attraction,
            covolume,
            limit_fraction: Self::DEFAULT_LIMIT_FRACTION,
        };
        eos.validate()?;
        Ok(eos)
    }

    /// From the paper's `k̄T`, ᾱ1, ᾱ2 under a [`Reading`].
    pub fn from_paper(
        kt: f64,
        alpha1: f64,
        alpha2: f64,
        reading: Reading,
    ) -> Result<Self, ConfigError> {
        match reading {
            Reading::CovolumeFirst => Self::new(kt, alpha2, alpha1),
            Reading::AttractionFirst => Self::new(kt, alpha1, alpha2),
        }
    }

    /// Checks every field; the error names the field and what is allowed.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let check = |field, value: f64, ok: bool, allowed| {
            if !value.is_finite() {
                Err(ConfigError::NonFinite { field })
            } else if !ok {
                Err(ConfigError::OutOfRange {
                    field,
                    value,
                    allowed,
                })
            } else {
                Ok(())
            }
        };
        check("eos.kt", self.kt, self.kt > 0.0, "kt > 0")?;
        check(
            "eos.attraction",
            self.attraction,
            self.attraction >= 0.0,
            "attraction >= 0",
        )?;
        check(
            "eos.covolume",
            self.covolume,
            self.covolume >= 0.0,
            "covolume >= 0",
        )?;
        check(
            "eos.limit_fraction",
            self.limit_fraction,
            self.limit_fraction > 0.0 && self.limit_fraction < 1.0,
            "0 < limit_fraction < 1",
        )
    }

    /// The density where the tangent continuation starts (`+∞` without a co-volume).
    pub fn density_limit(&self) -> f64 {
        if self.covolume > 0.0 {
            self.limit_fraction / self.covolume
        } else {
            f64::INFINITY
        }
    }

    /// Whether `rho` is beyond the co-volume policy's limit.
    pub fn beyond_limit(&self, rho: f64) -> bool {
        rho > self.density_limit()
    }

    #[inline]
    fn raw(&self, rho: f64) -> f64 {
        rho * self.kt / (1.0 - self.covolume * rho) - self.attraction * rho * rho
    }

    #[inline]
    fn raw_slope(&self, rho: f64) -> f64 {
        let d = 1.0 - self.covolume * rho;
        self.kt / (d * d) - 2.0 * self.attraction * rho
    }

    /// `P(ρ)`, with the tangent continuation above [`Self::density_limit`].
    #[inline]
    pub fn pressure(&self, rho: f64) -> f64 {
        let lim = self.density_limit();
        if rho <= lim {
            self.raw(rho)
        } else {
            self.raw(lim) + self.raw_slope(lim) * (rho - lim)
        }
    }

    /// `dP/dρ` (the squared sound speed where positive).
    pub fn slope(&self, rho: f64) -> f64 {
        self.raw_slope(rho.min(self.density_limit()))
    }

    /// Critical density `ρ_c = 1/(3 b̄)`.
    pub fn critical_density(&self) -> f64 {
        1.0 / (3.0 * self.covolume)
    }

    /// Critical temperature `k̄T_c = 8 ā / (27 b̄)`.
    pub fn critical_kt(&self) -> f64 {
        8.0 * self.attraction / (27.0 * self.covolume)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drop_set() -> VanDerWaals {
        VanDerWaals::from_paper(0.067, 0.014, 0.0052, Reading::CovolumeFirst).unwrap()
    }

    #[test]
    fn default_reading_puts_the_sets_near_six_tenths_of_critical() {
        for (kt, a1, a2) in [
            (0.067, 0.014, 0.0052),
            (0.08, 0.017, 0.0075),
            (0.1, 0.022, 0.013),
        ] {
            let e = VanDerWaals::from_paper(kt, a1, a2, Reading::default()).unwrap();
            let ratio = e.kt / e.critical_kt();
            assert!((0.5..0.75).contains(&ratio), "T/Tc = {ratio}");
        }
    }

    #[test]
    fn matches_formula_and_is_continuous_at_the_limit() {
        let e = drop_set();
        let rho = 40.0;
        let p = rho * 0.067 / (1.0 - 0.014 * rho) - 0.0052 * rho * rho;
        assert!((e.pressure(rho) - p).abs() < 1e-12);
        let lim = e.density_limit();
        let below = e.pressure(lim * (1.0 - 1e-12));
        let above = e.pressure(lim * (1.0 + 1e-12));
        assert!((above - below).abs() < 1e-6 * below.abs());
        // Past the singularity the pressure is finite and still increasing.
        for rho in [1.0 / e.covolume, 2.0 / e.covolume, 1e6] {
            assert!(e.pressure(rho).is_finite());
            assert!(e.pressure(rho) > e.pressure(lim));
        }
    }

    #[test]
    fn invalid_constants_are_named() {
        let err = VanDerWaals::new(-1.0, 0.1, 0.1).unwrap_err();
        assert!(matches!(
            err,
            ConfigError::OutOfRange {
                field: "eos.kt",
                ..
            }
        ));
        let err = VanDerWaals::new(0.1, f64::NAN, 0.1).unwrap_err();
        assert!(matches!(
            err,
            ConfigError::NonFinite {
                field: "eos.attraction"
            }
        ));
        let mut e = drop_set();
        e.limit_fraction = 1.0;
        assert!(matches!(
            e.validate(),
            Err(ConfigError::OutOfRange {
                field: "eos.limit_fraction",
                ..
            })
        ));
    }
}
