//! How a step runs its passes.
//!
//! A per-particle pass of a step reads shared state and writes a disjoint
//! range of per-particle outputs, so a pass over `0..n` may be cut into chunks run in any
//! order, on any thread, with bitwise the same result ([`Executor::run`]). A pair pass runs
//! color by color; the blocks of one color write to disjoint particles and run as independent
//! tasks ([`Executor::run_tasks`]). An [`Executor`] does the cutting: [`Serial`] runs one
//! chunk here; the host crate's executor runs chunks on rayon threads.

/// Per-particle output slices that can be cut into disjoint ranges.
pub trait Chunk: Sized + Send {
    /// Number of particles covered.
    fn len(&self) -> usize;
    /// Whether empty.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Cuts into `[0, mid)` and `[mid, len)`.
    fn split_at(self, mid: usize) -> (Self, Self);
}

impl<T: Send> Chunk for &mut [T] {
    fn len(&self) -> usize {
        <[T]>::len(self)
    }
    fn split_at(self, mid: usize) -> (Self, Self) {
        self.split_at_mut(mid)
    }
}

impl<A: Chunk, B: Chunk> Chunk for (A, B) {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (a0, a1) = self.0.split_at(mid);
        let (b0, b1) = self.1.split_at(mid);
        ((a0, b0), (a1, b1))
    }
}

impl<A: Chunk, B: Chunk, C: Chunk> Chunk for (A, B, C) {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (a0, a1) = self.0.split_at(mid);
        let (b0, b1) = self.1.split_at(mid);
        let (c0, c1) = self.2.split_at(mid);
        ((a0, b0, c0), (a1, b1, c1))
    }
}

impl<A: Chunk, B: Chunk, C: Chunk, D: Chunk> Chunk for (A, B, C, D) {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (a0, a1) = self.0.split_at(mid);
        let (b0, b1) = self.1.split_at(mid);
        let (c0, c1) = self.2.split_at(mid);
        let (d0, d1) = self.3.split_at(mid);
        ((a0, b0, c0, d0), (a1, b1, c1, d1))
    }
}

/// Runs the passes of a step: `f(start, chunk)` over disjoint chunks covering `data`
/// ([`Executor::run`]), and `f(task)` for the tasks of one color of a scatter pass
/// ([`Executor::run_tasks`]).
///
/// # Safety
///
/// The pair passes of [`crate::Simulation::step_with`] write to particles outside their own
/// block through shared pointers; what keeps those writes free of data races is that only
/// blocks of one color run at once and that no block runs twice at once. An implementation
/// must therefore keep, for every call:
///
/// * [`Executor::run_tasks`]`(count, f)` calls `f(t)` exactly once for each task index `t`
///   in `0..count` and never with an index outside `0..count`; a task never runs
///   concurrently with itself (the calls for *different* indices may run at once, on any
///   threads, in any order); and every call of `f` has returned before `run_tasks` returns.
/// * [`Executor::run`]`(data, f)` hands `f` chunks obtained from `data` by
///   [`Chunk::split_at`] only, so the chunks are disjoint, cover `data` exactly once, and each
///   comes with `start`, the index of its first particle in `data`; `f` is called once per
///   chunk and every call has returned before `run` returns.
///
/// Safe code cannot break the disjointness of [`Executor::run`]'s chunks (they are unique
/// borrows), but the step relies on the coverage and the offsets to leave every buffer the
/// unsafe pair code reads fully and correctly written. An executor that only delegates to
/// another one that keeps this contract (or runs everything in order on the calling
/// thread, like [`Serial`]) keeps it too.
#[allow(unsafe_code)]
pub unsafe trait Executor {
    /// Runs the pass.
    fn run<C: Chunk, F: Fn(usize, C) + Sync>(&self, data: C, f: F);

    /// Runs `f(task)` for every task in `0..count`, in any order or at once, each exactly
    /// once: the tasks of one call write to disjoint data (the blocks of one color of a
    /// scatter pass). The default runs them in order on the calling thread.
    fn run_tasks<F: Fn(usize) + Sync>(&self, count: usize, f: F) {
        for t in 0..count {
            f(t);
        }
    }

    /// How many threads the passes may run on at once (a study that starts whole runs of
    /// its own gives them as many). The default: 1.
    fn threads(&self) -> usize {
        1
    }
}

/// Runs every pass as one chunk on the calling thread.
#[derive(Clone, Copy, Debug, Default)]
pub struct Serial;

// SAFETY: one chunk (all of `data`, start 0) and the default `run_tasks` (every task once,
// in order, on the calling thread): the contract holds trivially.
#[allow(unsafe_code)]
unsafe impl Executor for Serial {
    fn run<C: Chunk, F: Fn(usize, C) + Sync>(&self, data: C, f: F) {
        f(0, data)
    }
}

/// Runs chunks of at most `size` particles one after the other: the same cuts a threaded
/// executor makes, on one thread (tests use it to show chunking changes no bit).
#[derive(Clone, Copy, Debug)]
pub struct Chunked {
    /// Largest chunk.
    pub size: usize,
}

// SAFETY: the chunks come from `split_at` and cover `data` once with their true offsets;
// the tasks run once each, last first, one after the other on the calling thread.
#[allow(unsafe_code)]
unsafe impl Executor for Chunked {
    fn run<C: Chunk, F: Fn(usize, C) + Sync>(&self, data: C, f: F) {
        let size = self.size.max(1);
        let mut rest = data;
        let mut start = 0;
        while rest.len() > size {
            let (head, tail) = rest.split_at(size);
            f(start, head);
            start += size;
            rest = tail;
        }
        f(start, rest)
    }

    /// Runs the tasks last first, to show that their order changes no bit.
    fn run_tasks<F: Fn(usize) + Sync>(&self, count: usize, f: F) {
        for t in (0..count).rev() {
            f(t);
        }
    }
}
