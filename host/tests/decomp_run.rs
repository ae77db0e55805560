//! The run driver on several ranks (`meniscus::run::run_on` over the in-process transport):
//! a particle scenario run on 2 and 4 ranks ends in the same state, bit for bit, as in one
//! process, writes one `.pvtu` per snapshot over the ranks' pieces and one
//! `diagnostics.csv`; a run stopped on 4 ranks resumes on 2 and in one process and still
//! ends bitwise equal; a fault on one rank stops every rank with that rank's message.

mod common;

use common::ranks::{on_ranks, opts, start};

use meniscus::error::HostError;
use meniscus::run::checkpoint::Checkpoint;
use meniscus::run::{run, Start};
use meniscus::scenario::with_overrides;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The 3D liquid on a no-slip wall, run 40 steps with a snapshot and a checkpoint every 10.
fn scenario(sets: &[&str]) -> String {
    let mut all: Vec<String> = vec![
        "time.steps=40".into(),
        "output.snapshot_every=10".into(),
        "output.checkpoint_every=10".into(),
    ];
    all.extend(sets.iter().map(|s| s.to_string()));
    with_overrides(common::SMALL_3D, &all).unwrap()
}

/// The final checkpoint's particles, by id: position, velocity, acceleration bits.
fn final_state(dir: &Path) -> BTreeMap<u32, Vec<u64>> {
    let ck = Checkpoint::read(&dir.join("checkpoint.bin")).unwrap();
    let s = ck.state;
    let acc = s.acc.expect("current accelerations");
    (0..s.pos.len())
        .map(|i| {
            let bits = [s.pos[i], s.vel[i], acc[i]]
                .iter()
                .flat_map(|v| v.to_array())
                .map(f64::to_bits)
                .collect();
            (s.id[i], bits)
        })
        .collect()
}

fn dir(name: &str) -> PathBuf {
    common::temp_dir(&format!("decomp-run-{name}"))
}

fn rows(dir: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(dir.join("diagnostics.csv"))
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[test]
fn two_and_four_ranks_end_bitwise_as_one_process() {
    let text = scenario(&[]);
    let one = dir("one");
    let single = run(start(&text), &opts(&one, None)).unwrap();
    let reference = final_state(&one);
    for ranks in [2, 4] {
        let d = dir(&format!("r{ranks}"));
        let reports = on_ranks(ranks, &d, || start(&text), None);
        for r in &reports {
            let r = r.as_ref().unwrap();
            assert_eq!(
                r.particles, single.particles,
                "every rank reports the whole count"
            );
            assert_eq!(r.steps, 40);
        }
        assert_eq!(final_state(&d), reference, "{ranks} ranks: the final state");
        // One diagnostics file: the same steps and counts; energies summed in rank order.
        let (a, b) = (rows(&one), rows(&d));
        assert_eq!(a.len(), b.len());
        assert_eq!(a[0], b[0], "header");
        for (x, y) in a.iter().zip(&b).skip(1) {
            assert_eq!(x[..3], y[..3], "time, step, dt");
            for (p, q) in x[3..].iter().zip(&y[3..]) {
                let (p, q): (f64, f64) = (p.parse().unwrap(), q.parse().unwrap());
                assert!((p - q).abs() <= 1e-12 * p.abs().max(1e-300), "{p} vs {q}");
            }
        }
        // A .pvtu per snapshot naming one piece per rank, each piece on disk.
        let pvtu = d.join("snapshots/small3d_00000040.pvtu");
        let text = std::fs::read_to_string(&pvtu).unwrap();
        for r in 0..ranks {
            let piece = format!("small3d_00000040_r{r}.vtu");
            assert!(text.contains(&format!("Source=\"{piece}\"")), "{text}");
            assert!(d.join("snapshots").join(piece).is_file());
        }
        let pvd = std::fs::read_to_string(d.join("small3d.pvd")).unwrap();
        assert!(pvd.contains("snapshots/small3d_00000040.pvtu"), "{pvd}");
    }
}

#[test]
fn a_run_stopped_on_four_ranks_resumes_on_two_and_in_one_process() {
    let text = scenario(&[]);
    let one = dir("ref");
    run(start(&text), &opts(&one, None)).unwrap();
    let reference = final_state(&one);
    // Stopped at step 20 on 4 ranks, resumed on 2.
    let d = dir("4to2");
    for r in on_ranks(4, &d, || start(&text), Some((1, 20))) {
        assert!(r.unwrap().interrupted);
    }
    let ck = d.join("checkpoint.bin");
    for r in on_ranks(2, &d, || Start::Resume(ck.clone()), None) {
        assert!(!r.unwrap().interrupted);
    }
    assert_eq!(final_state(&d), reference, "4 ranks, then 2");
    // Stopped on 4 ranks, resumed in one process.
    let d = dir("4to1");
    for r in on_ranks(4, &d, || start(&text), Some((1, 30))) {
        assert!(r.unwrap().interrupted);
    }
    run(Start::Resume(d.join("checkpoint.bin")), &opts(&d, None)).unwrap();
    assert_eq!(final_state(&d), reference, "4 ranks, then one process");
}

#[test]
fn a_fault_on_one_rank_stops_every_rank_with_its_message() {
    // dt far too large for a dense liquid: the run blows up near the wall.
    let text = scenario(&["time.dt=0.08", "time.steps=400"]);
    let d = dir("fault");
    let results = on_ranks(3, &d, || start(&text), None);
    let messages: Vec<String> = results
        .into_iter()
        .map(|r| match r {
            Err(HostError::Fault { fault, .. }) => fault.to_string(),
            other => panic!("expected a fault on every rank, got {other:?}"),
        })
        .collect();
    // The rank that found it states its fault; the others name it.
    let origin = messages
        .iter()
        .filter(|m| !m.starts_with("on rank "))
        .count();
    assert_eq!(origin, 1, "{messages:?}");
    assert!(
        messages.iter().any(|m| m.starts_with("on rank ")),
        "{messages:?}"
    );
}
