//! From an [`Experiment`] to the initial [`State`]: kinds and the interaction matrix \[11\],
//! walls, and the particles of every fill (lattice or seeded random points from
//! [`meniscus_core::placement`]), in the order the scenario lists them.
//!
//! The optional relaxation phase runs in [`crate::run`], which needs a live simulation.

use crate::error::{HostError, ScenarioError};
use crate::rng::SplitMix64;
use crate::run::state::State;
use crate::scenario::check::{Experiment, Method, WallDef, MAX_PARTICLES};
use meniscus_core::kinds::{KindId, KindTable};
use meniscus_core::placement;
use meniscus_core::DVec3;

impl Experiment {
    /// The kinds and the interaction matrix \[11\], in kind-index order.
    pub fn kind_table(&self) -> Result<KindTable, HostError> {
        let mut kinds = KindTable::new();
        for k in &self.kinds {
            kinds
                .add(*k)
                .map_err(|e| HostError::Core(format!("kinds: {e}")))?;
        }
        for &(a, b, s) in &self.interactions {
            kinds
                .set_interaction(KindId(a), KindId(b), s)
                .map_err(|e| HostError::Core(format!("interactions: {e}")))?;
        }
        Ok(kinds)
    }

    /// The initial state at `t = 0`.
    pub fn initial_state(&self) -> Result<State, HostError> {
        let kinds = self.kind_table()?;
        let dim = self.config.dim;
        let mut pos: Vec<DVec3> = Vec::new();
        let mut vel = Vec::new();
        let mut kind = Vec::new();
        for (i, f) in self.fills.iter().enumerate() {
            let before = pos.len();
            match f.method {
                Method::Lattice(dx) => {
                    placement::lattice(&f.shape, dim, dx, |p| {
                        pos.push(p);
                        (pos.len() as u64) <= MAX_PARTICLES
                    });
                }
                Method::Random { count, seed } => {
                    let mut rng = SplitMix64::new(seed);
                    let made =
                        placement::random(&f.shape, dim, count as usize, &mut rng, |p| pos.push(p));
                    if (made as u64) < count {
                        return Err(ScenarioError::invalid(
                            format!("particles[{i}].count"),
                            count,
                            format!("a count the shape can take by rejection sampling (only {made} drawn)"),
                        )
                        .into());
                    }
                }
            }
            if pos.len() as u64 > MAX_PARTICLES {
                return Err(ScenarioError::invalid(
                    "particles",
                    pos.len(),
                    format!("at most {MAX_PARTICLES} particles"),
                )
                .into());
            }
            let added = pos.len() - before;
            vel.extend(std::iter::repeat_n(f.velocity, added));
            kind.extend(std::iter::repeat_n(f.kind, added));
        }
        if pos.is_empty() {
            return Err(ScenarioError::invalid(
                "particles",
                "no particles",
                "fills that place at least one particle (is the spacing larger than the shape?)",
            )
            .into());
        }
        self.check_walls_admit(&pos, &kind)?;
        let n = pos.len() as u32;
        Ok(State {
            config: self.config,
            kinds,
            walls: self.walls.clone(),
            beta_max: self.beta_max,
            pos,
            vel,
            acc: None,
            id: (0..n).collect(),
            next_id: n,
            kind,
            time: 0.0,
            steps: 0,
            skin: 0.0,
            list_origin: None,
            lists_overflowed: false,
        })
    }
}

impl Experiment {
    /// Refuses a reflecting wall with every mobile particle on its solid side at the start
    /// (a normal or `inside` the wrong way round): they would all be thrown back through it
    /// at the first step.
    fn check_walls_admit(&self, pos: &[DVec3], kind: &[u8]) -> Result<(), HostError> {
        let mobile: Vec<DVec3> = pos
            .iter()
            .zip(kind)
            .filter(|(_, &k)| self.kinds.get(k as usize).is_none_or(|k| k.mobile))
            .map(|(p, _)| *p)
            .collect();
        if mobile.is_empty() {
            return Ok(());
        }
        for (k, w) in self.walls.iter().enumerate() {
            let (solid, fix): (Box<dyn Fn(DVec3) -> bool>, &str) = match w {
                WallDef::Plane { plane, .. } => (
                    Box::new(|p: DVec3| plane.normal.dot(p - plane.point) < 0.0),
                    "its normal points to the solid side: flip `normal`",
                ),
                WallDef::Cylinder { cylinder: c, .. } => {
                    let axis = c.axis.normalize_or_zero();
                    (
                        Box::new(move |p: DVec3| {
                            let d = p - c.center;
                            let r = (d - axis * d.dot(axis)).length();
                            if c.inside {
                                r > c.radius
                            } else {
                                r < c.radius
                            }
                        }),
                        "the fluid is on the other side: flip `inside` or change `radius`",
                    )
                }
                WallDef::NoSlip(_) => continue,
            };
            if mobile.iter().all(|&p| solid(p)) {
                return Err(ScenarioError::invalid(
                    format!("walls[{k}]"),
                    match w {
                        WallDef::Plane { .. } => "plane",
                        WallDef::Cylinder { .. } => "cylinder",
                        WallDef::NoSlip(_) => "no-slip",
                    },
                    format!(
                        "every one of the {} mobile particles starts on the solid side of this \
                         wall, so the first step would throw them all through it; {fix}",
                        mobile.len()
                    ),
                )
                .into());
            }
        }
        Ok(())
    }
}
