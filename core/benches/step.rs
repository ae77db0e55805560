//! Criterion benchmark of the serial core step: a 3D periodic box of liquid on a jittered
//! lattice at the fracture set's density (38 per unit volume, about 160 neighbours), with
//! the full physics (van der Waals EOS, Morris viscosity η = 1, pairwise forces s = 0.01).
//! Throughput is reported in particles, so criterion prints particle-steps per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use meniscus_core::params::FRACTURE;
use meniscus_core::prelude::*;

struct Store {
    v: [Vec<DVec3>; 4],
    f: [Vec<f64>; 4],
    kind: Vec<u8>,
    u: [Vec<u32>; 4],
}

impl Store {
    fn new(n: usize, cells: usize) -> Self {
        Store {
            v: std::array::from_fn(|_| vec![DVec3::ZERO; n]),
            f: std::array::from_fn(|_| vec![0.0; n]),
            kind: vec![0; n],
            u: [vec![0; n], vec![0; n], vec![0; n], vec![0; cells + 1]],
        }
    }
    fn buffers(&mut self) -> Buffers<'_> {
        let [pos, vel, vel_pred, acc] = &mut self.v;
        let [rho, inv_rho, pres, wall_d] = &mut self.f;
        let [id, cell_of, order, cell_start] = &mut self.u;
        Buffers {
            pos,
            vel,
            vel_pred,
            acc,
            rho,
            inv_rho,
            pres,
            wall_d,
            kind: &mut self.kind,
            id,
            cell_of,
            order,
            cell_start,
        }
    }
}

fn liquid_box(store: &mut Store, side: usize, dx: f64) -> Simulation<'_> {
    let l = side as f64 * dx;
    let mut config = Config::periodic_box(Dim::Three, DVec3::ZERO, DVec3::splat(l));
    config.eos = FRACTURE.eos(Default::default());
    config.dt = 0.005;
    let mut sim = Simulation::new(config, store.buffers()).expect("valid box");
    let k = sim.add_kind(Kind::fluid(1.0, 1.0)).unwrap();
    sim.set_interaction(k, k, 0.01).unwrap();
    let mut seed = 12345u64;
    let mut jitter = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.1 * dx
    };
    for k3 in 0..side {
        for j in 0..side {
            for i in 0..side {
                let p = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k3 as f64 + 0.5) * dx
                    + DVec3::new(jitter(), jitter(), jitter());
                sim.add_particle(Particle::at_rest(p, k)).unwrap();
            }
        }
    }
    sim
}

fn step(c: &mut Criterion) {
    let dx = 1.0 / 38f64.cbrt();
    let side = 27; // 19 683 particles
    let n = side * side * side;
    let mut store = Store::new(n, 8192);
    let mut sim = liquid_box(&mut store, side, dx);
    sim.run(2).unwrap();
    let mut group = c.benchmark_group("core");
    group.throughput(Throughput::Elements(n as u64));
    group.sample_size(10);
    group.bench_function("step_3d_20k_serial", |b| b.iter(|| sim.step().unwrap()));
    group.bench_function("refresh_3d_20k_serial", |b| b.iter(|| sim.refresh(&Serial)));
    group.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
