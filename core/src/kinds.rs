//! Particle kinds and the interaction matrix.
//!
//! A kind carries the mass `m` and dynamic viscosity `η` that enter \[8\] and \[9\], and whether
//! its particles move (fluid) or are immobile boundary particles (MODEL.md, "Boundaries").
//! The strengths `s_ij` of the pairwise force \[11\] form a symmetric matrix over kinds; the
//! ratio of fluid-boundary to fluid-fluid strength sets the contact angle.

use crate::error::KindError;

/// The number of kinds a simulation can hold.
pub const MAX_KINDS: usize = 8;

/// The index of a kind in a [`KindTable`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct KindId(pub u8);

/// One kind of particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kind {
    /// Particle mass (`m = 1` in the paper's units).
    pub mass: f64,
    /// Dynamic viscosity `η` (boundary kinds usually take the fluid's).
    pub viscosity: f64,
    /// Mobile (fluid) or immobile (boundary).
    pub mobile: bool,
}

impl Kind {
    /// A fluid kind.
    pub const fn fluid(mass: f64, viscosity: f64) -> Self {
        Kind {
            mass,
            viscosity,
            mobile: true,
        }
    }

    /// A boundary kind: immobile, in the density sum and the forces.
    pub const fn boundary(mass: f64, viscosity: f64) -> Self {
        Kind {
            mass,
            viscosity,
            mobile: false,
        }
    }

    fn validate(&self) -> Result<(), KindError> {
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return Err(KindError::Invalid {
                field: "kind.mass",
                value: self.mass,
                allowed: "mass must be finite and > 0",
            });
        }
        if !(self.viscosity.is_finite() && self.viscosity >= 0.0) {
            return Err(KindError::Invalid {
                field: "kind.viscosity",
                value: self.viscosity,
                allowed: "viscosity must be finite and >= 0",
            });
        }
        Ok(())
    }
}

/// Up to [`MAX_KINDS`] kinds and their symmetric interaction matrix `s_ij` (zero by default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KindTable {
    len: usize,
    mass: [f64; MAX_KINDS],
    inv_mass: [f64; MAX_KINDS],
    viscosity: [f64; MAX_KINDS],
    mobile: [bool; MAX_KINDS],
    strength: [[f64; MAX_KINDS]; MAX_KINDS],
}

impl Default for KindTable {
    fn default() -> Self {
        Self::new()
    }
}

impl KindTable {
    /// An empty table.
    pub const fn new() -> Self {
        KindTable {
            len: 0,
            mass: [1.0; MAX_KINDS],
            inv_mass: [1.0; MAX_KINDS],
            viscosity: [0.0; MAX_KINDS],
            mobile: [true; MAX_KINDS],
            strength: [[0.0; MAX_KINDS]; MAX_KINDS],
        }
    }

    /// Adds a kind; a full table hands it back.
    pub fn add(&mut self, kind: Kind) -> Result<KindId, KindError> {
        kind.validate()?;
        if self.len == MAX_KINDS {
            return Err(KindError::Full(kind));
        }
        let i = self.len;
        self.mass[i] = kind.mass;
        self.inv_mass[i] = 1.0 / kind.mass;
        self.viscosity[i] = kind.viscosity;
        self.mobile[i] = kind.mobile;
        self.len += 1;
        Ok(KindId(i as u8))
    }

    /// Replaces a kind's properties.
    pub fn set(&mut self, id: KindId, kind: Kind) -> Result<(), KindError> {
        self.check(id)?;
        kind.validate()?;
        let i = id.0 as usize;
        self.mass[i] = kind.mass;
        self.inv_mass[i] = 1.0 / kind.mass;
        self.viscosity[i] = kind.viscosity;
        self.mobile[i] = kind.mobile;
        Ok(())
    }

    /// Sets `s_ab = s_ba = s`.
    pub fn set_interaction(&mut self, a: KindId, b: KindId, s: f64) -> Result<(), KindError> {
        self.check(a)?;
        self.check(b)?;
        if !s.is_finite() {
            return Err(KindError::Invalid {
                field: "interaction",
                value: s,
                allowed: "interaction strength must be finite",
            });
        }
        self.strength[a.0 as usize][b.0 as usize] = s;
        self.strength[b.0 as usize][a.0 as usize] = s;
        Ok(())
    }

    /// Sets every pair's strength to `s`.
    pub fn set_all_interactions(&mut self, s: f64) -> Result<(), KindError> {
        for a in 0..self.len {
            for b in 0..self.len {
                self.set_interaction(KindId(a as u8), KindId(b as u8), s)?;
            }
        }
        Ok(())
    }

    fn check(&self, id: KindId) -> Result<(), KindError> {
        if (id.0 as usize) < self.len {
            Ok(())
        } else {
            Err(KindError::Unknown(id.0))
        }
    }

    /// Whether `id` is defined.
    pub fn contains(&self, id: KindId) -> bool {
        (id.0 as usize) < self.len
    }

    /// The number of kinds.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no kinds.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Kind `id`'s properties.
    pub fn get(&self, id: KindId) -> Option<Kind> {
        self.contains(id).then(|| {
            let i = id.0 as usize;
            Kind {
                mass: self.mass[i],
                viscosity: self.viscosity[i],
                mobile: self.mobile[i],
            }
        })
    }

    /// Mass of kind index `k` (unchecked range: `k < MAX_KINDS`).
    #[inline(always)]
    pub fn mass(&self, k: u8) -> f64 {
        self.mass[k as usize & (MAX_KINDS - 1)]
    }

    /// `1 / mass` of kind index `k`.
    #[inline(always)]
    pub fn inv_mass(&self, k: u8) -> f64 {
        self.inv_mass[k as usize & (MAX_KINDS - 1)]
    }

    /// Viscosity of kind index `k`.
    #[inline(always)]
    pub fn viscosity(&self, k: u8) -> f64 {
        self.viscosity[k as usize & (MAX_KINDS - 1)]
    }

    /// Whether kind index `k` moves.
    #[inline(always)]
    pub fn mobile(&self, k: u8) -> bool {
        self.mobile[k as usize & (MAX_KINDS - 1)]
    }

    /// Masses by kind index, for the vector lanes ([`crate::simd`]).
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    #[inline(always)]
    pub(crate) fn masses(&self) -> &[f64; MAX_KINDS] {
        &self.mass
    }

    /// `1 / mass` by kind index.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    #[inline(always)]
    pub(crate) fn inv_masses(&self) -> &[f64; MAX_KINDS] {
        &self.inv_mass
    }

    /// Viscosities by kind index.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    #[inline(always)]
    pub(crate) fn viscosities(&self) -> &[f64; MAX_KINDS] {
        &self.viscosity
    }

    /// The row `s_a·` of the interaction matrix.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    #[inline(always)]
    pub(crate) fn strengths(&self, a: u8) -> &[f64; MAX_KINDS] {
        &self.strength[a as usize & (MAX_KINDS - 1)]
    }

    /// `s_ab`.
    #[inline(always)]
    pub fn interaction(&self, a: u8, b: u8) -> f64 {
        self.strength[a as usize & (MAX_KINDS - 1)][b as usize & (MAX_KINDS - 1)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_table_hands_the_kind_back_and_matrix_is_symmetric() {
        let mut t = KindTable::new();
        for _ in 0..MAX_KINDS {
            t.add(Kind::fluid(1.0, 0.0)).unwrap();
        }
        let extra = Kind::boundary(2.0, 1.0);
        assert_eq!(t.add(extra), Err(KindError::Full(extra)));
        t.set_interaction(KindId(1), KindId(5), 0.25).unwrap();
        assert_eq!(t.interaction(5, 1), 0.25);
        assert_eq!(t.interaction(1, 5), 0.25);
        assert!(matches!(
            t.set_interaction(KindId(1), KindId(9), 1.0),
            Err(KindError::Unknown(9))
        ));
        assert!(matches!(
            t.set_interaction(KindId(1), KindId(2), f64::INFINITY),
            Err(KindError::Invalid { .. })
        ));
        assert!(matches!(
            t.add(Kind::fluid(-1.0, 0.0)),
            Err(KindError::Invalid {
                field: "kind.mass",
                ..
            })
        ));
    }
}
