//! [`Engine`]: how a run computes its steps and its whole-set quantities, in this process
//! alone or as one rank of a decomposed run ([`crate::decomp`]). The driver and the
//! protocols go through it for everything that spans the particles of every rank: the step,
//! a force evaluation, the automatic time step [14], the diagnostics' sums, a checkpoint's
//! state, the agreement on a fault or a stop request. In a single process each of these is
//! the simulation's own call; decomposed, each is collective (every rank calls it in the
//! same order), and the results are those of the single process (bitwise for the state,
//! the time step and the counts; sums of energies and momenta are taken in rank order).

use crate::comm::{Comm, CommError};
use crate::decomp::{Bricks, DecompError, Rank};
use crate::error::HostError;
use crate::exec::AnyExecutor;
use crate::run::state::State;
use crate::scenario::check::WallDef;
use meniscus_core::diagnostics::Summary;
use meniscus_core::error::StepError;
use meniscus_core::storage::Buffers;
use meniscus_core::{Config, DVec3, Simulation};

/// Steps between two looks at the balance of a decomposed run.
pub const BALANCE_EVERY: u64 = 100;

/// The imbalance (busiest brick's work over the mean) past which the cuts move.
pub const BALANCE_THRESHOLD: f64 = 1.10;

/// The executor of this process and, in a decomposed run, its rank.
pub struct Engine<'c> {
    ex: Ex<'c>,
    comm: Option<&'c mut dyn Comm>,
    rank: Option<Rank<&'c mut dyn Comm>>,
}

impl std::fmt::Debug for Engine<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Engine")
            .field("threads", &self.ex().threads())
            .field("ranks", &self.ranks())
            .finish()
    }
}

/// The executor, owned or borrowed.
enum Ex<'c> {
    Owned(AnyExecutor),
    Borrowed(&'c AnyExecutor),
}

impl Ex<'_> {
    fn get(&self) -> &AnyExecutor {
        match self {
            Ex::Owned(e) => e,
            Ex::Borrowed(e) => e,
        }
    }
}

/// Why a step failed.
#[derive(Debug)]
pub enum StepFailure {
    /// The core's step (on this rank).
    Step(StepError),
    /// The ranks could not exchange, or a handed-over particle was refused.
    Decomp(DecompError),
}

fn comm_err(e: CommError) -> HostError {
    HostError::Comm(e)
}

impl<'c> Engine<'c> {
    /// One process.
    pub fn single(ex: AnyExecutor) -> Self {
        Engine {
            ex: Ex::Owned(ex),
            comm: None,
            rank: None,
        }
    }

    /// One process, over a borrowed executor (a caller that keeps its own pool).
    pub fn borrowing(ex: &'c AnyExecutor) -> Self {
        Engine {
            ex: Ex::Borrowed(ex),
            comm: None,
            rank: None,
        }
    }

    /// One rank of a run over `comm` (with one rank, the same as [`Engine::single`]).
    pub fn ranked(ex: AnyExecutor, comm: &'c mut dyn Comm) -> Self {
        if comm.size() == 1 {
            return Engine::single(ex);
        }
        Engine {
            ex: Ex::Owned(ex),
            comm: Some(comm),
            rank: None,
        }
    }

    /// The executor.
    pub fn ex(&self) -> &AnyExecutor {
        self.ex.get()
    }

    /// Ranks in the run (1 for a single process).
    pub fn ranks(&self) -> usize {
        match (&self.rank, &self.comm) {
            (Some(r), _) => r.bricks().len(),
            (None, Some(c)) => c.size(),
            (None, None) => 1,
        }
    }

    /// This rank (0 for a single process).
    pub fn rank(&self) -> usize {
        match (&self.rank, &self.comm) {
            (Some(r), _) => r.rank(),
            (None, Some(c)) => c.rank(),
            (None, None) => 0,
        }
    }

    /// Whether this rank writes the run's shared files (rank 0).
    pub fn is_root(&self) -> bool {
        self.rank() == 0
    }

    /// The decomposition, if any.
    pub fn decomposition(&self) -> Option<&Rank<&'c mut dyn Comm>> {
        self.rank.as_ref()
    }

    /// The transport, for a collective call of the caller's own.
    fn comm(&mut self) -> Option<&mut dyn Comm> {
        if let Some(r) = &mut self.rank {
            return Some(r.comm());
        }
        match &mut self.comm {
            Some(c) => Some(&mut **c),
            None => None,
        }
    }

    /// Starts a phase on `config`'s box: even bricks, one per rank (decomposed only).
    pub fn begin_phase(&mut self, config: &Config) -> Result<(), HostError> {
        let comm = match (self.rank.take(), self.comm.take()) {
            (Some(r), _) => r.into_comm(),
            (None, Some(c)) => c,
            (None, None) => return Ok(()),
        };
        let bricks = Bricks::even(&config.domain, config.dim, comm.size());
        self.rank = Some(Rank::new(comm, bricks, 3.0 * config.h).map_err(comm_err)?);
        Ok(())
    }

    /// The part of a whole `state` this rank holds (all of it in one process).
    pub fn split(&self, state: State) -> State {
        match &self.rank {
            Some(r) => r.split(&state),
            None => state,
        }
    }

    /// Room beyond a rank's own particles for those it may be handed (ghosts and arrivals):
    /// the whole set's count, so that no rank runs out however the particles gather.
    pub fn room(&self, whole: usize) -> usize {
        if self.rank.is_some() {
            whole
        } else {
            0
        }
    }

    /// One step ([`Simulation::step_with`], or [`Rank::step`]).
    pub fn step(&mut self, sim: &mut Simulation<Buffers<'_>>) -> Result<(), StepFailure> {
        match &mut self.rank {
            None => sim.step_with(self.ex.get()).map_err(StepFailure::Step),
            Some(r) => r.step(sim, self.ex.get()).map_err(|e| match e {
                DecompError::Step(s) => StepFailure::Step(s),
                other => StepFailure::Decomp(other),
            }),
        }
    }

    /// Every [`BALANCE_EVERY`] steps, moves the cuts of a decomposed run whose busiest brick
    /// holds more than [`BALANCE_THRESHOLD`] times the mean work ([`Rank::balance`]).
    /// Returns the imbalance measured (and after the move) on the steps it looked.
    pub fn balance(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
    ) -> Result<Option<(f64, Option<f64>)>, HostError> {
        let Some(r) = &mut self.rank else {
            return Ok(None);
        };
        if !sim.steps().is_multiple_of(BALANCE_EVERY) {
            return Ok(None);
        }
        r.balance(sim, BALANCE_THRESHOLD)
            .map(Some)
            .map_err(comm_err)
    }

    /// [`Simulation::evaluate`] of the whole set.
    pub fn evaluate(&mut self, sim: &mut Simulation<Buffers<'_>>) -> Result<(), HostError> {
        match &mut self.rank {
            None => {
                sim.evaluate(self.ex.get());
                Ok(())
            }
            Some(r) => r.evaluate(sim, self.ex.get()).map_err(decomp_err),
        }
    }

    /// Morris's stable time step [14] of the whole set.
    pub fn stable_dt(&mut self, sim: &Simulation<Buffers<'_>>) -> Result<f64, HostError> {
        match &mut self.rank {
            None => Ok(sim.stable_dt().dt()),
            Some(r) => r.stable_dt(sim).map_err(comm_err),
        }
    }

    /// The whole set's diagnostics.
    pub fn summary(&mut self, sim: &Simulation<Buffers<'_>>) -> Result<Summary, HostError> {
        match &mut self.rank {
            None => Ok(sim.summary()),
            Some(r) => r.summary(sim).map_err(comm_err),
        }
    }

    /// The whole set's state (in id order when decomposed), on every rank.
    pub fn capture(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
        walls: &[WallDef],
        beta_max: f64,
    ) -> Result<State, HostError> {
        let local = State::capture(sim, walls, beta_max);
        match &mut self.rank {
            None => Ok(local),
            Some(r) => r.gather(&local).map_err(comm_err),
        }
    }

    /// Every rank's positions and kinds, in rank order, on every rank (pictures of the whole
    /// set).
    pub fn positions_and_kinds(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
    ) -> Result<(Vec<DVec3>, Vec<u8>), HostError> {
        let Some(comm) = self.comm() else {
            return Ok((sim.positions().to_vec(), sim.kind_indices().to_vec()));
        };
        let mut mine = Vec::with_capacity(25 * sim.len());
        for (p, &k) in sim.positions().iter().zip(sim.kind_indices()) {
            for x in p.to_array() {
                mine.extend_from_slice(&x.to_le_bytes());
            }
            mine.push(k);
        }
        let all = comm.all_gather(&mine).map_err(comm_err)?;
        let (mut pos, mut kind) = (Vec::new(), Vec::new());
        for bytes in &all {
            for b in bytes.chunks_exact(25) {
                let f = |k: usize| f64::from_le_bytes(b[8 * k..8 * k + 8].try_into().unwrap());
                pos.push(DVec3::new(f(0), f(1), f(2)));
                kind.push(b[24]);
            }
        }
        Ok((pos, kind))
    }

    /// Element-wise sums over ranks (counts of the whole set).
    pub fn sum_u64(&mut self, v: &mut [u64]) -> Result<(), HostError> {
        match self.comm() {
            None => Ok(()),
            Some(c) => c.sum_u64(v).map_err(comm_err),
        }
    }

    /// Element-wise sums over ranks, in rank order.
    pub fn sum_f64(&mut self, v: &mut [f64]) -> Result<(), HostError> {
        match self.comm() {
            None => Ok(()),
            Some(c) => c.sum_f64(v).map_err(comm_err),
        }
    }

    /// Whether any rank's `cond` holds.
    pub fn any(&mut self, cond: bool) -> Result<bool, HostError> {
        let mut v = [u64::from(cond)];
        self.sum_u64(&mut v)?;
        Ok(v[0] > 0)
    }

    /// Rank 0's bytes on every rank.
    pub fn broadcast(&mut self, bytes: &mut Vec<u8>) -> Result<(), HostError> {
        match self.comm() {
            None => Ok(()),
            Some(c) => c.broadcast(0, bytes).map_err(comm_err),
        }
    }

    /// The first failure among the ranks, the same on every rank: `None` when no rank
    /// failed, else the lowest failing rank and its message (this rank's own when it is
    /// that rank). One collective call per step.
    pub fn agree(&mut self, mine: Option<String>) -> Result<Option<(usize, String)>, HostError> {
        let Some(comm) = self.comm() else {
            return Ok(mine.map(|m| (0, m)));
        };
        let mut flag = [u64::from(mine.is_some())];
        comm.sum_u64(&mut flag).map_err(comm_err)?;
        if flag[0] == 0 {
            return Ok(None);
        }
        let bytes = mine.map(String::into_bytes).unwrap_or_default();
        let all = comm
            .all_gather(&[&[u8::from(!bytes.is_empty())][..], &bytes].concat())
            .map_err(comm_err)?;
        for (r, b) in all.iter().enumerate() {
            if b.first() == Some(&1) {
                return Ok(Some((r, String::from_utf8_lossy(&b[1..]).into_owned())));
            }
        }
        Ok(None)
    }

    /// Ends every rank after an error on this one (the others' next collective call fails).
    pub fn abort(&mut self, message: &str) {
        if let Some(c) = self.comm() {
            let _ = c.abort(message);
        }
    }
}

fn decomp_err(e: DecompError) -> HostError {
    match e {
        DecompError::Comm(c) => HostError::Comm(c),
        other => HostError::Core(other.to_string()),
    }
}
