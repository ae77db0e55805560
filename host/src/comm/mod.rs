//! Communication between the ranks of a decomposed run: the [`Comm`] trait that
//! the domain decomposition is written against, and its transports.
//!
//! * [`Single`]: one rank, no threads, nothing sent (a plain `meniscus run`).
//! * [`Local`]: n ranks as n threads of this process over a shared-memory mailbox, for the
//!   tests of the decomposition under plain `cargo test` (no MPI installed).
//! * `Mpi` (cargo feature `mpi`): the ranks of an `mpirun` over the system's MPI (rsmpi).
//!
//! The trait carries bytes and a few reductions; what the bytes mean (particles, ghosts,
//! work per cell) is the decomposition's business. Every call is collective: all ranks make
//! the same calls in the same order, and a call returns on a rank once every rank has made
//! it.
//!
//! ```
//! use meniscus::comm::{Comm, Local};
//!
//! // Three ranks on three threads: each sends its rank to the next one and sums over all.
//! let out = Local::run(3, |comm| -> Result<(u8, f64), meniscus::comm::CommError> {
//!     let (me, n) = (comm.rank(), comm.size());
//!     let mut outgoing = vec![Vec::new(); n];
//!     outgoing[(me + 1) % n] = vec![me as u8];
//!     let incoming = comm.exchange(outgoing)?;
//!     let mut total = [me as f64];
//!     comm.sum_f64(&mut total)?;
//!     Ok((incoming[(me + n - 1) % n][0], total[0]))
//! });
//! assert_eq!(out, vec![Ok((2, 3.0)), Ok((0, 3.0)), Ok((1, 3.0))]);
//! ```
//!
//! # Determinism
//!
//! Every result is a function of what the ranks passed in, never of thread or network
//! timing. The reductions are folds in rank order ([`fold_sum_f64`], [`fold_max_f64`]),
//! computed the same way by every transport, so a sum over ranks has the same bits on
//! [`Local`] and `Mpi` for a fixed rank count (MPI's own `MPI_SUM` leaves its order
//! unspecified, so `Mpi` does not use it).
//!
//! # Failure
//!
//! An error from a call is final: the ranks are out of step, so the run ends. A rank that
//! meets an unrecoverable error calls [`Comm::abort`] with a message: on MPI this prints the
//! message once and ends every rank (`MPI_Abort`); in-process, every other rank's pending and
//! next calls return [`CommError::Aborted`] with that rank and message, and the ones that
//! returned the error pass it up to the caller. A rank that ends (returns or panics) while the
//! others wait for it gives them [`CommError::PeerGone`]. A call whose arguments break the
//! contract (an `outgoing` of the wrong length, a `root` past the last rank) aborts, since the
//! other ranks are already inside the collective; arguments that the ranks disagree on (sums
//! of different lengths, different roots, different calls on [`Local`]) give every rank
//! [`CommError::Mismatch`]. Nothing hangs as long as each rank either makes its calls or ends.
//!
//! # Bytes sent
//!
//! [`Comm::bytes_sent`] counts the payload this rank hands to the other ranks, as if sent
//! straight to each: an exchange counts its slots to the other ranks, an all-gather its bytes
//! once per other rank, a reduction of k values 8k bytes per other rank, a broadcast the
//! bytes once per other rank on the root; a barrier counts nothing, and neither do the own
//! slot, the lengths sent before a variable-size transfer, nor the MPI library's own traffic.
//! [`Local`] and `Mpi` count the same numbers for the same calls.

mod local;
#[cfg(feature = "mpi")]
mod mpi;
pub mod selfcheck;

pub use local::Local;
#[cfg(feature = "mpi")]
pub use mpi::Mpi;

/// What the decomposed run needs from the ranks' transport. Every call is collective: all ranks
/// call the same methods in the same order.
pub trait Comm {
    /// This rank, `0..size()`.
    fn rank(&self) -> usize;
    /// The number of ranks.
    fn size(&self) -> usize;
    /// Sparse all-to-all: `outgoing[r]` goes to rank r (outgoing.len() == size(), empty vecs allowed,
    /// the own slot is returned to self); returns `incoming[r]` from every rank r.
    fn exchange(&mut self, outgoing: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>, CommError>;
    /// Every rank's bytes, in rank order, on every rank.
    fn all_gather(&mut self, bytes: &[u8]) -> Result<Vec<Vec<u8>>, CommError>;
    /// Element-wise sums / maxima over ranks (the same result on every rank; the sum is taken in rank
    /// order 0,1,2,.. so it is deterministic for a fixed rank count).
    ///
    /// Exactly [`fold_sum_f64`]. Every rank passes the same length, or all get
    /// [`CommError::Mismatch`].
    fn sum_f64(&mut self, v: &mut [f64]) -> Result<(), CommError>;
    /// Element-wise maxima over ranks, exactly [`fold_max_f64`] (a NaN anywhere gives NaN).
    fn max_f64(&mut self, v: &mut [f64]) -> Result<(), CommError>;
    /// Element-wise sums over ranks; a sum past `u64::MAX` gives every rank
    /// [`CommError::Overflow`].
    fn sum_u64(&mut self, v: &mut [u64]) -> Result<(), CommError>;
    /// Rank `root`'s bytes on every rank.
    fn broadcast(&mut self, root: usize, bytes: &mut Vec<u8>) -> Result<(), CommError>;
    /// Returns once every rank has called it.
    fn barrier(&mut self) -> Result<(), CommError>;
    /// Ends every rank after an unrecoverable error on this one, with `message` printed once (MPI: MPI_Abort
    /// after printing; in-process: the other ranks' next collective returns CommError::Aborted{rank,message}).
    ///
    /// In-process ([`Single`], [`Local`]) nothing is printed: the returned
    /// [`CommError::Aborted`] carries the message to the caller, which reports it.
    fn abort(&mut self, message: &str) -> CommError;
    /// Bytes this rank sent since creation (for the report of bytes per rank per step).
    fn bytes_sent(&self) -> u64;
}

/// Why a collective call failed. Every variant is final for the run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum CommError {
    /// A rank called [`Comm::abort`].
    #[error("rank {rank} aborted the run: {message}")]
    Aborted {
        /// The rank that aborted.
        rank: usize,
        /// Its message.
        message: String,
    },
    /// A rank ended while the others waited for it in a collective.
    #[error("rank {rank} {} before a call the other ranks were waiting in, so the run cannot go on{}", if *panicked { "panicked" } else { "ended" }, if *panicked { " (its panic message is above)" } else { "" })]
    PeerGone {
        /// The lowest rank that is gone.
        rank: usize,
        /// Whether it panicked (rather than returned).
        panicked: bool,
    },
    /// The ranks made calls that do not fit together (a bug in the decomposition).
    #[error("the ranks disagree in a collective call: {message}")]
    Mismatch {
        /// What each rank called.
        message: String,
    },
    /// An element of [`Comm::sum_u64`] does not fit a `u64`.
    #[error("sum_u64: the sum over ranks of element {index} is past u64::MAX")]
    Overflow {
        /// The element.
        index: usize,
    },
    /// The transport itself failed (MPI cannot start, a message too large for it).
    #[error("transport: {message}")]
    Transport {
        /// What failed, and the likely fix.
        message: String,
    },
}

/// The rank-order sum of every transport's [`Comm::sum_f64`]: `out[i] = ((v0[i] + v1[i]) +
/// v2[i]) + ..`, starting from rank 0's value (not from 0.0, which would turn a lone -0.0 into
/// +0.0). `values` are the ranks' slices in rank order, all of `out.len()`.
pub fn fold_sum_f64<'a>(out: &mut [f64], mut values: impl Iterator<Item = &'a [f64]>) {
    if let Some(first) = values.next() {
        out.copy_from_slice(first);
        for v in values {
            for (o, x) in out.iter_mut().zip(v) {
                *o += x;
            }
        }
    }
}

/// The rank-order maximum of every transport's [`Comm::max_f64`]: a NaN on any rank gives
/// NaN (a fault is not hidden), otherwise the largest value; of equal values (0.0 and -0.0)
/// the lowest rank's.
pub fn fold_max_f64<'a>(out: &mut [f64], mut values: impl Iterator<Item = &'a [f64]>) {
    if let Some(first) = values.next() {
        out.copy_from_slice(first);
        for v in values {
            for (o, &x) in out.iter_mut().zip(v) {
                if !o.is_nan() && (x.is_nan() || x > *o) {
                    *o = x;
                }
            }
        }
    }
}

/// The element-wise sum of every transport's [`Comm::sum_u64`], or the first element that
/// overflows.
pub fn fold_sum_u64<'a>(
    out: &mut [u64],
    mut values: impl Iterator<Item = &'a [u64]>,
) -> Result<(), CommError> {
    if let Some(first) = values.next() {
        out.copy_from_slice(first);
        for v in values {
            for (index, (o, x)) in out.iter_mut().zip(v).enumerate() {
                *o = o.checked_add(*x).ok_or(CommError::Overflow { index })?;
            }
        }
    }
    Ok(())
}

/// The message of an abort for a call that breaks the [`Comm`] contract on this rank.
fn misuse(rank: usize, what: std::fmt::Arguments<'_>) -> String {
    format!("rank {rank}: {what} (a bug in the caller of comm)")
}

/// One rank and nothing else: a run that is not decomposed. Every call returns at once;
/// nothing is sent.
#[derive(Debug, Default)]
pub struct Single {
    failed: Option<CommError>,
}

impl Single {
    /// The only rank.
    pub fn new() -> Self {
        Single::default()
    }

    fn ok(&self) -> Result<(), CommError> {
        match &self.failed {
            Some(e) => Err(e.clone()),
            None => Ok(()),
        }
    }
}

impl Comm for Single {
    fn rank(&self) -> usize {
        0
    }

    fn size(&self) -> usize {
        1
    }

    fn exchange(&mut self, outgoing: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>, CommError> {
        self.ok()?;
        if outgoing.len() != 1 {
            let m = misuse(
                0,
                format_args!("exchange got {} outgoing slots for 1 rank", outgoing.len()),
            );
            return Err(self.abort(&m));
        }
        Ok(outgoing)
    }

    fn all_gather(&mut self, bytes: &[u8]) -> Result<Vec<Vec<u8>>, CommError> {
        self.ok()?;
        Ok(vec![bytes.to_vec()])
    }

    fn sum_f64(&mut self, _v: &mut [f64]) -> Result<(), CommError> {
        self.ok()
    }

    fn max_f64(&mut self, _v: &mut [f64]) -> Result<(), CommError> {
        self.ok()
    }

    fn sum_u64(&mut self, _v: &mut [u64]) -> Result<(), CommError> {
        self.ok()
    }

    fn broadcast(&mut self, root: usize, _bytes: &mut Vec<u8>) -> Result<(), CommError> {
        self.ok()?;
        if root != 0 {
            let m = misuse(0, format_args!("broadcast from root {root} of 1 rank"));
            return Err(self.abort(&m));
        }
        Ok(())
    }

    fn barrier(&mut self) -> Result<(), CommError> {
        self.ok()
    }

    fn abort(&mut self, message: &str) -> CommError {
        let e = CommError::Aborted {
            rank: 0,
            message: message.to_string(),
        };
        self.failed.get_or_insert_with(|| e.clone());
        e
    }

    fn bytes_sent(&self) -> u64 {
        0
    }
}

/// A borrowed transport is a transport (a [`crate::decomp::Rank`] over `&mut Local` in a
/// [`Local::run`] closure).
impl<C: Comm + ?Sized> Comm for &mut C {
    fn rank(&self) -> usize {
        (**self).rank()
    }
    fn size(&self) -> usize {
        (**self).size()
    }
    fn exchange(&mut self, outgoing: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>, CommError> {
        (**self).exchange(outgoing)
    }
    fn all_gather(&mut self, bytes: &[u8]) -> Result<Vec<Vec<u8>>, CommError> {
        (**self).all_gather(bytes)
    }
    fn sum_f64(&mut self, v: &mut [f64]) -> Result<(), CommError> {
        (**self).sum_f64(v)
    }
    fn max_f64(&mut self, v: &mut [f64]) -> Result<(), CommError> {
        (**self).max_f64(v)
    }
    fn sum_u64(&mut self, v: &mut [u64]) -> Result<(), CommError> {
        (**self).sum_u64(v)
    }
    fn broadcast(&mut self, root: usize, bytes: &mut Vec<u8>) -> Result<(), CommError> {
        (**self).broadcast(root, bytes)
    }
    fn barrier(&mut self) -> Result<(), CommError> {
        (**self).barrier()
    }
    fn abort(&mut self, message: &str) -> CommError {
        (**self).abort(message)
    }
    fn bytes_sent(&self) -> u64 {
        (**self).bytes_sent()
    }
}
