//! One sessile drop of the contact-angle study with settings from the command line.
//! `cargo run --release --example contact_probe -- DIM R RATIO [relax=T] [damping=D] [threads=N]`

use meniscus::studies::contact;
use meniscus_core::prelude::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dim = match args.get(1).map(String::as_str) {
        Some("2") => Dim::Two,
        _ => Dim::Three,
    };
    let radius: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2.0);
    let ratio: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.5);
    let mut kv = std::collections::HashMap::new();
    for a in args.iter().skip(4) {
        if let Some((k, v)) = a.split_once('=') {
            kv.insert(k.to_string(), v.parse::<f64>().expect("a number"));
        }
    }
    let get = |k: &str, d: f64| kv.get(k).copied().unwrap_or(d);
    let ex = meniscus::Rayon::new(get("threads", 1.0) as usize).expect("a pool");
    let mut s = contact::ContactSetup::new(dim, radius, ratio);
    s.relax_time = get("relax", s.relax_time);
    s.damping = get("damping", s.damping);
    s.jitter = get("jitter", s.jitter);
    let t = std::time::Instant::now();
    let r = contact::run(s, &ex).expect("a stable sessile drop");
    println!(
        "contact dim={} R={radius} ratio={ratio} relax={} damping={} angle={:.1} spread={} fit_radius={:.3} h={:.3} points={} particles={} wall={:.0}s",
        dim.count(),
        s.relax_time,
        s.damping,
        r.angle_deg,
        r.spread,
        r.fit_radius,
        r.fit_center_height,
        r.fit_points,
        r.particles,
        t.elapsed().as_secs_f64()
    );
}
