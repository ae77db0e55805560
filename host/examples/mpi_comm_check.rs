//! Checks the MPI transport of `meniscus::comm` on the ranks of an `mpirun`: the same
//! self-check as the in-process tests ([`meniscus::comm::selfcheck`]), a disagreement that
//! every rank must see, and with `--abort RANK` an abort that must end every rank with a
//! nonzero exit and the message printed once; with `--drop RANK` that rank returns early
//! without `Mpi::finalize`, which must end every rank the same way instead of leaving them
//! waiting; `--panic RANK` the same for a panic. `--time` then times the calls (the slowest
//! rank's mean per call; build with `--release` for numbers).
//!
//! ```text
//! cargo build --features mpi -p meniscus --examples
//! mpirun --allow-run-as-root --oversubscribe -np 4 target/debug/examples/mpi_comm_check
//! mpirun --allow-run-as-root --oversubscribe -np 4 target/debug/examples/mpi_comm_check --abort 2   # exits nonzero
//! ```
//!
//! Exits 0 when every check passed on every rank; a failed check aborts the job with its
//! message (exit code 1).

use meniscus::comm::{selfcheck, Comm, CommError, Mpi};
use std::process::ExitCode;
use std::time::Instant;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (fail, rank) = match args.as_slice() {
        [] => (None, 0),
        [flag] if flag == "--time" => (Some("--time"), 0),
        [flag, r] if ["--abort", "--drop", "--panic"].contains(&flag.as_str()) => {
            match r.parse::<usize>() {
                Ok(r) => (Some(flag.as_str()), r),
                Err(_) => return usage(&format!("{flag} takes a rank number, not `{r}`")),
            }
        }
        _ => return usage(&format!("unknown arguments {args:?}")),
    };
    let mut comm = match Mpi::init() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("mpi_comm_check: {e}");
            return ExitCode::FAILURE;
        }
    };
    if let Err(m) = checks(&mut comm) {
        comm.abort(&m);
    }
    if fail == Some("--time") {
        if let Err(e) = time(&mut comm) {
            comm.abort(&e.to_string());
        }
        comm.finalize();
        return ExitCode::SUCCESS;
    }
    match fail {
        Some("--abort") if rank == comm.rank() => {
            comm.abort(&format!("mpi_comm_check: rank {rank} aborts on purpose"));
        }
        // Dropped without finalize: MPI_Abort from the drop.
        Some("--drop") if rank == comm.rank() => return ExitCode::FAILURE,
        Some("--panic") if rank == comm.rank() => panic!("rank {rank} panics on purpose"),
        _ => {}
    }
    if let Some(flag) = fail {
        // The others wait here until MPI_Abort ends them.
        let r = comm.barrier();
        comm.abort(&format!(
            "mpi_comm_check {flag} {rank}: the barrier after it returned {r:?}"
        ));
    }
    comm.finalize();
    ExitCode::SUCCESS
}

fn usage(m: &str) -> ExitCode {
    eprintln!(
        "mpi_comm_check: {m}\nusage: mpi_comm_check [--time | --abort RANK | --drop RANK | --panic RANK]"
    );
    ExitCode::FAILURE
}

fn checks(comm: &mut Mpi) -> Result<(), String> {
    let (me, n) = (comm.rank(), comm.size());
    let mut checks = 0;
    for seed in 1..=3 {
        // Large slots: 1 MiB per rank pair in one exchange round and the even roots' broadcast.
        checks += selfcheck::run(comm, seed, 1 << 20)?.checks;
    }

    // Sums of different lengths: every rank gets the same Mismatch, and the ranks stay in step.
    let mut v = vec![1.0; 3 + me % 2];
    match comm.sum_f64(&mut v) {
        Err(CommError::Mismatch { message }) if n > 1 => {
            if !message.contains("rank 1: sum_f64 of 4 values") {
                return Err(format!(
                    "rank {me}: the mismatch message does not name rank 1's call: {message}"
                ));
            }
        }
        Ok(()) if n == 1 => {}
        other => {
            return Err(format!(
                "rank {me}: sums of lengths 3 and 4 gave {other:?}, a Mismatch expected"
            ))
        }
    }
    checks += 1;
    comm.barrier().map_err(|e| e.to_string())?;

    let sent = comm
        .all_gather(&comm.bytes_sent().to_le_bytes())
        .map_err(|e| e.to_string())?;
    if me == 0 {
        let sent: Vec<u64> = sent
            .iter()
            .map(|b| u64::from_le_bytes(b.as_slice().try_into().unwrap_or_default()))
            .collect();
        println!("mpi_comm_check: {n} ranks, {checks} checks passed on rank 0, bytes sent per rank {sent:?}");
    }
    Ok(())
}

/// Mean seconds per call of each kind (slots built anew for every call, as a step would),
/// the slowest rank's, printed by rank 0.
fn time(comm: &mut Mpi) -> Result<(), CommError> {
    let n = comm.size();
    let mut names = Vec::new();
    let mut times = Vec::new();
    for (name, bytes, reps) in [
        ("exchange, 0 B per peer", 0, 2000),
        ("exchange, 4 KiB per peer", 4096, 1000),
        ("exchange, 256 KiB per peer", 256 << 10, 100),
        ("exchange, 4 MiB per peer", 4 << 20, 10),
    ] {
        comm.barrier()?;
        let t = Instant::now();
        for _ in 0..reps {
            comm.exchange(vec![vec![1u8; bytes]; n])?;
        }
        names.push(name);
        times.push(t.elapsed().as_secs_f64() / reps as f64);
    }
    let mut v = [0.0; 16];
    comm.barrier()?;
    let t = Instant::now();
    for _ in 0..2000 {
        comm.sum_f64(&mut v)?;
    }
    names.push("sum_f64 of 16 values");
    times.push(t.elapsed().as_secs_f64() / 2000.0);
    let t = Instant::now();
    for _ in 0..2000 {
        comm.barrier()?;
    }
    names.push("barrier");
    times.push(t.elapsed().as_secs_f64() / 2000.0);
    comm.max_f64(&mut times)?;
    if comm.rank() == 0 {
        println!("mpi_comm_check --time on {n} ranks (slowest rank's mean per call):");
        for (name, t) in names.iter().zip(&times) {
            println!("  {name:<28} {:>10.2} us", t * 1e6);
        }
    }
    Ok(())
}
