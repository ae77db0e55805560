//! The paper's invasion experiment at reduced scale (a 12 x 3 x 6 slab between parallel
//! plates of aperture 3, g = 0.01): a non-wetting fluid (s_nn 0.01, s_nb 0.001) advances with
//! a convex front (middle of the aperture ahead of the walls), a wetting fluid (s_ww 0.01,
//! s_wb 0.02) with a concave one (the fluid creeps ahead along the walls), as in the paper's
//! Figs. 8 and 10. The curvature (`front_mid - front_wall`) is averaged over the records
//! after the front has formed, so one noisy record cannot flip the verdict. The two runs take
//! one thread each, about 20 s apiece at opt-level 3 (8,208 particles filled: three copies of
//! a relaxed 4 x 3 x 6 block; about 2,730 of them frozen as walls, pool about 340, at most
//! about 4,000 particles).

mod common;

use meniscus::fracture::invasion::{BounceRule, InvasionConfig, InvasionReport, Wettability};
use meniscus::scenario::InvasionScenario;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Runs `c` on `threads` through the driver into a fresh folder.
fn run(c: &InvasionConfig, threads: usize) -> InvasionReport {
    static RUNS: AtomicUsize = AtomicUsize::new(0);
    let k = RUNS.fetch_add(1, Ordering::SeqCst);
    let s = InvasionScenario {
        name: "test".into(),
        description: "fracture_invasion test".into(),
        invasion: c.clone(),
        phases: None,
    };
    common::run_invasion(s, &format!("fracture-invasion-{k}"), threads)
}

fn reduced(fluid: Wettability) -> InvasionReport {
    let mut c = InvasionConfig::reduced(fluid, 0.01);
    c.relax_steps = 300;
    c.steps = 1200;
    c.record_every = 20;
    c.picture_steps.clear();
    let t = std::time::Instant::now();
    let rep = run(&c, 1);
    let last = rep.last().unwrap();
    eprintln!(
        "{fluid:?}: {} filled, {} boundary, pool {}, at most {}; {:.1} s; last {last:?}",
        rep.filled,
        rep.boundary,
        rep.pool,
        rep.max_particles,
        t.elapsed().as_secs_f64()
    );
    rep
}

fn mean_curvature(rep: &InvasionReport, from_step: u64) -> f64 {
    let late: Vec<f64> = rep
        .records
        .iter()
        .filter(|r| r.step >= from_step)
        .map(|r| r.curvature)
        .collect();
    late.iter().sum::<f64>() / late.len() as f64
}

fn common_checks(rep: &InvasionReport) {
    let first = &rep.records[0];
    let last = rep.last().unwrap();
    // The fluid entered: the front moved and the fracture holds fluid.
    assert!(last.front_mean > first.front_mean + 0.8, "{last:?}");
    assert!(last.saturation > 0.05 && last.saturation <= 1.0, "{last:?}");
    // Constant head: inflow equals the fluid gained (nothing reached the sink yet).
    assert_eq!(
        last.fluid as i64,
        first.fluid as i64 + last.inflow - last.outflow as i64 - last.leaked as i64
    );
    // Saturation only grows while nothing leaves.
    for w in rep.records.windows(2) {
        assert!(w[1].saturation >= w[0].saturation - 0.02, "{:?}", w);
    }
}

#[test]
fn non_wetting_front_is_convex() {
    let rep = reduced(Wettability::NON_WETTING);
    common_checks(&rep);
    // From walls frozen from the relaxed block the convex front forms later than from the
    // random fill (steps 400-900: +0.01), so the window starts at step 600.
    let k = mean_curvature(&rep, 600);
    eprintln!("non-wetting mean curvature (steps >= 600): {k:+.3}");
    assert!(k > 0.1, "non-wetting front not convex: {k}");
    assert_eq!(rep.last().unwrap().leaked, 0);
}

#[test]
fn wetting_front_is_concave() {
    let rep = reduced(Wettability::WETTING);
    common_checks(&rep);
    let k = mean_curvature(&rep, 600);
    eprintln!("wetting mean curvature (steps >= 600): {k:+.3}");
    assert!(k < -0.1, "wetting front not concave: {k}");
}

#[test]
fn same_seed_same_invasion_and_two_fluids_run() {
    let mut c = InvasionConfig::reduced(Wettability::WETTING, 0.01);
    c.relax_steps = 20;
    c.steps = 60;
    c.picture_steps.clear();
    let a = run(&c, 1);
    let b = run(&c, 2);
    assert_eq!(
        a.records, b.records,
        "not reproducible across thread counts"
    );
    // Wetting fluid displacing a non-wetting one that fills the fracture (s_wn = 0.005).
    // Its resident fluid is the fill itself, so it needs a longer relaxation: after 20 steps
    // particles still sit past the co-volume pole (a fault of the driver's).
    c.relax_steps = 40;
    c.steps = 200;
    c.resident = Some(meniscus::fracture::invasion::Resident {
        wettability: Wettability::NON_WETTING,
        cross: 0.005,
        viscosity: None,
        below: None,
    });
    let two = run(&c, 2);
    let (first, last) = (&two.records[0], two.last().unwrap());
    assert!(
        two.max_particles > a.max_particles + 2000,
        "no resident fluid"
    );
    assert!(last.fluid > first.fluid, "{last:?}");
    assert_eq!(last.leaked + last.outflow, 0);
}

/// The front measure alone, on synthetic fronts: lattices at about the liquid density fill
/// the pool and the aperture up to `x_front(ζ)`, bulging forward, flat, or hanging back in
/// the middle.
#[test]
fn front_curvature_measure_tells_convex_flat_and_concave_apart() {
    use meniscus::fracture::aperture::{ApertureSpec, Fracture};
    use meniscus::fracture::invasion::{Fronts, FLUID};
    use meniscus_core::DVec3;
    let f = Fracture::new(&ApertureSpec {
        lx: 12.0,
        ly: 3.0,
        aperture: (3.0, 3.0),
        thickness: 6.0,
        ..ApertureSpec::paper()
    })
    .unwrap();
    let fronts = Fronts::new(&f, 1.0, 11.0, 0.5);
    let shape = |bulge: f64| {
        let dx = 0.3;
        let mut pos = Vec::new();
        for i in 0..40 {
            for j in 0..10 {
                for k in 0..10 {
                    let p = DVec3::new(
                        (i as f64 + 0.5) * dx,
                        (j as f64 + 0.5) * dx,
                        1.5 + (k as f64 + 0.5) * dx,
                    );
                    let zeta = f.across(p.x, p.y, p.z);
                    let front = 4.0 + bulge * (1.0 - (2.0 * zeta - 1.0).powi(2));
                    if p.x < front {
                        pos.push(p);
                    }
                }
            }
        }
        let kind = vec![FLUID.0; pos.len()];
        let sections = fronts.sections(&fronts.counts(&f, &pos, &kind), 38.0);
        let m = fronts.measure(&f, &pos, &kind, 38.0);
        // The same front in every column: per section, the same curvature within the
        // bins' aliasing.
        assert!(
            (sections - (m[2] - m[3])).abs() < 0.3,
            "bulge {bulge}: per section {sections}, width-averaged {}",
            m[2] - m[3]
        );
        m
    };
    let convex = shape(2.0);
    let flat = shape(0.0);
    let concave = shape(-2.0);
    eprintln!("convex {convex:?}\nflat {flat:?}\nconcave {concave:?}");
    let curvature = |m: [f64; 4]| m[2] - m[3];
    assert!(curvature(convex) > 0.8, "{convex:?}");
    assert!(curvature(flat).abs() < 0.3, "{flat:?}");
    assert!(curvature(concave) < -0.8, "{concave:?}");
    // The flat front sits where it was put (within the lattice spacing and the bin
    // aliasing); leading >= mean.
    assert!((flat[1] - 4.0).abs() < 0.4, "{flat:?}");
    for m in [convex, flat, concave] {
        assert!(m[0] >= m[1] - 1e-12);
    }
}

/// Without the reflecting surfaces (`bounce = "none"`, the walls of boundary particles
/// alone) the wetting fluid seeps into the wall layer (`in_walls > 0`); with them (the
/// default) none is ever inside or through the walls, the surfaces bounce particles back,
/// and the particle count still balances. (The longer runs of both scales are in
/// `walls_hold.rs`.)
#[test]
fn the_reflecting_surfaces_keep_the_wetting_fluid_out_of_the_walls() {
    let mut c = InvasionConfig::reduced(Wettability::WETTING, 0.01);
    c.relax_steps = 20;
    c.steps = 300;
    c.picture_steps.clear();
    c.bounce = BounceRule::None;
    let off = run(&c, 1);
    c.bounce = BounceRule::Specular;
    let on = run(&c, 1);
    let (a, b) = (off.last().unwrap(), on.last().unwrap());
    eprintln!("off: {a:?}\non: {b:?}");
    assert!(a.in_walls > 0, "no seepage to stop: {a:?}");
    assert_eq!(a.bounced, 0);
    assert!(on.records.iter().all(|r| r.in_walls == 0 && r.leaked == 0));
    assert!(b.bounced > 0, "{b:?}");
    let first = &on.records[0];
    assert_eq!(
        b.fluid as i64,
        first.fluid as i64 + b.inflow - b.outflow as i64 - b.leaked as i64
    );
    assert!(b.saturation > first.saturation, "{b:?}");
}

#[test]
fn walls_frozen_from_the_relaxed_block_come_from_a_more_uniform_liquid() {
    // The built-ins relax a periodic block of about 4 units and copy it over the box: the same
    // number of particles as a fill of the whole box, but relaxed far longer for the cost.
    let mut block = InvasionConfig::reduced(Wettability::WETTING, 0.01);
    block.relax_steps = 300;
    block.steps = 1;
    block.picture_steps.clear();
    let (edges, n) = block.fill_block();
    assert_eq!(n, [3, 1, 1], "12 x 3 x 6 cut into blocks of 4 x 3 x 6");
    assert_eq!(edges, [4.0, 3.0, 6.0]);
    // The paper's procedure as first built: the whole box filled at random, 60 steps.
    let mut random = block.clone();
    random.relax_block = None;
    random.relax_steps = 60;
    random.relax_damping = 0.9;
    let (b, r) = (run(&block, 1), run(&random, 1));
    eprintln!(
        "density spread: block {:.4}, random fill {:.4}; filled {} / {}, walls {} / {}",
        b.fill_spread, r.fill_spread, b.filled, r.filled, b.boundary, r.boundary
    );
    // 3 blocks of round(38 * 72) particles against round(38 * 216): the same density.
    assert_eq!(b.filled, 3 * 2736);
    assert_eq!(r.filled, 8208);
    assert!(
        b.fill_spread > 0.0 && b.fill_spread < 0.015,
        "{}",
        b.fill_spread
    );
    assert!(
        r.fill_spread > 3.0 * b.fill_spread,
        "{} against {}",
        r.fill_spread,
        b.fill_spread
    );
    // About the same wall layer either way (one kernel range on both plates).
    let ratio = b.boundary as f64 / r.boundary as f64;
    assert!(
        (0.95..1.05).contains(&ratio),
        "walls {} against {}",
        b.boundary,
        r.boundary
    );
}
