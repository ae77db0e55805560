//! Bad input refused up front with a message naming the key or option, the value and what is
//! allowed: fills outside the domain, time steps that do not divide the run, scenarios too
//! big for memory, absurd `meniscus fracture` options, unknown study names, too many cells
//! and out-of-range invasion settings.

use meniscus::builtin;
use std::process::Command;

mod common;

fn exe() -> Command {
    Command::new(env!("CARGO_BIN_EXE_meniscus"))
}
use meniscus::scenario::ScenarioFile;

#[test]
fn an_out_of_range_invasion_setting_names_its_key() {
    let text = builtin::text("quickstart")
        .unwrap()
        .replace("relax_steps = 100 ", "relax_steps = 99999999999999999999 ");
    let msg = match ScenarioFile::from_toml(&text) {
        Ok(_) => panic!("accepted an overflowing relax_steps"),
        Err(e) => e.to_string(),
    };
    assert!(msg.contains("invasion.relax_steps"), "{msg}");
    assert!(!msg.contains("unknown field"), "{msg}");
    let text = builtin::text("quickstart")
        .unwrap()
        .replace("relax_steps = 100 ", "relax_steps = -1 ");
    let msg = ScenarioFile::from_toml(&text).unwrap_err().to_string();
    assert!(msg.contains("invasion.relax_steps"), "{msg}");
}

#[test]
fn an_unknown_study_creates_no_folder_and_lists_the_studies() {
    let dir = common::temp_dir("validate-nosuch");
    for with_out in [false, true] {
        let mut cmd = exe();
        cmd.current_dir(&dir).args(["validate", "nosuch"]);
        if with_out {
            cmd.args(["--out", "given"]);
        }
        let out = cmd.output().unwrap();
        assert_eq!(out.status.code(), Some(1));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("unknown study `nosuch`"), "{err}");
        for (name, _) in meniscus::studies::suite::STUDIES {
            assert!(err.contains(name), "lists {name}: {err}");
        }
    }
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert!(left.is_empty(), "left behind: {left:?}");
    // The library refuses before creating its folder too.
    let out = dir.join("lib");
    let ex = meniscus::Rayon::new(1).unwrap();
    let e = meniscus::studies::suite::run("nosuch", true, &out, &ex).unwrap_err();
    assert!(e.to_string().contains("contact-angle-3d"), "{e}");
    assert!(!out.exists());
}
