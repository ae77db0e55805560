//! A rayon [`Executor`] for core's per-range passes.
//!
//! Every pass of a core step (density \[9\], forces \[8\] and \[11\]-\[12\], the halves of velocity
//! Verlet \[14\]-\[15\]) writes a disjoint range of per-particle outputs from shared inputs, and
//! each particle's sums run in the grid's fixed order. So cutting a pass into chunks and running
//! them on any thread changes no bit: [`Rayon`] recursively halves the data with
//! [`Chunk::split_at`] and runs the halves with `rayon::join` inside its own thread pool, down
//! to a minimum chunk size. The result equals [`meniscus_core::exec::Serial`] bit for bit
//! (`tests/determinism.rs` pins a golden hash for 1, 2 and 8 threads).

use meniscus_core::exec::{Chunk, Executor};

/// Default smallest chunk, in particles: below this a split costs more than it gains.
pub const DEFAULT_MIN_CHUNK: usize = 256;

/// Why a thread pool could not be made.
#[derive(Debug, thiserror::Error)]
#[error("could not start a pool of {threads} threads")]
pub struct PoolError {
    /// The requested number of threads.
    pub threads: usize,
    /// rayon's reason.
    #[source]
    pub source: rayon::ThreadPoolBuildError,
}

/// Runs passes on a private rayon pool.
#[derive(Debug)]
pub struct Rayon {
    pool: rayon::ThreadPool,
    min_chunk: usize,
}

impl Rayon {
    /// A pool of `threads` threads (`0`: one per available core).
    pub fn new(threads: usize) -> Result<Self, PoolError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("meniscus-{i}"))
            .build()
            .map_err(|source| PoolError { threads, source })?;
        Ok(Rayon {
            pool,
            min_chunk: DEFAULT_MIN_CHUNK,
        })
    }

    /// Sets the smallest chunk (at least 1 particle).
    pub fn with_min_chunk(mut self, min_chunk: usize) -> Self {
        self.min_chunk = min_chunk.max(1);
        self
    }

    /// The number of threads in the pool.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// The smallest chunk.
    pub fn min_chunk(&self) -> usize {
        self.min_chunk
    }

    /// The chunk size for a pass over `n` particles: about four chunks per thread, so a slow
    /// chunk can be balanced by stealing, but never below [`Self::min_chunk`].
    fn grain(&self, n: usize) -> usize {
        let target = n.div_ceil(4 * self.threads().max(1));
        target.max(self.min_chunk)
    }
}

fn split<C: Chunk, F: Fn(usize, C) + Sync>(data: C, start: usize, grain: usize, f: &F) {
    let n = data.len();
    if n <= grain {
        f(start, data);
        return;
    }
    let mid = n / 2;
    let (a, b) = data.split_at(mid);
    rayon::join(
        || split(a, start, grain, f),
        || split(b, start + mid, grain, f),
    );
}

// SAFETY: `run` hands out only chunks made by `Chunk::split_at` (recursive halving), each
// with the offset of its first particle, each to exactly one call of `f`, and `rayon::join`
// returns only when both halves are done. `run_tasks` runs every index of `0..count` once:
// serially, or as the items of one `into_par_iter().for_each`, which visits each item once
// and returns when all are done; `install` blocks until then.
#[allow(unsafe_code)]
unsafe impl Executor for Rayon {
    fn run<C: Chunk, F: Fn(usize, C) + Sync>(&self, data: C, f: F) {
        let n = data.len();
        let grain = self.grain(n);
        if n <= grain || self.threads() <= 1 {
            f(0, data);
            return;
        }
        self.pool.install(|| split(data, 0, grain, &f));
    }

    fn run_tasks<F: Fn(usize) + Sync>(&self, count: usize, f: F) {
        use rayon::prelude::*;
        if count <= 1 || self.threads() <= 1 {
            (0..count).for_each(f);
            return;
        }
        self.pool
            .install(|| (0..count).into_par_iter().with_max_len(1).for_each(&f));
    }

    fn threads(&self) -> usize {
        Rayon::threads(self)
    }
}

/// Either executor, chosen at run time (`--threads 1` runs the serial core directly).
#[derive(Debug)]
pub enum AnyExecutor {
    /// The core's serial executor.
    Serial,
    /// A rayon pool.
    Rayon(Rayon),
}

impl AnyExecutor {
    /// Serial for one thread, a pool otherwise (`0`: all cores).
    pub fn with_threads(threads: usize) -> Result<Self, PoolError> {
        if threads == 1 {
            Ok(AnyExecutor::Serial)
        } else {
            Rayon::new(threads).map(AnyExecutor::Rayon)
        }
    }

    /// Threads in use.
    pub fn threads(&self) -> usize {
        match self {
            AnyExecutor::Serial => 1,
            AnyExecutor::Rayon(r) => r.threads(),
        }
    }
}

// SAFETY: `Serial` runs one chunk and every task once, in order, here; `Rayon` keeps the
// contract (see its impl) and is delegated to unchanged.
#[allow(unsafe_code)]
unsafe impl Executor for AnyExecutor {
    fn run<C: Chunk, F: Fn(usize, C) + Sync>(&self, data: C, f: F) {
        match self {
            AnyExecutor::Serial => f(0, data),
            AnyExecutor::Rayon(r) => r.run(data, f),
        }
    }

    fn run_tasks<F: Fn(usize) + Sync>(&self, count: usize, f: F) {
        match self {
            AnyExecutor::Serial => (0..count).for_each(f),
            AnyExecutor::Rayon(r) => r.run_tasks(count, f),
        }
    }

    fn threads(&self) -> usize {
        AnyExecutor::threads(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_cover_the_data_once_with_their_offsets() {
        let ex = Rayon::new(3).unwrap().with_min_chunk(7);
        let mut v = vec![0usize; 1000];
        ex.run(&mut v[..], |start, chunk: &mut [usize]| {
            for (k, x) in chunk.iter_mut().enumerate() {
                *x += start + k + 1;
            }
        });
        assert!(v.iter().enumerate().all(|(i, &x)| x == i + 1));
    }
}

#[cfg(test)]
mod task_tests {
    use super::*;

    #[test]
    fn tasks_run_on_several_threads() {
        let ex = Rayon::new(2).unwrap();
        let seen = std::sync::Mutex::new(std::collections::HashSet::new());
        ex.run_tasks(8, |_| {
            seen.lock().unwrap().insert(std::thread::current().id());
            std::thread::sleep(std::time::Duration::from_millis(20));
        });
        assert_eq!(seen.lock().unwrap().len(), 2);
    }
}
