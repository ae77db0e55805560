//! A checkpoint file, single or a manifest of pieces: decoded (an encoding that decodes must
//! re-encode to the same bytes), read from disk (a manifest's pieces beside it), and its
//! protocol state restored into the scenario it holds and checked against its state.
#![no_main]
use libfuzzer_sys::fuzz_target;
use meniscus::run::checkpoint::Checkpoint;
use meniscus::run::Protocol;
use meniscus::scenario::ScenarioFile;
use std::path::{Path, PathBuf};

fn dir() -> &'static Path {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("meniscus-fuzz-ck-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("a temporary folder");
        d
    })
}

/// `data` with its frame made consistent (the length field and the CRC-32 of the payload
/// rewritten), so that mutations reach the content past the checksum.
fn reframed(data: &[u8]) -> Option<Vec<u8>> {
    const HEADER: usize = 20;
    if data.len() < HEADER + 4 {
        return None;
    }
    let mut v = data.to_vec();
    let end = v.len() - 4;
    let len = (end - HEADER) as u64;
    v[12..20].copy_from_slice(&len.to_le_bytes());
    let crc = crc32fast::hash(&v[HEADER..end]);
    v[end..].copy_from_slice(&crc.to_le_bytes());
    Some(v)
}

fn decoded(data: &[u8], path: &Path) {
    if let Ok(ck) = Checkpoint::decode(data, path) {
        let bytes = ck.encode();
        let again = Checkpoint::decode(&bytes, path).expect("a checkpoint's own encoding decodes");
        assert_eq!(again.encode(), bytes, "decode and encode disagree");
        restore(&ck, path);
    }
}

fuzz_target!(|data: &[u8]| {
    meniscus_fuzz::bound_memory();
    let path = dir().join("checkpoint.bin");
    if let Some(fixed) = reframed(data) {
        decoded(&fixed, &path);
    }
    if let Ok(ck) = Checkpoint::decode(data, &path) {
        let bytes = ck.encode();
        let again = Checkpoint::decode(&bytes, &path).expect("a checkpoint's own encoding decodes");
        assert_eq!(again.encode(), bytes, "decode and encode disagree");
        restore(&ck, &path);
    }
    // The file reader: a manifest of pieces reads them from `checkpoint-pieces/` beside it.
    if std::fs::write(&path, data).is_ok() {
        if let Ok(ck) = Checkpoint::read(&path) {
            restore(&ck, &path);
        }
    }
});

fn restore(ck: &Checkpoint, path: &Path) {
    let Ok(s) = ScenarioFile::from_toml(&ck.scenario) else {
        return;
    };
    let phase = ck.phase as usize;
    match s {
        ScenarioFile::Particles(s) => {
            let Ok(exp) = s.validate() else { return };
            let mut p = meniscus::run::particles::Particles::new(exp);
            if p.restore(&ck.protocol, path).is_ok() && phase < p.phases().len() {
                let _ = p.check_restored(phase, &ck.state);
                let _ = p.spare(phase, &ck.state);
            }
        }
        ScenarioFile::Invasion(s) => {
            if s.validate().is_err() {
                return;
            }
            let Ok(mut p) = meniscus::fracture::invasion::Invasion::new(s) else {
                return;
            };
            if p.restore(&ck.protocol, path).is_ok()
                && phase < p.phases().len()
                && p.check_restored(phase, &ck.state).is_ok()
            {
                let _ = p.spare(phase, &ck.state);
            }
        }
    }
}
