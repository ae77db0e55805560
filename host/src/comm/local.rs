//! [`Local`]: n ranks as n threads of one process, meeting in a shared-memory mailbox.

use super::{fold_max_f64, fold_sum_f64, fold_sum_u64, misuse, Comm, CommError};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};

/// One rank of an in-process group of n ranks on n threads, meeting in a shared-memory
/// mailbox. `Send`, so each rank can live on its own thread; [`Local::run`] makes the group
/// and the threads.
///
/// Each collective is a rendezvous: a rank leaves its input in its slot of the mailbox and
/// waits; the last rank to arrive computes every rank's output from all the inputs at once (a
/// pure function of them, so the outcome never depends on which rank came last), advances the
/// call counter and wakes the others, who each take their own output. A rank's next input can
/// only go in after it took its output, so one mailbox serves every call.
///
/// Failure is a state of the mailbox, set once and kept: an abort sets it at once; a rank that
/// ends (its [`Local`] dropped, on return or during a panic's unwinding) is marked gone, and
/// once every rank has either arrived at the pending call or gone, the call fails with
/// [`CommError::PeerGone`] naming the lowest gone rank. Waiting for all of them before
/// deciding keeps the error the same from run to run. A call that completed stays completed:
/// a rank that wakes late still gets its output.
#[derive(Debug)]
pub struct Local {
    rank: usize,
    shared: Arc<Shared>,
    bytes_sent: u64,
}

#[derive(Debug)]
struct Shared {
    size: usize,
    state: Mutex<State>,
    wake: Condvar,
}

#[derive(Debug)]
struct State {
    /// Calls completed so far.
    completed: u64,
    /// Ranks that arrived at the pending call.
    arrived: usize,
    inputs: Vec<Option<Input>>,
    outputs: Vec<Option<Output>>,
    /// `Some(panicked)` once a rank's [`Local`] is dropped.
    gone: Vec<Option<bool>>,
    failure: Option<CommError>,
}

#[derive(Debug)]
enum Input {
    Exchange(Vec<Vec<u8>>),
    AllGather(Vec<u8>),
    SumF64(Vec<f64>),
    MaxF64(Vec<f64>),
    SumU64(Vec<u64>),
    /// The root's bytes travel; the others' are `None`.
    Broadcast(usize, Option<Vec<u8>>),
    Barrier,
}

impl Input {
    fn describe(&self) -> String {
        match self {
            Input::Exchange(_) => "exchange".into(),
            Input::AllGather(_) => "all_gather".into(),
            Input::SumF64(v) => format!("sum_f64 of {} values", v.len()),
            Input::MaxF64(v) => format!("max_f64 of {} values", v.len()),
            Input::SumU64(v) => format!("sum_u64 of {} values", v.len()),
            Input::Broadcast(root, _) => format!("broadcast from rank {root}"),
            Input::Barrier => "barrier".into(),
        }
    }
}

#[derive(Debug)]
enum Output {
    Slots(Vec<Vec<u8>>),
    F64(Vec<f64>),
    U64(Vec<u64>),
    Bytes(Vec<u8>),
    Done,
}

impl Local {
    /// A group of `size` ranks, rank r at index r: hand each to its own thread. (Two ranks of
    /// a group on one thread deadlock on the first collective, as two MPI ranks would.)
    pub fn group(size: usize) -> Vec<Local> {
        let shared = Arc::new(Shared {
            size,
            state: Mutex::new(State {
                completed: 0,
                arrived: 0,
                inputs: (0..size).map(|_| None).collect(),
                outputs: (0..size).map(|_| None).collect(),
                gone: vec![None; size],
                failure: None,
            }),
            wake: Condvar::new(),
        });
        (0..size)
            .map(|rank| Local {
                rank,
                shared: Arc::clone(&shared),
                bytes_sent: 0,
            })
            .collect()
    }

    /// Runs `f` on `size` ranks, each on its own thread, and returns their results in rank
    /// order. If a rank panicked, the others' calls fail with [`CommError::PeerGone`] (so
    /// they end too), and once all have ended the lowest panicking rank's panic is resumed
    /// here; [`Local::try_run`] returns it instead.
    pub fn run<T: Send>(size: usize, f: impl Fn(&mut Local) -> T + Sync) -> Vec<T> {
        let mut out = Vec::with_capacity(size);
        for r in Local::try_run(size, f) {
            match r {
                Ok(t) => out.push(t),
                Err(payload) => std::panic::resume_unwind(payload),
            }
        }
        out
    }

    /// [`Local::run`] that returns each rank's outcome, `Err` with the panic's payload for a
    /// rank that panicked.
    pub fn try_run<T: Send>(
        size: usize,
        f: impl Fn(&mut Local) -> T + Sync,
    ) -> Vec<std::thread::Result<T>> {
        let f = &f;
        std::thread::scope(|s| {
            let handles: Vec<_> = Local::group(size)
                .into_iter()
                .map(|mut comm| s.spawn(move || f(&mut comm)))
                .collect();
            handles.into_iter().map(|h| h.join()).collect()
        })
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        // No code holding the lock panics; a poisoned lock still holds a consistent state.
        self.shared
            .state
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
    }

    /// One collective: leave `input`, wait for the call to complete or fail.
    fn collective(&mut self, input: Input) -> Result<Output, CommError> {
        let size = self.shared.size;
        let mut st = self.lock();
        if let Some(e) = &st.failure {
            return Err(e.clone());
        }
        let call = st.completed;
        st.inputs[self.rank] = Some(input);
        st.arrived += 1;
        if st.arrived == size {
            complete(&mut st, size);
            self.shared.wake.notify_all();
        } else if check_gone(&mut st, size) {
            self.shared.wake.notify_all();
        }
        loop {
            if st.completed > call {
                return st.outputs[self.rank]
                    .take()
                    .ok_or_else(|| CommError::Transport {
                        message: format!(
                            "in-process comm: rank {} found no output for its call",
                            self.rank
                        ),
                    });
            }
            if let Some(e) = &st.failure {
                return Err(e.clone());
            }
            st = self
                .shared
                .wake
                .wait(st)
                .unwrap_or_else(PoisonError::into_inner);
        }
    }

    fn others(&self) -> u64 {
        self.shared.size.saturating_sub(1) as u64
    }
}

/// Marks the pending call failed if every rank has arrived or gone and some are gone.
/// Returns whether it did.
fn check_gone(st: &mut State, size: usize) -> bool {
    let gone = st.gone.iter().filter(|g| g.is_some()).count();
    if st.failure.is_some() || st.arrived == 0 || gone == 0 || st.arrived + gone < size {
        return false;
    }
    let (rank, panicked) = st
        .gone
        .iter()
        .enumerate()
        .find_map(|(r, g)| g.map(|p| (r, p)))
        .unwrap_or((0, false));
    st.failure = Some(CommError::PeerGone { rank, panicked });
    true
}

/// Every rank has arrived: compute all outputs, or the mismatch.
fn complete(st: &mut State, size: usize) {
    let inputs: Vec<Input> = st.inputs.iter_mut().filter_map(Option::take).collect();
    st.arrived = 0;
    match outputs(inputs, size) {
        Ok(outs) => {
            for (slot, o) in st.outputs.iter_mut().zip(outs) {
                *slot = Some(o);
            }
            st.completed += 1;
        }
        Err(e) => st.failure = Some(e),
    }
}

fn outputs(inputs: Vec<Input>, size: usize) -> Result<Vec<Output>, CommError> {
    let first = std::mem::discriminant(&inputs[0]);
    let same_kind = inputs.iter().all(|i| std::mem::discriminant(i) == first);
    let same_len = |len: &dyn Fn(&Input) -> Option<usize>| {
        let l0 = len(&inputs[0]);
        inputs.iter().all(|i| len(i) == l0)
    };
    let agree = same_kind
        && same_len(&|i| match i {
            Input::SumF64(v) | Input::MaxF64(v) => Some(v.len()),
            Input::SumU64(v) => Some(v.len()),
            Input::Broadcast(root, _) => Some(*root),
            _ => None,
        });
    if !agree {
        let calls: Vec<String> = inputs
            .iter()
            .enumerate()
            .map(|(r, i)| format!("rank {r}: {}", i.describe()))
            .collect();
        return Err(CommError::Mismatch {
            message: calls.join(", "),
        });
    }
    Ok(match &inputs[0] {
        Input::Exchange(_) => {
            let mut by_source: Vec<Vec<Vec<u8>>> = inputs
                .into_iter()
                .map(|i| match i {
                    Input::Exchange(slots) => slots,
                    _ => Vec::new(),
                })
                .collect();
            (0..size)
                .map(|dest| {
                    Output::Slots(
                        by_source
                            .iter_mut()
                            .map(|slots| std::mem::take(&mut slots[dest]))
                            .collect(),
                    )
                })
                .collect()
        }
        Input::AllGather(_) => {
            let all: Vec<Vec<u8>> = inputs
                .into_iter()
                .map(|i| match i {
                    Input::AllGather(b) => b,
                    _ => Vec::new(),
                })
                .collect();
            (0..size).map(|_| Output::Slots(all.clone())).collect()
        }
        Input::SumF64(v0) | Input::MaxF64(v0) => {
            let mut out = vec![0.0; v0.len()];
            let values = inputs.iter().map(|i| match i {
                Input::SumF64(v) | Input::MaxF64(v) => v.as_slice(),
                _ => &[],
            });
            if matches!(inputs[0], Input::SumF64(_)) {
                fold_sum_f64(&mut out, values);
            } else {
                fold_max_f64(&mut out, values);
            }
            (0..size).map(|_| Output::F64(out.clone())).collect()
        }
        Input::SumU64(v0) => {
            let mut out = vec![0; v0.len()];
            fold_sum_u64(
                &mut out,
                inputs.iter().map(|i| match i {
                    Input::SumU64(v) => v.as_slice(),
                    _ => &[],
                }),
            )?;
            (0..size).map(|_| Output::U64(out.clone())).collect()
        }
        Input::Broadcast(root, _) => {
            let bytes = match &inputs[*root] {
                Input::Broadcast(_, Some(b)) => b.clone(),
                _ => Vec::new(),
            };
            (0..size).map(|_| Output::Bytes(bytes.clone())).collect()
        }
        Input::Barrier => (0..size).map(|_| Output::Done).collect(),
    })
}

/// An output of the wrong kind: cannot happen, as every rank's output is made for its call.
fn wrong_output() -> CommError {
    CommError::Transport {
        message: "in-process comm: an output of the wrong kind (a bug in comm::Local)".into(),
    }
}

impl Comm for Local {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.shared.size
    }

    fn exchange(&mut self, outgoing: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>, CommError> {
        if outgoing.len() != self.shared.size {
            let m = misuse(
                self.rank,
                format_args!(
                    "exchange got {} outgoing slots for {} ranks",
                    outgoing.len(),
                    self.shared.size
                ),
            );
            return Err(self.abort(&m));
        }
        let sent: usize = outgoing
            .iter()
            .enumerate()
            .filter(|(r, _)| *r != self.rank)
            .map(|(_, s)| s.len())
            .sum();
        match self.collective(Input::Exchange(outgoing))? {
            Output::Slots(s) => {
                self.bytes_sent += sent as u64;
                Ok(s)
            }
            _ => Err(wrong_output()),
        }
    }

    fn all_gather(&mut self, bytes: &[u8]) -> Result<Vec<Vec<u8>>, CommError> {
        match self.collective(Input::AllGather(bytes.to_vec()))? {
            Output::Slots(s) => {
                self.bytes_sent += bytes.len() as u64 * self.others();
                Ok(s)
            }
            _ => Err(wrong_output()),
        }
    }

    fn sum_f64(&mut self, v: &mut [f64]) -> Result<(), CommError> {
        match self.collective(Input::SumF64(v.to_vec()))? {
            Output::F64(s) => {
                v.copy_from_slice(&s);
                self.bytes_sent += 8 * v.len() as u64 * self.others();
                Ok(())
            }
            _ => Err(wrong_output()),
        }
    }

    fn max_f64(&mut self, v: &mut [f64]) -> Result<(), CommError> {
        match self.collective(Input::MaxF64(v.to_vec()))? {
            Output::F64(s) => {
                v.copy_from_slice(&s);
                self.bytes_sent += 8 * v.len() as u64 * self.others();
                Ok(())
            }
            _ => Err(wrong_output()),
        }
    }

    fn sum_u64(&mut self, v: &mut [u64]) -> Result<(), CommError> {
        match self.collective(Input::SumU64(v.to_vec()))? {
            Output::U64(s) => {
                v.copy_from_slice(&s);
                self.bytes_sent += 8 * v.len() as u64 * self.others();
                Ok(())
            }
            _ => Err(wrong_output()),
        }
    }

    fn broadcast(&mut self, root: usize, bytes: &mut Vec<u8>) -> Result<(), CommError> {
        if root >= self.shared.size {
            let m = misuse(
                self.rank,
                format_args!("broadcast from root {root} of {} ranks", self.shared.size),
            );
            return Err(self.abort(&m));
        }
        let mine = (root == self.rank).then(|| bytes.clone());
        let sent = mine.as_ref().map_or(0, |b| b.len() as u64 * self.others());
        match self.collective(Input::Broadcast(root, mine))? {
            Output::Bytes(b) => {
                *bytes = b;
                self.bytes_sent += sent;
                Ok(())
            }
            _ => Err(wrong_output()),
        }
    }

    fn barrier(&mut self) -> Result<(), CommError> {
        match self.collective(Input::Barrier)? {
            Output::Done => Ok(()),
            _ => Err(wrong_output()),
        }
    }

    fn abort(&mut self, message: &str) -> CommError {
        let e = CommError::Aborted {
            rank: self.rank,
            message: message.to_string(),
        };
        let mut st = self.lock();
        if st.failure.is_none() {
            st.failure = Some(e.clone());
        }
        drop(st);
        self.shared.wake.notify_all();
        e
    }

    fn bytes_sent(&self) -> u64 {
        self.bytes_sent
    }
}

impl Drop for Local {
    fn drop(&mut self) {
        let panicked = std::thread::panicking();
        let size = self.shared.size;
        let mut st = self.lock();
        st.gone[self.rank] = Some(panicked);
        check_gone(&mut st, size);
        drop(st);
        self.shared.wake.notify_all();
    }
}
