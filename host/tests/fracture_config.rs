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
    // It prints the scenario it would run (a front of `meniscus run`).
    let s: InvasionScenario = toml::from_str(&String::from_utf8_lossy(&out.stdout)).unwrap();
    assert_eq!(s.name, "invade-nonwetting-paper");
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
