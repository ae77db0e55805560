//! `meniscus bench`: the speed of a full step on a periodic box of liquid.
//!
//! The box holds a jittered simple-cubic (3D) or square (2D) lattice whose spacing gives `K`
//! neighbours on average (`n = (K + 1) / (4π/3)` per unit volume, `(K + 1)/π` per unit area,
//! support 1), with the model's full physics: van der Waals EOS \[10\], Morris viscosity
//! η = 1 \[8\], pairwise forces s = 0.01 \[11\]. The EOS is one for which that density is a
//! stable liquid: MODEL.md's fracture set (liquid near 38 per unit volume, about 160
//! neighbours) for `K < 200`, its drop set (near 62, about 260) above. A step is everything
//! a normal step does: drift, cells and sort, density, forces, kick, the finite check.
//!
//! Pass shares come from a timing wrapper around the executor: core calls it once per pass,
//! in a fixed order (drift, cells, density, forces, kick); the rest of the step (the serial
//! counting sort and the finite check) is `other`.

use meniscus_core::exec::{Chunk, Executor};
use meniscus_core::params::{DROP, FRACTURE};
use meniscus_core::prelude::*;
use std::cell::RefCell;
use std::time::{Duration, Instant};

use crate::comm::Comm as _;
use crate::exec::AnyExecutor;
use crate::run::storage::HostStorage;
use meniscus_core::storage::Buffers;

/// What to measure.
#[derive(Clone, Copy, Debug)]
pub struct BenchSetup {
    /// 2D or 3D.
    pub dim: Dim,
    /// About this many particles.
    pub particles: usize,
    /// Mean neighbours wanted.
    pub neighbors: f64,
    /// Timed steps.
    pub steps: u64,
    /// Threads (0: all cores).
    pub threads: usize,
    /// The lanes of the pair passes (`meniscus_core::simd`): `Lanes::detect()` normally.
    pub lanes: meniscus_core::Lanes,
    /// The pair lists' skin, a length (0: search the cells at every step; `h` is 1/3).
    pub skin: f64,
}

/// What was measured.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchResult {
    /// Particles.
    pub particles: usize,
    /// Threads used.
    pub threads: usize,
    /// Timed steps.
    pub steps: u64,
    /// Particle-steps per second over the timed steps.
    pub particle_steps_per_s: f64,
    /// Mean neighbours per particle (pairs within the support, self excluded).
    pub neighbors_measured: f64,
    /// Peak resident memory over the particle count.
    pub bytes_per_particle: f64,
    /// Share of the step's time per pass.
    pub passes: Vec<(String, f64)>,
    /// Which parameter set's EOS was used.
    pub eos: String,
    /// The lanes the pair passes ran on: `scalar`, `avx2` or `avx2+avx512`.
    pub lanes: String,
    /// The pair lists' skin, a length (0: none).
    pub skin: f64,
    /// The smoothing length `h` of the box (the skin over it is the skin in units of h).
    pub h: f64,
    /// Pair lists built over the timed steps.
    pub list_builds: u64,
    /// A step that rebuilds its pair list, in mean timed steps (0 without lists).
    pub rebuild_cost: f64,
    /// Whether a pair list outgrew its storage, which turned the lists off.
    pub lists_overflowed: bool,
}

struct Timed<'a> {
    inner: &'a AnyExecutor,
    calls: RefCell<Vec<Duration>>,
}

// SAFETY: delegates every call unchanged to `AnyExecutor`, which keeps the contract; the
// timing around the calls touches no particle data.
#[allow(unsafe_code)]
unsafe impl Executor for Timed<'_> {
    fn run<C: Chunk, F: Fn(usize, C) + Sync>(&self, data: C, f: F) {
        let t = Instant::now();
        self.inner.run(data, f);
        self.calls.borrow_mut().push(t.elapsed());
    }

    fn run_tasks<F: Fn(usize) + Sync>(&self, count: usize, f: F) {
        let t = Instant::now();
        self.inner.run_tasks(count, f);
        self.calls.borrow_mut().push(t.elapsed());
    }
}

/// The executor calls of one step without no-slip walls, in order, grouped by pass: drift;
/// the pair list's check (positions in the build's images, moved half the skin?); cells;
/// the pair list (counts, entries); density (self term, 6 colors of pair blocks, pressure);
/// forces (zero, 6 colors, gravity); kick (and the finite check).
const PASSES: [(&str, usize); 7] = [
    ("drift", 1),
    ("list check", 1),
    ("cells", 1),
    ("lists", 2),
    ("density", 8),
    ("forces", 8),
    ("kick", 1),
];

/// Peak resident set size in bytes (Linux `VmHWM`), if known.
pub fn peak_rss() -> Option<usize> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: usize = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The benchmark's box: its config, its particles (positions; one fluid kind) and the
/// name of the EOS set.
fn bench_box(setup: &BenchSetup) -> (Config, Vec<DVec3>, &'static str) {
    let (config, _) = bench_shape(setup);
    let (m, dx, eos_name) = bench_grid(setup);
    let dim = setup.dim;
    let mut rng = crate::rng::SplitMix64::new(7);
    let nz = if dim == Dim::Three { m } else { 1 };
    let mut pos = Vec::with_capacity(m * m * nz);
    for k in 0..nz {
        for j in 0..m {
            for i in 0..m {
                let mut p = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * dx;
                for a in 0..dim.count() {
                    p[a] += 0.1 * dx * (meniscus_core::placement::uniform(&mut rng) - 0.5);
                }
                if dim == Dim::Two {
                    p.z = 0.0;
                }
                pos.push(p);
            }
        }
    }
    (config, pos, eos_name)
}

/// The benchmark box's config and particle count, without its particles.
fn bench_shape(setup: &BenchSetup) -> (Config, usize) {
    let (m, dx, _) = bench_grid(setup);
    let dim = setup.dim;
    let side = m as f64 * dx;
    let hi = match dim {
        Dim::Two => DVec3::new(side, side, 0.0),
        Dim::Three => DVec3::splat(side),
    };
    let set = if setup.neighbors < 200.0 {
        FRACTURE
    } else {
        DROP
    };
    let mut config = Config::periodic_box(dim, DVec3::ZERO, hi);
    config.eos = set.eos(Default::default());
    let nz = if dim == Dim::Three { m } else { 1 };
    (config, m * m * nz)
}

/// The lattice: points per axis, spacing and the EOS set's name.
fn bench_grid(setup: &BenchSetup) -> (usize, f64, &'static str) {
    let dim = setup.dim;
    let density = match dim {
        Dim::Two => (setup.neighbors + 1.0) / core::f64::consts::PI,
        Dim::Three => (setup.neighbors + 1.0) / (4.0 / 3.0 * core::f64::consts::PI),
    };
    let dx = match dim {
        Dim::Two => 1.0 / density.sqrt(),
        Dim::Three => 1.0 / density.cbrt(),
    };
    let per_axis = match dim {
        Dim::Two => (setup.particles as f64).sqrt(),
        Dim::Three => (setup.particles as f64).cbrt(),
    };
    // At least three supports per periodic axis, and three of the pair lists' reach (the
    // support 1 (3h with h = 1/3) and the skin, a length).
    let least = 3.0 * (1.0 + setup.skin);
    let m = (per_axis.round() as usize).max((least / dx).ceil() as usize);
    let eos_name = if setup.neighbors < 200.0 {
        "fracture"
    } else {
        "drop"
    };
    (m, dx, eos_name)
}

/// The benchmark's simulation over `storage`: `pos` of one fluid kind (η = 1, s = 0.01).
fn bench_sim<'a>(
    config: Config,
    storage: &'a mut HostStorage,
    pos: &[DVec3],
    lanes: meniscus_core::Lanes,
) -> Simulation<meniscus_core::storage::Buffers<'a>> {
    let mut sim = Simulation::new(config, storage.buffers()).expect("benchmark box is valid");
    sim.set_lanes(lanes);
    let fluid = sim.add_kind(Kind::fluid(1.0, 1.0)).expect("one kind");
    sim.set_interaction(fluid, fluid, 0.01).expect("finite");
    for &p in pos {
        sim.add_particle(Particle::at_rest(p, fluid))
            .expect("within capacity");
    }
    sim
}

/// About the bytes the benchmark's box holds resident and lends to its pair lists, from
/// the setup alone (before anything is allocated): the particles' positions, the core's
/// buffers and hit-mask scratch, the cells and, with a skin, the lists' positions,
/// densities and entries.
pub fn memory_estimate(setup: &BenchSetup) -> (f64, f64) {
    let (config, n) = bench_shape(setup);
    let cells = config.validate().map_or(0, |spec| spec.cells() + 1) as f64;
    let n = n as f64;
    let mut resident = n
        * (std::mem::size_of::<DVec3>()
            + Buffers::BYTES_PER_PARTICLE
            + Buffers::PAIR_MARKS_PER_PARTICLE) as f64
        + cells * Buffers::BYTES_PER_CELL as f64;
    let mut lent = 0.0;
    let skin = setup.skin;
    if skin > 0.0 {
        resident += n * (2 * std::mem::size_of::<DVec3>() + 8) as f64;
        let per =
            Buffers::pair_list_words_per_particle(setup.dim, setup.neighbors, skin, 3.0 * config.h);
        lent = n * (per * 4) as f64;
    }
    (resident, lent)
}

/// Refuses a setup whose [`memory_estimate`] is past what the machine has
/// ([`crate::memory::shortfall`]), naming the options and the estimate.
pub fn check_memory(setup: &BenchSetup) -> Result<(), crate::error::HostError> {
    let (resident, lent) = memory_estimate(setup);
    match crate::memory::shortfall(resident, lent) {
        None => Ok(()),
        Some(what) => Err(crate::error::HostError::Memory(format!(
            "--particles {} with --neighbors {} needs {what}: give fewer --particles, fewer \
             --neighbors or a smaller --skin-length",
            setup.particles, setup.neighbors
        ))),
    }
}

/// Runs the benchmark.
pub fn run(setup: BenchSetup) -> Result<BenchResult, crate::error::HostError> {
    check_memory(&setup)?;
    let ex = AnyExecutor::with_threads(setup.threads)?;
    let dim = setup.dim;
    let (config, pos, eos_name) = bench_box(&setup);
    let n = pos.len();
    let mut storage = HostStorage::for_config(&config, n).expect("benchmark box is valid");
    let skin = setup.skin;
    if skin > 0.0 {
        let per = Buffers::pair_list_words_per_particle(dim, setup.neighbors, skin, 3.0 * config.h);
        storage = storage.with_pair_list(per);
    }
    let mut sim = bench_sim(config, &mut storage, &pos, setup.lanes);
    if skin > 0.0 {
        sim.set_pair_list_skin(skin).map_err(|e| {
            crate::error::HostError::Core(format!("--skin-length {}: {e}", setup.skin))
        })?;
    }
    drop(pos);
    sim.evaluate(&ex);
    let dt = 0.5 * sim.stable_dt().dt();
    sim.set_dt(dt).expect("positive");
    for _ in 0..2 {
        sim.step_with(&ex).expect("stable warm-up");
    }
    let timed = Timed {
        inner: &ex,
        calls: RefCell::new(Vec::new()),
    };
    let per_step: usize = PASSES.iter().map(|p| p.1).sum();
    let builds = sim.pair_list_builds();
    let mut calls = Vec::with_capacity(per_step * setup.steps as usize);
    let start = Instant::now();
    for _ in 0..setup.steps {
        sim.step_with(&timed).expect("stable benchmark");
        // The passes a step did not run count as zero: one that reuses its pair list sorts
        // and lists nothing; one without lists has no check and lists nothing; one whose
        // list outgrew its storage counted its entries and filled none.
        let mut step = timed.calls.take();
        let listing = sim.pair_list_skin() > 0.0;
        if step.len() + 3 == per_step && listing {
            step.splice(2..2, [Duration::ZERO; 3]);
        } else if step.len() + 3 == per_step {
            step.insert(1, Duration::ZERO);
            step.splice(3..3, [Duration::ZERO; 2]);
        } else if step.len() + 1 == per_step && sim.pair_list_overflowed() {
            step.insert(4, Duration::ZERO);
        }
        if step.len() != per_step {
            return Err(crate::error::HostError::Core(format!(
                "bench: {} executor calls in a step where the passes make {per_step}",
                step.len()
            )));
        }
        calls.extend(step);
    }
    let total = start.elapsed();
    let builds = sim.pair_list_builds() - builds;
    // The run's peak, before the independent neighbour count below allocates its bins.
    let peak = peak_rss();
    // With lists: the cost of a step that rebuilds its list, in steps that reuse it (the
    // timed steps of a box at rest rarely rebuild; a flowing liquid does every few steps).
    let overflowed = sim.pair_list_overflowed();
    let rebuild_cost = if skin > 0.0 && !overflowed {
        let mean = total.as_secs_f64() / setup.steps as f64;
        sim.set_pair_list_skin(skin).expect("the same skin");
        let t = Instant::now();
        sim.step_with(&ex).expect("stable benchmark");
        t.elapsed().as_secs_f64() / mean
    } else {
        0.0
    };
    let mut per = [Duration::ZERO; PASSES.len()];
    for step in calls.chunks(per_step) {
        let mut k = 0;
        for (slot, &(_, count)) in per.iter_mut().zip(&PASSES) {
            *slot += step[k..k + count].iter().sum::<Duration>();
            k += count;
        }
    }
    let mut passes: Vec<(String, f64)> = PASSES
        .iter()
        .zip(per)
        .map(|(&(n, _), d)| (n.to_string(), d.as_secs_f64() / total.as_secs_f64()))
        .collect();
    let other = 1.0 - passes.iter().map(|p| p.1).sum::<f64>();
    passes.push(("other (sort, list builds, checks)".into(), other.max(0.0)));
    let neighbors = count_neighbors(sim.positions(), &sim.config().domain, dim);
    Ok(BenchResult {
        particles: n,
        threads: ex.threads(),
        steps: setup.steps,
        particle_steps_per_s: (n as f64 * setup.steps as f64) / total.as_secs_f64(),
        neighbors_measured: neighbors,
        bytes_per_particle: peak.map(|b| b as f64 / n as f64).unwrap_or(f64::NAN),
        passes,
        eos: eos_name.to_string(),
        lanes: setup.lanes.name().to_string(),
        skin: setup.skin,
        h: config.h,
        list_builds: builds,
        rebuild_cost,
        lists_overflowed: overflowed,
    })
}

/// Mean number of partners within the support (1), self excluded, by an independent binning.
pub fn count_neighbors(pos: &[DVec3], domain: &Domain, dim: Dim) -> f64 {
    let size = domain.size();
    let cells: Vec<usize> = (0..3)
        .map(|a| {
            if a < dim.count() {
                (size[a].floor() as usize).max(1)
            } else {
                1
            }
        })
        .collect();
    let idx = |p: DVec3| -> [usize; 3] {
        let mut c = [0usize; 3];
        for a in 0..dim.count() {
            let f = ((p[a] - domain.lo[a]) / size[a] * cells[a] as f64).floor() as isize;
            c[a] = f.rem_euclid(cells[a] as isize) as usize;
        }
        c
    };
    let mut bins: Vec<Vec<usize>> = vec![Vec::new(); cells[0] * cells[1] * cells[2]];
    let flat = |c: [usize; 3]| (c[2] * cells[1] + c[1]) * cells[0] + c[0];
    for (i, p) in pos.iter().enumerate() {
        bins[flat(idx(*p))].push(i);
    }
    let mut pairs = 0usize;
    let range = |a: usize| -> Vec<isize> {
        if a < dim.count() {
            if cells[a] >= 3 {
                vec![-1, 0, 1]
            } else {
                (0..cells[a] as isize).collect()
            }
        } else {
            vec![0]
        }
    };
    for (i, p) in pos.iter().enumerate() {
        let c = idx(*p);
        for dz in range(2) {
            for dy in range(1) {
                for dxx in range(0) {
                    let mut q = c;
                    for (a, d) in [(0usize, dxx), (1, dy), (2, dz)] {
                        if a < dim.count() {
                            q[a] = if cells[a] >= 3 {
                                (c[a] as isize + d).rem_euclid(cells[a] as isize) as usize
                            } else {
                                d as usize
                            };
                        }
                    }
                    for &j in &bins[flat(q)] {
                        if j != i && domain.min_image(*p, pos[j]).length_squared() < 1.0 {
                            pairs += 1;
                        }
                    }
                }
            }
        }
    }
    pairs as f64 / pos.len().max(1) as f64
}

/// What one rank of a decomposed benchmark measured ([`run_ranked`]).
#[derive(Clone, Debug, serde::Serialize)]
pub struct RankedResult {
    /// Particles in the whole box.
    pub particles: usize,
    /// Ranks.
    pub ranks: usize,
    /// Threads per rank.
    pub threads: usize,
    /// Timed steps.
    pub steps: u64,
    /// Particle-steps per second of the whole box over the timed steps.
    pub particle_steps_per_s: f64,
    /// Per rank: the share of the step's wall time spent in communication calls
    /// (exchanges and reductions, waiting for the slower ranks included).
    pub comm_share: Vec<f64>,
    /// Per rank: bytes sent per step.
    pub bytes_per_step: Vec<f64>,
    /// Per rank: owned particles and ghosts at the end.
    pub owned: Vec<usize>,
    /// Per rank: ghosts in the last evaluation.
    pub ghosts: Vec<usize>,
}

/// A transport that times its calls.
struct TimedComm<'c> {
    inner: &'c mut dyn crate::comm::Comm,
    spent: Duration,
}

impl TimedComm<'_> {
    fn time<T>(&mut self, f: impl FnOnce(&mut dyn crate::comm::Comm) -> T) -> T {
        let t = Instant::now();
        let r = f(&mut *self.inner);
        self.spent += t.elapsed();
        r
    }
}

impl crate::comm::Comm for TimedComm<'_> {
    fn rank(&self) -> usize {
        self.inner.rank()
    }
    fn size(&self) -> usize {
        self.inner.size()
    }
    fn exchange(&mut self, o: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>, crate::comm::CommError> {
        self.time(|c| c.exchange(o))
    }
    fn all_gather(&mut self, b: &[u8]) -> Result<Vec<Vec<u8>>, crate::comm::CommError> {
        self.time(|c| c.all_gather(b))
    }
    fn sum_f64(&mut self, v: &mut [f64]) -> Result<(), crate::comm::CommError> {
        self.time(|c| c.sum_f64(v))
    }
    fn max_f64(&mut self, v: &mut [f64]) -> Result<(), crate::comm::CommError> {
        self.time(|c| c.max_f64(v))
    }
    fn sum_u64(&mut self, v: &mut [u64]) -> Result<(), crate::comm::CommError> {
        self.time(|c| c.sum_u64(v))
    }
    fn broadcast(&mut self, root: usize, b: &mut Vec<u8>) -> Result<(), crate::comm::CommError> {
        self.time(|c| c.broadcast(root, b))
    }
    fn barrier(&mut self) -> Result<(), crate::comm::CommError> {
        self.time(|c| c.barrier())
    }
    fn abort(&mut self, message: &str) -> crate::comm::CommError {
        self.inner.abort(message)
    }
    fn bytes_sent(&self) -> u64 {
        self.inner.bytes_sent()
    }
}

/// The benchmark on the ranks of `comm` (every rank calls it with the same setup): the same
/// box, cut into even bricks ([`crate::decomp`]), each rank stepping its part on
/// `setup.threads` threads. Reports the whole box's speed and, per rank, the share of time in
/// communication and the bytes sent per step.
pub fn run_ranked(
    setup: BenchSetup,
    comm: &mut dyn crate::comm::Comm,
) -> Result<RankedResult, crate::error::HostError> {
    use crate::decomp::{Bricks, Rank};
    check_memory(&setup)?;
    let ex = AnyExecutor::with_threads(setup.threads)?;
    let (config, pos, _) = bench_box(&setup);
    let n = pos.len();
    let ranks = comm.size();
    let bricks = Bricks::even(&config.domain, config.dim, ranks);
    let me = comm.rank();
    // Ids are global: particle k of the whole box is id k on whichever rank holds it.
    let (ids, mine): (Vec<u32>, Vec<DVec3>) = pos
        .iter()
        .enumerate()
        .filter(|(_, &p)| bricks.owner(p) == me)
        .map(|(k, &p)| (k as u32, p))
        .unzip();
    drop(pos);
    let mut timed = TimedComm {
        inner: comm,
        spent: Duration::ZERO,
    };
    let reach = 3.0 * config.h;
    let mut rank = Rank::new(&mut timed, bricks, reach)?;
    // Room for the rank's own, its ghosts and arrivals (a slab's ghosts on both sides).
    let room = mine.len() + n.min(mine.len() + 4 * n / ranks.max(1));
    let mut storage = HostStorage::for_config(&config, room)
        .map_err(|e| crate::error::HostError::Core(e.to_string()))?;
    let mut sim = bench_sim(config, &mut storage, &mine, setup.lanes);
    sim.restore(&meniscus_core::Restore {
        ids: &ids,
        next_id: n as u32,
        time: 0.0,
        steps: 0,
        accelerations: None,
        pair_list: meniscus_core::SavedPairList::Off,
    })
    .map_err(|e| crate::error::HostError::Core(e.to_string()))?;
    let step_err = |e: crate::decomp::DecompError| crate::error::HostError::Core(e.to_string());
    rank.evaluate(&mut sim, &ex).map_err(step_err)?;
    let dt = 0.5 * rank.stable_dt(&sim)?;
    sim.set_dt(dt)
        .map_err(|e| crate::error::HostError::Core(e.to_string()))?;
    for _ in 0..2 {
        rank.step(&mut sim, &ex).map_err(step_err)?;
    }
    rank.comm().barrier()?;
    let (sent0, spent0) = (rank.comm().bytes_sent(), rank.comm().spent);
    let start = Instant::now();
    for _ in 0..setup.steps {
        rank.step(&mut sim, &ex).map_err(step_err)?;
    }
    rank.comm().barrier()?;
    let total = start.elapsed().as_secs_f64();
    let sent = (rank.comm().bytes_sent() - sent0) as f64 / setup.steps.max(1) as f64;
    let share = (rank.comm().spent - spent0).as_secs_f64() / total;
    let ghosts = rank.ghost_count();
    let owned = sim.len();
    let c = rank.comm();
    let mut per = vec![0.0; 3 * ranks];
    per[me] = share;
    per[ranks + me] = sent;
    per[2 * ranks + me] = owned as f64;
    c.sum_f64(&mut per)?;
    let mut gh = vec![0u64; ranks];
    gh[me] = ghosts as u64;
    c.sum_u64(&mut gh)?;
    Ok(RankedResult {
        particles: n,
        ranks,
        threads: ex.threads(),
        steps: setup.steps,
        particle_steps_per_s: n as f64 * setup.steps as f64 / total,
        comm_share: per[..ranks].to_vec(),
        bytes_per_step: per[ranks..2 * ranks].to_vec(),
        owned: per[2 * ranks..].iter().map(|&x| x as usize).collect(),
        ghosts: gh.iter().map(|&g| g as usize).collect(),
    })
}
