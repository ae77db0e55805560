//! Measured fractures from files: the committed example maps (an ESRI ASCII aperture field
//! and a CSV surface pair) become fractures that `meniscus fracture` writes out and an
//! invasion scenario runs; bad maps and mismatched footprints are named.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples/fractures")
        .join(name)
}

fn meniscus(args: &[&str]) -> (bool, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_meniscus"))
        .args(args)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o.status.success(), text)
}

#[test]
fn both_formats_become_fractures() {
    let dir = common::temp_dir("import-cli");
    let asc = example("aperture.asc");
    let out = dir.join("asc");
    let (ok, text) = meniscus(&[
        "fracture",
        "--from",
        asc.to_str().unwrap(),
        "--unit",
        "0.1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{text}");
    for f in ["aperture.png", "aperture.csv", "lower.vtu", "upper.vtu"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // 40 x 6 cells of 0.05 with unit 0.1, mirrored across the width: 20 x 6.
    assert!(text.contains("20 x 6"), "{text}");
    let (lo, up) = (example("lower.csv"), example("upper.csv"));
    let out = dir.join("pair");
    let (ok, text) = meniscus(&[
        "fracture",
        "--lower",
        lo.to_str().unwrap(),
        "--upper",
        up.to_str().unwrap(),
        "--spacing",
        "0.05",
        "--unit",
        "0.1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{text}");
    // The pair's apertures are the ESRI field's (the same function), within the 4-digit
    // rounding of the files.
    let aperture = |f: &str| -> f64 {
        f.lines()
            .find(|l| l.starts_with("aperture max"))
            .and_then(|l| l.split_whitespace().last())
            .and_then(|v| v.parse().ok())
            .unwrap()
    };
    let (_, asc_text) = meniscus(&[
        "fracture",
        "--from",
        asc.to_str().unwrap(),
        "--unit",
        "0.1",
        "--out",
        dir.join("asc2").to_str().unwrap(),
    ]);
    assert!(
        (aperture(&text) - aperture(&asc_text)).abs() < 0.01,
        "{text}\n{asc_text}"
    );
    // A CSV grid needs its spacing; a gap in a map is named by row and column.
    let (ok, text) = meniscus(&["fracture", "--from", lo.to_str().unwrap()]);
    assert!(!ok && text.contains("spacing"), "{text}");
    let bad = dir.join("gap.csv");
    std::fs::write(&bad, "1,2,3\n4,nan,6\n").unwrap();
    let (ok, text) = meniscus(&[
        "fracture",
        "--from",
        bad.to_str().unwrap(),
        "--spacing",
        "1",
    ]);
    assert!(!ok && text.contains("row 1, column 1"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_invasion_runs_through_a_measured_aperture_field() {
    let file = example("measured-invasion.toml");
    let file = file.to_str().unwrap();
    let (ok, text) = meniscus(&["check", file]);
    assert!(ok, "{text}");
    // The footprint must be the map's, and the message says which.
    let (ok, text) = meniscus(&["check", file, "--set", "invasion.fracture.ly=3"]);
    assert!(
        !ok && text.contains("`invasion.fracture.ly`") && text.contains("6"),
        "{text}"
    );
    let dir = common::temp_dir("import-run");
    let (ok, text) = meniscus(&[
        "run",
        file,
        "--set",
        "invasion.relax_steps=10",
        "--set",
        "invasion.steps=60",
        "--set",
        "invasion.picture_steps=[]",
        "--threads",
        "2",
        "--out",
        dir.join("run").to_str().unwrap(),
    ]);
    assert!(ok, "{text}");
    let csv = std::fs::read_to_string(dir.join("run/invasion.csv")).unwrap();
    let last: Vec<&str> = csv.lines().last().unwrap().split(',').collect();
    let inflow: i64 = last[9].parse().unwrap();
    assert!(inflow > 0, "{csv}");
    let _ = std::fs::remove_dir_all(&dir);
}
