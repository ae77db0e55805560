//! The `meniscus` command: run, check and list scenarios (see `meniscus --help`).
//! With no arguments it runs the `quickstart` scenario (a small fracture invasion) into
//! `./out/quickstart/`.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use meniscus::run::interrupt::Interrupt;
use meniscus::run::progress::ProgressMode;
use meniscus::run::{RunOptions, Start};
use meniscus::scenario::ScenarioFile;
use std::path::PathBuf;
use std::process::ExitCode;

/// `println!` that ends the program quietly when stdout is closed early (`meniscus bench |
/// head`), where `println!` would panic; any other write error ends it with a message.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout(), $($t)*) {
            if e.kind() != std::io::ErrorKind::BrokenPipe {
                eprintln!("error: writing to stdout: {e}");
                std::process::exit(1);
            }
            std::process::exit(0);
        }
    }};
}

/// Pairwise-force SPH for unsaturated flow in rock fractures (Tartakovsky & Meakin 2005).
#[derive(Parser, Debug)]
#[command(name = "meniscus", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scenario file or built-in (default: quickstart, a small fracture invasion).
    Run {
        /// A scenario file or a built-in name.
        scenario: Option<String>,
        /// Output folder (default: ./out/NAME).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Threads (default: all cores; 1 runs the serial core).
        #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..=1024))]
        threads: u16,
        /// Continue from a checkpoint (the scenario inside it is used).
        #[arg(long, value_name = "CHECKPOINT")]
        resume: Option<PathBuf>,
        /// Plain log lines instead of a progress bar.
        #[arg(long)]
        plain: bool,
        /// Override a key of the scenario, as a dotted TOML path: `--set invasion.g=0.0001`,
        /// `--set time.end_time=20`, `--set kinds\[0\].viscosity=2` (repeatable; checked exactly
        /// like the file).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Clear the output folder first if it holds another run (a meniscus output folder
        /// only).
        #[arg(long)]
        force: bool,
    },
    /// Check a scenario file (or built-in) without running it.
    Check {
        /// A scenario file or a built-in name.
        file: String,
        /// Override a key, as for `meniscus run` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Make a self-affine fracture and write its aperture field (PNG, CSV, VTU).
    Fracture(meniscus::fracture::cli::FractureArgs),
    /// Compose the figure of an invasion run (its stages and its saturation and curvature
    /// against time), as the paper's Figs. 8-11, into DIR/figure.png.
    Figure {
        /// The run's output folder.
        dir: PathBuf,
        /// The title (default: the folder's name).
        #[arg(long)]
        title: Option<String>,
        /// Also draw the set-up of the run's scenario (the paper's Fig. 7) into
        /// DIR/setup.png.
        #[arg(long)]
        setup: bool,
    },
    /// Run the paper's fracture invasion experiment: an alias of `meniscus run` with the
    /// built-in `fracture-FLUID[-SCALE]` and its options as `--set` overrides.
    Invade(meniscus::fracture::cli::InvadeArgs),
    /// Run a validation study against theory: poiseuille, laplace, oscillation, contact-angle,
    /// contact-angle-3d, contact-angle-fracture, surface-tension-fracture, laplace-fracture,
    /// slit-dynamic-angle, slit-entry.
    Validate {
        /// The study.
        name: String,
        /// Output folder (default: ./out/validate/NAME).
        #[arg(long)]
        out: Option<PathBuf>,
        /// The small, 2D variant the test suite runs.
        #[arg(long)]
        quick: bool,
        /// Threads (default: all cores).
        #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..=1024))]
        threads: u16,
        /// Print one JSON object with the figures and the verdict.
        #[arg(long)]
        json: bool,
    },
    /// The capillary pressure-saturation curve of a `capillary` run (pc-slit, pc-rough) from
    /// its columns at rest, with van Genuchten and Brooks-Corey fits per branch, into
    /// DIR/retention.csv and DIR/retention_fit.csv.
    Retention {
        /// The run's output folder.
        dir: PathBuf,
        /// A stage is settled when its last two windows' saturations differ by less than
        /// this; only settled stages are fitted.
        #[arg(long, default_value_t = 0.01)]
        settle: f64,
        /// Bins this close to the reservoir or the far end are left out.
        #[arg(long, default_value_t = 1.0)]
        margin: f64,
    },
    /// Relative permeabilities of two fluids in layers: each `relperm-slit` run's fluxes
    /// over the single-phase flux of a `permeability-slit` run of the same fracture, against
    /// the local cubic law's layered share, with Corey fits; the points into --csv.
    Relperm {
        /// The single-phase run's output folder (permeability-slit).
        single: PathBuf,
        /// The two-fluid runs' folders (relperm-slit, each with its invasion.resident.below).
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// Where the points go.
        #[arg(long, default_value = meniscus::relperm::CSV)]
        csv: PathBuf,
    },
    /// Measure the speed of a full step on a periodic box of liquid.
    Bench {
        /// 2 or 3.
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(2..=3))]
        dim: u8,
        /// About this many particles.
        #[arg(long, default_value_t = 100_000, value_parser = clap::value_parser!(u64).range(1000..=50_000_000))]
        particles: u64,
        /// Mean neighbours per particle.
        #[arg(long, default_value_t = 150.0)]
        neighbors: f64,
        /// Timed steps (after two warm-up steps).
        #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
        steps: u64,
        /// Threads (default: all cores).
        #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..=1024))]
        threads: u16,
        /// The vector lanes of the pair passes: the widest this CPU has (auto), at most AVX2,
        /// or none. The results are the same bits; only the speed differs.
        #[arg(long, value_enum, default_value_t = LanesArg::Auto)]
        lanes: LanesArg,
        /// The pair lists' skin, a length (h = 1/3: the default 0.1 is 0.3 h), as
        /// `kernel.skin` and `invasion.skin` in a scenario: lists of partners within 3h + skin
        /// kept until a particle has moved half of it (0: search the cells at every step).
        #[arg(long, default_value_t = 0.1)]
        skin_length: f64,
        /// Refused: the skin in units of h, replaced by `--skin-length` (a length).
        #[arg(long, hide = true)]
        skin: Option<f64>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// List the built-in scenarios.
    Scenarios,
    /// Print a built-in scenario as TOML, to start a file from.
    Scenario {
        /// The built-in's name.
        name: String,
        /// An invasion with its phases, operators and observers written out as `[[phases]]`
        /// (what its `[invasion]` keys expand to: the same run, bit for bit).
        #[arg(long)]
        expanded: bool,
    },
}

/// `meniscus bench --lanes`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum LanesArg {
    /// The widest lanes this CPU has.
    Auto,
    /// AVX2 at most.
    Avx2,
    /// The scalar code.
    Scalar,
}

impl LanesArg {
    fn lanes(self) -> meniscus_core::Lanes {
        use meniscus_core::Lanes;
        match self {
            LanesArg::Auto => Lanes::detect(),
            LanesArg::Avx2 => Lanes::detect().at_most_avx2(),
            LanesArg::Scalar => Lanes::scalar(),
        }
    }
}

static INTERRUPT: Interrupt = Interrupt::new();

fn install_signals() {
    if let Err(e) = INTERRUPT.install() {
        meniscus::note!(
            "warning: Ctrl-C and SIGTERM cannot be caught ({e}); they will stop without a checkpoint"
        );
    }
}

/// What a scenario comes from: a file or built-in name (`meniscus invade` names one too).
enum Source {
    /// A file path or a built-in name.
    Named(String),
}

/// What `meniscus run` was given.
struct RunArgs {
    source: Option<Source>,
    out: Option<PathBuf>,
    threads: usize,
    resume: Option<PathBuf>,
    plain: bool,
    sets: Vec<String>,
    force: bool,
}

fn load(source: &Source, sets: &[String]) -> Result<ScenarioFile> {
    Ok(match source {
        Source::Named(n) => meniscus::load_scenario_with(n, sets)?,
    })
}

/// The ranks of this run: MPI's world when the process was started by an MPI launcher (and
/// built with the `mpi` feature), else one process.
enum Ranks {
    One(meniscus::comm::Single),
    #[cfg(feature = "mpi")]
    Mpi(meniscus::comm::Mpi),
}

impl Ranks {
    #[cfg(feature = "mpi")]
    fn start() -> Result<Self> {
        // OpenMPI, MPICH/Hydra and Intel MPI, PMIx launchers (srun) set one of these.
        let launched = ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMI_RANK", "PMIX_RANK"]
            .iter()
            .any(|v| std::env::var_os(v).is_some());
        Ok(if launched {
            Ranks::Mpi(meniscus::comm::Mpi::init()?)
        } else {
            Ranks::One(meniscus::comm::Single::new())
        })
    }

    #[cfg(not(feature = "mpi"))]
    fn start() -> Result<Self> {
        Ok(Ranks::One(meniscus::comm::Single::new()))
    }

    fn comm(&mut self) -> &mut dyn meniscus::comm::Comm {
        match self {
            Ranks::One(c) => c,
            #[cfg(feature = "mpi")]
            Ranks::Mpi(c) => c,
        }
    }

    /// Ends this rank's part once the run returned on every rank (MPI_Finalize). A rank
    /// that met an error of its own has already ended the job inside the run.
    fn finish(self) {
        match self {
            Ranks::One(_) => {}
            #[cfg(feature = "mpi")]
            Ranks::Mpi(c) => c.finalize(),
        }
    }
}

/// `meniscus run`: any scenario (particles or an invasion) through the one run driver.
fn run(a: RunArgs) -> Result<ExitCode> {
    let (start, name, default_out) = match (&a.resume, &a.source) {
        (Some(ck), given) => {
            anyhow::ensure!(
                a.sets.is_empty(),
                "--set cannot change a run being resumed (the checkpoint holds its scenario); \
                 start a new run instead"
            );
            let (_, s) = meniscus::run::load_checkpoint(ck)?;
            if let Some(g) = given {
                let given = load(g, &[])?;
                anyhow::ensure!(
                    given.name() == s.name(),
                    "the checkpoint holds scenario `{}`, not `{}`; leave out the scenario to resume it",
                    s.name(),
                    given.name()
                );
            }
            // By default a run resumes into the folder of its checkpoint.
            let dir = ck
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .map_or_else(|| PathBuf::from("."), PathBuf::from);
            (Start::Resume(ck.clone()), s.name().to_string(), dir)
        }
        (None, given) => {
            let source = match given {
                Some(s) => s,
                None => &Source::Named("quickstart".into()),
            };
            let s = load(source, &a.sets)?;
            let name = s.name().to_string();
            let start = Start::fresh(s).with_context(|| format!("`{name}` cannot run"))?;
            (start, name.clone(), PathBuf::from("out").join(&name))
        }
    };
    // Under `mpirun` (a build with the `mpi` feature), every process is a rank of one run.
    let mut ranks = Ranks::start()?;
    let comm = ranks.comm();
    let root = comm.rank() == 0;
    if !root {
        meniscus::silence_notes();
    }
    // An explicit --out holding another run is refused (or cleared with --force); the default
    // folder of a fresh run is never refused: a used `out/NAME` moves on to `out/NAME-2`,
    // `out/NAME-3`, ... so that two runs never share one. Rank 0 decides.
    let out_dir = match a.out {
        Some(d) => d,
        None if a.resume.is_none() && !a.force => {
            let mut chosen = Vec::new();
            if root {
                chosen = meniscus::run::manifest::first_free(&default_out)
                    .to_string_lossy()
                    .into_owned()
                    .into_bytes();
            }
            comm.broadcast(0, &mut chosen)?;
            PathBuf::from(String::from_utf8_lossy(&chosen).into_owned())
        }
        None => default_out,
    };
    install_signals();
    let opts = RunOptions {
        out_dir: out_dir.clone(),
        threads: a.threads,
        progress: if a.plain {
            ProgressMode::Lines
        } else {
            ProgressMode::Auto
        },
        stop: INTERRUPT.stop_flag(),
        stop_at: None,
        force: a.force,
    };
    if comm.size() > 1 {
        meniscus::note!(
            "running `{name}` into {} on {} ranks",
            out_dir.display(),
            comm.size()
        );
    } else {
        meniscus::note!("running `{name}` into {}", out_dir.display());
    }
    let report = meniscus::run::run_on(start, &opts, comm);
    ranks.finish();
    let report = report?;
    if root {
        say!("outputs in {}", report.out_dir.display());
        if !report.detail.is_empty() {
            say!("{}", report.detail);
        }
        say!("{}", report.summary_line());
    }
    if report.interrupted {
        meniscus::note!("stopped early; continue with: {}", report.resume_command());
        return Ok(ExitCode::from(
            INTERRUPT
                .exit_code()
                .unwrap_or(meniscus::run::interrupt::SIGINT_EXIT),
        ));
    }
    Ok(ExitCode::SUCCESS)
}

fn validate(
    name: &str,
    out: Option<PathBuf>,
    quick: bool,
    threads: usize,
    json: bool,
) -> Result<()> {
    use meniscus::studies::suite::{StudyError, STUDIES};
    // The name first: an unknown study announces nothing and creates no folder.
    if !STUDIES.iter().any(|(n, _)| *n == name) {
        return Err(StudyError::Unknown(name.to_string()).into());
    }
    let out = out.unwrap_or_else(|| PathBuf::from("out").join("validate").join(name));
    let ex = meniscus::Rayon::new(threads)?;
    if !json {
        eprintln!(
            "[meniscus] validating `{name}`{} on {} threads into {}",
            if quick { " (quick)" } else { "" },
            ex.threads(),
            out.display()
        );
    }
    let verdict = meniscus::studies::suite::run(name, quick, &out, &ex)?;
    if json {
        say!("{}", verdict.to_json());
    } else {
        print!("{verdict}");
    }
    anyhow::ensure!(verdict.passed, "study `{name}` missed a tolerance");
    Ok(())
}

/// `meniscus bench --skin`, in units of h until it became `--skin-length` (a length): refused
/// rather than read in the new unit.
fn old_skin(skin: Option<f64>) -> Result<()> {
    match skin {
        None => Ok(()),
        Some(s) => anyhow::bail!(
            "--skin is gone: it was in units of h; give --skin-length, a length as \
             kernel.skin and invasion.skin (h = 1/3: --skin {s} is --skin-length {})",
            (s / 3.0 * 1e6).round() / 1e6
        ),
    }
}

fn bench(setup: meniscus::bench::BenchSetup, json: bool) -> Result<()> {
    let (neighbors, skin) = (setup.neighbors, setup.skin);
    anyhow::ensure!(
        neighbors.is_finite() && (20.0..=600.0).contains(&neighbors),
        "--neighbors {neighbors} is out of range: give 20 to 600"
    );
    anyhow::ensure!(
        skin.is_finite() && (0.0..=1.0).contains(&skin),
        "--skin-length {skin} is out of range: give 0 (no lists) to 1 (a kernel range 3h)"
    );
    let mut ranks = Ranks::start()?;
    if ranks.comm().size() > 1 {
        let r = meniscus::bench::run_ranked(setup, ranks.comm());
        let root = ranks.comm().rank() == 0;
        ranks.finish();
        let r = r?;
        if !root {
            return Ok(());
        }
        if json {
            say!("{}", serde_json::to_string(&r)?);
        } else {
            say!(
                "{} particles on {} ranks x {} threads, {} steps",
                r.particles,
                r.ranks,
                r.threads,
                r.steps
            );
            say!("  particle-steps/s   {:.4e}", r.particle_steps_per_s);
            for k in 0..r.ranks {
                say!(
                    "  rank {k}: {} particles, {} ghosts, {:.1}% of the time in communication, {:.0} bytes sent per step",
                    r.owned[k],
                    r.ghosts[k],
                    100.0 * r.comm_share[k],
                    r.bytes_per_step[k]
                );
            }
        }
        return Ok(());
    }
    ranks.finish();
    let r = meniscus::bench::run(setup)?;
    if json {
        let passes: serde_json::Map<String, serde_json::Value> = r
            .passes
            .iter()
            .map(|(k, v)| (k.clone(), serde_json::json!(v)))
            .collect();
        say!(
            "{}",
            serde_json::json!({
                "particles": r.particles,
                "threads": r.threads,
                "steps": r.steps,
                "particle_steps_per_s": r.particle_steps_per_s,
                "neighbors_measured": r.neighbors_measured,
                "bytes_per_particle": r.bytes_per_particle,
                "passes": passes,
                "eos": r.eos,
                "lanes": r.lanes,
                "skin_length": r.skin,
                "list_builds": r.list_builds,
                "rebuild_cost": r.rebuild_cost,
                "lists_overflowed": r.lists_overflowed,
            })
        );
    } else {
        say!(
            "{} particles, {} threads, {} steps, {} set EOS, {} lanes",
            r.particles,
            r.threads,
            r.steps,
            r.eos,
            r.lanes
        );
        say!("  particle-steps/s   {:.4e}", r.particle_steps_per_s);
        say!("  neighbours         {:.1}", r.neighbors_measured);
        say!(
            "  bytes/particle     {:.0} (peak RSS)",
            r.bytes_per_particle
        );
        for (k, v) in &r.passes {
            say!("  {k:<20} {:5.1}%", 100.0 * v);
        }
        if r.skin > 0.0 {
            say!(
                "  pair lists         skin {} ({} h), {} built in the timed steps; a step that rebuilds costs {:.2} steps",
                r.skin,
                (r.skin / r.h * 1e6).round() / 1e6,
                r.list_builds,
                r.rebuild_cost
            );
        }
        if r.lists_overflowed {
            say!(
                "  pair lists         outgrew their storage and were turned off: a smaller --skin-length"
            );
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match dispatch(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            meniscus::note!("error: {}", error_text(&e));
            ExitCode::FAILURE
        }
    }
}

/// An error and its causes joined by ": ", each cause once: a cause whose text its
/// message already holds (an error that prints its source) is not repeated.
fn error_text(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let t = cause.to_string();
        if !text.contains(&t) {
            text.push_str(": ");
            text.push_str(&t);
        }
    }
    text
}

fn dispatch(cli: Cli) -> Result<ExitCode> {
    let ok = |r: Result<()>| r.map(|()| ExitCode::SUCCESS);
    match cli.command {
        None => run(RunArgs {
            source: None,
            out: None,
            threads: 0,
            resume: None,
            plain: false,
            sets: Vec::new(),
            force: false,
        }),
        Some(Command::Run {
            scenario,
            out,
            threads,
            resume,
            plain,
            sets,
            force,
        }) => run(RunArgs {
            source: scenario.map(Source::Named),
            out,
            threads: usize::from(threads),
            resume,
            plain,
            sets,
            force,
        }),
        Some(Command::Check { file, sets }) => ok(check(&file, &sets)),
        Some(Command::Figure { dir, title, setup }) => {
            if setup {
                let (_, s) = meniscus::run::load_checkpoint(&dir.join("checkpoint.bin"))?;
                let ScenarioFile::Invasion(s) = s else {
                    anyhow::bail!("{} holds no invasion run", dir.display());
                };
                let f = s.validate()?;
                let c = &s.invasion;
                let path = dir.join("setup.png");
                meniscus::fracture::paper::sketch(
                    &f,
                    c.pool_length,
                    c.outflow_length,
                    c.wall_layer,
                )
                .write_png(&path)
                .with_context(|| format!("writing {}", path.display()))?;
                say!("wrote {}", path.display());
            }
            let title = title.unwrap_or_else(|| dir.display().to_string());
            let c = meniscus::fracture::paper::figure(&dir, &title)
                .with_context(|| format!("composing the figure of {}", dir.display()))?;
            let path = dir.join("figure.png");
            c.write_png(&path)
                .with_context(|| format!("writing {}", path.display()))?;
            say!("wrote {}", path.display());
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Fracture(args)) => ok(meniscus::fracture::cli::fracture(&args)),
        Some(Command::Invade(args)) => {
            // `meniscus run SCENARIO --set ...`, the scenario and overrides the options name.
            let (scenario, sets) = meniscus::fracture::cli::invade_alias(&args)?;
            if args.print_config {
                let s = load(&Source::Named(scenario), &sets)?;
                print!("{}", s.to_toml());
                return Ok(ExitCode::SUCCESS);
            }
            run(RunArgs {
                source: Some(Source::Named(scenario)),
                out: args.out.clone(),
                threads: args.threads,
                resume: None,
                plain: false,
                sets,
                force: args.force,
            })
        }
        Some(Command::Retention {
            dir,
            settle,
            margin,
        }) => ok(retention(&dir, settle, margin)),
        Some(Command::Relperm { single, runs, csv }) => ok(relperm(&single, &runs, &csv)),
        Some(Command::Validate {
            name,
            out,
            quick,
            threads,
            json,
        }) => ok(validate(&name, out, quick, usize::from(threads), json)),
        Some(Command::Bench {
            dim,
            particles,
            neighbors,
            steps,
            threads,
            lanes,
            skin_length,
            skin,
            json,
        }) => ok(old_skin(skin).and_then(|()| {
            bench(
                meniscus::bench::BenchSetup {
                    dim: if dim == 2 {
                        meniscus_core::domain::Dim::Two
                    } else {
                        meniscus_core::domain::Dim::Three
                    },
                    particles: particles as usize,
                    neighbors,
                    steps,
                    threads: usize::from(threads),
                    lanes: lanes.lanes(),
                    skin: skin_length,
                },
                json,
            )
        })),
        Some(Command::Scenarios) => {
            for (name, line, _) in meniscus::scenario::builtin::BUILTINS {
                say!("{name:<30} {line}");
            }
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Scenario { name, expanded }) => {
            let text = meniscus::scenario::builtin::text(&name).with_context(|| {
                format!(
                    "no built-in scenario `{name}`; built-ins: {}",
                    meniscus::scenario::builtin::names()
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })?;
            match ScenarioFile::from_toml(text)? {
                ScenarioFile::Invasion(s) if expanded => print!("{}", s.expanded().to_toml()),
                ScenarioFile::Particles(_) if expanded => anyhow::bail!(
                    "`{name}` is a particle scenario: --expanded writes out an invasion's phases"
                ),
                _ => print!("{text}"),
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// `meniscus check`: reads and checks a scenario (with overrides) without running it.
fn check(file: &str, sets: &[String]) -> Result<()> {
    let s = match meniscus::load_scenario_with(file, sets)? {
        ScenarioFile::Particles(s) => s,
        ScenarioFile::Invasion(s) => {
            let f = s
                .validate()
                .with_context(|| format!("{file} is not a valid scenario"))?;
            let (c, st) = (&s.invasion, f.stats());
            let phases = s.phases();
            let imposes = phases
                .iter()
                .position(|p| p.leave == meniscus::experiment::Leave::ImposeFracture)
                .unwrap_or(0);
            let steps: u64 = phases[imposes + 1..].iter().map(|p| p.steps).sum();
            let list: Vec<String> = phases
                .iter()
                .map(|p| match &p.until {
                    Some(u) => format!(
                        "{} at most {}, until the saturation changes by less than {} over {}",
                        p.name, p.steps, u.saturation_change, u.every
                    ),
                    None => format!("{} {}", p.name, p.steps),
                })
                .collect();
            say!(
                "{file}: ok: invasion `{}`, fracture {} x {} x {} (aperture {:.2} to {:.2}), \
                         about {:.0} particles in the fill, g = {}, {} steps (phases: {})",
                s.name,
                c.fracture.lx,
                c.fracture.ly,
                c.fracture.thickness,
                st.min,
                st.max,
                c.density * c.fracture.lx * c.fracture.ly * c.fracture.thickness,
                c.g,
                steps,
                list.join(", ")
            );
            let l = c.stable_dt();
            say!(
                "  dt = {} against Morris's limits at the fill density: sound {:.4e}, \
                         viscous {:.4e}, gravity {:.4e}",
                c.dt,
                l.sound,
                l.viscous,
                l.force
            );
            return Ok(());
        }
    };
    let exp = s
        .validate()
        .with_context(|| format!("{file} is not a valid scenario"))?;
    let st = exp.initial_state()?;
    say!(
        "{file}: ok: `{}`, {}D, {} kinds, {} particles, {} walls",
        exp.scenario.name,
        exp.config.dim.count(),
        exp.kinds.len(),
        st.len(),
        exp.walls.len()
    );
    Ok(())
}

/// `meniscus relperm SINGLE RUN...`: the points and the Corey fits, written and summarised.
fn relperm(
    single: &std::path::Path,
    runs: &[PathBuf],
    csv: &std::path::Path,
) -> anyhow::Result<()> {
    let c = meniscus::relperm::analyse(single, runs).map_err(anyhow::Error::msg)?;
    say!(
        "single-phase flux per width {:.6} ({})",
        c.single_flux,
        single.display()
    );
    for p in &c.points {
        say!(
            "S {:.3} (below z = {}): kr resident {:.4}, invader {:.4}, sum {:.4}; local cubic \
             law, layered: {:.4} and {:.4}{}",
            p.saturation,
            p.below,
            p.kr_resident,
            p.kr_invader,
            p.kr_resident + p.kr_invader,
            p.reference,
            1.0 - p.reference,
            if p.viscosity_ratio == 1.0 {
                String::new()
            } else {
                format!(
                    " (for equal viscosities; this run's ratio is {})",
                    p.viscosity_ratio
                )
            }
        );
    }
    for (who, f) in [
        ("resident, S^n", c.corey_resident),
        ("invader, (1 - S)^n", c.corey_invader),
    ] {
        if let Some(f) = f {
            say!(
                "Corey {who}: n {:.3} ± {:.3} (rms {:.4})",
                f.n,
                f.stderr,
                f.rms
            );
        }
    }
    std::fs::write(csv, meniscus::relperm::csv(&c))
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", csv.display()))?;
    say!("wrote {}", csv.display());
    Ok(())
}

/// `meniscus retention DIR`: the curve's points and fits, written and summarised.
fn retention(dir: &std::path::Path, settle: f64, margin: f64) -> anyhow::Result<()> {
    let a = meniscus::retention::analyse(dir, settle, margin).map_err(anyhow::Error::msg)?;
    for (k, st) in a.curve.stages.iter().enumerate() {
        say!(
            "stage {k}: g = {}, {}, {} windows to step {}, saturation change {:.4} over the last \
             ({})",
            st.g,
            if st.drainage {
                "drainage"
            } else {
                "imbibition"
            },
            st.windows,
            st.step,
            st.change,
            if st.settled {
                "settled"
            } else {
                "not settled: left out"
            }
        );
    }
    for b in &a.fits {
        let name = if b.drainage { "drainage" } else { "imbibition" };
        match &b.van_genuchten {
            Some(f) => say!(
                "{name}: van Genuchten alpha {:.4} ± {:.4}, n {:.3} ± {:.3}, Sr {:.3} ± {:.3} \
                 (rms {:.4}, {} points)",
                f.params[0],
                f.stderr[0],
                f.params[1],
                f.stderr[1],
                f.params[2],
                f.stderr[2],
                f.rms,
                b.points
            ),
            None => say!("{name}: no van Genuchten fit ({} points)", b.points),
        }
        match &b.brooks_corey {
            Some(f) => {
                say!(
                "{name}: Brooks-Corey entry {:.4} ± {:.4}, lambda {:.3} ± {:.3}, Sr {:.3} ± {:.3} \
                 (rms {:.4})",
                f.params[0], f.stderr[0], f.params[1], f.stderr[1], f.params[2], f.stderr[2],
                f.rms
            )
            }
            None => say!("{name}: no Brooks-Corey fit"),
        }
    }
    if a.fits.is_empty() {
        say!("no settled stage: nothing fitted (see --settle)");
    }
    say!(
        "wrote {} and {}",
        dir.join(meniscus::retention::CSV).display(),
        dir.join(meniscus::retention::FIT_CSV).display()
    );
    Ok(())
}
