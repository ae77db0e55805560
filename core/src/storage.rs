//! Storage in two layers.
//!
//! [`Buffers`] is the set of arrays a simulation works in, lent by the caller: a C code or
//! firmware owns the memory and the simulation borrows it. Its layout is this module's
//! business: a caller hands over one block ([`Buffers::in_memory`], [`Buffers::in_words`]) of
//! [`Buffers::bytes_for`] bytes, checked for length and alignment. [`FixedStorage`] is the
//! convenience layer on top: const-generic arrays for `N` particles and `C` cells that lend
//! themselves as [`Buffers`]. Capacity is fixed when a simulation is made and nothing grows
//! during a step.
//!
//! The per-particle arrays are listed once, in `per_particle!` below; the fields of
//! [`Buffers`] and [`FixedStorage`], the byte counts, the layout in caller memory, the arrays
//! [`Simulation::retain`](crate::Simulation::retain) moves and the arrays the cell sort
//! permutes are all derived from that list. To add an array, add one line there.

use crate::error::ConfigError;
use core::mem::{align_of, size_of};
use glam::DVec3;

/// Calls `$m!` with the list of per-particle arrays: `name: Type = zero, role, "doc";`.
///
/// Roles: `state` (part of a particle: moved by `retain` and by the cell sort), `force`
/// (`a(t)`: as `state`, except that the cell sort skips it when the forces are recomputed
/// right after), `derived` (recomputed from the state at every evaluation: moved by `retain`
/// so that readers keep seeing each particle's last value, not by the sort), `scratch`
/// (working space of a pass: never moved). Arrays are laid out in caller memory in this
/// order, so larger alignments come first.
macro_rules! per_particle {
    ($m:ident) => {
        $m! {
            pos: DVec3 = DVec3::ZERO, state, "Positions.";
            vel: DVec3 = DVec3::ZERO, state, "Velocities.";
            vel_pred: DVec3 = DVec3::ZERO, state,
                "Predicted velocities `v* = v + Δt a` (the viscous term of `a(t+Δt)`).";
            acc: DVec3 = DVec3::ZERO, force, "Accelerations.";
            rho: f64 = 0.0, derived, "Densities.";
            inv_rho: f64 = 0.0, derived, "`1/ρ`, kept with the densities for the force pass.";
            pres: f64 = 0.0, derived, "Pressures.";
            wall_d: f64 = 0.0, derived,
                "Signed distance to the nearest no-slip wall (Morris walls only).";
            id: u32 = 0, state,
                "Persistent particle ids (particles move in the arrays as they are sorted by cell).";
            cell_of: u32 = 0, scratch, "Each particle's cell.";
            order: u32 = 0, scratch, "The cell sort's permutation (scratch of each grid rebuild).";
            kind: u8 = 0, state, "Kind indices.";
        }
    };
}

/// The cell sort's move of one array, by role (`force`: unless the forces follow; `derived`
/// and `scratch` arrays are not moved).
macro_rules! sort_step {
    (state, $b:ident . $name:ident, $order:ident, $n:ident, $forces_follow:ident) => {
        crate::grid::permute($order, &mut $b.$name[..$n]);
    };
    (force, $b:ident . $name:ident, $order:ident, $n:ident, $forces_follow:ident) => {
        if !$forces_follow {
            crate::grid::permute($order, &mut $b.$name[..$n]);
        }
    };
    (derived, $b:ident . $name:ident, $order:ident, $n:ident, $forces_follow:ident) => {};
    (scratch, $b:ident . $name:ident, $order:ident, $n:ident, $forces_follow:ident) => {};
}

/// Whether `retain` moves an array of this role.
macro_rules! kept {
    (scratch) => {
        false
    };
    ($other:ident) => {
        true
    };
}

/// The per-cell array: `cell_start`, one entry more than the cells.
type CellEntry = u32;

macro_rules! define_buffers {
    ($($name:ident: $ty:ty = $zero:expr, $role:ident, $doc:literal;)*) => {
        /// The number of per-particle arrays.
        const ARRAYS: usize = [$(stringify!($name)),*].len();

        /// The arrays a simulation works in, over caller memory: one entry per particle in
        /// each per-particle array (all of the same length, the particle capacity) and one
        /// more than the cell capacity in the cell starts. The layout is private: make them
        /// with [`Buffers::in_memory`] or [`Buffers::in_words`] from a block of
        /// [`Buffers::bytes_for`] bytes, or lend a [`FixedStorage`].
        #[derive(Debug)]
        pub struct Buffers<'a> {
            $(
                #[doc = $doc]
                pub(crate) $name: &'a mut [$ty],
            )*
            /// Start of each cell's run of particles (cells + 1 entries).
            pub(crate) cell_start: &'a mut [CellEntry],
            /// Optional scratch (any length, may be empty; [`Buffers::with_pair_marks`]): the
            /// density pass's hit masks, which the force pass of the same step reads instead
            /// of testing the candidates again (AVX2 lanes; `passes::MarksOut`). A particle
            /// needs half a byte per group of four candidates: about 35 bytes at 155
            /// neighbours, 56 at 250; those that do not fit in their run of cells' share
            /// (`len / particles` bytes each) are searched twice. The results are the same
            /// bits with or without it. Not one entry per particle, so not in the
            /// per-particle list nor in the caller-memory layout.
            pub(crate) pair_marks: &'a mut [u8],
            /// Optional pair-list storage ([`Buffers::with_pair_list`], `crate::pairlist`):
            /// the positions at the last list build (the first `capacity`), then the current
            /// ones in the build's periodic images (the next `capacity`; or empty: no lists)...
            pub(crate) list_origin: &'a mut [DVec3],
            /// ... the fixed part of each immobile particle's density (its immobile partners'
            /// share, which the list leaves out), one per particle...
            pub(crate) list_fixed: &'a mut [f64],
            /// ... and the list's words: `particles + 1` starts, then the entries.
            pub(crate) pair_list: &'a mut [u32],
            /// Optional storage for a fracture's two reflecting surfaces
            /// ([`Buffers::with_surfaces`], `crate::surfaces`): two heights per grid point.
            pub(crate) surfaces: &'a mut [f64],
        }

        /// The arrays of a [`Buffers`], shared (what a simulation reads between steps).
        #[derive(Clone, Copy, Debug)]
        #[allow(dead_code)] // Not every array is read between steps.
        pub struct BuffersRef<'a> {
            $(
                #[doc = $doc]
                pub(crate) $name: &'a [$ty],
            )*
            /// Start of each cell's run of particles (cells + 1 entries).
            pub(crate) cell_start: &'a [CellEntry],
            /// The pair list's build positions ([`Buffers::with_pair_list`]; may be empty).
            pub(crate) list_origin: &'a [DVec3],
            /// The surfaces' heights ([`Buffers::with_surfaces`]; may be empty).
            pub(crate) surfaces: &'a [f64],
        }

        impl<'a> BuffersRef<'a> {
            /// The same view with the pair list's build positions (what
            /// [`Buffers::with_pair_list`] lent as `origin`), for storage that lends them.
            pub fn with_list_origin(self, origin: &'a [DVec3]) -> Self {
                BuffersRef {
                    list_origin: origin,
                    ..self
                }
            }

            /// The same view with the surfaces' heights (what [`Buffers::with_surfaces`]
            /// lent), for storage that lends them.
            pub fn with_surfaces(self, heights: &'a [f64]) -> Self {
                BuffersRef {
                    surfaces: heights,
                    ..self
                }
            }

            /// As [`Buffers::in_memory`], shared: the arrays of a block laid out by
            /// [`Buffers::bytes_for`], for reading.
            pub fn in_memory(
                memory: &'a [u8],
                particles: usize,
                cells: usize,
            ) -> Result<Self, ConfigError> {
                Buffers::check_memory(memory, particles, cells)?;
                let (offsets, cell_start, _) =
                    Buffers::layout(particles, cells).expect("checked above");
                let base = memory.as_ptr();
                let mut i = 0;
                #[allow(unsafe_code, unused_assignments)]
                // SAFETY: as in `Buffers::carve`, for shared slices of a shared block.
                let view = unsafe {
                    BuffersRef {
                        $(
                            $name: {
                                let p = base.add(offsets[i]).cast::<$ty>();
                                i += 1;
                                core::slice::from_raw_parts(p, particles)
                            },
                        )*
                        cell_start: core::slice::from_raw_parts(
                            base.add(cell_start).cast::<CellEntry>(),
                            cells + 1,
                        ),
                        list_origin: &[],
                        surfaces: &[],
                    }
                };
                Ok(view)
            }

            /// As [`Buffers::in_words`], shared.
            pub fn in_words(
                memory: &'a [u64],
                particles: usize,
                cells: usize,
            ) -> Result<Self, ConfigError> {
                Self::in_memory(bytes_of_words_ref(memory), particles, cells)
            }
        }

        impl<'a> Buffers<'a> {
            /// The arrays, reborrowed mutably for a shorter time.
            pub fn reborrow(&mut self) -> Buffers<'_> {
                Buffers {
                    $($name: &mut *self.$name,)*
                    cell_start: &mut *self.cell_start,
                    pair_marks: &mut *self.pair_marks,
                    list_origin: &mut *self.list_origin,
                    list_fixed: &mut *self.list_fixed,
                    pair_list: &mut *self.pair_list,
                    surfaces: &mut *self.surfaces,
                }
            }

            /// The arrays, shared.
            pub fn view(&self) -> BuffersRef<'_> {
                BuffersRef {
                    $($name: &*self.$name,)*
                    cell_start: &*self.cell_start,
                    list_origin: &*self.list_origin,
                    surfaces: &*self.surfaces,
                }
            }

            /// Bytes of buffer per particle (the sum over the per-particle arrays).
            pub const BYTES_PER_PARTICLE: usize = 0 $(+ size_of::<$ty>())*;

            /// The alignment [`Buffers::in_memory`] needs: the largest of the arrays'.
            pub const ALIGN: usize = {
                let mut a = align_of::<CellEntry>();
                $(
                    if align_of::<$ty>() > a {
                        a = align_of::<$ty>();
                    }
                )*
                a
            };

            /// Byte offsets of each per-particle array and of the cell starts, and the total
            /// size, for `particles` particles and `cells` cells (`None` on overflow).
            fn layout(particles: usize, cells: usize) -> Option<([usize; ARRAYS], usize, usize)> {
                let mut at = 0usize;
                let mut offsets = [0usize; ARRAYS];
                let mut i = 0;
                $(
                    at = at.checked_next_multiple_of(align_of::<$ty>())?;
                    offsets[i] = at;
                    at = at.checked_add(particles.checked_mul(size_of::<$ty>())?)?;
                    i += 1;
                )*
                debug_assert_eq!(i, ARRAYS);
                at = at.checked_next_multiple_of(align_of::<CellEntry>())?;
                let cell_start = at;
                at = at.checked_add(cells.checked_add(1)?.checked_mul(size_of::<CellEntry>())?)?;
                let total = at.checked_next_multiple_of(Self::ALIGN)?;
                (total <= isize::MAX as usize).then_some((offsets, cell_start, total))
            }

            /// Carves the arrays out of `memory` (checked by the callers: aligned to
            /// [`Self::ALIGN`] and at least the layout's total long).
            #[allow(unsafe_code)] // Reinterpreting bytes as plain numbers, argued below.
            #[allow(unused_assignments)] // The last array's `i += 1`.
            fn carve(memory: &'a mut [u8], particles: usize, cells: usize) -> Self {
                let (offsets, cell_start, total) =
                    Self::layout(particles, cells).expect("checked by the caller");
                assert!(memory.len() >= total && (memory.as_ptr() as usize).is_multiple_of(Self::ALIGN));
                let base = memory.as_mut_ptr();
                let mut i = 0;
                // SAFETY: every region lies inside `memory` (`layout`, and the length checked
                // above), is aligned for its type (the block is aligned to `ALIGN`, the
                // largest alignment, and each offset to its type's) and is disjoint from the
                // others (offsets increase by each region's size). The types are plain
                // numbers (`f64`, `u32`, `u8` and `DVec3`, three `f64`s) for which every
                // initialised bit pattern is a valid value, and `memory` is initialised
                // bytes. The regions borrow `memory` for `'a`, exclusively, as it was lent.
                unsafe {
                    Buffers {
                        $(
                            $name: {
                                let p = base.add(offsets[i]).cast::<$ty>();
                                i += 1;
                                core::slice::from_raw_parts_mut(p, particles)
                            },
                        )*
                        cell_start: core::slice::from_raw_parts_mut(
                            base.add(cell_start).cast::<CellEntry>(),
                            cells + 1,
                        ),
                        pair_marks: &mut [],
                        list_origin: &mut [],
                        list_fixed: &mut [],
                        pair_list: &mut [],
                        surfaces: &mut [],
                    }
                }
            }

            /// Moves particle `from`'s entries to `to` in every array `retain` keeps.
            pub(crate) fn move_particle(&mut self, from: usize, to: usize) {
                $(
                    if kept!($role) {
                        self.$name[to] = self.$name[from];
                    }
                )*
            }

            /// Moves the first `n` particles into the cell order of `self.order[..n]`
            /// (`crate::grid::permute`): every `state` array, and `a(t)` unless
            /// `forces_follow` (it is about to be overwritten).
            pub(crate) fn permute_into_cell_order(&mut self, n: usize, forces_follow: bool) {
                let b = self;
                let order = &mut b.order[..n];
                $(sort_step!($role, b.$name, order, n, forces_follow);)*
            }

            /// Particle capacity.
            pub fn particle_capacity(&self) -> usize {
                self.pos.len()
            }
        }

        /// Owned fixed-capacity storage for `N` particles and `C - 1` cells (`C` cell-start
        /// entries: one more than the cells closes the last cell).
        #[derive(Debug)]
        pub struct FixedStorage<const N: usize, const C: usize> {
            $($name: [$ty; N],)*
            cell_start: [CellEntry; C],
        }

        impl<const N: usize, const C: usize> FixedStorage<N, C> {
            /// Zeroed storage.
            pub const fn new() -> Self {
                FixedStorage {
                    $($name: [$zero; N],)*
                    cell_start: [0; C],
                }
            }

            /// Lends the arrays. The cell capacity is `C - 1` (one entry closes the last cell).
            pub fn buffers(&mut self) -> Buffers<'_> {
                Buffers {
                    $($name: &mut self.$name,)*
                    cell_start: &mut self.cell_start,
                    pair_marks: &mut [],
                    list_origin: &mut [],
                    list_fixed: &mut [],
                    pair_list: &mut [],
                    surfaces: &mut [],
                }
            }

            /// The arrays, shared.
            pub fn view(&self) -> BuffersRef<'_> {
                BuffersRef {
                    $($name: &self.$name,)*
                    cell_start: &self.cell_start,
                    list_origin: &[],
                    surfaces: &[],
                }
            }
        }
    };
}

per_particle!(define_buffers);

impl<'a> Buffers<'a> {
    /// Bytes per cell.
    pub const BYTES_PER_CELL: usize = size_of::<CellEntry>();

    /// The bytes of [`Buffers::with_pair_marks`] scratch per particle the host lends (not
    /// counted in [`Buffers::BYTES_PER_PARTICLE`] nor in [`Buffers::bytes_for`]: the scratch
    /// is optional).
    pub const PAIR_MARKS_PER_PARTICLE: usize = 40;

    /// The same buffers with `marks` as the optional hit-mask scratch of the density and
    /// force passes (any length; [`Buffers::PAIR_MARKS_PER_PARTICLE`] per particle is what
    /// the host lends). The results are the same bits for any length, empty included (what
    /// [`Buffers::in_memory`] and [`FixedStorage`] lend).
    pub fn with_pair_marks(self, marks: &'a mut [u8]) -> Self {
        Buffers {
            pair_marks: marks,
            ..self
        }
    }

    /// The same buffers with storage for pair lists kept over several steps
    /// ([`crate::Simulation::set_pair_list_skin`]): `origin` holds the positions at the last
    /// list build and the current ones in that build's periodic images (two per particle of
    /// the capacity), `fixed` the share of each immobile particle's density that its
    /// immobile partners give (one per particle: the list leaves pairs of two immobile
    /// particles out, as their positions never change), `words` the list (the capacity plus
    /// one starts, then about [`Buffers::pair_list_words_per_particle`] entries per
    /// particle). Lists are used only when both are long enough; a list that outgrows
    /// `words` turns them off for the rest of the run ([`crate::Simulation::pair_list_overflowed`]).
    pub fn with_pair_list(
        self,
        origin: &'a mut [DVec3],
        fixed: &'a mut [f64],
        words: &'a mut [u32],
    ) -> Self {
        Buffers {
            list_origin: origin,
            list_fixed: fixed,
            pair_list: words,
            ..self
        }
    }

    /// The same buffers with storage for a fracture's two reflecting surfaces
    /// ([`crate::Simulation::set_surfaces`]): at least two heights per grid point (the
    /// lower surface's, then the upper one's).
    pub fn with_surfaces(self, heights: &'a mut [f64]) -> Self {
        Buffers {
            surfaces: heights,
            ..self
        }
    }

    /// The list entries per particle to lend for a skin of `skin` over the support
    /// `support`, with `neighbours` partners within the support: half of them (each pair
    /// is listed once) times the volume ratio `(1 + skin/support)^d`, with a margin of a
    /// half for denser spots.
    pub fn pair_list_words_per_particle(
        dim: crate::domain::Dim,
        neighbours: f64,
        skin: f64,
        support: f64,
    ) -> usize {
        let ratio = libm::pow(1.0 + skin / support, dim.count() as f64);
        libm::ceil(0.5 * neighbours * ratio * 1.5) as usize
    }

    /// The bytes [`Buffers::in_memory`] needs for `particles` particles and `cells` cells
    /// (a multiple of [`Buffers::ALIGN`]; padding between arrays included), or `None` if that
    /// cannot be addressed.
    pub fn bytes_for(particles: usize, cells: usize) -> Option<usize> {
        Self::layout(particles, cells).map(|(_, _, total)| total)
    }

    /// The `u64` words [`Buffers::in_words`] needs (`bytes_for / 8`).
    pub fn words_for(particles: usize, cells: usize) -> Option<usize> {
        Self::bytes_for(particles, cells).map(|b| b.div_ceil(size_of::<u64>()))
    }

    /// Buffers for `particles` particles and `cells` cells in caller memory, which must be
    /// aligned to [`Buffers::ALIGN`] and hold at least [`Buffers::bytes_for`] bytes (more is
    /// left unused). The content of `memory` does not matter (a simulation starts empty).
    ///
    /// Errors: [`ConfigError::Misaligned`], [`ConfigError::BufferTooSmall`] (naming the
    /// bytes needed), and [`ConfigError::OutOfRange`] for counts whose size cannot be
    /// addressed.
    pub fn in_memory(
        memory: &'a mut [u8],
        particles: usize,
        cells: usize,
    ) -> Result<Self, ConfigError> {
        Self::check_memory(memory, particles, cells)?;
        Ok(Self::carve(memory, particles, cells))
    }

    /// The checks of [`Buffers::in_memory`].
    fn check_memory(memory: &[u8], particles: usize, cells: usize) -> Result<(), ConfigError> {
        let Some(needed) = Self::bytes_for(particles, cells) else {
            return Err(ConfigError::OutOfRange {
                field: "particles and cells",
                value: particles as f64,
                allowed: "a buffer size that can be addressed",
            });
        };
        let address = memory.as_ptr() as usize;
        if !address.is_multiple_of(Self::ALIGN) {
            return Err(ConfigError::Misaligned {
                address,
                align: Self::ALIGN,
            });
        }
        if memory.len() < needed {
            return Err(ConfigError::BufferTooSmall {
                buffer: "memory (bytes)",
                needed,
                got: memory.len(),
            });
        }
        Ok(())
    }

    /// As [`Buffers::in_memory`], over `u64` words (always aligned; at least
    /// [`Buffers::words_for`] of them): what a host that allocates uses.
    pub fn in_words(
        memory: &'a mut [u64],
        particles: usize,
        cells: usize,
    ) -> Result<Self, ConfigError> {
        const { assert!(Self::ALIGN <= align_of::<u64>()) };
        let bytes = core::mem::size_of_val(memory);
        // Safe view of the words as bytes (u64 has no padding; u8 any alignment).
        let bytes = bytes_of_words(memory, bytes);
        Self::in_memory(bytes, particles, cells)
    }

    /// Cell capacity.
    pub fn cell_capacity(&self) -> usize {
        self.cell_start.len().saturating_sub(1)
    }
}

/// `words` as bytes.
#[allow(unsafe_code)] // A view of plain integers as bytes.
fn bytes_of_words(words: &mut [u64], len: usize) -> &mut [u8] {
    debug_assert_eq!(len, core::mem::size_of_val(words));
    // SAFETY: `words` is `len` initialised bytes (u64 has no padding), u8 has alignment 1
    // and every bit pattern is a valid u8 and u64; the borrow is moved into the result.
    unsafe { core::slice::from_raw_parts_mut(words.as_mut_ptr().cast::<u8>(), len) }
}

/// `words` as bytes, shared.
#[allow(unsafe_code)] // A view of plain integers as bytes.
fn bytes_of_words_ref(words: &[u64]) -> &[u8] {
    // SAFETY: as in `bytes_of_words`, shared.
    unsafe {
        core::slice::from_raw_parts(words.as_ptr().cast::<u8>(), core::mem::size_of_val(words))
    }
}

/// Where a simulation's arrays live: owned ([`FixedStorage`] inline, a host's heap block) or
/// lent ([`Buffers`] over caller memory). A `Simulation<S>` holds its `S` and asks it for
/// the arrays when it works on them; nothing is allocated.
///
/// # Contract
/// Every call returns the same arrays (the same memory, of the same lengths, holding what the
/// last call left in them) for as long as the storage lives: the simulation's state is in
/// them between calls.
pub trait Storage {
    /// The arrays, for changing them.
    fn buffers(&mut self) -> Buffers<'_>;
    /// The arrays, for reading them.
    fn view(&self) -> BuffersRef<'_>;
    /// Asked by [`crate::Simulation::set_surfaces`] before it copies `heights` surface
    /// heights in: storage that can make room for them (a host's heap) may do so here. The
    /// default does nothing (the room is what [`Buffers::with_surfaces`] lent).
    fn make_room_for_surfaces(&mut self, heights: usize) {
        let _ = heights;
    }
}

impl Storage for Buffers<'_> {
    fn buffers(&mut self) -> Buffers<'_> {
        self.reborrow()
    }
    fn view(&self) -> BuffersRef<'_> {
        Buffers::view(self)
    }
}

impl<const N: usize, const C: usize> Storage for FixedStorage<N, C> {
    fn buffers(&mut self) -> Buffers<'_> {
        FixedStorage::buffers(self)
    }
    fn view(&self) -> BuffersRef<'_> {
        FixedStorage::view(self)
    }
}

impl<S: Storage + ?Sized> Storage for &mut S {
    fn buffers(&mut self) -> Buffers<'_> {
        (**self).buffers()
    }
    fn view(&self) -> BuffersRef<'_> {
        (**self).view()
    }
    fn make_room_for_surfaces(&mut self, heights: usize) {
        (**self).make_room_for_surfaces(heights)
    }
}

impl<const N: usize, const C: usize> Default for FixedStorage<N, C> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn caller_memory_is_checked_and_carved_into_disjoint_aligned_arrays() {
        let (n, c) = (10, 7);
        let bytes = Buffers::bytes_for(n, c).unwrap();
        assert!(bytes >= n * Buffers::BYTES_PER_PARTICLE + (c + 1) * Buffers::BYTES_PER_CELL);
        assert_eq!(bytes % Buffers::ALIGN, 0);
        assert_eq!(Buffers::BYTES_PER_PARTICLE, 4 * 24 + 4 * 8 + 3 * 4 + 1);
        let mut words = [0u64; 256];
        let words_needed = Buffers::words_for(n, c).unwrap();
        assert_eq!(
            Buffers::in_words(&mut words[..words_needed - 1], n, c).unwrap_err(),
            ConfigError::BufferTooSmall {
                buffer: "memory (bytes)",
                needed: bytes,
                got: 8 * (words_needed - 1)
            }
        );
        {
            let all = bytes_of_words(&mut words, 256 * 8);
            let err = Buffers::in_memory(&mut all[4..], n, c).unwrap_err();
            assert!(
                matches!(err, ConfigError::Misaligned { align: 8, .. }),
                "{err:?}"
            );
        }
        let base = words.as_ptr() as usize;
        let b = Buffers::in_words(&mut words[..words_needed], n, c).unwrap();
        assert_eq!((b.particle_capacity(), b.cell_capacity()), (n, c));
        // Every array in the block, aligned, none overlapping another.
        let mut regions = [
            (b.pos.as_ptr() as usize, 24 * n, 8),
            (b.vel.as_ptr() as usize, 24 * n, 8),
            (b.vel_pred.as_ptr() as usize, 24 * n, 8),
            (b.acc.as_ptr() as usize, 24 * n, 8),
            (b.rho.as_ptr() as usize, 8 * n, 8),
            (b.inv_rho.as_ptr() as usize, 8 * n, 8),
            (b.pres.as_ptr() as usize, 8 * n, 8),
            (b.wall_d.as_ptr() as usize, 8 * n, 8),
            (b.id.as_ptr() as usize, 4 * n, 4),
            (b.cell_of.as_ptr() as usize, 4 * n, 4),
            (b.order.as_ptr() as usize, 4 * n, 4),
            (b.kind.as_ptr() as usize, n, 1),
            (b.cell_start.as_ptr() as usize, 4 * (c + 1), 4),
        ];
        regions.sort();
        let mut end = base;
        for (start, len, align) in regions {
            assert!(start >= end && start % align == 0);
            end = start + len;
        }
        assert!(end <= base + bytes);
        assert!(Buffers::bytes_for(usize::MAX / 8, 1).is_none());
        assert!(Buffers::bytes_for(1, usize::MAX).is_none());
    }

    #[test]
    fn fixed_storage_lends_every_array_at_its_capacity() {
        let mut s = FixedStorage::<5, 4>::new();
        let b = s.buffers();
        assert_eq!((b.particle_capacity(), b.cell_capacity()), (5, 3));
        assert!(b.kind.len() == 5 && b.order.len() == 5 && b.wall_d.len() == 5);
        assert!(b.pair_marks.is_empty());
    }

    #[test]
    fn pair_marks_are_lent_beside_the_layout_and_kept_by_reborrows() {
        let (n, c) = (6, 3);
        let mut words = [0u64; 128];
        let needed = Buffers::words_for(n, c).unwrap();
        let mut marks = [0u8; 6 * 5];
        let marks_at = marks.as_ptr();
        // The caller-memory layout holds no marks: the same size with or without them.
        let b = Buffers::in_words(&mut words[..needed], n, c).unwrap();
        assert!(b.pair_marks.is_empty());
        let mut b = b.with_pair_marks(&mut marks);
        assert_eq!((b.particle_capacity(), b.cell_capacity()), (n, c));
        let r = b.reborrow();
        assert_eq!((r.pair_marks.len(), r.pair_marks.as_ptr()), (30, marks_at));
        let via_trait = Storage::buffers(&mut b);
        assert_eq!(via_trait.pair_marks.len(), 30);
    }
}
