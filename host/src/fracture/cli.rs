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
    /// A measured aperture field (CSV grid or ESRI ASCII `.asc`) instead of a synthetic
    /// fracture; `--size`, `--hurst`, `--shift`, `--aperture` and `--seed` are then unused.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["lower", "upper"])]
    pub from: Option<PathBuf>,
    /// A measured lower wall (with `--upper`): a surface pair.
    #[arg(long, value_name = "FILE", requires = "upper")]
    pub lower: Option<PathBuf>,
    /// A measured upper wall (with `--lower`).
    #[arg(long, value_name = "FILE", requires = "lower")]
    pub upper: Option<PathBuf>,
    /// The measured map's grid spacing in its own unit (CSV; `.asc` files give `cellsize`).
    #[arg(long)]
    pub spacing: Option<f64>,
    /// One model unit (the kernel range 3h) in the measured map's unit.
    #[arg(long, default_value_t = 1.0)]
    pub unit: f64,
    /// How the measured map's edges across the flow are made periodic.
    #[arg(long, value_enum, default_value_t = EdgesArg::Mirror)]
    pub edges: EdgesArg,
    /// Write into `--out` even if it holds files that `meniscus fracture` did not write
    /// (the files of the same names are replaced).
    #[arg(long)]
    pub force: bool,
}

/// The mark `meniscus fracture` leaves in its output folder: a folder with it holds only
/// files a fracture run wrote, and may be written over.
pub const MARK: &str = ".meniscus-fracture";

/// The files `meniscus fracture` writes.
pub const FILES: [&str; 4] = ["aperture.png", "aperture.csv", "lower.vtu", "upper.vtu"];

/// Refuses `out` if it holds files that no fracture run wrote (no [`MARK`]), unless
/// `force`.
fn check_out(out: &std::path::Path, force: bool) -> Result<()> {
    let Ok(entries) = std::fs::read_dir(out) else {
        return Ok(());
    };
    let names: Vec<String> = entries
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    if force || names.is_empty() || names.iter().any(|n| n == MARK) {
        return Ok(());
    }
    let clash: Vec<&str> = FILES
        .iter()
        .copied()
        .filter(|f| names.iter().any(|n| n == f))
        .collect();
    anyhow::bail!(
        "--out {}: the folder holds files that `meniscus fracture` did not write{}: give an \
         empty or new folder with --out, or add --force to write into it anyway",
        out.display(),
        if clash.is_empty() {
            String::new()
        } else {
            format!(" ({} would be replaced)", clash.join(", "))
        }
    )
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

/// `--edges`.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgesArg {
    /// Mirrored across the last row (the width doubles).
    Mirror,
    /// Taken as periodic as they are.
    Periodic,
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
            measured: None,
        }
    }

    /// The measured fracture these arguments name, if any.
    pub fn measured(&self) -> Option<super::import::Measured> {
        (self.from.is_some() || self.lower.is_some()).then(|| super::import::Measured {
            aperture: self.from.clone(),
            lower: self.lower.clone(),
            upper: self.upper.clone(),
            spacing: self.spacing,
            unit: self.unit,
            edges: match self.edges {
                EdgesArg::Mirror => super::import::Edges::Mirror,
                EdgesArg::Periodic => super::import::Edges::Periodic,
            },
        })
    }
}

/// Writes `aperture.png`, `aperture.csv`, `lower.vtu`, `upper.vtu` into `out` and returns
/// the fracture.
pub fn write_fracture(spec: &ApertureSpec, out: &std::path::Path) -> Result<Fracture> {
    let f = Fracture::new(spec)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    std::fs::write(out.join(MARK), "").with_context(|| format!("writing {}", out.display()))?;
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
    check_out(&args.out, args.force)?;
    let mut spec = args.spec();
    if let Some(m) = args.measured() {
        let (lx, ly) = super::import::footprint(&m)?;
        (spec.lx, spec.ly) = (lx, ly);
        spec.measured = Some(m);
    }
    let f = write_fracture(&spec, &args.out)?;
    let st = f.stats();
    match &spec.measured {
        Some(m) => println!(
            "measured fracture {}, {} x {} (grid {} x {})",
            m.aperture
                .as_ref()
                .or(m.lower.as_ref())
                .map_or_else(String::new, |p| p.display().to_string()),
            f.lower.lx,
            f.lower.ly,
            f.lower.nx,
            f.lower.ny
        ),
        None => println!(
            "fracture H = {}, {} x {} (grid {} x {}), shift {:?} grid steps, seed {}",
            args.hurst, f.lower.lx, f.lower.ly, f.lower.nx, f.lower.ny, f.shift_steps, args.seed
        ),
    }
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

/// `meniscus invade`: a short front of `meniscus run` for the paper's fracture invasion. It
/// makes the scenario that its options describe (a preset of the scale and fluid, with
/// `--g`, `--steps` and the rest as `--set` overrides) and runs it through the same driver,
/// with checkpoints, fault checks and `--resume` like any scenario.
#[derive(clap::Args, Debug, Clone)]
pub struct InvadeArgs {
    /// The invading fluid.
    #[arg(long, value_enum, default_value_t = Fluid::Nonwetting)]
    pub fluid: Fluid,
    /// Gravity along x (the paper: 0.01 and 0.0001 non-wetting, 0.01 and 0.001 wetting).
    #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
    pub g: f64,
    /// Paper, small (rough) or reduced (parallel plates) scale.
    #[arg(long, value_enum, default_value_t = Scale::Reduced)]
    pub scale: Scale,
    /// Invasion steps (default: the scale's; the pictures move to a third, two thirds and
    /// the end).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Relaxation steps (default: the scale's).
    #[arg(long)]
    pub relax_steps: Option<u64>,
    /// Bounce-back at the fracture surfaces: specular (the default), no-slip or none (the
    /// walls of boundary particles alone).
    #[arg(long, value_enum, default_value_t = BounceArg::Specular)]
    pub bounce: BounceArg,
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
    /// Run this scenario file instead of a preset (`--set` still applies).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Override a key of the scenario (`--set invasion.wall_layer=1.5`; repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Clear the output folder first if it holds another run.
    #[arg(long)]
    pub force: bool,
    /// Print the scenario the options describe as TOML, and stop.
    #[arg(long)]
    pub print_config: bool,
}

impl InvadeArgs {
    /// The experiment of the preset these arguments pick, before the overrides.
    pub fn config(&self) -> super::invasion::InvasionConfig {
        use super::invasion::{BounceRule, InvasionConfig, Resident, Wettability};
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
        c.bounce = match self.bounce {
            BounceArg::Specular => BounceRule::Specular,
            BounceArg::NoSlip => BounceRule::NoSlip,
            BounceArg::None => BounceRule::None,
        };
        c
    }

    /// The scenario's name: `invade-FLUID-SCALE`.
    pub fn name(&self) -> String {
        format!(
            "invade-{}-{}",
            format!("{:?}", self.fluid).to_lowercase(),
            format!("{:?}", self.scale).to_lowercase()
        )
    }
}

/// The scenario text `meniscus invade` runs and its overrides: the file of `--config`, or
/// the preset the options describe.
pub fn invade_scenario(args: &InvadeArgs) -> Result<(String, Vec<String>)> {
    let text = match &args.config {
        Some(path) => {
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?
        }
        None => crate::scenario::InvasionScenario {
            name: args.name(),
            description: format!(
                "meniscus invade --fluid {:?} --scale {:?} --g {}",
                args.fluid, args.scale, args.g
            )
            .to_lowercase(),
            invasion: args.config(),
        }
        .to_toml(),
    };
    Ok((text, args.sets.clone()))
}

/// `--bounce` of `meniscus invade`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BounceArg {
    /// The normal velocity reversed.
    Specular,
    /// The whole velocity reversed.
    NoSlip,
    /// No reflecting surfaces.
    None,
}
