//! Criterion benchmark of the serial core step: a 3D periodic box of liquid on a jittered
//! lattice at the fracture set's density (38 per unit volume, about 160 neighbours), with
//! the full physics (van der Waals EOS, Morris viscosity η = 1, pairwise forces s = 0.01).
//! Throughput is reported in particles, so criterion prints particle-steps per second.
//! `core/step_3d_20k_serial` is a whole step; the `core_passes_3d_20k_serial` group times
//! the cell sort, the density pass and the force pass on their own.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use meniscus_core::internals::{
    self as passes, blocks, cell_pass, permute, sort_pass, Blocks, ForceInputs, GridView, Physics,
    Shared,
};
use meniscus_core::kernel::Kernel;
use meniscus_core::kinds::KindTable;
use meniscus_core::pairwise::PairForce;
use meniscus_core::params::FRACTURE;
use meniscus_core::prelude::*;

/// One heap block laid out by the core and the hit-mask scratch, as the host's storage.
struct Store {
    words: Vec<u64>,
    marks: Vec<u8>,
    n: usize,
    cells: usize,
}

impl Store {
    fn new(n: usize, cells: usize) -> Self {
        let words = Buffers::words_for(n, cells).expect("addressable");
        Store {
            words: vec![0; words],
            marks: vec![0; n * Buffers::PAIR_MARKS_PER_PARTICLE],
            n,
            cells,
        }
    }
    fn buffers(&mut self) -> Buffers<'_> {
        Buffers::in_words(&mut self.words, self.n, self.cells)
            .expect("sized for it")
            .with_pair_marks(&mut self.marks)
    }
}

/// A `side³` lattice of spacing `dx`, each point moved by up to `±0.05 dx` per axis (seeded).
fn jittered_lattice(side: usize, dx: f64) -> Vec<DVec3> {
    let mut seed = 12345u64;
    let mut jitter = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.1 * dx
    };
    let mut pos = Vec::with_capacity(side * side * side);
    for k in 0..side {
        for j in 0..side {
            for i in 0..side {
                let p = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * dx;
                pos.push(p + DVec3::new(jitter(), jitter(), jitter()));
            }
        }
    }
    pos
}

fn liquid_box(store: &mut Store, side: usize, dx: f64) -> Simulation<Buffers<'_>> {
    let l = side as f64 * dx;
    let mut config = Config::periodic_box(Dim::Three, DVec3::ZERO, DVec3::splat(l));
    config.eos = FRACTURE.eos(Default::default());
    config.dt = 0.005;
    let mut sim = Simulation::new(config, store.buffers()).expect("valid box");
    let k = sim.add_kind(Kind::fluid(1.0, 1.0)).unwrap();
    sim.set_interaction(k, k, 0.01).unwrap();
    for p in jittered_lattice(side, dx) {
        sim.add_particle(Particle::at_rest(p, k)).unwrap();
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
    group.bench_function("refresh_3d_20k_serial", |b| {
        b.iter(|| meniscus_core::internals::force_evaluation(&mut sim, &Serial))
    });
    group.finish();
}

/// The passes of one force evaluation on their own, over the same box sorted by cell as the
/// simulation keeps it: the cell sort, the density sum (self term, six colors of pair
/// blocks, pressure) and the force sum (zero, six colors, gravity).
fn passes(c: &mut Criterion) {
    let dx = 1.0 / 38f64.cbrt();
    let side = 27;
    let l = side as f64 * dx;
    let domain = Domain {
        lo: DVec3::ZERO,
        hi: DVec3::splat(l),
        periodic: [true; 3],
    };
    let h = 1.0 / 3.0;
    let kernel = Kernel::new(Dim::Three, h);
    let mut kinds = KindTable::new();
    let k = kinds.add(Kind::fluid(1.0, 1.0)).unwrap();
    kinds.set_interaction(k, k, 0.01).unwrap();
    let phys = Physics {
        kernel,
        pair: PairForce::new(kernel.support()),
        eos: FRACTURE.eos(Default::default()),
        kinds,
        gravity: DVec3::ZERO,
        beta_max: 1.5,
        lanes: Lanes::detect(),
        boundary_floor: f64::NEG_INFINITY,
    };
    let spec = GridSpec::with_reach(&domain, Dim::Three, 3.0 * h, 2).unwrap();
    let mut pos = jittered_lattice(side, dx);
    let n = pos.len();
    let mut cell_of = vec![0u32; n];
    let mut order = vec![0u32; n];
    let mut cell_start = vec![0u32; spec.cells() + 1];
    let ids: Vec<u32> = (0..n as u32).collect();
    let sort =
        |pos: &mut Vec<DVec3>, cell_of: &mut Vec<u32>, order: &mut Vec<u32>, cs: &mut Vec<u32>| {
            cell_pass(&spec, pos, 0, cell_of);
            sort_pass(&spec, cell_of, &ids, cs, order);
            permute(order, pos);
            permute(order, cell_of);
        };
    sort(&mut pos, &mut cell_of, &mut order, &mut cell_start);
    let kind = vec![0u8; n];
    let vel = vec![DVec3::ZERO; n];
    let wall_d = vec![f64::INFINITY; n];
    let (mut rho, mut pres, mut inv_rho) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut acc = vec![DVec3::ZERO; n];
    let blocks = blocks(&spec);

    let mut group = c.benchmark_group("core_passes_3d_20k_serial");
    group.throughput(Throughput::Elements(n as u64));
    group.sample_size(10);
    group.bench_function("cell_sort", |b| {
        b.iter(|| sort(&mut pos, &mut cell_of, &mut order, &mut cell_start))
    });
    let view = GridView {
        spec,
        cell_start: &cell_start,
        cell_of: &cell_of,
    };
    let density = |rho: &mut [f64], pres: &mut [f64], inv_rho: &mut [f64]| {
        passes::density_init(&phys, &kind, 0, rho);
        // SAFETY: the blocks run one after the other on this thread.
        let shared = unsafe { Shared::new(rho) };
        // The pass on its own keeps no hit masks (the whole step above does).
        let mut none: [u8; 0] = [];
        // SAFETY: empty.
        let bytes = unsafe { Shared::new(&mut none[..]) };
        let marks = passes::MarksOut {
            bytes: &bytes,
            per: 0,
        };
        for color in 0..Blocks::COLORS {
            for t in 0..blocks.in_color(color) {
                let block = blocks.block(color, t);
                passes::density_block(&phys, &view, &pos, &kind, block, &shared, &marks, None);
            }
        }
        passes::pressure(&phys, rho, &kind, 0, pres, inv_rho);
    };
    group.bench_function("density", |b| {
        b.iter(|| density(&mut rho, &mut pres, &mut inv_rho))
    });
    density(&mut rho, &mut pres, &mut inv_rho);
    let inp = ForceInputs {
        pos: &pos,
        vel: &vel,
        inv_rho: &inv_rho,
        pres: &pres,
        kind: &kind,
        wall_d: &wall_d,
        marks: &[],
        marks_per: 0,
    };
    group.bench_function("forces", |b| {
        b.iter(|| {
            acc.fill(DVec3::ZERO);
            // SAFETY: the blocks run one after the other on this thread.
            let shared = unsafe { Shared::new(&mut acc) };
            for color in 0..Blocks::COLORS {
                for t in 0..blocks.in_color(color) {
                    passes::forces_block::<false>(
                        &phys,
                        &view,
                        &inp,
                        blocks.block(color, t),
                        &shared,
                        None,
                    );
                }
            }
            passes::forces_finish(&phys, &kind, 0, &mut acc);
        })
    });
    group.finish();
}

criterion_group!(benches, step, passes);
criterion_main!(benches);
