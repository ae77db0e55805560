//! The invasion's set-up: the relaxed block copied over the fracture's box, then the
//! fracture imposed (the paper's procedure, steps 1-2 of [`super`]): what the phase that
//! leaves with `leave = "impose-fracture"` hands on.

use super::{run_config, Invasion, FLUID, RESIDENT, WALL};
use crate::error::HostError;
use crate::experiment::Setup;
use crate::run::state::State;
use meniscus_core::domain::{Dim, Domain};
use meniscus_core::kinds::{Kind, KindTable};
use meniscus_core::{Config, DVec3};

impl Invasion {
    /// The relaxed block copied over the whole box (the fill itself without
    /// `relax_block`), in the box's cell order.
    pub(super) fn tiled(&self, block: &[DVec3]) -> Result<Vec<DVec3>, HostError> {
        let c = self.c();
        let (edges, n) = c.fill_block();
        if n == [1, 1, 1] {
            return Ok(block.to_vec());
        }
        let s = &c.fracture;
        let spec =
            Config::periodic_box(Dim::Three, DVec3::ZERO, DVec3::new(s.lx, s.ly, s.thickness))
                .validate()
                .map_err(|e| HostError::Core(format!("the fill's box: {e}")))?;
        let mut all = Vec::with_capacity(block.len() * n[0] * n[1] * n[2]);
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    let o = DVec3::new(
                        i as f64 * edges[0],
                        j as f64 * edges[1],
                        k as f64 * edges[2],
                    );
                    all.extend(block.iter().map(|&p| p + o));
                }
            }
        }
        all.sort_by_key(|&p| spec.cell_of(p));
        Ok(all)
    }

    /// The state of the fracture imposed on the relaxed fill `filled` (the whole set, so
    /// every rank makes the same state; `root` prints what it made), at time step `dt`.
    pub(super) fn impose(
        &mut self,
        filled: &[DVec3],
        root: bool,
        dt: f64,
    ) -> Result<State, HostError> {
        let c = self.site.c.clone();
        let f = &self.site.f;
        let (dx, _) = f.spacing();
        let sample = (0.5 * dx).min(0.125);
        let (lx, ly, lz) = (c.fracture.lx, c.fracture.ly, c.fracture.thickness);
        let (mut walls, mut pool, mut resident) = (Vec::new(), Vec::new(), Vec::new());
        for &p in filled {
            if f.is_open(p.x, p.y, p.z) {
                // Periodic along the flow: the whole aperture keeps its fluid.
                let below = c.resident.and_then(|r| r.below).is_some_and(|z| p.z < z);
                if c.periodic_x && below {
                    resident.push(p);
                } else if c.periodic_x || p.x < c.pool_length {
                    pool.push(p);
                } else if c.resident.is_some() && p.x < self.site.sink {
                    resident.push(p);
                }
            } else if f.solid_distance(p.x, p.y, p.z, c.wall_layer, sample) <= c.wall_layer {
                walls.push(p);
            }
        }
        let mut config = run_config(&c);
        config.dt = dt;
        let core = |e: &dyn std::fmt::Display| HostError::Core(format!("invasion kinds: {e}"));
        let mut kinds = KindTable::new();
        kinds
            .add(Kind::fluid(1.0, c.viscosity))
            .map_err(|e| core(&e))?;
        kinds
            .add(Kind::boundary(1.0, c.viscosity))
            .map_err(|e| core(&e))?;
        kinds
            .set_interaction(FLUID, FLUID, c.fluid.fluid)
            .map_err(|e| core(&e))?;
        kinds
            .set_interaction(FLUID, WALL, c.fluid.boundary)
            .map_err(|e| core(&e))?;
        if let Some(r) = c.resident {
            kinds
                .add(Kind::fluid(1.0, r.viscosity_or(c.viscosity)))
                .map_err(|e| core(&e))?;
            kinds
                .set_interaction(RESIDENT, RESIDENT, r.wettability.fluid)
                .map_err(|e| core(&e))?;
            kinds
                .set_interaction(RESIDENT, WALL, r.wettability.boundary)
                .map_err(|e| core(&e))?;
            kinds
                .set_interaction(RESIDENT, FLUID, r.cross)
                .map_err(|e| core(&e))?;
        }
        let n = walls.len() + pool.len() + resident.len();
        let mut kind = vec![WALL.0; walls.len()];
        kind.extend(std::iter::repeat_n(FLUID.0, pool.len()));
        kind.extend(std::iter::repeat_n(RESIDENT.0, resident.len()));
        self.setup = Setup {
            rng: self.rng.clone(),
            pool: pool.len() as u64,
            mobile0: (pool.len() + resident.len()) as u64,
            boundary: walls.len() as u64,
            filled: filled.len() as u64,
            particles: n as u64,
        };
        if root {
            crate::note!(
                "fill of {} particles relaxed in {:.1} s; {} boundary, pool {}, resident {}; \
                 open volume {:.1}",
                filled.len(),
                self.relax_seconds,
                walls.len(),
                pool.len(),
                resident.len(),
                self.site.open_volume
            );
        }
        let mut pos = walls;
        pos.extend(pool);
        pos.extend(resident);
        // Partners within the kernel range (the box padded by one range along its closed axes,
        // so the count's periodic binning finds no pair across them): what `meniscus bench
        // --neighbors` compares with.
        let padded = Domain {
            lo: DVec3::ZERO,
            hi: DVec3::new(lx + 1.0, ly, lz + 1.0),
            periodic: [true, true, true],
        };
        if root {
            crate::note!(
                "{} particles at the start of the invasion, {:.1} neighbours each on average",
                pos.len(),
                crate::bench::count_neighbors(&pos, &padded, Dim::Three)
            );
        }
        Ok(State {
            config,
            kinds,
            walls: self.walls.clone(),
            beta_max: 1.5,
            vel: vec![DVec3::ZERO; n],
            acc: None,
            kind,
            id: (0..n as u32).collect(),
            next_id: n as u32,
            pos,
            time: 0.0,
            steps: 0,
            skin: 0.0,
            list_origin: None,
            lists_overflowed: false,
        })
    }
}
