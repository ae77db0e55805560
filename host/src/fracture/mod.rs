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
pub mod aperture;
pub mod cli;
pub mod export;
pub mod figures;
pub mod invasion;
pub mod surface;
