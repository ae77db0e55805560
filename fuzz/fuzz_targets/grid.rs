//! A measured map's text, as a CSV grid or (first byte odd) an ESRI ASCII grid: parsed, and
//! a grid that parses is whole (every row complete, every value finite and bounded).
#![no_main]
use libfuzzer_sys::fuzz_target;
use meniscus::fracture::import::{parse_grid, MAX_VALUE};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Some((&first, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let asc = first & 1 == 1;
    if let Ok(g) = parse_grid(text, Path::new("fuzz.asc"), asc) {
        assert!(g.nx >= 2 && g.ny >= 2);
        assert_eq!(g.values.len(), g.nx * g.ny);
        assert!(g
            .values
            .iter()
            .all(|v| v.is_finite() && v.abs() <= MAX_VALUE));
        if asc {
            assert!(g.spacing.is_some_and(|s| s.is_finite() && s > 0.0));
        }
    }
});
