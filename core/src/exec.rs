//! How a step runs its passes.
//!
//! A per-particle pass of a step ([`crate::passes`]) reads shared state and writes a disjoint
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

/// Runs `f(start, chunk)` over disjoint chunks covering `data`; `start` is the index of the
/// chunk's first particle.
pub trait Executor {
    /// Runs the pass.
    fn run<C: Chunk, F: Fn(usize, C) + Sync>(&self, data: C, f: F);

    /// Runs `f(task)` for every task in `0..count`, in any order or at once: the tasks of
    /// one call write to disjoint data (the blocks of one color of a scatter pass,
    /// [`crate::grid::Blocks`]). The default runs them in order on the calling thread.
    fn run_tasks<F: Fn(usize) + Sync>(&self, count: usize, f: F) {
        for t in 0..count {
            f(t);
        }
    }
}

/// Runs every pass as one chunk on the calling thread.
#[derive(Clone, Copy, Debug, Default)]
pub struct Serial;

impl Executor for Serial {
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

impl Executor for Chunked {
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
