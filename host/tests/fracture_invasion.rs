//! The paper's invasion experiment at reduced scale (a 12 x 3 x 6 slab between parallel
//! plates of aperture 3, g = 0.01): a non-wetting fluid (s_nn 0.01, s_nb 0.001) advances with
//! a convex front (middle of the aperture ahead of the walls), a wetting fluid (s_ww 0.01,
//! s_wb 0.02) with a concave one (the fluid creeps ahead along the walls), as in the paper's
//! Figs. 8 and 10. The curvature (`front_mid - front_wall`) is averaged over the records
//! after the front has formed, so one noisy record cannot flip the verdict. The two runs take
//! one thread each, about 20 s apiece at opt-level 3 (8,208 particles filled and relaxed,
//! 2,732 of them frozen as walls, pool 351, at most about 4,000 particles).

use meniscus::fracture::invasion::{run, InvasionConfig, InvasionReport, Wettability};

fn reduced(fluid: Wettability) -> InvasionReport {
    let mut c = InvasionConfig::reduced(fluid, 0.01);
    c.relax_steps = 60;
    c.steps = 900;
    c.threads = 1;
    c.record_every = 20;
    c.picture_steps.clear();
    let t = std::time::Instant::now();
    let rep = run(&c).unwrap();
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
    let k = mean_curvature(&rep, 400);
    eprintln!("non-wetting mean curvature (steps >= 400): {k:+.3}");
    assert!(k > 0.1, "non-wetting front not convex: {k}");
    assert_eq!(rep.last().unwrap().leaked, 0);
}

#[test]
fn wetting_front_is_concave() {
    let rep = reduced(Wettability::WETTING);
    common_checks(&rep);
    let k = mean_curvature(&rep, 400);
    eprintln!("wetting mean curvature (steps >= 400): {k:+.3}");
    assert!(k < -0.1, "wetting front not concave: {k}");
}

#[test]
fn same_seed_same_invasion_and_two_fluids_run() {
    let mut c = InvasionConfig::reduced(Wettability::WETTING, 0.01);
    c.relax_steps = 20;
    c.steps = 60;
    c.threads = 1;
    c.picture_steps.clear();
    let a = run(&c).unwrap();
    c.threads = 2;
    let b = run(&c).unwrap();
    assert_eq!(
        a.records, b.records,
        "not reproducible across thread counts"
    );
    // Wetting fluid displacing a non-wetting one that fills the fracture (s_wn = 0.005).
    c.resident = Some(meniscus::fracture::invasion::Resident {
        wettability: Wettability::NON_WETTING,
        cross: 0.005,
    });
    let two = run(&c).unwrap();
    let (first, last) = (&two.records[0], two.last().unwrap());
    assert!(
        two.max_particles > a.max_particles + 2000,
        "no resident fluid"
    );
    assert!(last.fluid > first.fluid, "{last:?}");
    assert_eq!(last.leaked + last.outflow, 0);
}
