//! Bad input refused up front with a message naming the key or option, the value and what is
//! allowed: fills outside the domain, time steps that do not divide the run, scenarios too
//! big for memory, absurd `meniscus fracture` options, unknown study names, too many cells
//! and out-of-range invasion settings.

use meniscus::builtin;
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
