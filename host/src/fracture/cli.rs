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
    /// Heights `Z` of a layered two-fluid split (`invasion.resident.below`): prints the
    /// share of the local cubic law's flux below each, the stratified relative
    /// permeabilities of two fluids of equal viscosity.
    #[arg(long, num_args = 1.., value_name = "Z", allow_negative_numbers = true)]
    pub below: Vec<f64>,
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
    match super::reynolds::local_cubic_law(&f) {
        Ok(r) => println!(
            "local cubic law (Reynolds equation, flow along x): hydraulic aperture {:.4} against \
             the mean aperture {:.4} (ratio {:.3}); permeability of the gap a_h^2/12 = {:.4}",
            r.hydraulic_aperture,
            r.mean_aperture,
            r.hydraulic_aperture / r.mean_aperture,
            r.hydraulic_aperture.powi(2) / 12.0
        ),
        Err(e) => println!("local cubic law: {e}"),
    }
    for &z in &args.below {
        match super::reynolds::stratified_share(&f, z) {
            Ok(kr) => println!(
                "layers split at z = {z}: the local cubic law carries {kr:.4} of its flux below \
                 and {:.4} above (equal viscosities)",
                1.0 - kr
            ),
            Err(e) => println!("layers split at z = {z}: {e}"),
        }
    }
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
    /// `s_nn = 0.01`, `s_nb = 0.001` (the built-ins `fracture-nonwetting*`).
    Nonwetting,
    /// `s_ww = 0.01`, `s_wb = 0.02` (`fracture-wetting*`).
    Wetting,
    /// Wetting fluid displacing a non-wetting one that fills the fracture
    /// (`fracture-displacement*`).
    WettingDisplacingNonwetting,
}

/// The experiment's scale.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// The paper's 32 x 32 x 16 fracture of aperture 0.5 to 9 (`fracture-FLUID`).
    Paper,
    /// A small self-affine fracture, 16 x 8 x 8, aperture 1 to 4 (`fracture-FLUID-small`; a
    /// few minutes on 2 cores).
    Small,
    /// A thin 12 x 3 x 6 slab between plates of aperture 3 (`fracture-FLUID-reduced`; about a
    /// minute on 2 cores).
    Reduced,
}

/// `meniscus invade`: an alias of `meniscus run` for the paper's fracture invasion. It picks
/// the built-in scenario of `--fluid` and `--scale` (or the file of `--config`) and turns
/// each option given into a `--set` override ([`invade_alias`]): `meniscus invade --fluid
/// wetting --scale small --g 0.001` is `meniscus run fracture-wetting-small --set
/// invasion.g=0.001`, the same scenario through the same run.
#[derive(clap::Args, Debug, Clone)]
pub struct InvadeArgs {
    /// The invading fluid.
    #[arg(long, value_enum, default_value_t = Fluid::Nonwetting, conflicts_with = "config")]
    pub fluid: Fluid,
    /// Gravity along x, `--set invasion.g=G` (default: the scenario's, 0.01; the paper:
    /// 0.01 and 0.0001 non-wetting, 0.01 and 0.001 wetting).
    #[arg(long, allow_negative_numbers = true)]
    pub g: Option<f64>,
    /// Paper, small (rough) or reduced (parallel plates) scale.
    #[arg(long, value_enum, default_value_t = Scale::Reduced, conflicts_with = "config")]
    pub scale: Scale,
    /// Invasion steps (default: the scenario's), with the pictures moved to a third, two
    /// thirds and the end: `--set phases.invade.steps=N` and the invade phase's `pictures`
    /// and `snapshots` observers' `steps` (a compact file without `[[phases]]`:
    /// `--set invasion.steps=N --set invasion.picture_steps=[..]`).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Relaxation steps, `--set phases.relax.steps=N` (a compact file:
    /// `--set invasion.relax_steps=N`; default: the scenario's).
    #[arg(long)]
    pub relax_steps: Option<u64>,
    /// Bounce-back at the fracture surfaces, `--set invasion.bounce=..` (default: the
    /// scenario's, specular): specular, no-slip or none (the walls of boundary particles
    /// alone).
    #[arg(long, value_enum)]
    pub bounce: Option<BounceArg>,
    /// Cross-fluid strength s_wn of the two-fluid case, `--set invasion.resident.cross=S`
    /// (default: the scenario's, 0.005).
    #[arg(long)]
    pub s_wn: Option<f64>,
    /// Seed of the fill, `--set invasion.seed=S` (default: the scenario's, 1).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Output folder (default: out/NAME, NAME the scenario's).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run this scenario file instead of a built-in (the options still apply).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Override a key of the scenario (`--set invasion.wall_layer=1.5`; repeatable; after the
    /// options', so it wins).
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
    /// The built-in scenario of `--fluid` and `--scale`.
    pub fn builtin(&self) -> &'static str {
        match (self.fluid, self.scale) {
            (Fluid::Nonwetting, Scale::Paper) => "fracture-nonwetting",
            (Fluid::Nonwetting, Scale::Small) => "fracture-nonwetting-small",
            (Fluid::Nonwetting, Scale::Reduced) => "fracture-nonwetting-reduced",
            (Fluid::Wetting, Scale::Paper) => "fracture-wetting",
            (Fluid::Wetting, Scale::Small) => "fracture-wetting-small",
            (Fluid::Wetting, Scale::Reduced) => "fracture-wetting-reduced",
            (Fluid::WettingDisplacingNonwetting, Scale::Paper) => "fracture-displacement",
            (Fluid::WettingDisplacingNonwetting, Scale::Small) => "fracture-displacement-small",
            (Fluid::WettingDisplacingNonwetting, Scale::Reduced) => "fracture-displacement-reduced",
        }
    }
}

/// A number as a TOML value (`nan` and `inf` as TOML spells them, so that the scenario's
/// check names the key and the value).
fn toml_number(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{x:?}")
    }
}

/// What `meniscus invade` runs: the scenario (a built-in name or the `--config` file) and the
/// `--set` overrides its options stand for, then the `--set`s given. `meniscus run SCENARIO
/// --set ...` with these runs the same scenario the same way.
pub fn invade_alias(args: &InvadeArgs) -> Result<(String, Vec<String>)> {
    let scenario = match &args.config {
        Some(path) => path.to_string_lossy().into_owned(),
        None => args.builtin().to_string(),
    };
    let mut sets = Vec::new();
    if let Some(g) = args.g {
        sets.push(format!("invasion.g={}", toml_number(g)));
    }
    if args.steps.is_some() || args.relax_steps.is_some() {
        let crate::scenario::ScenarioFile::Invasion(s) = crate::load_scenario_with(&scenario, &[])?
        else {
            anyhow::bail!("--steps, --relax-steps: {scenario} is not an invasion scenario");
        };
        sets.extend(phase_sets(&s, &scenario, args.steps, args.relax_steps)?);
    }
    if let Some(b) = args.bounce {
        let name = match b {
            BounceArg::Specular => "specular",
            BounceArg::NoSlip => "no-slip",
            BounceArg::None => "none",
        };
        sets.push(format!("invasion.bounce=\"{name}\""));
    }
    if let Some(s) = args.s_wn {
        anyhow::ensure!(
            args.config.is_some() || args.fluid == Fluid::WettingDisplacingNonwetting,
            "--s-wn is the strength between two fluids: give it with --fluid \
             wetting-displacing-nonwetting"
        );
        sets.push(format!("invasion.resident.cross={}", toml_number(s)));
    }
    if let Some(s) = args.seed {
        sets.push(format!("invasion.seed={s}"));
    }
    sets.extend(args.sets.iter().cloned());
    Ok((scenario, sets))
}

/// The overrides of `--steps N` (the invasion's steps, the pictures moved to a third, two
/// thirds and the end as [`InvasionConfig::set_steps`] moves them) and `--relax-steps N` for
/// scenario `s` (named `name`): its `[invasion]` keys in the compact form, or with
/// `[[phases]]` the keys of the phase that imposes the fracture (relax) and of the one after
/// it (invade), each picked by its name.
///
/// [`InvasionConfig::set_steps`]: crate::fracture::invasion::InvasionConfig::set_steps
fn phase_sets(
    s: &crate::scenario::InvasionScenario,
    name: &str,
    steps: Option<u64>,
    relax_steps: Option<u64>,
) -> Result<Vec<String>> {
    use crate::experiment::{Leave, ObserverSpec};
    use crate::fracture::invasion::spread_pictures;
    let list = |v: &[u64]| {
        let v: Vec<String> = v.iter().map(u64::to_string).collect();
        format!("[{}]", v.join(", "))
    };
    let mut sets = Vec::new();
    let Some(phases) = &s.phases else {
        if let Some(n) = steps {
            sets.push(format!("invasion.steps={n}"));
            let moved = spread_pictures(&s.invasion.picture_steps, n);
            sets.push(format!("invasion.picture_steps={}", list(&moved)));
        }
        if let Some(n) = relax_steps {
            sets.push(format!("invasion.relax_steps={n}"));
        }
        return Ok(sets);
    };
    // A phase by its name where that picks it, else by its index.
    let key = |i: usize| {
        let n = &phases[i].name;
        let simple = !n.is_empty() && !n.contains(['.', '[', ']', '=', ' ']);
        if simple && phases.iter().filter(|p| &p.name == n).count() == 1 {
            format!("phases.{n}")
        } else {
            format!("phases[{i}]")
        }
    };
    let names = phases
        .iter()
        .map(|p| p.name.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    let imposed = phases
        .iter()
        .position(|p| p.leave == Leave::ImposeFracture)
        .ok_or_else(|| {
            anyhow::anyhow!(
                "--steps, --relax-steps: no phase of {name} imposes the fracture (its phases:                  {names}): set a phase's steps with --set phases.NAME.steps=N"
            )
        })?;
    if let Some(n) = steps {
        if imposed + 2 != phases.len() {
            anyhow::bail!(
                "--steps: {name} has {} phases after the one that imposes the fracture (its                  phases: {names}): set the one to lengthen with --set phases.NAME.steps=N",
                phases.len() - imposed - 1
            );
        }
        let i = imposed + 1;
        let at = key(i);
        sets.push(format!("{at}.steps={n}"));
        for o in &phases[i].observers {
            match o {
                ObserverSpec::Pictures { steps } => sets.push(format!(
                    "{at}.observers.pictures.steps={}",
                    list(&spread_pictures(steps, n))
                )),
                ObserverSpec::Snapshots { steps } => sets.push(format!(
                    "{at}.observers.snapshots.steps={}",
                    list(&spread_pictures(steps, n))
                )),
                _ => {}
            }
        }
    }
    if let Some(n) = relax_steps {
        sets.push(format!("{}.steps={n}", key(imposed)));
    }
    Ok(sets)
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
