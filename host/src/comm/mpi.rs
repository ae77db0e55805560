//! [`Mpi`]: the ranks of an `mpirun` over the system's MPI (rsmpi 0.8), behind the cargo
//! feature `mpi`.
//!
//! * `exchange`: an all-to-all of the slot lengths, then one `MPI_Alltoallv` of the bytes
//!   (the own slot is moved back, not sent).
//! * `all_gather`: an all-gather of the lengths, then `MPI_Allgatherv`.
//! * The reductions: an all-gather of the lengths (ranks that disagree all get
//!   [`CommError::Mismatch`]), an all-gather of the values, then the rank-order fold of
//!   [`fold_sum_f64`] on every rank. `MPI_Allreduce` with `MPI_SUM` is not used: MPI leaves
//!   its order of additions unspecified, so its bits could change with the library, the rank
//!   count's tree, or the message sizes.
//! * `broadcast`: the root's length, then its bytes (`MPI_Bcast`).
//! * `abort`: the message on standard error with the rank, then `MPI_Abort` with code 1,
//!   which ends every rank of the job.
//!
//! MPI's default error handler ends the job on a failed call, so a transport failure is MPI's
//! own message and exit; a message past MPI's `int` counts (2 GiB) aborts with a message.
//! MPI is started with thread level `MPI_THREAD_FUNNELED`: each rank may run its passes on
//! threads (`--threads`), and only the thread that made the [`Mpi`] calls MPI ([`Mpi`] is not
//! `Send`).
//!
//! Unlike [`Local`](super::Local), `Mpi` cannot tell that ranks made calls of different
//! kinds (one a barrier, another a sum): MPI's behaviour is then undefined, likely a hang or
//! MPI's own abort. Test a new sequence of calls on `Local` first, which reports it as
//! [`CommError::Mismatch`]. Reductions of different lengths are caught on both.

use super::{fold_max_f64, fold_sum_f64, fold_sum_u64, misuse, Comm, CommError};
use mpi::datatype::{Partition, PartitionMut};
use mpi::environment::Universe;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use mpi::Count;

/// The world communicator of an MPI job: [`Mpi::init`] once per process, [`Mpi::finalize`]
/// at the end of a run that went well.
///
/// An [`Mpi`] dropped without [`Mpi::finalize`] (an error passed up with `?`, a panic) ends
/// the whole job with `MPI_Abort`, after a line naming the rank: the other ranks may be
/// waiting for this one in a collective, and a rank that just finalised and exited would
/// leave them waiting forever.
pub struct Mpi {
    // Dropped before the universe, whose drop finalises MPI.
    world: SimpleCommunicator,
    _universe: Universe,
    rank: usize,
    size: usize,
    bytes_sent: u64,
    finalized: bool,
    /// Not `Send`, whatever the MPI library's handle type (OpenMPI's is a pointer, MPICH's an
    /// `int`): under `MPI_THREAD_FUNNELED` only the thread that started MPI may call it.
    _funneled: std::marker::PhantomData<*const ()>,
}

impl std::fmt::Debug for Mpi {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mpi")
            .field("rank", &self.rank)
            .field("size", &self.size)
            .field("bytes_sent", &self.bytes_sent)
            .finish()
    }
}

impl Mpi {
    /// Starts MPI and wraps its world communicator. Started without `mpirun`, it is a world
    /// of one rank (MPI's singleton mode).
    pub fn init() -> Result<Mpi, CommError> {
        let (universe, provided) = mpi::initialize_with_threading(mpi::Threading::Funneled)
            .ok_or_else(|| CommError::Transport {
                message: "MPI is already initialised in this process: make one comm::Mpi, with Mpi::init, once".into(),
            })?;
        if provided == mpi::Threading::Single {
            return Err(CommError::Transport {
                message: "this MPI library gives only MPI_THREAD_SINGLE; meniscus needs MPI_THREAD_FUNNELED (threads that do not call MPI): use an MPI built with thread support".into(),
            });
        }
        let world = universe.world();
        let (rank, size) = (world.rank(), world.size());
        let (Ok(rank), Ok(size)) = (usize::try_from(rank), usize::try_from(size)) else {
            return Err(CommError::Transport {
                message: format!("MPI reports rank {rank} of {size} ranks"),
            });
        };
        Ok(Mpi {
            world,
            _universe: universe,
            rank,
            size,
            bytes_sent: 0,
            finalized: false,
            _funneled: std::marker::PhantomData,
        })
    }

    /// Ends this rank's part in the job (`MPI_Finalize`): every rank calls it once it has made
    /// all its calls.
    pub fn finalize(mut self) {
        self.finalized = true;
    }

    /// A length as an MPI count, or the abort that a message past MPI's `int` counts needs.
    fn count(&mut self, len: usize, what: &str) -> Count {
        match Count::try_from(len) {
            Ok(c) => c,
            Err(_) => {
                let m = format!(
                    "rank {}: {what} of {len} elements is past MPI's limit of {} per call: send it in parts",
                    self.rank,
                    Count::MAX
                );
                // `abort` does not return on MPI.
                self.abort(&m);
                Count::MAX
            }
        }
    }

    /// Displacements of consecutive blocks of `counts`.
    fn displs(&mut self, counts: &[Count], what: &str) -> (Vec<Count>, usize) {
        let mut displs = Vec::with_capacity(counts.len());
        let mut total = 0usize;
        for &c in counts {
            displs.push(self.count(total, what));
            total += c as usize;
        }
        self.count(total, what);
        (displs, total)
    }

    /// Every rank's `len`, in rank order.
    fn gather_lens(&mut self, len: usize) -> Vec<u64> {
        let mut lens = vec![0u64; self.size];
        self.world.all_gather_into(&(len as u64), &mut lens[..]);
        lens
    }

    /// Every rank's `v` (all of `v.len()`, checked), concatenated in rank order.
    fn gather_equal<T: Equivalence + Default + Clone>(
        &mut self,
        what: &str,
        v: &[T],
    ) -> Result<Vec<T>, CommError> {
        let lens = self.gather_lens(v.len());
        if lens.iter().any(|&l| l != lens[0]) {
            let calls: Vec<String> = lens
                .iter()
                .enumerate()
                .map(|(r, l)| format!("rank {r}: {what} of {l} values"))
                .collect();
            return Err(CommError::Mismatch {
                message: calls.join(", "),
            });
        }
        self.count(v.len() * self.size, what);
        let mut all = vec![T::default(); v.len() * self.size];
        if !v.is_empty() {
            self.world.all_gather_into(v, &mut all[..]);
            self.bytes_sent += (std::mem::size_of_val(v) * (self.size - 1)) as u64;
        }
        Ok(all)
    }
}

impl Comm for Mpi {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.size
    }

    fn exchange(&mut self, outgoing: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>, CommError> {
        let n = self.size;
        if outgoing.len() != n {
            let m = misuse(
                self.rank,
                format_args!(
                    "exchange got {} outgoing slots for {n} ranks",
                    outgoing.len()
                ),
            );
            return Err(self.abort(&m));
        }
        // The own slot stays here (moved, not copied): zero counts to self in MPI.
        let mut outgoing = outgoing;
        let own = std::mem::take(&mut outgoing[self.rank]);
        let mut send_counts: Vec<Count> = Vec::with_capacity(n);
        for s in &outgoing {
            send_counts.push(self.count(s.len(), "an exchange slot"));
        }
        let mut recv_counts: Vec<Count> = vec![0; n];
        self.world
            .all_to_all_into(&send_counts[..], &mut recv_counts[..]);
        let (send_displs, sent) = self.displs(&send_counts, "an exchange's outgoing bytes");
        let (recv_displs, total) = self.displs(&recv_counts, "an exchange's incoming bytes");
        // One spare byte each: two empty Vecs share the same dangling address, which MPI
        // takes for an aliased send and receive buffer (MPI_ERR_ARG).
        let mut sendbuf: Vec<u8> = Vec::with_capacity(sent + 1);
        for s in &outgoing {
            sendbuf.extend_from_slice(s);
        }
        drop(outgoing);
        sendbuf.push(0);
        let mut recvbuf = vec![0u8; total + 1];
        {
            let send = Partition::new(&sendbuf[..], &send_counts[..], &send_displs[..]);
            let mut recv = PartitionMut::new(&mut recvbuf[..], &recv_counts[..], &recv_displs[..]);
            self.world.all_to_all_varcount_into(&send, &mut recv);
        }
        self.bytes_sent += sent as u64;
        let mut incoming: Vec<Vec<u8>> = recv_counts
            .iter()
            .zip(&recv_displs)
            .map(|(&c, &d)| recvbuf[d as usize..d as usize + c as usize].to_vec())
            .collect();
        incoming[self.rank] = own;
        Ok(incoming)
    }

    fn all_gather(&mut self, bytes: &[u8]) -> Result<Vec<Vec<u8>>, CommError> {
        self.count(bytes.len(), "an all_gather");
        let counts: Vec<Count> = self
            .gather_lens(bytes.len())
            .into_iter()
            .map(|l| self.count(l as usize, "an all_gather"))
            .collect();
        let (displs, total) = self.displs(&counts, "an all_gather's bytes");
        // A spare byte: never the dangling address of an empty `bytes` (see `exchange`).
        let mut recvbuf = vec![0u8; total + 1];
        {
            let mut recv = PartitionMut::new(&mut recvbuf[..], &counts[..], &displs[..]);
            self.world.all_gather_varcount_into(bytes, &mut recv);
        }
        self.bytes_sent += (bytes.len() * (self.size - 1)) as u64;
        Ok(counts
            .iter()
            .zip(&displs)
            .map(|(&c, &d)| recvbuf[d as usize..d as usize + c as usize].to_vec())
            .collect())
    }

    fn sum_f64(&mut self, v: &mut [f64]) -> Result<(), CommError> {
        let all = self.gather_equal("sum_f64", v)?;
        if !v.is_empty() {
            fold_sum_f64(v, all.chunks(v.len()));
        }
        Ok(())
    }

    fn max_f64(&mut self, v: &mut [f64]) -> Result<(), CommError> {
        let all = self.gather_equal("max_f64", v)?;
        if !v.is_empty() {
            fold_max_f64(v, all.chunks(v.len()));
        }
        Ok(())
    }

    fn sum_u64(&mut self, v: &mut [u64]) -> Result<(), CommError> {
        let all = self.gather_equal("sum_u64", v)?;
        if v.is_empty() {
            return Ok(());
        }
        fold_sum_u64(v, all.chunks(v.len()))
    }

    fn broadcast(&mut self, root: usize, bytes: &mut Vec<u8>) -> Result<(), CommError> {
        if root >= self.size {
            let m = misuse(
                self.rank,
                format_args!("broadcast from root {root} of {} ranks", self.size),
            );
            return Err(self.abort(&m));
        }
        if root == self.rank {
            self.count(bytes.len(), "a broadcast");
        }
        let from = self.world.process_at_rank(root as mpi::Rank);
        let mut len = bytes.len() as u64;
        from.broadcast_into(&mut len);
        if root != self.rank {
            bytes.clear();
            bytes.resize(len as usize, 0);
        }
        if len > 0 {
            from.broadcast_into(&mut bytes[..]);
        }
        if root == self.rank {
            self.bytes_sent += len * (self.size as u64 - 1);
        }
        Ok(())
    }

    fn barrier(&mut self) -> Result<(), CommError> {
        self.world.barrier();
        Ok(())
    }

    fn abort(&mut self, message: &str) -> CommError {
        use std::io::Write as _;
        // One write, so that the launcher, which merges the ranks' outputs, never cuts the
        // line with another rank's.
        let line = format!(
            "[meniscus] rank {} of {} aborts the run: {message}\n",
            self.rank, self.size
        );
        let mut err = std::io::stderr().lock();
        let _ = err.write_all(line.as_bytes());
        let _ = err.flush();
        self.world.abort(1)
    }

    fn bytes_sent(&self) -> u64 {
        self.bytes_sent
    }
}

impl Drop for Mpi {
    fn drop(&mut self) {
        if !self.finalized {
            let why = if std::thread::panicking() {
                "panicked (the panic message is above)"
            } else {
                "ended without Mpi::finalize (an error above?)"
            };
            self.abort(&format!("this rank {why}: ending the other ranks"));
        }
    }
}
