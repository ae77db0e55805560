//! The built-in scenarios, each also shipped as `examples/scenarios/NAME.toml` (a test checks
//! that the files equal these texts):
//!
//! * `quickstart`: a 2D square of liquid pulled into a round drop by the pairwise forces
//!   [11]-[12] in its own vapour; small, finishes in well under two minutes on 2 cores.
//! * `poiseuille`: transient plane Poiseuille flow (MODEL.md experiment 2) with Morris no-slip
//!   walls [13], the Poiseuille parameter set.
//! * `poiseuille-bounce-back`: the same channel with bounce-back walls and pairwise forces of
//!   strength 0.001 between all kinds, the paper's other wall treatment.
//! * `drop`: the 3D drop set (experiment 1): a lattice sphere of radius 5 relaxed, squeezed
//!   between two closing reflecting plates, released, left to oscillate.
//! * `drop-prolate`: the same drop squeezed inside a reflecting cylinder of shrinking radius.

/// `(name, one line, TOML text)` of every built-in.
pub const BUILTINS: &[(&str, &str, &str)] = &[
    (
        "quickstart",
        "2D square of liquid rounding into a drop (small: under two minutes on 2 cores)",
        include_str!("scenarios/quickstart.toml"),
    ),
    (
        "poiseuille",
        "2D transient Poiseuille flow between Morris no-slip walls (Poiseuille set)",
        include_str!("scenarios/poiseuille.toml"),
    ),
    (
        "poiseuille-bounce-back",
        "2D transient Poiseuille flow with bounce-back walls and pairwise forces (s = 0.001)",
        include_str!("scenarios/poiseuille-bounce-back.toml"),
    ),
    (
        "drop",
        "3D drop of radius 5 (drop set): relaxed, squeezed between plates, released to oscillate",
        include_str!("scenarios/drop.toml"),
    ),
    (
        "drop-prolate",
        "3D drop of radius 5 (drop set): relaxed, squeezed in a shrinking cylinder, released",
        include_str!("scenarios/drop-prolate.toml"),
    ),
];

/// The TOML text of built-in `name`.
pub fn text(name: &str) -> Option<&'static str> {
    BUILTINS.iter().find(|b| b.0 == name).map(|b| b.2)
}

/// The names of the built-ins.
pub fn names() -> impl Iterator<Item = &'static str> {
    BUILTINS.iter().map(|b| b.0)
}
