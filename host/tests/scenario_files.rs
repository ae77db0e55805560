//! Scenario files: the four classes of rejection (unknown key, missing key, wrong type,
//! out-of-range value) each name the key, the value and what is allowed; the built-ins are
//! valid and equal the files shipped in `examples/scenarios/`, the invasions among them.

mod common;

use meniscus::scenario::builtin;
use meniscus::scenario::ScenarioFile;
use meniscus::Scenario;
use meniscus::ScenarioError;
use std::path::Path;

/// The small 2D particle scenario (the old quickstart; the quickstart is now an invasion).
fn drop_2d() -> String {
    builtin::text("drop-2d").unwrap().to_string()
}

fn reject(text: &str) -> String {
    match Scenario::from_toml(text).and_then(|s| s.validate().map(|_| ())) {
        Ok(()) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn unknown_key_is_named_with_the_allowed_keys() {
    let text = drop_2d().replace("viscosity = 1.0", "viscosity = 1.0\nviscosty = 2.0");
    let msg = reject(&text);
    assert!(msg.contains("`kinds[0].viscosty`"), "the dotted key: {msg}");
    assert!(msg.contains("unknown field"), "{msg}");
    assert!(msg.contains("`mobile`"), "lists what is allowed: {msg}");
}

#[test]
fn missing_key_is_named() {
    let text = drop_2d().replace("covolume = 0.017\n", "");
    let msg = reject(&text);
    assert!(
        msg.contains("missing field `covolume`") && msg.contains("`eos`"),
        "{msg}"
    );
    // A key needed by a combination of settings.
    let text = drop_2d().replace("spacing = 0.15\n", "");
    match Scenario::from_toml(&text).unwrap().validate() {
        Err(ScenarioError::Missing { key, needed }) => {
            assert_eq!(key, "particles[0].spacing");
            assert!(needed.contains("lattice"), "{needed}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn wrong_type_is_named_with_the_expected_type() {
    let text = drop_2d().replace("kt = 0.08", "kt = \"warm\"");
    let msg = reject(&text);
    assert!(msg.contains("`eos.kt`"), "the dotted key: {msg}");
    assert!(msg.contains("\"warm\"") || msg.contains("warm"), "{msg}");
    assert!(msg.contains("expected"), "{msg}");
}

#[test]
fn out_of_range_values_name_key_value_and_range() {
    let cases = [
        ("dt = 0.02", "dt = -0.5", "time.dt", "-0.5", "> 0"),
        ("kt = 0.08", "kt = 0.0", "eos.kt", "0", "> 0"),
        (
            "spacing = 0.15",
            "spacing = 0.0",
            "particles[0].spacing",
            "0",
            "> 0",
        ),
        ("dim = 2", "dim = 4", "dim", "4", "2 or 3"),
        (
            "snapshot_every = 250",
            "snapshot_every = 0",
            "output.snapshot_every",
            "0",
            "at least 1",
        ),
        (
            "hi = [12.0, 12.0]",
            "hi = [12.0, 1.5]",
            "domain",
            "1.5",
            "three kernel ranges",
        ),
        (
            "lo = [3.5, 3.5], hi = [8.5, 8.5]",
            "lo = [3.5, 3.5, 0.0], hi = [8.5, 8.5]",
            "particles[0].shape.lo",
            "[3.5, 3.5, 0]",
            "exactly 2 numbers",
        ),
    ];
    for (from, to, key, value, allowed) in cases {
        let text = drop_2d().replace(from, to);
        assert_ne!(text, drop_2d(), "{from}");
        let msg = reject(&text);
        assert!(msg.contains(key), "key {key}: {msg}");
        assert!(msg.contains(value), "value {value}: {msg}");
        assert!(msg.contains(allowed), "allowed {allowed}: {msg}");
    }
    // Unknown kind names list the kinds.
    let text = drop_2d().replace("kind = \"liquid\"", "kind = \"water\"");
    let msg = reject(&text);
    assert!(
        msg.contains("particles[0].kind") && msg.contains("\"water\"") && msg.contains("liquid"),
        "{msg}"
    );
}

#[test]
fn builtins_are_valid_and_equal_the_shipped_files() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/scenarios");
    let (mut shipped, mut invasions) = (0, 0);
    for (name, _, text) in builtin::BUILTINS {
        let s = ScenarioFile::from_toml(text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(s.name(), *name);
        match &s {
            ScenarioFile::Particles(p) => {
                let exp = p.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
                assert!(exp.initial_state().unwrap().len() > 100, "{name}");
            }
            ScenarioFile::Invasion(i) => {
                i.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
                // Run settings are not part of the schema: a file naming them is refused.
                let with_threads = i
                    .to_toml()
                    .replace("[invasion]\n", "[invasion]\nthreads = 2\n");
                let e = meniscus::scenario::ScenarioFile::from_toml(&with_threads).unwrap_err();
                assert!(e.to_string().contains("threads"), "{name}: {e}");
                invasions += 1;
            }
        }
        let file = std::fs::read_to_string(dir.join(format!("{name}.toml")))
            .unwrap_or_else(|e| panic!("examples/scenarios/{name}.toml: {e}"));
        assert_eq!(
            &file, text,
            "examples/scenarios/{name}.toml differs from the built-in"
        );
        // A scenario survives serialisation.
        assert_eq!(ScenarioFile::from_toml(&s.to_toml()).unwrap(), s, "{name}");
        shipped += 1;
    }
    assert_eq!(
        shipped,
        std::fs::read_dir(&dir).unwrap().count(),
        "a file without a built-in"
    );
    for needed in [
        "quickstart",
        "drop-2d",
        "poiseuille",
        "poiseuille-bounce-back",
        "drop",
        "fracture-nonwetting",
        "fracture-wetting",
        "fracture-displacement",
        "fracture-nonwetting-small",
        "fracture-wetting-small",
        "fracture-displacement-small",
        "fracture-nonwetting-reduced",
        "fracture-wetting-reduced",
        "fracture-displacement-reduced",
        "imbibition-slit",
        "permeability-slit",
        "relperm-slit",
        "pc-slit",
        "pc-rough",
    ] {
        assert!(builtin::text(needed).is_some(), "{needed}");
    }
    assert_eq!(
        invasions, 15,
        "quickstart, nine fracture-*, imbibition-slit, permeability-slit, relperm-slit, \
         pc-slit and pc-rough"
    );
    // The paper's strengths.
    let inv = |n: &str| match ScenarioFile::from_toml(builtin::text(n).unwrap()).unwrap() {
        ScenarioFile::Invasion(i) => i.invasion,
        _ => panic!("{n} is not an invasion"),
    };
    use meniscus::fracture::invasion::Wettability;
    for scale in ["", "-small", "-reduced"] {
        assert_eq!(
            inv(&format!("fracture-nonwetting{scale}")).fluid,
            Wettability::NON_WETTING
        );
        assert_eq!(
            inv(&format!("fracture-wetting{scale}")).fluid,
            Wettability::WETTING
        );
        let d = inv(&format!("fracture-displacement{scale}"));
        assert_eq!(d.fluid, Wettability::WETTING);
        assert_eq!(d.resident.unwrap().wettability, Wettability::NON_WETTING);
    }
    assert_eq!(inv("fracture-wetting").fracture.aperture, (0.5, 9.0));
    // The library's presets are the built-ins (the reduced ones with the skin their periodic
    // y of 3 takes).
    use meniscus::fracture::invasion::InvasionConfig;
    for (fluid, name) in [
        (Wettability::NON_WETTING, "nonwetting"),
        (Wettability::WETTING, "wetting"),
    ] {
        assert_eq!(
            InvasionConfig::paper(fluid, 0.01),
            inv(&format!("fracture-{name}"))
        );
        assert_eq!(
            InvasionConfig::small(fluid, 0.01),
            inv(&format!("fracture-{name}-small"))
        );
        let reduced = InvasionConfig {
            skin: 0.19,
            ..InvasionConfig::reduced(fluid, 0.01)
        };
        assert_eq!(reduced, inv(&format!("fracture-{name}-reduced")));
    }
    assert_eq!(
        inv("fracture-wetting-reduced").fracture.aperture,
        (3.0, 3.0)
    );
}

#[test]
fn the_command_checks_lists_and_prints() {
    let exe = env!("CARGO_BIN_EXE_meniscus");
    let out = std::process::Command::new(exe)
        .arg("scenarios")
        .output()
        .unwrap();
    let list = String::from_utf8(out.stdout).unwrap();
    assert!(out.status.success());
    for (name, _, _) in builtin::BUILTINS {
        assert!(list.contains(name), "{list}");
    }
    let out = std::process::Command::new(exe)
        .args(["scenario", "poiseuille"])
        .output()
        .unwrap();
    assert_eq!(
        String::from_utf8(out.stdout).unwrap(),
        builtin::text("poiseuille").unwrap()
    );

    let dir = common::temp_dir("check");
    let good = dir.join("good.toml");
    std::fs::write(&good, drop_2d()).unwrap();
    let out = std::process::Command::new(exe)
        .arg("check")
        .arg(&good)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("ok"));
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, drop_2d().replace("dt = 0.02", "dt = 0.0")).unwrap();
    let out = std::process::Command::new(exe)
        .arg("check")
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("time.dt") && err.contains("> 0"), "{err}");
    assert!(!dir.join("out").exists(), "check runs nothing");
}
