//! Heap-owned buffers lent to the core (the core borrows, the host owns).
//!
//! [`HostStorage`] holds one block laid out by the core, sized once for a particle capacity
//! and a cell count, and beside it the optional hit-mask scratch ([`Buffers::with_pair_marks`]),
//! and lends them as [`Buffers`]. Nothing grows during a run.

use meniscus_core::storage::{Buffers, BuffersRef, Storage};
use meniscus_core::Config;
use meniscus_core::GridSpec;

/// Most neighbour cells the host allocates (256 MiB of cell starts).
pub const MAX_CELLS: usize = 1 << 26;

/// Heap storage for a fixed number of particles and cells: one block of
/// [`Buffers::words_for`] words, laid out by the core, and the hit-mask scratch
/// ([`Buffers::PAIR_MARKS_PER_PARTICLE`] bytes per particle unless
/// [`HostStorage::with_pair_marks`] says otherwise).
#[derive(Debug)]
pub struct HostStorage {
    words: Vec<u64>,
    pair_marks: Vec<u8>,
    /// The optional pair-list storage ([`HostStorage::with_pair_list`]).
    list_origin: Vec<meniscus_core::DVec3>,
    list_fixed: Vec<f64>,
    pair_list: Vec<u32>,
    /// The optional heights of a fracture's reflecting surfaces
    /// ([`HostStorage::with_surfaces`]).
    surfaces: Vec<f64>,
    particles: usize,
    cells: usize,
}

impl Default for HostStorage {
    /// Storage for no particle and no cell.
    fn default() -> Self {
        Self::new(0, 0)
    }
}

impl HostStorage {
    /// Storage for `particles` particles and `cells` neighbour cells.
    ///
    /// # Panics
    /// If the size cannot be addressed (counts beyond memory: [`HostStorage::for_config`]
    /// checks the cells against [`MAX_CELLS`]).
    pub fn new(particles: usize, cells: usize) -> Self {
        let words = Buffers::words_for(particles, cells)
            .expect("a particle and cell count whose storage can be addressed");
        HostStorage {
            words: vec![0; words],
            pair_marks: vec![0; particles * Buffers::PAIR_MARKS_PER_PARTICLE],
            list_origin: Vec::new(),
            list_fixed: Vec::new(),
            pair_list: Vec::new(),
            surfaces: Vec::new(),
            particles,
            cells,
        }
    }

    /// The same storage with `bytes` per particle of the optional hit-mask scratch
    /// ([`Buffers::with_pair_marks`]; [`Buffers::PAIR_MARKS_PER_PARTICLE`] by default, 0 for
    /// none). The results are the same bits for any size.
    pub fn with_pair_marks(mut self, bytes: usize) -> Self {
        self.pair_marks = vec![0; self.particles * bytes];
        self
    }

    /// The same storage with room for pair lists kept over steps
    /// ([`Buffers::with_pair_list`]): two positions, a density and `entries` list entries per
    /// particle (see [`Buffers::pair_list_words_per_particle`]). The hit-mask scratch, which
    /// only the per-step search reads, is dropped.
    pub fn with_pair_list(mut self, entries: usize) -> Self {
        let words = self
            .particles
            .checked_mul(entries)
            .and_then(|w| w.checked_add(self.particles + 1))
            .expect("a pair list whose size can be addressed");
        self.list_origin = vec![meniscus_core::DVec3::ZERO; 2 * self.particles];
        self.list_fixed = vec![0.0; self.particles];
        self.pair_list = vec![0; words];
        self.pair_marks = Vec::new();
        self
    }

    /// The same storage with room for a fracture's two reflecting surfaces of `points` grid
    /// points each ([`Buffers::with_surfaces`], `Simulation::set_surfaces`).
    pub fn with_surfaces(mut self, points: usize) -> Self {
        self.surfaces = vec![0.0; 2 * points];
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
        if Buffers::words_for(particles, cells).is_none() {
            return Err(meniscus_core::error::ConfigError::OutOfRange {
                field: "particles",
                value: particles as f64,
                allowed: "a count whose storage can be addressed",
            });
        }
        Ok(Self::new(particles, cells))
    }

    /// Bytes held (the hit-mask scratch included).
    pub fn bytes(&self) -> usize {
        self.words.len() * std::mem::size_of::<u64>()
            + self.pair_marks.len()
            + std::mem::size_of_val(self.list_origin.as_slice())
            + std::mem::size_of_val(self.list_fixed.as_slice())
            + std::mem::size_of_val(self.pair_list.as_slice())
            + std::mem::size_of_val(self.surfaces.as_slice())
    }

    /// Lends every buffer.
    pub fn buffers(&mut self) -> Buffers<'_> {
        Buffers::in_words(&mut self.words, self.particles, self.cells)
            .expect("HostStorage::new sized the block with Buffers::words_for")
            .with_pair_marks(&mut self.pair_marks)
            .with_pair_list(
                &mut self.list_origin,
                &mut self.list_fixed,
                &mut self.pair_list,
            )
            .with_surfaces(&mut self.surfaces)
    }
}

/// A simulation may also own its heap storage (`Simulation<HostStorage>`); the host's runs
/// lend it instead (`Simulation<Buffers<'_>>` over [`HostStorage::buffers`]).
impl Storage for HostStorage {
    fn buffers(&mut self) -> Buffers<'_> {
        HostStorage::buffers(self)
    }

    fn view(&self) -> BuffersRef<'_> {
        BuffersRef::in_words(&self.words, self.particles, self.cells)
            .expect("HostStorage::new sized the block with Buffers::words_for")
            .with_list_origin(&self.list_origin)
            .with_surfaces(&self.surfaces)
    }

    /// Grows the surfaces' room to `heights` (heap storage may: it is set once per run).
    fn make_room_for_surfaces(&mut self, heights: usize) {
        if self.surfaces.len() < heights {
            self.surfaces.resize(heights, 0.0);
        }
    }
}
