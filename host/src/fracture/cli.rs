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

impl FractureArgs {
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
