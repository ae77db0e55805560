//! The sections of particle kinds: `[[kinds]]` and `[[interactions]]`.

use super::{finite, positive};
use crate::error::ScenarioError;
use crate::scenario::Scenario;
use meniscus_core::kinds::{Kind, MAX_KINDS};

/// The checked kinds, in kind-index order, with their names.
pub(super) struct KindTable {
    /// Kind names.
    pub(super) names: Vec<String>,
    /// Kinds.
    pub(super) kinds: Vec<Kind>,
}

impl KindTable {
    /// The index of the kind called `name`, or an error at `key` listing the kinds.
    pub(super) fn index(&self, key: String, name: &str) -> Result<u8, ScenarioError> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| i as u8)
            .ok_or_else(|| {
                ScenarioError::invalid(
                    key,
                    format!("{name:?}"),
                    format!("one of the kinds: {}", self.names.join(", ")),
                )
            })
    }

    /// Whether kind `kind` moves (false: a boundary kind).
    pub(super) fn mobile(&self, kind: u8) -> bool {
        self.kinds[kind as usize].mobile
    }
}

impl Scenario {
    /// `[[kinds]]`: 1 to [`MAX_KINDS`] kinds, each with a non-empty name of its own, a mass
    /// `> 0` and a viscosity `>= 0`.
    pub(super) fn kinds(&self) -> Result<KindTable, ScenarioError> {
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
        Ok(KindTable {
            names: kind_names,
            kinds,
        })
    }

    /// `[[interactions]]`: the strengths `s_ij` \[11\], finite, between named kinds, each pair
    /// at most once (unlisted pairs: 0).
    pub(super) fn interactions(
        &self,
        kinds: &KindTable,
    ) -> Result<Vec<(u8, u8, f64)>, ScenarioError> {
        let mut interactions: Vec<(u8, u8, f64)> = Vec::new();
        for (i, s) in self.interactions.iter().enumerate() {
            let a = kinds.index(format!("interactions[{i}].between[0]"), &s.between[0])?;
            let b = kinds.index(format!("interactions[{i}].between[1]"), &s.between[1])?;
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
        Ok(interactions)
    }
}
