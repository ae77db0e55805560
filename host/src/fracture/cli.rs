//! The `meniscus fracture` and `meniscus invade` subcommands' arguments and bodies (the
//! binary's `main.rs` only forwards to them).

use super::aperture::{ApertureSpec, Contact, Fracture};
use super::{export, figures};
use anyhow::{Context, Result};
use std::path::PathBuf;

/// `meniscus fracture`: make a self-affine fracture and write its aperture field.
#[derive(clap::Args, Debug, Clone)]
pub struct FractureArgs {
    /// Hurst exponent of the surface.
    #[arg(long, default_value_t = 0.7)]
    pub hurst: f64,
    /// Footprint NX NY (units of 3h; x is the flow direction).
    #[arg(long, num_args = 2, value_names = ["NX", "NY"], default_values_t = [32.0, 32.0])]
    pub size: Vec<f64>,
    /// Aperture range MIN MAX (units of 3h). MIN <= 0 makes contact spots.
    #[arg(long, num_args = 2, value_names = ["MIN", "MAX"], allow_negative_numbers = true,
          default_values_t = [0.5, 9.0])]
    pub aperture: Vec<f64>,
    /// Lateral shift of the replica SX SY (units of 3h).
    #[arg(long, num_args = 2, value_names = ["SX", "SY"], default_values_t = [8.0, 4.0])]
    pub shift: Vec<f64>,
    /// Height of the box (the walls are centred in it).
    #[arg(long, default_value_t = 16.0)]
    pub thickness: f64,
    /// Surface grid points per unit length.
    #[arg(long, default_value_t = 4)]
    pub resolution: usize,
    /// Clamp the aperture to at least this value instead of keeping closed contact spots.
    #[arg(long, value_name = "MIN_APERTURE")]
    pub clamp: Option<f64>,
    /// Seed of the surface.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder.
    #[arg(long, default_value = "out/fracture")]
    pub out: PathBuf,
}

/// Largest magnitude of the length options of `meniscus fracture` (`--size`, `--aperture`,
/// `--shift`, `--thickness`, `--clamp`), in units of 3h: the paper's fracture is 32 long.
pub const MAX_LENGTH: f64 = 1000.0;

/// Refuses `option` unless every one of `values` passes `ok`, naming the option, the values
/// and `allowed`.
fn bounded(option: &str, values: &[f64], ok: impl Fn(f64) -> bool, allowed: &str) -> Result<()> {
    if values.iter().all(|&x| ok(x)) {
        return Ok(());
    }
    let given: Vec<String> = values.iter().map(|x| x.to_string()).collect();
    anyhow::bail!("{option} {} is out of range: {allowed}", given.join(" "))
}

impl FractureArgs {
    /// Checks every numeric option: finite and within its range (NaN, infinities and
    /// absurdly large values are refused with the option's name and the allowed range).
    pub fn check(&self) -> Result<()> {
        let m = MAX_LENGTH;
        let length = |x: f64| x > 0.0 && x <= m;
        let signed = |x: f64| (-m..=m).contains(&x);
        bounded(
            "--hurst",
            &[self.hurst],
            |h| h > 0.0 && h < 1.0,
            "give a number in (0, 1)",
        )?;
        bounded(
            "--size",
            &self.size,
            length,
            &format!("give two numbers in (0, {m}]"),
        )?;
        bounded(
            "--aperture",
            &self.aperture,
            signed,
            &format!("give two numbers in [-{m}, {m}]"),
        )?;
        bounded(
            "--shift",
            &self.shift,
            signed,
            &format!("give two numbers in [-{m}, {m}]"),
        )?;
        bounded(
            "--thickness",
            &[self.thickness],
            length,
            &format!("give a number in (0, {m}]"),
        )?;
        if let Some(c) = self.clamp {
            bounded(
                "--clamp",
                &[c],
                |x| (0.0..=m).contains(&x),
                &format!("give a number in [0, {m}]"),
            )?;
        }
        anyhow::ensure!(
            (1..=64).contains(&self.resolution),
            "--resolution {} is out of range: give 1 to 64 grid points per unit length",
            self.resolution
        );
        Ok(())
    }

    /// The fracture these arguments describe.
    pub fn spec(&self) -> ApertureSpec {
        ApertureSpec {
            hurst: self.hurst,
            lx: self.size[0],
            ly: self.size[1],
            resolution: self.resolution,
            shift: (self.shift[0], self.shift[1]),
            aperture: (self.aperture[0], self.aperture[1]),
            contact: match self.clamp {
                Some(m) => Contact::Clamp(m),
                None => Contact::Closed,
            },
            thickness: self.thickness,
            seed: self.seed,
        }
    }
}

/// Writes `aperture.png`, `aperture.csv`, `lower.vtu`, `upper.vtu` into `out` and returns
/// the fracture.
pub fn write_fracture(spec: &ApertureSpec, out: &std::path::Path) -> Result<Fracture> {
    let f = Fracture::new(spec)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    figures::aperture_map(&f)
        .write_png(&out.join("aperture.png"))
        .context("writing aperture.png")?;
    export::write_aperture_csv(&out.join("aperture.csv"), &f).context("writing aperture.csv")?;
    export::write_surface_vtu(&out.join("lower.vtu"), &f.lower, &f).context("writing lower.vtu")?;
    export::write_surface_vtu(&out.join("upper.vtu"), &f.upper, &f).context("writing upper.vtu")?;
    Ok(f)
}

/// Runs `meniscus fracture`.
pub fn fracture(args: &FractureArgs) -> Result<()> {
    args.check()?;
    let f = write_fracture(&args.spec(), &args.out)?;
    let st = f.stats();
    println!(
        "fracture H = {}, {} x {} (grid {} x {}), shift {:?} grid steps, seed {}",
        args.hurst, f.lower.lx, f.lower.ly, f.lower.nx, f.lower.ny, f.shift_steps, args.seed
    );
    println!("{st}");
    if st.lower_min < 1.0 || st.upper_max > f.thickness - 1.0 {
        println!(
            "note: the walls plus their one-unit layers of boundary particles do not fit in the \
             thickness {}: use a larger --thickness or another --shift",
            f.thickness
        );
    }
    println!(
        "wrote {}/aperture.png, aperture.csv, lower.vtu, upper.vtu",
        args.out.display()
    );
    Ok(())
}

/// Which fluid invades.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fluid {
    /// `s_nn = 0.01`, `s_nb = 0.001`.
    Nonwetting,
    /// `s_ww = 0.01`, `s_wb = 0.02`.
    Wetting,
    /// Wetting fluid displacing a non-wetting one that fills the fracture.
    WettingDisplacingNonwetting,
}

/// The experiment's scale.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// The paper's 32 x 32 x 16 fracture of aperture 0.5 to 9.
    Paper,
    /// A small self-affine fracture, 16 x 8 x 8, aperture 1 to 4 (a few minutes on 2 cores).
    Small,
    /// A thin 12 x 3 x 6 slab between plates of aperture 3 (about a minute on 2 cores).
    Reduced,
}

/// `meniscus invade`: the paper's fracture invasion experiment.
#[derive(clap::Args, Debug, Clone)]
pub struct InvadeArgs {
    /// The invading fluid.
    #[arg(long, value_enum, default_value_t = Fluid::Nonwetting)]
    pub fluid: Fluid,
    /// Gravity along x (the paper: 0.01 and 0.0001 non-wetting, 0.01 and 0.001 wetting).
    #[arg(long, default_value_t = 0.01)]
    pub g: f64,
    /// Paper, small (rough) or reduced (parallel plates) scale.
    #[arg(long, value_enum, default_value_t = Scale::Reduced)]
    pub scale: Scale,
    /// Invasion steps (default: the scale's).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Relaxation steps (default: the scale's).
    #[arg(long)]
    pub relax_steps: Option<u64>,
    /// Put fluid that crosses a fracture surface back into the aperture (no seepage into
    /// the wall layer; see the invasion module's docs).
    #[arg(long)]
    pub return_from_walls: bool,
    /// Cross-fluid strength s_wn of the two-fluid case.
    #[arg(long, default_value_t = 0.005)]
    pub s_wn: f64,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Output folder (default: out/invade-FLUID-SCALE).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run the experiment a TOML file describes (see --print-config) instead.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Print the experiment the options describe as TOML, and stop.
    #[arg(long)]
    pub print_config: bool,
}

impl InvadeArgs {
    /// The experiment these arguments describe.
    pub fn config(&self) -> super::invasion::InvasionConfig {
        use super::invasion::{InvasionConfig, Resident, Wettability};
        let fluid = match self.fluid {
            Fluid::Nonwetting => Wettability::NON_WETTING,
            _ => Wettability::WETTING,
        };
        let mut c = match self.scale {
            Scale::Paper => InvasionConfig::paper(fluid, self.g),
            Scale::Reduced => InvasionConfig::reduced(fluid, self.g),
            Scale::Small => InvasionConfig::small(fluid, self.g),
        };
        if self.fluid == Fluid::WettingDisplacingNonwetting {
            c.resident = Some(Resident {
                wettability: Wettability::NON_WETTING,
                cross: self.s_wn,
            });
        }
        if let Some(s) = self.steps {
            c.set_steps(s);
        }
        if let Some(s) = self.relax_steps {
            c.relax_steps = s;
        }
        c.seed = self.seed;
        c.return_from_walls = self.return_from_walls;
        c.threads = self.threads;
        c.verbose = true;
        let name = format!(
            "invade-{}-{}",
            format!("{:?}", self.fluid).to_lowercase(),
            format!("{:?}", self.scale).to_lowercase()
        );
        c.out = Some(
            self.out
                .clone()
                .unwrap_or_else(|| PathBuf::from("out").join(name)),
        );
        c
    }
}

/// Runs `meniscus invade`.
pub fn invade(args: &InvadeArgs) -> Result<()> {
    let mut c = args.config();
    if let Some(path) = &args.config {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let out = c.out.take();
        // A scenario file with an [invasion] table, or a bare experiment.
        c = match crate::scenario::ScenarioFile::from_toml(&text) {
            Ok(crate::scenario::ScenarioFile::Invasion(s)) => s.invasion,
            _ => toml::from_str(&text)
                .with_context(|| format!("{} is not an invasion", path.display()))?,
        };
        if args.out.is_some() || c.out.is_none() {
            c.out = out;
        }
        // The options that can tell "given" from "default" still apply.
        if let Some(n) = args.steps {
            c.set_steps(n);
        }
        if let Some(n) = args.relax_steps {
            c.relax_steps = n;
        }
        if args.threads != 0 {
            c.threads = args.threads;
        }
        if args.return_from_walls {
            c.return_from_walls = true;
        }
        c.verbose = true;
    }
    if args.print_config {
        print!("{}", toml::to_string(&c)?);
        return Ok(());
    }
    let rep = super::invasion::run(&c)?;
    print_report(&rep, &c)
}

/// Prints what an invasion run did (`meniscus invade`, and `meniscus run` of an invasion
/// scenario).
pub fn print_report(
    rep: &super::invasion::InvasionReport,
    c: &super::invasion::InvasionConfig,
) -> Result<()> {
    let last = rep.last().context("no record")?;
    println!(
        "{} particles filled (relaxed in {:.1} s), {} boundary, pool {}, at most {} at once",
        rep.filled, rep.relax_seconds, rep.boundary, rep.pool, rep.max_particles
    );
    println!(
        "after {} steps (t = {:.1}, {:.1} s): saturation {:.3}, front leading {:.2} mean {:.2}, \
         mid {:.2} wall {:.2}, curvature {:+.3}, inflow {}, outflow {}, leaked {}",
        last.step,
        last.time,
        rep.invade_seconds,
        last.saturation,
        last.front_leading,
        last.front_mean,
        last.front_mid,
        last.front_wall,
        last.curvature,
        last.inflow,
        last.outflow,
        last.leaked
    );
    if let Some(out) = &c.out {
        println!(
            "wrote {}/invasion.csv, invasion.pvd, aperture.png, pictures/*.png, snapshot_*.vtu",
            out.display()
        );
    }
    Ok(())
}
