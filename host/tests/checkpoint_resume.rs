//! Checkpoints: `--resume` continues bitwise identically to an uninterrupted run; truncated,
//! corrupted and wrong-version files give a clear error and change nothing.

mod common;

use meniscus::run::checkpoint::{Checkpoint, FORMAT_VERSION};
use meniscus::run::progress::ProgressMode;
use meniscus::run::{run, RunOptions, RunReport, Start};
use meniscus::{CheckpointError, HostError, Scenario};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

static NO_STOP: AtomicBool = AtomicBool::new(false);

fn opts(dir: &Path, stop_at_step: Option<u64>) -> RunOptions<'static> {
    RunOptions {
        out_dir: dir.to_path_buf(),
        threads: 2,
        progress: ProgressMode::Quiet,
        stop: &NO_STOP,
        stop_at: stop_at_step.map(|s| (1, s)),
        force: true,
    }
}

fn fresh(text: &str) -> Start {
    Start::Fresh(Box::new(
        Scenario::from_toml(text).unwrap().validate().unwrap(),
    ))
}

fn bits(ck: &Checkpoint) -> Vec<u64> {
    let s = &ck.state;
    s.pos
        .iter()
        .chain(&s.vel)
        .chain(s.acc.iter().flatten())
        .flat_map(|v| [v.x, v.y, v.z])
        .map(f64::to_bits)
        .collect()
}

/// The small scenario with a relaxation phase, walls that move and vanish mid-run and an
/// automatic time step.
fn scenario() -> String {
    common::SMALL_3D
        .replacen(
            "[[kinds]]",
            "[relax]\nsteps = 4\ndamp_every = 2\n\n[[kinds]]",
            1,
        )
        .replace("dt = 0.004", "auto_dt = { safety = 0.3, every = 7 }")
        .replace(
            "normal = [0.0, 0.0, -1.0]\n",
            "normal = [0.0, 0.0, -1.0]\nspeed = 0.5\nstop = 0.5\nuntil = 0.05\n",
        )
}

fn listing(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    for sub in ["", "snapshots", "pictures"] {
        let d = dir.join(sub);
        let mut entries: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.is_file())
            .collect();
        entries.sort();
        for p in entries {
            let b = std::fs::read(&p).unwrap();
            out.push((p, b));
        }
    }
    out
}

#[test]
fn resume_continues_bitwise_like_an_uninterrupted_run() {
    let text = scenario();
    let whole = common::temp_dir("whole");
    let a: RunReport = run(fresh(&text), &opts(&whole, None)).unwrap();
    assert_eq!(a.steps, 30);
    assert!(!a.interrupted);

    let ca = Checkpoint::read(&a.checkpoint).unwrap();
    let da = std::fs::read_to_string(whole.join("diagnostics.csv")).unwrap();
    let pa = std::fs::read_to_string(whole.join("small3d.pvd")).unwrap();
    // Step 2 is where the lid vanishes (a(t) is stale in the checkpoint), step 7 where the
    // automatic time step is re-evaluated, step 13 an ordinary one.
    for stop in [2, 7, 13] {
        let split = common::temp_dir(&format!("split{stop}"));
        let b = run(fresh(&text), &opts(&split, Some(stop))).unwrap();
        assert!(b.interrupted);
        assert_eq!(b.steps, stop);
        let stale = Checkpoint::read(&b.checkpoint).unwrap().state.acc.is_none();
        assert_eq!(
            stale,
            stop == 2,
            "a(t) is stale exactly after the lid vanished"
        );
        let c = run(Start::Resume(b.checkpoint.clone()), &opts(&split, None)).unwrap();
        assert_eq!(c.steps, 30);
        assert_eq!(c.steps_run, 30 - stop);

        let cc = Checkpoint::read(&c.checkpoint).unwrap();
        assert_eq!(
            ca.state.time.to_bits(),
            cc.state.time.to_bits(),
            "split at {stop}"
        );
        assert_eq!(
            ca.state.config.dt.to_bits(),
            cc.state.config.dt.to_bits(),
            "split at {stop}"
        );
        assert!(
            bits(&ca) == bits(&cc),
            "positions, velocities, accelerations (split at {stop})"
        );
        assert!(
            ca.state == cc.state,
            "same state, walls and kinds (split at {stop})"
        );
        assert_eq!(ca.snapshots, cc.snapshots);
        assert_eq!(ca.scenario, cc.scenario);
        // The two runs leave the same diagnostics and collection.
        let dc = std::fs::read_to_string(split.join("diagnostics.csv")).unwrap();
        assert_eq!(da, dc, "split at {stop}");
        let pc = std::fs::read_to_string(split.join("small3d.pvd")).unwrap();
        assert_eq!(pa, pc, "split at {stop}");
    }
}

#[test]
fn checkpoints_round_trip_and_bad_files_change_nothing() {
    let dir = common::temp_dir("badck");
    let r = run(fresh(&scenario()), &opts(&dir, Some(5))).unwrap();
    let good = std::fs::read(&r.checkpoint).unwrap();
    let ck = Checkpoint::decode(&good, &r.checkpoint).unwrap();
    assert_eq!(ck.encode(), good);
    assert_eq!(ck.state.steps, 5);

    // A version-3 file (particles inline, no piece count: the format before decomposed
    // checkpoints) still reads, to the same checkpoint.
    let st = &ck.state;
    let mut tail = Vec::new();
    tail.extend_from_slice(&st.time.to_bits().to_le_bytes());
    tail.extend_from_slice(&st.steps.to_le_bytes());
    tail.extend_from_slice(&(st.len() as u64).to_le_bytes());
    tail.push(st.acc.is_some() as u8);
    let payload = &good[20..good.len() - 4];
    let at = payload
        .windows(tail.len())
        .position(|w| w == tail.as_slice())
        .expect("the clock and particle count")
        + tail.len();
    assert_eq!(&payload[at..at + 4], &[0u8; 4], "no pieces");
    // This scenario keeps no pair list: the last byte says no build positions follow.
    assert_eq!(payload.last(), Some(&0u8), "no pair list's build positions");
    let framed = |version: u32, payload: &[u8]| {
        let mut file = good[..8].to_vec();
        file.extend_from_slice(&version.to_le_bytes());
        file.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        file.extend_from_slice(payload);
        file.extend_from_slice(&crc32fast::hash(payload).to_le_bytes());
        file
    };
    // Lists that had overflowed: flag 2, read back as such; no other flag reads.
    let mut overflowed = ck.clone();
    overflowed.state.lists_overflowed = true;
    let bytes = overflowed.encode();
    assert_eq!(bytes[bytes.len() - 5], 2, "the pair list's flag");
    assert_eq!(
        Checkpoint::decode(&bytes, Path::new("overflowed")).unwrap(),
        overflowed
    );
    let mut flag3 = payload.to_vec();
    *flag3.last_mut().unwrap() = 3;
    let err = Checkpoint::decode(&framed(5, &flag3), Path::new("flag3")).unwrap_err();
    assert!(err.to_string().contains("pair list origin"), "{err}");
    // Version 4: the same without the pair list's flag.
    let v4 = &payload[..payload.len() - 1];
    let old = |version| Checkpoint {
        version,
        ..ck.clone()
    };
    assert_eq!(
        Checkpoint::decode(&framed(4, v4), Path::new("v4")).unwrap(),
        old(4)
    );
    let v3: Vec<u8> = [&v4[..at], &v4[at + 4..]].concat();
    assert_eq!(
        Checkpoint::decode(&framed(3, &v3), Path::new("v3")).unwrap(),
        old(3)
    );

    let before = listing(&dir);
    let bad = |name: &str, bytes: Vec<u8>| -> HostError {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        let err = run(Start::Resume(p.clone()), &opts(&dir, None)).unwrap_err();
        std::fs::remove_file(&p).unwrap();
        assert_eq!(listing(&dir), before, "{name} changed the output folder");
        err
    };
    let truncated = bad("truncated.bin", good[..good.len() / 2].to_vec());
    assert!(
        matches!(
            truncated,
            HostError::Checkpoint(CheckpointError::Truncated { .. })
        ),
        "{truncated}"
    );
    assert!(truncated.to_string().contains("truncated"));

    let mut flipped = good.clone();
    let mid = flipped.len() / 2;
    flipped[mid] ^= 0x10;
    let corrupted = bad("corrupted.bin", flipped);
    assert!(
        matches!(
            corrupted,
            HostError::Checkpoint(CheckpointError::Corrupted { .. })
        ),
        "{corrupted}"
    );
    assert!(corrupted.to_string().contains("corrupted"));

    let mut v2 = good.clone();
    v2[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    let version = bad("version.bin", v2);
    match &version {
        HostError::Checkpoint(CheckpointError::WrongVersion {
            found, supported, ..
        }) => {
            assert_eq!((*found, *supported), (FORMAT_VERSION + 1, FORMAT_VERSION));
        }
        other => panic!("{other}"),
    }
    let foreign = bad("foreign.bin", b"PK\x03\x04 not a checkpoint".to_vec());
    assert!(
        matches!(
            foreign,
            HostError::Checkpoint(CheckpointError::NotACheckpoint { .. })
        ),
        "{foreign}"
    );
    let empty = bad("empty.bin", Vec::new());
    assert!(
        matches!(
            empty,
            HostError::Checkpoint(CheckpointError::NotACheckpoint { .. })
        ),
        "{empty}"
    );
    // Every truncation point is an error, never a panic.
    for cut in (0..good.len()).step_by(97) {
        assert!(
            Checkpoint::decode(&good[..cut], Path::new("x")).is_err(),
            "cut at {cut}"
        );
    }
    assert!(
        !dir.join("checkpoint.bin.tmp").exists(),
        "the temporary file is renamed"
    );
}
