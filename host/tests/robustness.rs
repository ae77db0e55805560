//! No panics on bad input: mutated scenario files and mutated
//! checkpoints (with the checksum recomputed, so the decoder itself is exercised) give errors,
//! never panics, and a decoded garbage state is refused by the setup rather than crashing it.

mod common;

use meniscus::rng::SplitMix64;
use meniscus::run::checkpoint::Checkpoint;
use meniscus::scenario::builtin;
use meniscus::scenario::ScenarioFile;
use meniscus::Scenario;
use rand_core::RngCore;
use std::path::Path;

fn small_checkpoint() -> Vec<u8> {
    let exp = Scenario::from_toml(common::SMALL_3D)
        .unwrap()
        .validate()
        .unwrap();
    let state = exp.initial_state().unwrap();
    Checkpoint {
        scenario: common::SMALL_3D.to_string(),
        run_id: "test".into(),
        phase: 1,
        protocol: meniscus::run::particles::protocol_state(&[false, false]),
        snapshots: vec![(0.0, 0)],
        state,
        version: meniscus::run::checkpoint::FORMAT_VERSION,
    }
    .encode()
}

#[test]
fn mutated_checkpoints_never_panic() {
    let good = small_checkpoint();
    let payload = 20..good.len() - 4;
    let mut rng = SplitMix64::new(7);
    let mut decoded = 0;
    for _ in 0..3000 {
        let mut b = good.clone();
        for _ in 0..1 + rng.next_u32() % 4 {
            let at = payload.start + (rng.next_u64() as usize) % payload.len();
            b[at] = rng.next_u32() as u8;
        }
        let n = b.len();
        let crc = crc32fast::hash(&b[20..n - 4]);
        b[n - 4..].copy_from_slice(&crc.to_le_bytes());
        if let Ok(ck) = Checkpoint::decode(&b, Path::new("fuzz")) {
            decoded += 1;
            // A decodable but nonsensical state must be refused or run, never crash.
            if ck.state.len() < 10_000 {
                if let Ok(mut store) = ck.state.storage(0) {
                    let _ = ck.state.instantiate(&mut store);
                }
            }
        }
    }
    assert!(decoded > 0, "some mutations only change values");
}

#[test]
fn mutated_scenarios_never_panic() {
    let mut rng = SplitMix64::new(11);
    let pieces = [
        "-1", "0", "1e308", "nan", "\"x\"", "[]", "[1.0]", "true", "{}", "", "=", "[[", "\n",
    ];
    for (_, _, text) in builtin::BUILTINS {
        let lines: Vec<&str> = text.lines().collect();
        for _ in 0..300 {
            let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            let at = rng.next_u64() as usize % l.len();
            let piece = pieces[rng.next_u64() as usize % pieces.len()];
            match rng.next_u32() % 3 {
                0 => {
                    if let Some(eq) = l[at].find('=') {
                        l[at] = format!("{} {piece}", &l[at][..=eq]);
                    }
                }
                1 => {
                    l.remove(at);
                }
                _ => l.insert(at, piece.to_string()),
            }
            let mutated = l.join("\n");
            match ScenarioFile::from_toml(&mutated) {
                Ok(ScenarioFile::Particles(s)) => {
                    if let Ok(exp) = s.validate() {
                        if let Ok(st) = exp.initial_state() {
                            assert!(!st.is_empty());
                        }
                    }
                }
                // An invasion is checked (its fracture built), not run.
                Ok(ScenarioFile::Invasion(s)) => {
                    let _ = s.validate();
                }
                Err(_) => {}
            }
        }
    }
}
