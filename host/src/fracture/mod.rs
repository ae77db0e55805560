//! Self-affine rock fractures and the paper's invasion experiment (MODEL.md, experiment 3;
//! Tartakovsky & Meakin 2005, "Flow in Fracture Apertures").
//!
//! * [`surface`]: self-affine surfaces by Fourier filtering, and the height-difference
//!   structure function that measures their Hurst exponent.
pub mod surface;
