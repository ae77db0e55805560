//! The `--quick` variants of `meniscus validate` that hold their tolerances, run
//! through the same code as the command. Each prints the verdict it measured.

use meniscus::studies::suite;
use std::path::PathBuf;

fn out(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("meniscus-validate-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
#[ignore = "long: `cargo test --workspace -- --ignored`, which .ci/run runs"]
fn contact_angle_falls_with_wetting_strength() {
    let ex = meniscus::Rayon::new(2).unwrap();
    let dir = out("contact");
    let v = suite::run("contact-angle", true, &dir, &ex).unwrap();
    println!("{v}");
    assert!(v.passed, "{v}");
    for f in &v.files {
        assert!(
            f.exists() && std::fs::metadata(f).unwrap().len() > 0,
            "{}",
            f.display()
        );
    }
    let json: serde_json::Value = serde_json::from_str(&v.to_json()).unwrap();
    assert_eq!(json["verdict"], "pass");
}

#[test]
#[ignore = "long: `cargo test --workspace -- --ignored`, which .ci/run runs"]
fn laplace_law_holds_for_2d_drops() {
    let ex = meniscus::Rayon::new(2).unwrap();
    let dir = out("laplace");
    let v = suite::run("laplace", true, &dir, &ex).unwrap();
    println!("{v}");
    assert!(v.passed, "{v}");
}

#[test]
fn unknown_study_is_an_error_naming_the_choices() {
    let ex = meniscus::Rayon::new(1).unwrap();
    let err = suite::run("bogus", true, &out("bogus"), &ex).unwrap_err();
    assert!(err.to_string().contains("contact-angle"), "{err}");
}

// The longer quick studies (`oscillation`, `contact-angle-fracture`, `slit-dynamic-angle`,
// `slit-entry`: half a minute to two minutes each) keep the test suite within its 10 minutes:
// `.ci/run` runs them as `meniscus validate NAME --quick`, which fails on a missed tolerance.
