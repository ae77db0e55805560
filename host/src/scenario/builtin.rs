//! The built-in scenarios, each also shipped as `examples/scenarios/NAME.toml` (a test checks
//! that the files equal these texts):
//!
//! * `quickstart`: a small fracture invasion (the reduced scale of `fracture-nonwetting`,
//!   2400 steps): a non-wetting fluid enters parallel plates of aperture 3 with a convex
//!   front; finishes in well under two minutes on 2 cores.
//! * `drop-2d`: a 2D square of liquid pulled into a round drop by the pairwise forces
//!   \[11\]-\[12\] in its own vapour (the quickstart before the fracture invasion took its name).
//! * `poiseuille`: transient plane Poiseuille flow (MODEL.md experiment 2) with Morris no-slip
//!   walls \[13\], the Poiseuille parameter set.
//! * `poiseuille-bounce-back`: the same channel with bounce-back walls and pairwise forces of
//!   strength 0.001 between all kinds, the paper's other wall treatment.
//! * `drop`: the 3D drop set (experiment 1): a lattice sphere of radius 5 relaxed, squeezed
//!   between two closing reflecting plates, released, left to oscillate.
//! * `drop-prolate`: the same drop squeezed inside a reflecting cylinder of shrinking radius.
//! * `fracture-nonwetting`, `fracture-wetting`: the paper's invasion experiment (experiment
//!   3, Figs. 8-11) in its 32 x 32 x 16 self-affine fracture, `s_nn = 0.01, s_nb = 0.001` and
//!   `s_ww = 0.01, s_wb = 0.02`, `g = 0.01` (`meniscus run NAME --set invasion.g=G` for the others).
//! * `fracture-displacement`: the wetting fluid displacing a non-wetting one (`s_wn = 0.005`)
//!   that fills the fracture.
//! * `fracture-*-small`: the same three in a small 16 x 8 x 8 self-affine fracture (aperture
//!   1 to 4), a few minutes on 2 cores each.
//! * `fracture-*-reduced`: the same three at the reduced scale (a 12 x 3 x 6 slab between
//!   parallel plates of aperture 3), about a minute on 2 cores each.
//!
//! * `imbibition-slit`: a wetting fluid drawn into a parallel-plate slit from a wetting
//!   reservoir without gravity, then the reservoir let go: three `[[phases]]` composed of
//!   the operators and observers ([`crate::experiment`]), no code of its own.
//! * `permeability-slit`: single-phase flow between parallel plates, periodic along the
//!   flow and driven by a body force: the hydraulic aperture (`flux.csv`) against the cubic
//!   law.
//! * `relperm-slit`: the same slab holding two fluids in layers (a resident below a height,
//!   `[invasion.resident] below`): each phase's flux against two-layer Poiseuille flow.
//! * `pc-slit`: a wetting liquid held between plates above a reservoir against gravity,
//!   drained and re-imbibed by stepping gravity per phase: the capillary pressure at the
//!   meniscus (`capillary.csv`) against Young-Laplace.
//! * `pc-rough`: the same in a rough fracture, imbibed then drained: each slice's saturation
//!   at its hydrostatic capillary pressure, a Pc(S) curve per window
//!   (`capillary_profile.csv`, `meniscus retention`).
//!
//! Every invasion lists its phases as `[[phases]]` (the fracture invasions and the
//! quickstart: relax and invade, exactly what their `[invasion]` keys expand to,
//! [`crate::experiment::expand`]). The scale is part of the name (each file is a complete
//! description); `g` and any other key of the set-up are set with `meniscus run NAME --set
//! invasion.g=G`, a phase's by its name (`--set phases.invade.steps=N`). `meniscus
//! invade` picks one of the invasions by `--fluid` and `--scale` and turns its options into
//! such overrides ([`crate::fracture::cli::invade_alias`]).

/// `(name, one line, TOML text)` of every built-in.
pub const BUILTINS: &[(&str, &str, &str)] = &[
    (
        "quickstart",
        "a non-wetting fluid invading a small fracture, convex front (under two minutes on 2 cores)",
        include_str!("../scenarios/quickstart.toml"),
    ),
    (
        "drop-2d",
        "2D square of liquid rounding into a drop (small: under two minutes on 2 cores)",
        include_str!("../scenarios/drop-2d.toml"),
    ),
    (
        "poiseuille",
        "2D transient Poiseuille flow between Morris no-slip walls (Poiseuille set)",
        include_str!("../scenarios/poiseuille.toml"),
    ),
    (
        "poiseuille-bounce-back",
        "2D transient Poiseuille flow with bounce-back walls and pairwise forces (s = 0.001)",
        include_str!("../scenarios/poiseuille-bounce-back.toml"),
    ),
    (
        "drop",
        "3D drop of radius 5 (drop set): relaxed, squeezed between plates, released to oscillate",
        include_str!("../scenarios/drop.toml"),
    ),
    (
        "drop-prolate",
        "3D drop of radius 5 (drop set): relaxed, squeezed in a shrinking cylinder, released",
        include_str!("../scenarios/drop-prolate.toml"),
    ),
    (
        "fracture-nonwetting",
        "paper's fracture invaded by a non-wetting fluid (s_nn 0.01, s_nb 0.001), g = 0.01",
        include_str!("../scenarios/fracture-nonwetting.toml"),
    ),
    (
        "fracture-wetting",
        "paper's fracture invaded by a wetting fluid (s_ww 0.01, s_wb 0.02), g = 0.01",
        include_str!("../scenarios/fracture-wetting.toml"),
    ),
    (
        "fracture-displacement",
        "paper's fracture: wetting fluid displacing a non-wetting one (s_wn 0.005), g = 0.01",
        include_str!("../scenarios/fracture-displacement.toml"),
    ),
    (
        "fracture-nonwetting-small",
        "small self-affine fracture (16 x 8 x 8), non-wetting fluid, g = 0.01 (a few minutes)",
        include_str!("../scenarios/fracture-nonwetting-small.toml"),
    ),
    (
        "fracture-wetting-small",
        "small self-affine fracture (16 x 8 x 8), wetting fluid, g = 0.01 (a few minutes)",
        include_str!("../scenarios/fracture-wetting-small.toml"),
    ),
    (
        "fracture-displacement-small",
        "small self-affine fracture (16 x 8 x 8), wetting displacing non-wetting, g = 0.01",
        include_str!("../scenarios/fracture-displacement-small.toml"),
    ),
    (
        "fracture-nonwetting-reduced",
        "reduced fracture (plates, aperture 3), non-wetting fluid, g = 0.01 (about a minute)",
        include_str!("../scenarios/fracture-nonwetting-reduced.toml"),
    ),
    (
        "fracture-wetting-reduced",
        "reduced fracture (plates, aperture 3), wetting fluid, g = 0.01 (about a minute)",
        include_str!("../scenarios/fracture-wetting-reduced.toml"),
    ),
    (
        "fracture-displacement-reduced",
        "reduced fracture (plates, aperture 3), wetting displacing non-wetting, g = 0.01",
        include_str!("../scenarios/fracture-displacement-reduced.toml"),
    ),
    (
        "imbibition-slit",
        "wetting fluid imbibing into a slit without gravity, then its reservoir let go (a minute)",
        include_str!("../scenarios/imbibition-slit.toml"),
    ),
    (
        "permeability-slit",
        "single-phase flow between plates, periodic along the flow: a_h against the cubic law",
        include_str!("../scenarios/permeability-slit.toml"),
    ),
    (
        "relperm-slit",
        "two fluids in layers between plates, periodic: each phase's flux against two-layer Poiseuille",
        include_str!("../scenarios/relperm-slit.toml"),
    ),
    (
        "pc-slit",
        "wetting liquid held between plates against gravity, drained and re-imbibed: Pc at the meniscus",
        include_str!("../scenarios/pc-slit.toml"),
    ),
    (
        "pc-rough",
        "wetting liquid in a rough fracture above a reservoir, imbibed then drained: Pc(S) by the hanging column",
        include_str!("../scenarios/pc-rough.toml"),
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
