//! The aperture between a self-affine surface and its shifted replica: the requested range,
//! the replica relation, contact spots, flat plates, and the files `meniscus fracture` writes.

use meniscus::fracture::aperture::{ApertureSpec, Contact, Fracture};

#[test]
fn paper_fracture_spans_the_requested_range_and_upper_is_a_translated_replica() {
    let spec = ApertureSpec::paper();
    let f = Fracture::new(&spec).unwrap();
    let st = f.stats();
    assert!(
        (st.min - 0.5).abs() < 1e-9 && (st.max - 9.0).abs() < 1e-9,
        "{st}"
    );
    assert_eq!(st.closed_fraction, 0.0);
    // Walls and their one-unit boundary layers fit in the box of thickness 16.
    assert!(st.lower_min > 1.0 && st.upper_max < 15.0, "{st}");
    // upper(i, j) = lower(i + sx, j + sy) + dz: the difference is one constant.
    let (sx, sy) = f.shift_steps;
    let dz0 = f.upper.at(0, 0) - f.lower.at(sx as i64, sy as i64);
    for j in 0..f.lower.ny as i64 {
        for i in 0..f.lower.nx as i64 {
            let dz = f.upper.at(i, j) - f.lower.at(i + sx as i64, j + sy as i64);
            assert!((dz - dz0).abs() < 1e-9);
        }
    }
    // Periodic: the bilinear walls agree one period apart.
    assert!((f.bottom(0.3, 1.7) - f.bottom(32.3, -30.3)).abs() < 1e-9);
    // Centred in the box.
    let mid = (0..f.lower.heights.len())
        .map(|k| f.lower.heights[k] + f.upper.heights[k])
        .sum::<f64>()
        / (2 * f.lower.heights.len()) as f64;
    assert!((mid - 8.0).abs() < 1e-9);
}

#[test]
fn contact_spots_are_closed_or_clamped() {
    let spec = ApertureSpec {
        aperture: (-1.0, 4.0),
        ..ApertureSpec::paper()
    };
    let closed = Fracture::new(&spec).unwrap();
    let st = closed.stats();
    assert_eq!(st.min, 0.0);
    assert!(st.closed_fraction > 0.0 && st.closed_fraction < 0.5, "{st}");
    // A closed spot is solid through: no open point above it.
    let (dx, dy) = closed.spacing();
    let k = (0..closed.lower.heights.len())
        .find(|&k| closed.upper.heights[k] <= closed.lower.heights[k])
        .unwrap();
    let (x, y) = (
        (k % closed.lower.nx) as f64 * dx,
        (k / closed.lower.nx) as f64 * dy,
    );
    assert!((0..160).all(|m| !closed.is_open(x, y, m as f64 * 0.1)));
    let clamped = Fracture::new(&ApertureSpec {
        contact: Contact::Clamp(0.25),
        ..spec
    })
    .unwrap();
    let st = clamped.stats();
    assert!(
        (st.min - 0.25).abs() < 1e-12 && st.closed_fraction == 0.0,
        "{st}"
    );
}

#[test]
fn equal_bounds_give_parallel_plates_and_bad_input_is_an_error() {
    let f = Fracture::new(&ApertureSpec {
        aperture: (3.0, 3.0),
        thickness: 6.0,
        ..ApertureSpec::paper()
    })
    .unwrap();
    let st = f.stats();
    assert!((st.min - 3.0).abs() < 1e-12 && (st.max - 3.0).abs() < 1e-12);
    assert!((f.bottom(5.0, 5.0) - 1.5).abs() < 1e-12);
    assert!((f.solid_distance(5.0, 5.0, 1.0, 1.0, 0.25) - 0.5).abs() < 1e-12);
    assert_eq!(f.solid_distance(5.0, 5.0, 3.0, 1.0, 0.25), 0.0);
    assert!(f.solid_distance(5.0, 5.0, 0.2, 1.0, 0.25).is_infinite());
    for bad in [
        ApertureSpec {
            aperture: (2.0, 1.0),
            ..ApertureSpec::paper()
        },
        ApertureSpec {
            hurst: 1.5,
            ..ApertureSpec::paper()
        },
        ApertureSpec {
            lx: 0.0,
            ..ApertureSpec::paper()
        },
        ApertureSpec {
            resolution: 0,
            ..ApertureSpec::paper()
        },
    ] {
        assert!(Fracture::new(&bad).is_err());
    }
}

#[test]
fn fracture_command_writes_png_csv_and_vtu() {
    let dir = std::env::temp_dir().join(format!("meniscus-fracture-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_meniscus"))
        .args([
            "fracture",
            "--hurst",
            "0.8",
            "--size",
            "16",
            "8",
            "--aperture",
            "1",
            "5",
        ])
        .args(["--seed", "3", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let stdout = String::from_utf8_lossy(&status.stdout);
    assert!(stdout.contains("aperture min      1.0000"), "{stdout}");
    let csv = std::fs::read_to_string(dir.join("aperture.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 64 * 32);
    let png = std::fs::read(dir.join("aperture.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    for name in ["lower.vtu", "upper.vtu"] {
        let vtu = std::fs::read_to_string(dir.join(name)).unwrap();
        assert!(vtu.contains("NumberOfPoints=\"2145\" NumberOfCells=\"2048\""));
        assert!(vtu.trim_end().ends_with("</VTKFile>"));
    }
    let _ = std::fs::remove_dir_all(&dir);
}
