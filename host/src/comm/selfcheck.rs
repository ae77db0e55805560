//! A self-check of a [`Comm`] transport: the same seeded calls and the same expected results
//! on every transport, for the tests of [`Local`](super::Local) and [`Single`](super::Single)
//! and for `examples/mpi_comm_check.rs` on MPI.
//!
//! Every rank makes the same calls; each rank knows what every rank sent (the payloads are
//! functions of the seed and the ranks), so it checks its own results bitwise: each exchange
//! slot came from the right rank, the all-gather is in rank order, the sum is the rank-order
//! sum (computed here with a plain loop, not with [`fold_sum_f64`](super::fold_sum_f64)), the
//! maximum keeps a NaN, broadcasts arrive from every root, and [`Comm::bytes_sent`] grew by
//! what the calls sent.

use super::Comm;
use crate::rng::SplitMix64;
use rand_core::RngCore;

/// What a passed self-check did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Summary {
    /// Results compared.
    pub checks: u64,
    /// Bytes this rank sent during the check.
    pub bytes_sent: u64,
}

fn rng(seed: u64, tags: &[u64]) -> SplitMix64 {
    let mut s = SplitMix64::new(seed).next_u64();
    for &t in tags {
        s = SplitMix64::new(s ^ t.wrapping_mul(0x9E37_79B9_7F4A_7C15)).next_u64();
    }
    SplitMix64::new(s)
}

/// `len` seeded bytes.
fn bytes(seed: u64, tags: &[u64], len: usize) -> Vec<u8> {
    let mut v = vec![0; len];
    rng(seed, tags).fill_bytes(&mut v);
    v
}

/// The bytes `src` sends `dest` in exchange `round`: 0 to 63 bytes, or about `big` bytes in
/// the last round (a large message for the transport).
fn payload(seed: u64, round: u64, src: usize, dest: usize, big: usize) -> Vec<u8> {
    let tags = [1, round, src as u64, dest as u64];
    let r = rng(seed, &tags).next_u64();
    let len = if round == ROUNDS - 1 {
        big + (r % 7) as usize
    } else {
        (r % 64) as usize
    };
    bytes(seed, &tags, len)
}

const ROUNDS: u64 = 4;

/// Values of rank `rank` for the reductions: mixed signs and magnitudes from 1e-12 to 1e12,
/// so the order of a sum shows in its bits; element 0 is the order test 1e16, 1, -1e16, 1
/// over ranks 0..3.
fn values(seed: u64, rank: usize, len: usize) -> Vec<f64> {
    let mut r = rng(seed, &[2, rank as u64]);
    let mut v: Vec<f64> = (0..len)
        .map(|_| {
            let m = (r.next_u64() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let e = (r.next_u64() % 25) as i32 - 12;
            m * 10f64.powi(e)
        })
        .collect();
    v[0] = [1e16, 1.0, -1e16, 1.0][rank % 4];
    v
}

macro_rules! ensure {
    ($checks:ident, $cond:expr, $($msg:tt)*) => {{
        $checks += 1;
        if !$cond {
            return Err(format!($($msg)*));
        }
    }};
}

/// Runs the self-check on `comm` (collective: every rank calls it with the same `seed`).
/// `big` is the size of the large exchange slots and broadcast (bytes). An `Err` names the
/// check and what differs; the caller should [`Comm::abort`] with it, as the other ranks may
/// be waiting in the next call.
pub fn run(comm: &mut dyn Comm, seed: u64, big: usize) -> Result<Summary, String> {
    let (me, n) = (comm.rank(), comm.size());
    let others = n as u64 - 1;
    let start = comm.bytes_sent();
    let mut expected_sent = 0u64;
    let mut checks = 0u64;
    let err = |what: &str, e: super::CommError| format!("rank {me}: {what}: {e}");

    // Sparse all-to-all, including empty slots and one round of large ones.
    for round in 0..ROUNDS {
        let outgoing: Vec<Vec<u8>> = (0..n).map(|d| payload(seed, round, me, d, big)).collect();
        expected_sent += outgoing
            .iter()
            .enumerate()
            .filter(|(d, _)| *d != me)
            .map(|(_, s)| s.len() as u64)
            .sum::<u64>();
        let incoming = comm.exchange(outgoing).map_err(|e| err("exchange", e))?;
        ensure!(
            checks,
            incoming.len() == n,
            "rank {me}: exchange round {round} returned {} slots for {n} ranks",
            incoming.len()
        );
        for (src, got) in incoming.iter().enumerate() {
            let want = payload(seed, round, src, me, big);
            ensure!(checks, *got == want, "rank {me}: exchange round {round}: the slot from rank {src} has {} bytes, {} expected, or other bytes", got.len(), want.len());
        }
    }

    // All-gather in rank order (rank 0 sends nothing).
    let mine = bytes(seed, &[3, me as u64], me * 5 % 64);
    let all = comm.all_gather(&mine).map_err(|e| err("all_gather", e))?;
    expected_sent += mine.len() as u64 * others;
    ensure!(
        checks,
        all.len() == n,
        "rank {me}: all_gather returned {} slots for {n} ranks",
        all.len()
    );
    for (src, got) in all.iter().enumerate() {
        let want = &bytes(seed, &[3, src as u64], src * 5 % 64);
        ensure!(
            checks,
            got == want,
            "rank {me}: all_gather: slot {src} is not rank {src}'s bytes"
        );
    }

    // The rank-order sum, bit for bit.
    let len = 33;
    let mut v = values(seed, me, len);
    comm.sum_f64(&mut v).map_err(|e| err("sum_f64", e))?;
    expected_sent += 8 * len as u64 * others;
    let all_values: Vec<Vec<f64>> = (0..n).map(|r| values(seed, r, len)).collect();
    for (i, got) in v.iter().enumerate() {
        let mut want = all_values[0][i];
        for vals in &all_values[1..] {
            want += vals[i];
        }
        ensure!(
            checks,
            got.to_bits() == want.to_bits(),
            "rank {me}: sum_f64 element {i} is {got:e}, the rank-order sum is {want:e}"
        );
    }
    if n == 4 {
        // 1e16 + 1 - 1e16 + 1 in rank order is 1; in reverse order it would be 0.
        ensure!(
            checks,
            v[0] == 1.0,
            "rank {me}: sum_f64 of 1e16, 1, -1e16, 1 is {}, not 1: not summed in rank order",
            v[0]
        );
    }

    // Maxima: a NaN on the last rank survives, -0.0 and 0.0 keep the lowest rank's.
    let mut m = values(seed, me, len);
    m[1] = if me + 1 == n { f64::NAN } else { 1.0 };
    m[2] = if me % 2 == 0 { -0.0 } else { 0.0 };
    comm.max_f64(&mut m).map_err(|e| err("max_f64", e))?;
    expected_sent += 8 * len as u64 * others;
    ensure!(
        checks,
        m[1].is_nan(),
        "rank {me}: max_f64 lost the NaN of rank {}: got {}",
        n - 1,
        m[1]
    );
    ensure!(
        checks,
        m[2] == 0.0 && m[2].is_sign_negative(),
        "rank {me}: max_f64 of -0.0 (rank 0) and 0.0 gave {:?}, rank 0's -0.0 expected",
        m[2]
    );
    for (i, got) in m.iter().enumerate().skip(3) {
        let want = all_values
            .iter()
            .map(|vals| vals[i])
            .fold(f64::NEG_INFINITY, f64::max);
        ensure!(
            checks,
            got.to_bits() == want.to_bits(),
            "rank {me}: max_f64 element {i} is {got:e}, {want:e} expected"
        );
    }

    // Integer sums.
    let mut u: Vec<u64> = (0..5).map(|i| (me as u64 + 1) * 1_000_003 + i).collect();
    comm.sum_u64(&mut u).map_err(|e| err("sum_u64", e))?;
    expected_sent += 8 * 5 * others;
    for (i, got) in u.iter().enumerate() {
        let want: u64 = (0..n as u64).map(|r| (r + 1) * 1_000_003 + i as u64).sum();
        ensure!(
            checks,
            *got == want,
            "rank {me}: sum_u64 element {i} is {got}, {want} expected"
        );
    }

    // Broadcast from every root; the others' buffers start with other bytes and lengths.
    for root in 0..n {
        let want = bytes(seed, &[4, root as u64], if root % 2 == 0 { big } else { 0 });
        let mut b = if me == root {
            want.clone()
        } else {
            vec![7; me + 3]
        };
        comm.broadcast(root, &mut b)
            .map_err(|e| err("broadcast", e))?;
        if me == root {
            expected_sent += want.len() as u64 * others;
        }
        ensure!(
            checks,
            b == want,
            "rank {me}: broadcast from rank {root} gave {} bytes, {} expected, or other bytes",
            b.len(),
            want.len()
        );
    }

    comm.barrier().map_err(|e| err("barrier", e))?;

    let sent = comm.bytes_sent() - start;
    ensure!(
        checks,
        sent == expected_sent,
        "rank {me}: bytes_sent grew by {sent} during the check, the calls sent {expected_sent}"
    );
    Ok(Summary {
        checks,
        bytes_sent: sent,
    })
}
