//! Heap-owned buffers lent to the core (STYLE.md practice 3: the core borrows, the host owns).
//!
//! [`HostStorage`] holds one `Vec` per core buffer, sized once for a particle capacity and a
//! cell count, and lends them as [`Buffers`]. Nothing grows during a run.

use meniscus_core::storage::Buffers;
use meniscus_core::GridSpec;
use meniscus_core::{Config, DVec3};

/// Most neighbour cells the host allocates (256 MiB of cell starts).
pub const MAX_CELLS: usize = 1 << 26;

/// `Vec`-backed storage for a fixed number of particles and cells.
#[derive(Debug, Default)]
pub struct HostStorage {
    pos: Vec<DVec3>,
    vel: Vec<DVec3>,
    vel_pred: Vec<DVec3>,
    acc: Vec<DVec3>,
    rho: Vec<f64>,
    inv_rho: Vec<f64>,
    pres: Vec<f64>,
    wall_d: Vec<f64>,
    kind: Vec<u8>,
    id: Vec<u32>,
    cell_of: Vec<u32>,
    order: Vec<u32>,
    cell_start: Vec<u32>,
    pair_marks: Vec<u8>,
}

impl HostStorage {
    /// Storage for `particles` particles and `cells` neighbour cells.
    pub fn new(particles: usize, cells: usize) -> Self {
        HostStorage {
            pos: vec![DVec3::ZERO; particles],
            vel: vec![DVec3::ZERO; particles],
            vel_pred: vec![DVec3::ZERO; particles],
            acc: vec![DVec3::ZERO; particles],
            rho: vec![0.0; particles],
            inv_rho: vec![0.0; particles],
            pres: vec![0.0; particles],
            wall_d: vec![0.0; particles],
            kind: vec![0; particles],
            id: vec![0; particles],
            cell_of: vec![0; particles],
            order: vec![0; particles],
            cell_start: vec![0; cells + 1],
            pair_marks: vec![0; particles * Buffers::PAIR_MARKS_PER_PARTICLE],
        }
    }

    /// The same storage with `bytes` per particle of the optional hit-mask scratch
    /// ([`Buffers::pair_marks`]; [`Buffers::PAIR_MARKS_PER_PARTICLE`] by default, 0 for none).
    /// The results are the same bits for any size.
    pub fn with_pair_marks(mut self, bytes: usize) -> Self {
        self.pair_marks = vec![0; self.pos.len() * bytes];
        self
    }

    /// Storage for `particles` particles and exactly the cells `config`'s domain needs.
    pub fn for_config(
        config: &Config,
        particles: usize,
    ) -> Result<Self, meniscus_core::error::ConfigError> {
        let spec = config.validate()?;
        let cells = GridSpec::cells(&spec);
        if cells > MAX_CELLS {
            return Err(meniscus_core::error::ConfigError::TooManyCells {
                needed: cells,
                capacity: MAX_CELLS,
            });
        }
        Ok(Self::new(particles, cells))
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.pos.len() * Buffers::BYTES_PER_PARTICLE
            + self.cell_start.len() * Buffers::BYTES_PER_CELL
            + self.pair_marks.len()
    }

    /// Lends every buffer.
    pub fn buffers(&mut self) -> Buffers<'_> {
        Buffers {
            pos: &mut self.pos,
            vel: &mut self.vel,
            vel_pred: &mut self.vel_pred,
            acc: &mut self.acc,
            rho: &mut self.rho,
            inv_rho: &mut self.inv_rho,
            pres: &mut self.pres,
            wall_d: &mut self.wall_d,
            kind: &mut self.kind,
            id: &mut self.id,
            cell_of: &mut self.cell_of,
            order: &mut self.order,
            cell_start: &mut self.cell_start,
            pair_marks: &mut self.pair_marks,
        }
    }
}
