//! Self-affine rock fractures and the paper's invasion experiment (MODEL.md, experiment 3;
//! Tartakovsky & Meakin 2005, "Flow in Fracture Apertures").
//!
//! * [`surface`]: self-affine surfaces by Fourier filtering, and the height-difference
//!   structure function that measures their Hurst exponent.
//! * [`aperture`]: the gap between a surface and its shifted replica, scaled to an aperture
//!   range, with a documented contact rule.
//! * [`export`], [`figures`]: CSV and VTU files; the aperture map and particle pictures.
//! * [`invasion`]: the paper's invasion experiment (fill, relax, freeze walls, constant
//!   head, outflow sink), its measures (saturation, fronts, front curvature) and pictures.
//! * [`cli`]: the `meniscus fracture` and `meniscus invade` subcommands.
//!
//! Reproducing the paper (one command per case; `--g` as in Figs. 8-11):
//!
//! ```text
//! meniscus fracture --hurst 0.7 --size 32 32 --aperture 0.5 9 --out out/fracture   # Fig. 6
//! meniscus invade --fluid nonwetting --g 0.01 --scale paper                        # Fig. 8
//! meniscus invade --fluid nonwetting --g 0.0001 --scale paper --steps 20000        # Fig. 9
//! meniscus invade --fluid wetting --g 0.01 --scale paper                           # Fig. 10
//! meniscus invade --fluid wetting --g 0.001 --scale paper --steps 10000            # Fig. 11
//! meniscus invade --fluid wetting-displacing-nonwetting --scale small              # two fluids
//! ```
//!
//! `meniscus invade` is an alias ([`cli::invade_alias`]): the same cases are built-in scenarios
//! (files in `examples/scenarios/` with an `[invasion]` table, see
//! [`crate::scenario::InvasionScenario`]), `--fluid` and `--scale` pick one and the other
//! options are `--set` overrides, so Fig. 9's line is `meniscus run fracture-nonwetting --set
//! invasion.g=0.0001 --set invasion.steps=20000 --set 'invasion.picture_steps=[6666, 13333,
//! 20000]'`. `fracture-nonwetting`, `fracture-wetting`, `fracture-displacement` are each also
//! `NAME-small` and `NAME-reduced`; the `quickstart` is `fracture-nonwetting-reduced` run for
//! 2400 steps.
//!
//! `--scale small` (a 16 x 8 self-affine fracture) and `--scale reduced` (a thin slab between
//! parallel plates) run in minutes. At paper scale the fill is 622,592 particles; 60
//! relaxation steps took about 5 minutes and 1500 invasion steps (t = 37.5, g = 0.01,
//! non-wetting) about 8.5 minutes on 2 shared cores, reaching saturation 0.22 with at most
//! 143,000 particles; continued to 3600 steps (t = 90, 37 minutes) it reached saturation 0.59
//! with 205,000 particles, the first fluid arriving at the outlet.
pub mod aperture;
pub mod cli;
pub mod export;
pub mod figures;
pub mod import;
pub mod invasion;
pub mod paper;
pub mod surface;
