//! Checkpoints of a decomposed run (`meniscus::run::checkpoint`): one piece per rank beside
//! `checkpoint.bin`, which is their manifest. Read back, the pieces are the whole set, equal
//! to one process's checkpoint; only the latest checkpoint's pieces stay; a missing,
//! corrupted or foreign piece is an error that names it; new pieces written without their
//! manifest (a crash between the two) leave the previous checkpoint whole.

mod common;

use common::ranks::{on_ranks, opts, start};

use meniscus::error::{CheckpointError, HostError};
use meniscus::run::checkpoint::{self, Checkpoint, PIECES_DIR};
use meniscus::run::{run, Start};
use meniscus::scenario::with_overrides;
use std::path::{Path, PathBuf};

/// The 3D liquid on a no-slip wall, 40 steps, a checkpoint every 10.
fn scenario() -> String {
    let sets = [
        "time.steps=40",
        "output.snapshot_every=40",
        "output.checkpoint_every=10",
    ];
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    with_overrides(common::SMALL_3D, &sets).unwrap()
}

fn dir(name: &str) -> PathBuf {
    common::temp_dir(&format!("ck-pieces-{name}"))
}

/// The file names in `dir/checkpoint-pieces`, sorted.
fn pieces(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = match std::fs::read_dir(dir.join(PIECES_DIR)) {
        Ok(e) => e
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect(),
        Err(_) => Vec::new(),
    };
    v.sort();
    v
}

/// A run of 3 ranks stopped at step 20, and its folder.
fn stopped_on_three(name: &str) -> PathBuf {
    let d = dir(name);
    for r in on_ranks(3, &d, || start(&scenario()), Some((1, 20))) {
        assert!(r.unwrap().interrupted);
    }
    d
}

#[test]
fn the_pieces_read_back_as_the_one_process_checkpoint() {
    let text = scenario();
    let one = dir("one");
    run(start(&text), &opts(&one, None)).unwrap();
    let d = dir("three");
    for r in on_ranks(3, &d, || start(&text), None) {
        r.unwrap();
    }
    // Only the last checkpoint's pieces are left: one per rank, named by phase, step, rank
    // and checksum.
    let names = pieces(&d);
    assert_eq!(names.len(), 3, "{names:?}");
    for (r, n) in names.iter().enumerate() {
        let prefix = format!("p1-s0000000040-r{r:05}-of-00003-c");
        assert!(n.starts_with(&prefix) && n.ends_with(".bin"), "{n}");
    }
    assert_eq!(
        pieces(&one),
        Vec::<String>::new(),
        "one process writes no pieces"
    );
    let whole = Checkpoint::read(&one.join("checkpoint.bin")).unwrap();
    let joined = Checkpoint::read(&d.join("checkpoint.bin")).unwrap();
    assert_eq!(joined.state, whole.state, "the pieces joined, bit for bit");
    assert_eq!(joined.phase, whole.phase);
    assert_eq!(joined.snapshots, whole.snapshots);
    // The manifest holds no particles: each piece holds its rank's, and none holds them all.
    let manifest = std::fs::metadata(d.join("checkpoint.bin")).unwrap().len();
    let single = std::fs::metadata(one.join("checkpoint.bin")).unwrap().len();
    assert!(
        manifest < single / 4,
        "manifest {manifest} bytes, one file {single}"
    );
    let sizes: Vec<u64> = names
        .iter()
        .map(|n| std::fs::metadata(d.join(PIECES_DIR).join(n)).unwrap().len())
        .collect();
    assert!(
        sizes.iter().all(|&s| s < single),
        "{sizes:?} against {single}"
    );
    // The manifest is not a whole checkpoint on its own.
    let bytes = std::fs::read(d.join("checkpoint.bin")).unwrap();
    let e = Checkpoint::decode(&bytes, &d.join("checkpoint.bin")).unwrap_err();
    assert!(e.to_string().contains("manifest of 3 pieces"), "{e}");
}

#[test]
fn a_resume_in_one_process_replaces_the_pieces_by_one_file() {
    let d = stopped_on_three("to-one");
    assert_eq!(pieces(&d).len(), 3);
    let r = run(Start::Resume(d.join("checkpoint.bin")), &opts(&d, None)).unwrap();
    assert_eq!(r.steps, 40);
    assert!(!d.join(PIECES_DIR).exists(), "stale pieces removed");
    let ck = Checkpoint::read(&d.join("checkpoint.bin")).unwrap();
    assert_eq!(ck.state.steps, 40);
}

fn read_err(d: &Path) -> CheckpointError {
    match Checkpoint::read(&d.join("checkpoint.bin")) {
        Err(e) => e,
        Ok(_) => panic!("the damaged checkpoint was read"),
    }
}

#[test]
fn a_missing_corrupted_or_foreign_piece_is_an_error_naming_it() {
    let d = stopped_on_three("damaged");
    let names = pieces(&d);
    let piece = |k: usize| d.join(PIECES_DIR).join(&names[k]);
    let good = std::fs::read(piece(1)).unwrap();

    // Corrupted: one byte flipped inside the payload.
    let mut bad = good.clone();
    let at = bad.len() / 2;
    bad[at] ^= 0x40;
    std::fs::write(piece(1), &bad).unwrap();
    match read_err(&d) {
        CheckpointError::Corrupted { path, .. } => assert_eq!(path, piece(1)),
        e => panic!("expected a checksum error, got {e}"),
    }

    // Missing.
    std::fs::remove_file(piece(1)).unwrap();
    match read_err(&d) {
        CheckpointError::Io { path, .. } => assert_eq!(path, piece(1)),
        e => panic!("expected a missing file, got {e}"),
    }

    // Foreign: rank 2's piece in rank 1's place (whole and valid, but not the listed one).
    std::fs::write(piece(1), std::fs::read(piece(2)).unwrap()).unwrap();
    let e = read_err(&d);
    assert!(
        matches!(&e, CheckpointError::Malformed { path, .. } if *path == piece(1))
            && e.to_string().contains("belongs to another checkpoint"),
        "{e}"
    );

    // Cut short (the listed length is checked before the piece is read).
    std::fs::write(piece(1), &good[..good.len() - 10]).unwrap();
    let e = read_err(&d);
    assert!(e.to_string().contains("or was cut short"), "{e}");

    // Restored, it reads again.
    std::fs::write(piece(1), &good).unwrap();
    Checkpoint::read(&d.join("checkpoint.bin")).unwrap();
}

#[test]
fn a_piece_of_other_content_at_the_same_step_takes_another_name() {
    // A resumed run's first checkpoint can fall on the step of the one it resumed from,
    // with other cuts: its pieces must not replace the listed ones.
    let d = stopped_on_three("same-step");
    let before = Checkpoint::read(&d.join("checkpoint.bin")).unwrap();
    let mut other = before.clone();
    other.state.vel.iter_mut().for_each(|v| v.y += 1.0);
    let a = checkpoint::write_piece(&d, &before, (0, 3)).unwrap();
    let b = checkpoint::write_piece(&d, &other, (0, 3)).unwrap();
    assert_ne!(a.file, b.file);
    assert_eq!(
        a,
        checkpoint::write_piece(&d, &before, (0, 3)).unwrap(),
        "same bytes, same name"
    );
    assert_eq!(Checkpoint::read(&d.join("checkpoint.bin")).unwrap(), before);
}

#[test]
fn the_driver_reports_a_damaged_piece_before_running() {
    let d = stopped_on_three("driver");
    let names = pieces(&d);
    std::fs::remove_file(d.join(PIECES_DIR).join(&names[0])).unwrap();
    let ck = d.join("checkpoint.bin");
    for r in on_ranks(2, &d, || Start::Resume(ck.clone()), None) {
        match r {
            Err(HostError::Checkpoint(CheckpointError::Io { path, .. })) => {
                assert_eq!(path, d.join(PIECES_DIR).join(&names[0]))
            }
            other => panic!("expected the missing piece, got {other:?}"),
        }
    }
}

#[test]
fn new_pieces_without_their_manifest_leave_the_previous_checkpoint_whole() {
    let d = stopped_on_three("crash");
    let before = Checkpoint::read(&d.join("checkpoint.bin")).unwrap();
    // A later checkpoint whose pieces were written but whose manifest never was (the job
    // died in between): its pieces have names of their own.
    let mut later = before.clone();
    later.state.steps += 10;
    later.state.pos.iter_mut().for_each(|p| p.x += 0.5);
    for r in 0..3 {
        checkpoint::write_piece(&d, &later, (r, 3)).unwrap();
    }
    assert_eq!(pieces(&d).len(), 6);
    let again = Checkpoint::read(&d.join("checkpoint.bin")).unwrap();
    assert_eq!(again, before, "the manifest still reads its own pieces");
    // The resumed run ends where an uninterrupted one does, and clears the strays.
    let one = dir("crash-ref");
    run(start(&scenario()), &opts(&one, None)).unwrap();
    let ck = d.join("checkpoint.bin");
    for r in on_ranks(2, &d, || Start::Resume(ck.clone()), None) {
        r.unwrap();
    }
    let a = Checkpoint::read(&one.join("checkpoint.bin")).unwrap();
    let b = Checkpoint::read(&d.join("checkpoint.bin")).unwrap();
    assert_eq!(a.state, b.state);
    assert_eq!(pieces(&d).len(), 2, "{:?}", pieces(&d));
}

#[test]
fn a_manifest_naming_a_file_outside_its_pieces_folder_is_refused() {
    let d = stopped_on_three("outside");
    let mut ck = Checkpoint::read(&d.join("checkpoint.bin")).unwrap();
    let mut piece = checkpoint::write_piece(&d, &ck, (0, 1)).unwrap();
    piece.file = format!("{PIECES_DIR}/../../elsewhere.bin");
    ck.state.pos.clear();
    ck.state.vel.clear();
    ck.state.kind.clear();
    ck.state.id.clear();
    ck.state.acc = ck.state.acc.map(|_| Vec::new());
    let path = d.join("checkpoint.bin");
    ck.write_manifest(&path, &[piece]).unwrap();
    let e = read_err(&d);
    assert!(e.to_string().contains("outside checkpoint-pieces/"), "{e}");
}
