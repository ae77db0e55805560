//! Diagnostics for the Laplace study: one drop or one slab with settings from the command
//! line, printing the pressure measures side by side.
//!
//! `cargo run --release --example laplace_probe -- drop DIM R [key=value ...]`
//! `cargo run --release --example laplace_probe -- slab DIM [key=value ...]`
//! `cargo run --release --example laplace_probe -- plot DIM kb=SIGMA 1/R:dP ...`
//! keys: density, anneal (temperature), anneal_time, relax, melt, seed, threads, width,
//! thickness, bins, measure, samples, jitter, damping.

use meniscus::studies::{drop, slab};
use meniscus_core::prelude::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let what = args.get(1).map(String::as_str).unwrap_or("drop");
    let dim = match args.get(2).map(String::as_str) {
        Some("2") => Dim::Two,
        _ => Dim::Three,
    };
    let mut kv = std::collections::HashMap::new();
    for a in args.iter().skip(3) {
        if let Some((k, v)) = a.split_once('=') {
            kv.insert(k.to_string(), v.parse::<f64>().expect("a number"));
        }
    }
    let get = |k: &str, d: f64| kv.get(k).copied().unwrap_or(d);
    let threads = get("threads", 1.0) as usize;
    let ex = meniscus::Rayon::new(threads).expect("a pool");
    let t0 = std::time::Instant::now();
    match what {
        "plot" => {
            // `plot DIM kb=SIGMA x:y x:y ...`: the Laplace figure into laplace_DIMd.png.
            let pts: Vec<(f64, f64)> = args
                .iter()
                .skip(3)
                .filter_map(|a| a.split_once(':'))
                .map(|(x, y)| (x.parse().expect("1/R"), y.parse().expect("dP")))
                .collect();
            let (a, b, r2) = meniscus::studies::suite::linear_fit(&pts);
            let sigma_l = if dim == Dim::Two { b } else { 0.5 * b };
            let kb = get("kb", f64::NAN);
            let plot = meniscus::studies::suite::laplace_plot(dim, &pts, sigma_l, r2, kb);
            let png = format!("laplace_{}d.png", dim.count());
            plot.write_png(std::path::Path::new(&png))
                .expect("writable");
            println!(
                "intercept {a:.4} sigma {sigma_l:.4} R2 {r2:.5} against {kb:.4}: {:+.1}% -> {png}",
                100.0 * (sigma_l - kb) / kb
            );
        }
        "drop" => {
            let r: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(3.0);
            let mut d = drop::DropSetup::new(dim, r);
            d.density = get("density", 62.2);
            d.anneal_temperature = get("anneal", 0.0);
            d.anneal_time = get("anneal_time", 0.0);
            d.relax_time = get("relax", d.relax_time);
            d.melt_time = get("melt", d.melt_time);
            d.seed = get("seed", 1.0) as u64;
            d.jitter = get("jitter", d.jitter);
            d.damping = get("damping", d.damping);
            d.measure_time = get("measure", d.measure_time);
            d.samples = get("samples", d.samples as f64) as usize;
            let mut dr = drop::Drop::new(d);
            let mut sim = dr.simulation();
            let s = drop::relax_and_measure(&mut sim, &d, &ex).expect("a stable drop");
            let t = s.inside_tensor;
            println!(
                "drop dim={} R0={r} N={} R={:.4} rho_in={:.3} P_mech_in={:.4} P_virial_in={:.4} tensor=({:.4},{:.4},{:.4}) P_out={:.4} dP={:.4} dP_virial={:.4} asph={:.4} vap={:.4} dt={:.4} steps={} wall={:.0}s",
                dim.count(), s.particles, s.radius, s.liquid_density, s.inside_pressure,
                s.inside_pressure_virial, t.x, t.y, t.z, s.outside_pressure, s.pressure_jump(),
                s.inside_pressure_virial - s.outside_pressure, s.asphericity, s.vapour_density,
                s.dt, s.steps, t0.elapsed().as_secs_f64()
            );
        }
        _ => {
            let mut s = slab::SlabSetup::new(dim);
            s.density = get("density", 62.2);
            s.width = get("width", s.width);
            s.thickness = get("thickness", s.thickness);
            s.profile_bins = get("bins", 20.0) as usize;
            s.seed = get("seed", 2.0) as u64;
            s.relax_time = get("relax", s.relax_time);
            s.jitter = get("jitter", s.jitter);
            s.anneal_temperature = get("anneal", 0.0);
            s.anneal_time = get("anneal_time", 0.0);
            s.melt_time = get("melt", s.melt_time);
            s.measure_time = get("measure", s.measure_time);
            s.samples = get("samples", s.samples as f64) as usize;
            let r = slab::run(s, &ex).expect("a stable slab");
            println!("y,P_N,P_T,P_mech,n");
            for b in &r.profile {
                println!(
                    "{:.3},{:.4},{:.4},{:.4},{:.3}",
                    b.y, b.normal, b.tangential, b.mechanical, b.density
                );
            }
            let t = r.bulk_tensor;
            println!(
                "slab dim={} N={} width={} thickness={} sigma={:.4}+-{:.4} sigma_pf={:.4} rho_mid={:.3} bulk P_mech={:.4} bulk tensor=({:.4},{:.4},{:.4}) wall={:.0}s",
                dim.count(), r.particles, s.width, s.thickness, r.sigma, r.sigma_error,
                r.sigma_pairwise_only, r.liquid_density, r.bulk_mechanical_pressure, t.x, t.y, t.z,
                t0.elapsed().as_secs_f64()
            );
        }
    }
}
