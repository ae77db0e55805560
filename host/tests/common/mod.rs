//! Helpers shared by the host's integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// A fresh, empty folder for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("meniscus-host-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// FNV-1a over the bits of every coordinate.
pub fn fnv_bits(values: impl IntoIterator<Item = f64>) -> u64 {
    let bytes: Vec<u8> = values
        .into_iter()
        .flat_map(|v| v.to_bits().to_le_bytes())
        .collect();
    meniscus::run::manifest::fnv1a(&bytes)
}

/// A small 3D scenario: random fluid above a layer of boundary particles with a no-slip wall,
/// a reflecting lid, gravity, periodic in x and y. Exercises every pass of the core.
pub const SMALL_3D: &str = r#"
name = "small3d"
description = "determinism and resume tests"
dim = 3
gravity = [0.01, 0.0, -0.02]

[domain]
lo = [0.0, 0.0, -1.0]
hi = [3.0, 3.0, 3.0]
periodic = [true, true, false]

[eos]
kt = 0.067
attraction = 0.0052
covolume = 0.014

[time]
dt = 0.004
steps = 30

[output]
snapshot_every = 10
checkpoint_every = 10
png_width = 120

[[kinds]]
name = "liquid"
viscosity = 0.5
mobile = true

[[kinds]]
name = "wall"
viscosity = 0.5
mobile = false

[[interactions]]
between = ["liquid", "liquid"]
strength = 0.01

[[interactions]]
between = ["liquid", "wall"]
strength = 0.005

[[particles]]
kind = "liquid"
fill = "random"
count = 300
seed = 42
velocity = [0.05, -0.02, 0.0]
shape = { type = "box", lo = [0.0, 0.0, 0.2], hi = [3.0, 3.0, 2.8] }

[[walls]]
type = "layer"
kind = "wall"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
thickness = 1.0
spacing = 0.375

[[walls]]
type = "no-slip"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]

[[walls]]
type = "plane"
point = [0.0, 0.0, 3.0]
normal = [0.0, 0.0, -1.0]
"#;
pub mod ranks;

/// Runs invasion `s` on `threads` through the driver into a fresh folder named after
/// `folder` (removed afterwards), quietly and never stopped; returns its report.
pub fn run_invasion(
    s: meniscus::scenario::InvasionScenario,
    folder: &str,
    threads: usize,
) -> meniscus::fracture::invasion::InvasionReport {
    static NO_STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
    let dir = temp_dir(folder);
    let opts = meniscus::run::RunOptions {
        out_dir: dir.clone(),
        threads,
        progress: meniscus::run::progress::ProgressMode::Quiet,
        stop: &NO_STOP,
        stop_at: None,
        force: true,
    };
    let (_, rep) = meniscus::fracture::invasion::run(s, &opts).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    rep
}

/// The built-in invasion `name` in the compact form, as a user's own file without
/// `[[phases]]` writes it: its text cut before its first `[[phases]]` and the comments above
/// it. Its `[invasion]` keys then expand ([`meniscus::experiment::expand`]) to the phases the
/// built-in lists, so it runs the same bits.
pub fn compact(name: &str) -> String {
    let text = meniscus::scenario::builtin::text(name).unwrap();
    let at = text
        .find("\n[[phases]]")
        .unwrap_or_else(|| panic!("{name} lists no [[phases]]"));
    let mut lines: Vec<&str> = text[..at].lines().collect();
    while lines
        .last()
        .is_some_and(|l| l.starts_with('#') || l.trim().is_empty())
    {
        lines.pop();
    }
    lines.join("\n") + "\n"
}
