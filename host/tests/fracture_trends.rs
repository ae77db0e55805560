//! The paper's trends with gravity (Tartakovsky & Meakin 2005, Figs. 8-11), at the reduced
//! scale (the 12 x 3 x 6 parallel-plate slab, 300 relaxation steps of its relaxed block, 1500
//! invasion steps):
//!
//! 1. the non-wetting front is convex, more so at larger g (compared at equal times, steps
//!    600-1500: at g = 0.001 the front barely enters);
//! 3. the wetting front is concave, more so at smaller g (compared at equal front positions,
//!    mean filled length 1.6 to 2.4, and at equal times).
//!
//! (Claim 2, complete filling at g = 0.0001, needs of order 10^5 steps: docs/PAPER.md.)
//! Measured on the built-ins' walls (frozen from the relaxed block, `relax_block = 4`, with
//! the reflecting surfaces and the boundary pressure floor): non-wetting +0.87 (g = 0.01)
//! against +0.32 (g = 0.001); wetting -0.53 against -0.67 at equal positions, -0.16 against
//! -0.61 at equal times (docs/PAPER.md, "The trends at the reduced scale").
mod common;

use meniscus::fracture::invasion::{InvasionReport, Record};
use meniscus::scenario::{builtin, with_overrides, ScenarioFile};

fn reduced(name: &str, g: f64) -> InvasionReport {
    let sets: Vec<String> = [
        format!("invasion.g={g}"),
        "phases.invade.steps=1500".into(),
        "phases.relax.steps=300".into(),
        "phases.invade.observers.pictures.steps=[]".into(),
        "phases.invade.observers.snapshots.steps=[]".into(),
        "invasion.checkpoint_every=0".into(),
    ]
    .into();
    let text = with_overrides(builtin::text(name).unwrap(), &sets).unwrap();
    let ScenarioFile::Invasion(s) = ScenarioFile::from_toml(&text).unwrap() else {
        panic!("{name} is not an invasion");
    };
    common::run_invasion(s, &format!("trend-{name}-{g}"), 1)
}

fn mean(records: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = records.collect();
    assert!(!v.is_empty(), "no records in the window");
    v.iter().sum::<f64>() / v.len() as f64
}

fn late(r: &InvasionReport) -> f64 {
    mean(
        r.records
            .iter()
            .filter(|x| (600..=1500).contains(&x.step))
            .map(|x| x.curvature),
    )
}

fn at_front(r: &InvasionReport) -> f64 {
    let near = |x: &&Record| (1.6..=2.4).contains(&x.front_mean);
    mean(r.records.iter().filter(near).map(|x| x.curvature))
}

#[test]
fn non_wetting_front_is_more_convex_at_larger_g() {
    let (hi, lo) = (
        reduced("fracture-nonwetting-reduced", 0.01),
        reduced("fracture-nonwetting-reduced", 0.001),
    );
    let (k_hi, k_lo) = (late(&hi), late(&lo));
    eprintln!("non-wetting curvature, steps 600-1500: g = 0.01 {k_hi:+.3}, g = 0.001 {k_lo:+.3}");
    assert!(k_hi > 0.3, "not convex at g = 0.01: {k_hi}");
    assert!(k_hi > k_lo + 0.2, "{k_hi} against {k_lo}");
}

#[test]
fn wetting_front_is_more_concave_at_smaller_g() {
    let (hi, lo) = (
        reduced("fracture-wetting-reduced", 0.01),
        reduced("fracture-wetting-reduced", 0.001),
    );
    let (p_hi, p_lo) = (at_front(&hi), at_front(&lo));
    let (t_hi, t_lo) = (late(&hi), late(&lo));
    eprintln!(
        "wetting curvature at front 1.6-2.4: g = 0.01 {p_hi:+.3}, g = 0.001 {p_lo:+.3}; \
         steps 600-1500: {t_hi:+.3}, {t_lo:+.3}"
    );
    assert!(p_hi < -0.2 && p_lo < -0.2, "not concave: {p_hi}, {p_lo}");
    assert!(
        p_lo < p_hi - 0.05,
        "at equal positions: {p_lo} against {p_hi}"
    );
    assert!(t_lo < t_hi - 0.1, "at equal times: {t_lo} against {t_hi}");
}
