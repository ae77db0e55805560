//! Shared writes for the scatter passes ([`crate::passes::density_block`],
//! [`crate::passes::forces_block`]).
//!
//! A scatter pass visits each pair once and adds to both particles, so a task writes to
//! particles outside its own range. [`crate::grid::Blocks`] colors the blocks so that tasks of
//! one color write to disjoint particles; [`Shared`] is the one place that turns that
//! guarantee into concurrent `&mut` access. Indices are bounds-checked, so a mistake in the
//! coloring cannot reach outside the array, but it is a data race (two threads writing one
//! particle's sum at once), which is undefined behaviour: hence [`Shared::new`] is `unsafe`
//! and the module is private to the crate.
#![allow(unsafe_code)]

use core::marker::PhantomData;

/// A mutable slice that tasks of one color write through at once.
#[derive(Debug)]
pub struct Shared<'a, T> {
    ptr: *mut T,
    len: usize,
    _borrow: PhantomData<&'a mut [T]>,
}

// SAFETY: `Shared` only hands out `&mut T` through `get`, whose contract is that no two
// threads use the same index at once; `T: Send` lets the values be written from any thread.
unsafe impl<T: Send> Sync for Shared<'_, T> {}
// SAFETY: as above; moving the handle moves a unique borrow of the slice.
unsafe impl<T: Send> Send for Shared<'_, T> {}

impl<'a, T> Shared<'a, T> {
    /// Borrows `data` for the length of the pass.
    ///
    /// # Safety
    /// While the handle lives, no element may be accessed through it ([`Self::get`], or the
    /// pair passes that take it) from two threads at once: only blocks of one
    /// [`crate::grid::Blocks`] color may run concurrently, and never one block twice at once
    /// (what an [`crate::exec::Executor`] promises for the tasks of one `run_tasks` call).
    pub unsafe fn new(data: &'a mut [T]) -> Self {
        Shared {
            ptr: data.as_mut_ptr(),
            len: data.len(),
            _borrow: PhantomData,
        }
    }

    /// Element `i`.
    ///
    /// # Safety
    /// No other thread may access element `i` while the reference lives. The scatter passes
    /// keep this by running only blocks of one [`crate::grid::Blocks`] color at a time.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn get(&self, i: usize) -> &mut T {
        assert!(i < self.len, "scatter index {i} out of {}", self.len);
        // SAFETY: in bounds (checked above); exclusive by the caller's contract.
        unsafe { &mut *self.ptr.add(i) }
    }

    /// Elements `range`.
    ///
    /// # Safety
    /// No other thread may access these elements while the slice lives (as for [`Self::get`]).
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn slice(&self, range: core::ops::Range<usize>) -> &mut [T] {
        assert!(
            range.start <= range.end && range.end <= self.len,
            "scatter range {range:?} out of {}",
            self.len
        );
        // SAFETY: in bounds (checked above); exclusive by the caller's contract.
        unsafe { core::slice::from_raw_parts_mut(self.ptr.add(range.start), range.len()) }
    }
}
