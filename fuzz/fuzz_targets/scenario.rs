//! A scenario's TOML and its `--set` overrides (after the first NUL, one per NUL), read,
//! checked and, for a particle scenario that passes, its initial state made.
#![no_main]
use libfuzzer_sys::fuzz_target;
use meniscus::scenario::ScenarioFile;

fuzz_target!(|data: &[u8]| {
    meniscus_fuzz::bound_memory();
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let mut parts = text.split('\0');
    let toml = parts.next().unwrap_or("");
    let sets: Vec<String> = parts.map(str::to_string).collect();
    let Ok(text) = meniscus::scenario::with_overrides(toml, &sets) else {
        return;
    };
    match ScenarioFile::from_toml(&text) {
        Ok(ScenarioFile::Particles(s)) => {
            if let Ok(exp) = s.validate() {
                let _ = exp.initial_state();
            }
        }
        Ok(ScenarioFile::Invasion(s)) => {
            let _ = s.validate();
        }
        Err(_) => {}
    }
});
