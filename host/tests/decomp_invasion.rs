//! The fracture invasion on several ranks (`meniscus::run::run_on` over the in-process
//! transport): a short quickstart invasion (wetting walls, so fluid bounces at the
//! reflecting surfaces on every rank, and the pool's particles are added) run
//! in one process and on 2 and 4 ranks ends in the same checkpoint, bit for bit (particles
//! by id, the random generator and the books), writes the same `invasion.csv` byte for byte
//! and writes its snapshot as one piece per rank with a `.pvtu` listed in `invasion.pvd`; a
//! two-fluid run on a square footprint (the built-in displacement, shortened: the resident
//! fluid leaves through the sink, and 4 ranks cut the pool in two) agrees too; a run stopped on 4 ranks resumes on 2, one stopped on 2 resumes in one process, and
//! both still end bitwise equal.

mod common;

use common::ranks::{on_ranks, opts, start};

use meniscus::run::checkpoint::Checkpoint;
use meniscus::run::{run, Start};
use meniscus::scenario::{builtin, with_overrides};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The quickstart shortened: 30 relaxation steps, 300 invasion steps, a row every 10 steps,
/// a checkpoint every 50, pictures and snapshots at steps 0 and 300; wetting walls
/// (`s_fb = 0.02`) that the fluid bounces at; no pair lists (decomposed runs
/// keep none, so the one-process reference searches the cells at every step too).
const SETS: &[&str] = &[
    "invasion.skin=0",
    "phases.relax.steps=30",
    "phases.invade.steps=300",
    "phases.invade.observers.fronts.every=10",
    "phases.invade.observers.diagnostics.every=10",
    "invasion.checkpoint_every=50",
    "phases.invade.observers.pictures.steps=[0, 300]",
    "phases.invade.observers.snapshots.steps=[0, 300]",
    "invasion.fluid.boundary=0.02",
];

fn scenario(name: &str, extra: &[&str]) -> String {
    let sets: Vec<String> = SETS.iter().chain(extra).map(|s| s.to_string()).collect();
    with_overrides(builtin::text(name).unwrap(), &sets).unwrap()
}

/// The final checkpoint: its particles by id (position, velocity, acceleration bits and
/// kind), the next id, the phase and step, the protocol's named state (the random
/// generators and every operator's counters, as saved), and its snapshot list as (time
/// bits, step): a decomposed run's snapshot is a `.pvtu`, one process's a `.vtu`.
#[derive(Debug, PartialEq)]
struct Final {
    particles: BTreeMap<u32, (Vec<u64>, u8)>,
    next_id: u32,
    phase_step: (u32, u64),
    books: Vec<u8>,
    snapshots: Vec<(u64, u64)>,
}

fn final_state(dir: &Path) -> Final {
    let ck = Checkpoint::read(&dir.join("checkpoint.bin")).unwrap();
    let s = ck.state;
    let acc = s
        .acc
        .unwrap_or_else(|| vec![meniscus_core::DVec3::NAN; s.pos.len()]);
    let particles = (0..s.pos.len())
        .map(|i| {
            let bits = [s.pos[i], s.vel[i], acc[i]]
                .iter()
                .flat_map(|v| v.to_array())
                .map(f64::to_bits)
                .collect();
            (s.id[i], (bits, s.kind[i]))
        })
        .collect();
    Final {
        particles,
        next_id: s.next_id,
        phase_step: (ck.phase, s.steps),
        books: ck.protocol.clone(),
        snapshots: ck
            .snapshots
            .iter()
            .map(|&(t, s)| (t.to_bits(), s))
            .collect(),
    }
}

fn dir(name: &str) -> PathBuf {
    common::temp_dir(&format!("decomp-invasion-{name}"))
}

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The column `name` of `invasion.csv`.
fn column(csv: &str, name: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let c = header.iter().position(|h| *h == name).unwrap();
    lines
        .map(|l| l.split(',').nth(c).unwrap().parse().unwrap())
        .collect()
}

/// `diagnostics.csv` of two runs: the same rows; steps and counts equal, the sums of
/// energies and momenta (taken in rank order) within 1e-12 relative.
fn same_diagnostics(a: &Path, b: &Path) {
    let rows = |d: &Path| -> Vec<Vec<String>> {
        read(d, "diagnostics.csv")
            .lines()
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect()
    };
    let (x, y) = (rows(a), rows(b));
    assert_eq!(x.len(), y.len(), "diagnostics rows");
    assert_eq!(x[0], y[0], "header");
    for (p, q) in x.iter().zip(&y).skip(1) {
        assert_eq!(p[..3], q[..3], "time, step, dt");
        for (u, v) in p[3..].iter().zip(&q[3..]) {
            let (u, v): (f64, f64) = (u.parse().unwrap(), v.parse().unwrap());
            assert!(
                (u - v).abs() <= 1e-12 * u.abs().max(v.abs()).max(1e-300),
                "{u} vs {v}"
            );
        }
    }
}

#[test]
fn an_invasion_on_two_and_four_ranks_ends_bitwise_as_one_process() {
    let text = scenario("quickstart", &[]);
    let one = dir("one");
    let t = std::time::Instant::now();
    let single = run(start(&text), &opts(&one, None)).unwrap();
    eprintln!(
        "one process: {:.1} s, {} particles at the end",
        t.elapsed().as_secs_f64(),
        single.particles
    );
    let reference = final_state(&one);
    let csv = read(&one, "invasion.csv");
    // Every operator acted: fluid went into the pool and bounced at the walls.
    let (inflow, bounced) = (column(&csv, "inflow"), column(&csv, "bounced"));
    assert!(*bounced.last().unwrap() > 0.0, "{csv}");
    assert!(*inflow.last().unwrap() > 0.0, "{csv}");
    assert_eq!(column(&csv, "step").len(), 31, "{csv}");
    for ranks in [2, 4] {
        let d = dir(&format!("r{ranks}"));
        let t = std::time::Instant::now();
        for r in on_ranks(ranks, &d, || start(&text), None) {
            let r = r.unwrap();
            assert!(!r.interrupted && r.steps == 300, "{r:?}");
            assert_eq!(r.particles, single.particles, "every rank: the whole count");
            assert_eq!(r.detail, single.detail, "every rank: the same summary");
        }
        eprintln!("{ranks} ranks: {:.1} s", t.elapsed().as_secs_f64());
        assert!(
            final_state(&d) == reference,
            "{ranks} ranks: the final state"
        );
        // Every column of invasion.csv is a count or made from counts: byte for byte.
        assert_eq!(read(&d, "invasion.csv"), csv, "{ranks} ranks: invasion.csv");
        same_diagnostics(&one, &d);
        // The snapshot: a piece per rank and the .pvtu naming them, listed in the .pvd.
        for step in ["00000000", "00000300"] {
            let pvtu = read(&d, &format!("snapshots/quickstart_{step}.pvtu"));
            for r in 0..ranks {
                let piece = format!("quickstart_{step}_r{r}.vtu");
                assert!(pvtu.contains(&format!("Source=\"{piece}\"")), "{pvtu}");
                assert!(d.join("snapshots").join(&piece).is_file(), "{piece}");
            }
            let pvd = read(&d, "quickstart.pvd");
            assert!(
                pvd.contains(&format!("snapshots/quickstart_{step}.pvtu")),
                "{pvd}"
            );
        }
        for f in [
            "aperture.png",
            "figure.png",
            "pictures/quickstart_00000300_xz.png",
            "pictures/quickstart_00000000_views.png",
        ] {
            assert!(d.join(f).is_file(), "{ranks} ranks: no {f}");
        }
        let _ = std::fs::remove_dir_all(&d);
    }
    let _ = std::fs::remove_dir_all(&one);
}

#[test]
fn a_two_fluid_invasion_with_outflow_and_a_pool_across_ranks_agrees_on_four_ranks() {
    // A square 6 x 6 footprint: 4 ranks cut it 2 x 2, so the pool (x < 1) lies in two
    // bricks and its draws, removals and additions are shared by two ranks. The resident
    // fluid fills the fracture up to the sink and leaves through it from the first steps.
    let domain = meniscus_core::domain::Domain {
        lo: meniscus_core::DVec3::ZERO,
        hi: meniscus_core::DVec3::splat(6.0),
        periodic: [false, true, false],
    };
    let bricks = meniscus::decomp::Bricks::even(&domain, meniscus_core::domain::Dim::Three, 4);
    assert_eq!(bricks.shape(), [2, 2]);
    let text = scenario(
        "fracture-displacement-reduced",
        &[
            "phases.invade.steps=200",
            "phases.relax.steps=40",
            "phases.invade.observers.pictures.steps=[]",
            "phases.invade.observers.snapshots.steps=[]",
            "invasion.fracture.lx=6.0",
            "invasion.fracture.ly=6.0",
        ],
    );
    let one = dir("two-one");
    run(start(&text), &opts(&one, None)).unwrap();
    let csv = read(&one, "invasion.csv");
    assert!(
        *column(&csv, "outflow_resident").last().unwrap() > 0.0,
        "{csv}"
    );
    assert!(*column(&csv, "inflow").last().unwrap() > 0.0, "{csv}");
    let d = dir("two-r4");
    for r in on_ranks(4, &d, || start(&text), None) {
        assert!(!r.unwrap().interrupted);
    }
    assert!(
        final_state(&d) == final_state(&one),
        "4 ranks: the final state"
    );
    assert_eq!(read(&d, "invasion.csv"), csv);
    let _ = std::fs::remove_dir_all(&d);
    let _ = std::fs::remove_dir_all(&one);
}

#[test]
fn an_invasion_stopped_on_four_ranks_resumes_on_two_and_ends_the_same() {
    let text = scenario("quickstart", &[]);
    let one = dir("ref");
    run(start(&text), &opts(&one, None)).unwrap();
    let reference = final_state(&one);
    // Stopped in the invasion off the checkpoint cadence (the stop writes one).
    let d = dir("4to2");
    for r in on_ranks(4, &d, || start(&text), Some((1, 170))) {
        let r = r.unwrap();
        assert!(r.interrupted && r.steps == 170, "{r:?}");
    }
    let ck = d.join("checkpoint.bin");
    for r in on_ranks(2, &d, || Start::Resume(ck.clone()), None) {
        assert!(!r.unwrap().interrupted);
    }
    assert!(final_state(&d) == reference, "4 ranks, then 2");
    assert_eq!(read(&d, "invasion.csv"), read(&one, "invasion.csv"));
    // The collection lists the 4-rank snapshot of step 0 and the 2-rank one of step 300.
    let pvd = read(&d, "quickstart.pvd");
    assert!(
        pvd.contains("snapshots/quickstart_00000000.pvtu")
            && pvd.contains("snapshots/quickstart_00000300.pvtu"),
        "{pvd}"
    );
    let first = read(&d, "snapshots/quickstart_00000000.pvtu");
    assert!(first.contains("quickstart_00000000_r3.vtu"), "{first}");
    let last = read(&d, "snapshots/quickstart_00000300.pvtu");
    assert!(last.contains("quickstart_00000300_r1.vtu") && !last.contains("_r2.vtu"));
    // Stopped on 2 ranks, resumed in one process.
    let d1 = dir("2to1");
    for r in on_ranks(2, &d1, || start(&text), Some((1, 120))) {
        assert!(r.unwrap().interrupted);
    }
    run(Start::Resume(d1.join("checkpoint.bin")), &opts(&d1, None)).unwrap();
    assert!(final_state(&d1) == reference, "2 ranks, then one process");
    assert_eq!(read(&d1, "invasion.csv"), read(&one, "invasion.csv"));
    let _ = std::fs::remove_dir_all(&d1);
    let _ = std::fs::remove_dir_all(&d);
    let _ = std::fs::remove_dir_all(&one);
}

#[test]
fn a_composed_experiment_runs_its_phases_on_two_ranks_as_in_one_process() {
    // imbibition-slit shortened: its reservoir let go part-way (a phase that continues the
    // same particles on every rank), the operators and observers collective throughout.
    let sets: Vec<String> = [
        "phases[0].steps=30",
        "phases[1].steps=120",
        "phases[2].steps=80",
        "invasion.skin=0",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let text = with_overrides(builtin::text("imbibition-slit").unwrap(), &sets).unwrap();
    let one = dir("composed-one");
    run(start(&text), &opts(&one, None)).unwrap();
    let d = dir("composed-r2");
    for r in on_ranks(2, &d, || start(&text), None) {
        let r = r.unwrap();
        assert!(
            !r.interrupted && r.phase == "release" && r.steps == 200,
            "{r:?}"
        );
    }
    assert!(
        final_state(&d) == final_state(&one),
        "2 ranks: the final state"
    );
    assert_eq!(read(&d, "invasion.csv"), read(&one, "invasion.csv"));
    let _ = std::fs::remove_dir_all(&d);
    let _ = std::fs::remove_dir_all(&one);
}
