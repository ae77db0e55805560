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
//! * [`reynolds`]: the local cubic law, the Reynolds lubrication equation solved on the
//!   aperture field: the hydraulic aperture and permeability of the open gap.
//! * [`cli`]: the `meniscus fracture` and `meniscus invade` subcommands.
//!
//! Reproducing the paper (one command per case; docs/PAPER.md has each run's numbers, wall
//! time and machine):
//!
//! ```text
//! meniscus fracture --hurst 0.7 --size 32 32 --aperture 0.5 9 --out out/fracture   # Fig. 6
//! meniscus run fracture-nonwetting                                                 # Fig. 8
//! meniscus run fracture-nonwetting --set invasion.g=0.0001 --set phases.invade.steps=100000   # Fig. 9
//! meniscus run fracture-wetting                                                    # Fig. 10
//! meniscus run fracture-wetting --set invasion.g=0.001 --set phases.invade.steps=12000  # Fig. 11
//! meniscus run fracture-displacement-small                                         # two fluids
//! ```
//!
//! `meniscus invade` is an alias ([`cli::invade_alias`]): the same cases are built-in scenarios
//! (files in `examples/scenarios/` with an `[invasion]` table, see
//! [`crate::scenario::InvasionScenario`]); `--fluid` and `--scale` pick one and the other
//! options are `--set` overrides. `fracture-nonwetting`, `fracture-wetting`,
//! `fracture-displacement` are each also `NAME-small` (a 16 x 8 self-affine fracture) and
//! `NAME-reduced` (a thin slab between parallel plates), which run in minutes; the
//! `quickstart` is `fracture-nonwetting-reduced` run for 2400 steps. At the paper's scale a
//! run takes from a quarter of an hour (Fig. 8) to about an hour (Fig. 11) on 2 cores.
pub mod aperture;
pub mod cli;
pub mod export;
pub mod figures;
pub mod import;
pub mod invasion;
pub mod paper;
pub mod reynolds;
pub mod surface;
