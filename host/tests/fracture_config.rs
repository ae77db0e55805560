//! An invasion experiment reads from and writes to TOML, so scenario files can hold one.

use meniscus::fracture::aperture::Contact;
use meniscus::fracture::invasion::{InvasionConfig, Resident, Wettability};
use meniscus::scenario::InvasionScenario;

#[test]
fn invasion_config_round_trips_through_toml() {
    let mut c = InvasionConfig::paper(Wettability::WETTING, 0.001);
    c.resident = Some(Resident {
        wettability: Wettability::NON_WETTING,
        cross: 0.005,
        viscosity: None,
        below: None,
    });
    c.fracture.contact = Contact::Clamp(0.25);
    let text = toml::to_string(&c).unwrap();
    let back: InvasionConfig = toml::from_str(&text).unwrap();
    assert_eq!(back, c);
    // Unknown fields are errors, not silently ignored.
    assert!(toml::from_str::<InvasionConfig>(&format!("{text}\nbogus = 1\n")).is_err());
}

#[test]
fn invade_command_prints_and_reads_its_config() {
    let bin = env!("CARGO_BIN_EXE_meniscus");
    let out = std::process::Command::new(bin)
        .args([
            "invade",
            "--fluid",
            "nonwetting",
            "--g",
            "0.0001",
            "--scale",
            "paper",
        ])
        .arg("--print-config")
        .output()
        .unwrap();
    assert!(out.status.success());
    // It prints the scenario it would run (the built-in of the fluid and scale).
    let s: InvasionScenario = toml::from_str(&String::from_utf8_lossy(&out.stdout)).unwrap();
    assert_eq!(s.name, "fracture-nonwetting");
    let c = s.invasion;
    assert_eq!(c.g, 0.0001);
    assert_eq!(c.fluid, Wettability::NON_WETTING);
    assert_eq!(c.fracture.aperture, (0.5, 9.0));
    // A bad experiment is refused before anything runs.
    let dir = std::env::temp_dir().join(format!("meniscus-invade-cfg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    let mut c = c;
    c.pool_length = 40.0;
    let s = InvasionScenario {
        name: "bad".into(),
        description: String::new(),
        invasion: c,
        phases: None,
    };
    std::fs::write(&bad, s.to_toml()).unwrap();
    let out = std::process::Command::new(bin)
        .args(["invade", "--config"])
        .arg(&bad)
        .arg("--out")
        .arg(dir.join("run"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("invasion.pool_length"));
    // `--set` overrides the preset, checked like a file.
    let out = std::process::Command::new(bin)
        .args(["invade", "--set", "invasion.bin=1e300", "--out"])
        .arg(dir.join("run2"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("`invasion.bin`"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `meniscus invade ARGS --print-config`.
fn invade_config(args: &[&str]) -> String {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_meniscus"))
        .arg("invade")
        .args(args)
        .arg("--print-config")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// `meniscus run NAME --set ...`'s scenario, resolved as `meniscus run` resolves it.
fn run_config(name: &str, sets: &[&str]) -> String {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    meniscus::load_scenario_with(name, &sets).unwrap().to_toml()
}

/// `meniscus invade` is an alias: its options name a built-in and `--set` overrides, and the
/// configuration it resolves is exactly that of `meniscus run NAME --set ...`.
#[test]
fn invade_resolves_the_configuration_of_run_with_sets() {
    let cases: &[(&[&str], &str, &[&str])] = &[
        (&[], "fracture-nonwetting-reduced", &[]),
        (
            &["--fluid", "wetting", "--scale", "small", "--g", "0.001"],
            "fracture-wetting-small",
            &["invasion.g=0.001"],
        ),
        (
            &[
                "--fluid",
                "wetting-displacing-nonwetting",
                "--scale",
                "paper",
                "--g",
                "1e-4",
                "--steps",
                "900",
                "--relax-steps",
                "50",
                "--bounce",
                "no-slip",
                "--s-wn",
                "0.004",
                "--seed",
                "7",
                "--set",
                "invasion.bin=1.0",
            ],
            "fracture-displacement",
            &[
                "invasion.g=0.0001",
                "phases.invade.steps=900",
                "phases.invade.observers.pictures.steps=[300, 600, 900]",
                "phases.invade.observers.snapshots.steps=[300, 600, 900]",
                "phases.relax.steps=50",
                "invasion.bounce=no-slip",
                "invasion.resident.cross=0.004",
                "invasion.seed=7",
                "invasion.bin=1.0",
            ],
        ),
        (
            &["--scale", "small", "--bounce", "none", "--steps", "10"],
            "fracture-nonwetting-small",
            &[
                "invasion.bounce=none",
                "phases.invade.steps=10",
                "phases.invade.observers.pictures.steps=[3, 6, 10]",
                "phases.invade.observers.snapshots.steps=[3, 6, 10]",
            ],
        ),
    ];
    for (args, name, sets) in cases {
        let invade = invade_config(args);
        assert_eq!(invade, run_config(name, sets), "invade {args:?}");
        // The options took effect (not the built-in unchanged).
        if !sets.is_empty() {
            assert_ne!(invade, run_config(name, &[]), "invade {args:?}");
        }
    }
    // --s-wn belongs to the two-fluid case.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_meniscus"))
        .args(["invade", "--s-wn", "0.004", "--print-config"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--s-wn"));
}
