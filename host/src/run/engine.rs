//! [`Engine`]: how a run computes its steps and its whole-set quantities, in this process
//! alone or as one rank of a decomposed run ([`crate::decomp`]). The driver and the
//! protocols go through it for everything that spans the particles of every rank: the step,
//! a force evaluation, the automatic time step \[14\], the diagnostics' sums, a checkpoint's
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

    /// Morris's stable time step \[14\] of the whole set.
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

    /// This rank's own particles' state in id order (the whole set in one process): its
    /// piece of a decomposed checkpoint. `next_id` is this rank's own.
    pub fn capture_own(
        &self,
        sim: &Simulation<Buffers<'_>>,
        walls: &[WallDef],
        beta_max: f64,
    ) -> State {
        by_id(State::capture(sim, walls, beta_max))
    }

    /// Every rank's `mine`, in rank order, on every rank (`[mine]` in one process).
    pub fn gather_bytes(&mut self, mine: &[u8]) -> Result<Vec<Vec<u8>>, HostError> {
        match self.comm() {
            None => Ok(vec![mine.to_vec()]),
            Some(c) => c.all_gather(mine).map_err(comm_err),
        }
    }

    /// The largest of every rank's `v` (exact for every `u64`).
    pub fn max_u64(&mut self, v: u64) -> Result<u64, HostError> {
        let all = self.gather_bytes(&v.to_le_bytes())?;
        let mut max = v;
        for b in &all {
            let b: [u8; 8] = b.as_slice().try_into().map_err(|_| {
                comm_err(CommError::Mismatch {
                    message: format!("a rank sent {} bytes for one u64", b.len()),
                })
            })?;
            max = max.max(u64::from_le_bytes(b));
        }
        Ok(max)
    }

    /// The particles `i` of every rank for which `keep(i)` holds, in id order, on every
    /// rank: what an operator or an observer of the whole set reads (the same list, in the
    /// same order, for every rank count). Ghosts must have been dropped.
    pub fn gather_particles(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
        keep: impl Fn(usize) -> bool,
    ) -> Result<Gathered, HostError> {
        let (pos, vel, rho) = (sim.positions(), sim.velocities(), sim.densities());
        let (kind, id) = (sim.kind_indices(), sim.ids());
        let mut mine = Vec::new();
        for i in (0..sim.len()).filter(|&i| keep(i)) {
            mine.extend_from_slice(&id[i].to_le_bytes());
            for x in pos[i].to_array().into_iter().chain(vel[i].to_array()) {
                mine.extend_from_slice(&x.to_le_bytes());
            }
            mine.extend_from_slice(&rho[i].to_le_bytes());
            mine.push(kind[i]);
        }
        let all = self.gather_bytes(&mine)?;
        let mut parts: Vec<(u32, DVec3, DVec3, f64, u8)> = Vec::new();
        for bytes in &all {
            if !bytes.len().is_multiple_of(GATHERED) {
                return Err(comm_err(CommError::Mismatch {
                    message: format!(
                        "a gather of {} bytes is not a whole number of {GATHERED}-byte particles",
                        bytes.len()
                    ),
                }));
            }
            for b in bytes.chunks_exact(GATHERED) {
                let f = |k: usize| f64::from_le_bytes(b[4 + 8 * k..12 + 8 * k].try_into().unwrap());
                parts.push((
                    u32::from_le_bytes(b[..4].try_into().unwrap()),
                    DVec3::new(f(0), f(1), f(2)),
                    DVec3::new(f(3), f(4), f(5)),
                    f(6),
                    b[GATHERED - 1],
                ));
            }
        }
        parts.sort_by_key(|p| p.0);
        Ok(Gathered {
            id: parts.iter().map(|p| p.0).collect(),
            pos: parts.iter().map(|p| p.1).collect(),
            vel: parts.iter().map(|p| p.2).collect(),
            rho: parts.iter().map(|p| p.3).collect(),
            kind: parts.iter().map(|p| p.4).collect(),
        })
    }

    /// Whether this rank owns a particle at `pos` (its brick holds it; every position in
    /// one process): where an operator adds a particle, only its owner does.
    pub fn owns(&self, pos: DVec3) -> bool {
        match &self.rank {
            None => true,
            Some(r) => r.bricks().owner(pos) == r.rank(),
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

    /// Waits until every rank has come here (a write of one rank that another reads next).
    pub fn barrier(&mut self) -> Result<(), HostError> {
        match self.comm() {
            None => Ok(()),
            Some(c) => c.barrier().map_err(comm_err),
        }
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

/// Bytes per particle of [`Engine::gather_particles`]: id, position, velocity, density,
/// kind.
const GATHERED: usize = 4 + 7 * 8 + 1;

/// Particles of the whole set in id order ([`Engine::gather_particles`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Gathered {
    /// Ids, ascending.
    pub id: Vec<u32>,
    /// Positions.
    pub pos: Vec<DVec3>,
    /// Velocities.
    pub vel: Vec<DVec3>,
    /// Densities of the last evaluation.
    pub rho: Vec<f64>,
    /// Kind indices.
    pub kind: Vec<u8>,
}

impl Gathered {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }
}

/// `state` with its particles in id order (what a decomposed run's gather gives).
fn by_id(mut state: State) -> State {
    if state.id.windows(2).all(|w| w[0] <= w[1]) {
        return state;
    }
    let mut order: Vec<usize> = (0..state.len()).collect();
    order.sort_by_key(|&i| state.id[i]);
    let pick = |v: &[DVec3]| order.iter().map(|&i| v[i]).collect::<Vec<_>>();
    state.pos = pick(&state.pos);
    state.vel = pick(&state.vel);
    state.acc = state.acc.as_deref().map(pick);
    state.list_origin = state.list_origin.as_deref().map(pick);
    state.kind = order.iter().map(|&i| state.kind[i]).collect();
    state.id = order.iter().map(|&i| state.id[i]).collect();
    state
}

fn decomp_err(e: DecompError) -> HostError {
    match e {
        DecompError::Comm(c) => HostError::Comm(c),
        other => HostError::Core(other.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::comm::Local;
    use meniscus_core::domain::Dim;
    use meniscus_core::kinds::{Kind, KindTable};

    /// Four particles whose ids are out of order (as a cell sort leaves them).
    fn state() -> State {
        let mut config = Config::periodic_box(Dim::Three, DVec3::ZERO, DVec3::splat(3.0));
        config.dt = 0.001;
        let mut kinds = KindTable::new();
        kinds.add(Kind::fluid(1.0, 1.0)).unwrap();
        let pos: Vec<DVec3> = (0..4).map(|i| DVec3::splat(0.5 + 0.5 * i as f64)).collect();
        State {
            config,
            kinds,
            walls: Vec::new(),
            beta_max: 1.5,
            vel: pos.iter().map(|p| *p * 0.1).collect(),
            acc: Some(pos.iter().map(|p| -*p).collect()),
            kind: vec![0; 4],
            id: vec![3, 0, 2, 1],
            next_id: 4,
            pos,
            time: 0.0,
            steps: 0,
            skin: 0.0,
            list_origin: None,
            lists_overflowed: false,
        }
    }

    /// One process: `capture_own` and `gather_particles` list the particles by id, each with
    /// its own values; `max_u64` and `owns` are the process's own.
    #[test]
    fn one_process_reads_the_whole_set_in_id_order() {
        let st = state();
        let mut store = st.storage(0).unwrap();
        let sim = st.instantiate(&mut store).unwrap();
        let mut eng = Engine::single(AnyExecutor::with_threads(1).unwrap());
        let c = eng.capture_own(&sim, &[], 1.5);
        assert_eq!(c.id, [0, 1, 2, 3]);
        for (k, &i) in [1usize, 3, 2, 0].iter().enumerate() {
            assert_eq!(c.pos[k], st.pos[i]);
            assert_eq!(c.vel[k], st.vel[i]);
            assert_eq!(c.acc.as_ref().unwrap()[k], st.acc.as_ref().unwrap()[i]);
        }
        let g = eng.gather_particles(&sim, |i| sim.ids()[i] != 2).unwrap();
        assert_eq!(g.id, [0, 1, 3]);
        assert_eq!(g.pos, [st.pos[1], st.pos[3], st.pos[0]]);
        assert_eq!(g.vel, [st.vel[1], st.vel[3], st.vel[0]]);
        assert_eq!(eng.max_u64(7).unwrap(), 7);
        assert!(eng.owns(DVec3::splat(2.9)));
    }

    /// Over ranks: every rank gets every rank's chosen particles, in id order, and the
    /// largest value of any rank.
    #[test]
    fn ranks_gather_in_id_order_and_agree_on_the_maximum() {
        let results = Local::run(3, |comm| {
            let r = comm.rank();
            let mut st = state();
            // Rank r holds the particles of ids r, r + 3, ... of a set of 9 (ids descending).
            let keep: Vec<usize> = (0..4).filter(|&i| i != 3).collect();
            st.pos = keep
                .iter()
                .map(|&i| st.pos[i] + DVec3::X * r as f64 * 0.01)
                .collect();
            st.vel = keep.iter().map(|&i| st.vel[i]).collect();
            st.acc = None;
            st.kind = vec![0; 3];
            st.id = vec![6 + r as u32, 3 + r as u32, r as u32];
            st.next_id = 9 + 10 * r as u32;
            let mut store = st.storage(0).unwrap();
            let sim = st.instantiate(&mut store).unwrap();
            let mut eng = Engine::ranked(AnyExecutor::with_threads(1).unwrap(), comm);
            let g = eng.gather_particles(&sim, |_| true).unwrap();
            let max = eng.max_u64(u64::from(sim.next_id())).unwrap();
            (g, max)
        });
        let first = &results[0].0;
        assert_eq!(first.id, (0..9).collect::<Vec<u32>>());
        // Id 3 r + j sits on rank r (its x shifted by 0.01 r).
        for (k, &id) in first.id.iter().enumerate() {
            let r = (id % 3) as f64;
            let j = 2 - (id / 3) as usize;
            let x = 0.5 + 0.5 * j as f64 + 0.01 * r;
            assert_eq!(first.pos[k].x, x, "id {id}");
        }
        for (g, max) in &results {
            assert_eq!(g, first, "every rank gathers the same list");
            assert_eq!(*max, 29);
        }
    }
}
