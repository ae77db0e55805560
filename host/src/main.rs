//! The `meniscus` command: run, check and list scenarios (see `meniscus --help`).
//! With no arguments it runs the `quickstart` scenario (a small fracture invasion) into
//! `./out/quickstart/`.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use meniscus::interrupt::{Interrupt, Press};
use meniscus::progress::ProgressMode;
use meniscus::run::{RunOptions, Start};
use meniscus::scenario::{InvasionScenario, ScenarioFile};
use std::path::PathBuf;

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
        /// Invasion scenarios only: gravity along x (replaces `invasion.gravity`; the paper:
        /// 0.01 and 0.0001 non-wetting, 0.01 and 0.001 wetting).
        #[arg(long, allow_negative_numbers = true)]
        g: Option<f64>,
        /// Invasion scenarios only: invasion steps (replaces `invasion.steps`; the pictures
        /// move to a third, two thirds and the end).
        #[arg(long)]
        steps: Option<u64>,
    },
    /// Check a scenario file (or built-in) without running it.
    Check {
        /// A scenario file or a built-in name.
        file: String,
    },
    /// Make a self-affine fracture and write its aperture field (PNG, CSV, VTU).
    Fracture(meniscus::fracture::cli::FractureArgs),
    /// Run the paper's fracture invasion experiment (writes invasion.csv and pictures).
    Invade(meniscus::fracture::cli::InvadeArgs),
    /// Run a validation study against theory: poiseuille, laplace, oscillation, contact-angle,
    /// contact-angle-3d.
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
    fn lanes(self) -> meniscus_core::simd::Lanes {
        use meniscus_core::simd::Lanes;
        match self {
            LanesArg::Auto => Lanes::detect(),
            LanesArg::Avx2 => Lanes::detect().at_most_avx2(),
            LanesArg::Scalar => Lanes::scalar(),
        }
    }
}

static INTERRUPT: Interrupt = Interrupt::new();

fn install_ctrlc() {
    let res = ctrlc::set_handler(|| {
        match INTERRUPT.press() {
        Press::First => eprintln!(
            "\n[meniscus] stopping after this step and writing a checkpoint (Ctrl-C again to quit at once)"
        ),
        Press::Again => {
            eprintln!("\n[meniscus] quitting now");
            std::process::exit(130);
        }
    }
    });
    if let Err(e) = res {
        eprintln!(
            "[meniscus] warning: Ctrl-C cannot be caught ({e}); it will stop without a checkpoint"
        );
    }
}

/// What `meniscus run` was given.
struct RunArgs {
    scenario: Option<String>,
    out: Option<PathBuf>,
    threads: usize,
    resume: Option<PathBuf>,
    plain: bool,
    g: Option<f64>,
    steps: Option<u64>,
}

fn run(a: RunArgs) -> Result<()> {
    let invasion_only = |what: &str| {
        anyhow::anyhow!(
            "`{what}` applies to invasion scenarios only (files with an [invasion] table, \
             e.g. `meniscus run fracture-wetting {what} ...`)"
        )
    };
    let (start, name) = match (&a.resume, &a.scenario) {
        (Some(ck), given) => {
            if a.g.is_some() {
                return Err(invasion_only("--g"));
            }
            if a.steps.is_some() {
                return Err(invasion_only("--steps"));
            }
            let (_, exp) = meniscus::run::load_checkpoint(ck)?;
            if let Some(g) = given {
                let s = meniscus::load_scenario(g)?;
                anyhow::ensure!(
                    s.name == exp.scenario.name,
                    "the checkpoint holds scenario `{}`, not `{}`; leave out the scenario to resume it",
                    exp.scenario.name,
                    s.name
                );
            }
            (Start::Resume(ck.clone()), exp.scenario.name.clone())
        }
        (None, given) => {
            match meniscus::load_scenario_file(given.as_deref().unwrap_or("quickstart"))? {
                ScenarioFile::Invasion(s) => return run_invasion(s, &a),
                ScenarioFile::Particles(s) => {
                    if a.g.is_some() {
                        return Err(invasion_only("--g"));
                    }
                    if a.steps.is_some() {
                        return Err(invasion_only("--steps"));
                    }
                    let exp = s.validate()?;
                    let name = exp.scenario.name.clone();
                    (Start::Fresh(Box::new(exp)), name)
                }
            }
        }
    };
    let out_dir = a.out.unwrap_or_else(|| PathBuf::from("out").join(&name));
    install_ctrlc();
    let opts = RunOptions {
        out_dir: out_dir.clone(),
        threads: a.threads,
        progress: if a.plain {
            ProgressMode::Lines
        } else {
            ProgressMode::Auto
        },
        stop: INTERRUPT.stop_flag(),
        stop_at_step: None,
    };
    eprintln!("[meniscus] running `{name}` into {}", out_dir.display());
    let report = meniscus::run::run(start, &opts)?;
    say!("outputs in {}:", report.out_dir.display());
    say!(
        "  {}.pvd (open in ParaView), snapshots/*.vtu, pictures/*.png, diagnostics.csv, checkpoint.bin",
        name
    );
    say!("{}", report.summary_line());
    Ok(())
}

/// `meniscus run` of an invasion scenario: the file's experiment with the command line's
/// `--g`, `--steps`, `--threads` and `--out`, run by the invasion driver. It has no
/// checkpoints; Ctrl-C stops at once and `invasion.csv` keeps every record written so far.
fn run_invasion(mut s: InvasionScenario, a: &RunArgs) -> Result<()> {
    let c = &mut s.invasion;
    if let Some(g) = a.g {
        c.gravity = g;
    }
    if let Some(n) = a.steps {
        c.set_steps(n);
    }
    if a.threads != 0 {
        c.threads = a.threads;
    }
    if let Some(out) = &a.out {
        c.out = Some(out.clone());
    } else if c.out.is_none() {
        c.out = Some(PathBuf::from("out").join(&s.name));
    }
    c.verbose = true;
    s.validate()
        .with_context(|| format!("`{}` cannot run", s.name))?;
    let c = &s.invasion;
    eprintln!(
        "[meniscus] running invasion `{}` (g = {}, {} steps) into {}",
        s.name,
        c.gravity,
        c.steps,
        c.out
            .as_deref()
            .unwrap_or(std::path::Path::new("."))
            .display()
    );
    let t = std::time::Instant::now();
    let rep = meniscus::fracture::invasion::run(c)?;
    meniscus::fracture::cli::print_report(&rep, c)?;
    say!("{}: {:.1} s wall time", s.name, t.elapsed().as_secs_f64());
    Ok(())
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

fn bench(
    dim: u8,
    particles: u64,
    neighbors: f64,
    steps: u64,
    threads: usize,
    lanes: meniscus_core::simd::Lanes,
    json: bool,
) -> Result<()> {
    anyhow::ensure!(
        neighbors.is_finite() && (20.0..=600.0).contains(&neighbors),
        "--neighbors {neighbors} is out of range: give 20 to 600"
    );
    let setup = meniscus::bench::BenchSetup {
        dim: if dim == 2 {
            meniscus_core::domain::Dim::Two
        } else {
            meniscus_core::domain::Dim::Three
        },
        particles: particles as usize,
        neighbors,
        steps,
        threads,
        lanes,
    };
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
    }
    Ok(())
}

fn main() -> std::process::ExitCode {
    match dispatch(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        None => run(RunArgs {
            scenario: None,
            out: None,
            threads: 0,
            resume: None,
            plain: false,
            g: None,
            steps: None,
        }),
        Some(Command::Run {
            scenario,
            out,
            threads,
            resume,
            plain,
            g,
            steps,
        }) => run(RunArgs {
            scenario,
            out,
            threads: usize::from(threads),
            resume,
            plain,
            g,
            steps,
        }),
        Some(Command::Check { file }) => {
            let s = match meniscus::load_scenario_file(&file)? {
                ScenarioFile::Particles(s) => s,
                ScenarioFile::Invasion(s) => {
                    let f = s
                        .validate()
                        .with_context(|| format!("{file} is not a valid scenario"))?;
                    let (c, st) = (&s.invasion, f.stats());
                    say!(
                        "{file}: ok: invasion `{}`, fracture {} x {} x {} (aperture {:.2} to {:.2}), \
                         about {:.0} particles in the fill, g = {}, {} steps",
                        s.name,
                        c.fracture.lx,
                        c.fracture.ly,
                        c.fracture.thickness,
                        st.min,
                        st.max,
                        c.density * c.fracture.lx * c.fracture.ly * c.fracture.thickness,
                        c.gravity,
                        c.steps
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
        Some(Command::Fracture(args)) => meniscus::fracture::cli::fracture(&args),
        Some(Command::Invade(args)) => meniscus::fracture::cli::invade(&args),
        Some(Command::Validate {
            name,
            out,
            quick,
            threads,
            json,
        }) => validate(&name, out, quick, usize::from(threads), json),
        Some(Command::Bench {
            dim,
            particles,
            neighbors,
            steps,
            threads,
            lanes,
            json,
        }) => bench(
            dim,
            particles,
            neighbors,
            steps,
            usize::from(threads),
            lanes.lanes(),
            json,
        ),
        Some(Command::Scenarios) => {
            for (name, line, _) in meniscus::builtin::BUILTINS {
                say!("{name:<30} {line}");
            }
            Ok(())
        }
        Some(Command::Scenario { name }) => {
            let text = meniscus::builtin::text(&name).with_context(|| {
                format!(
                    "no built-in scenario `{name}`; built-ins: {}",
                    meniscus::builtin::names().collect::<Vec<_>>().join(", ")
                )
            })?;
            print!("{text}");
            Ok(())
        }
    }
}
