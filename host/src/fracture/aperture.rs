//! The fracture aperture (MODEL.md, experiment 3; the paper's Fig. 6 and 7).
//!
//! The lower wall is a self-affine surface `z(x, y)` ([`super::surface`]); the upper wall is a
//! replica of it translated laterally by `(sx, sy)` (whole grid steps, so the replica is exact)
//! and vertically, without rotation. Both are periodic in `x` and `y`. The aperture is
//!
//! `a(x, y) = z(x + sx, y + sy) + dz - z(x, y)`.
//!
//! **Scaling.** The raw difference `d = h(x + sx, y + sy) - h(x, y)` of the unit-rms surface
//! `h` is mapped linearly onto the requested aperture range `[a_min, a_max]`: the heights are
//! multiplied by `s = (a_max - a_min) / (d_max - d_min)` and the vertical offset is
//! `dz = a_min - s·d_min`, so `min a = a_min` and `max a = a_max` exactly (the paper: 0.5 to 9
//! in units of the kernel range `3h` on a 32 x 32 footprint, thickness 16). Equal `a_min` and
//! `a_max` give two flat parallel plates. The pair is centred at half the thickness.
//!
//! **Contact.** With `a_min <= 0` the replica touches or crosses the surface. [`Contact`]
//! says what happens there: [`Contact::Closed`] keeps the spots as closed regions (rock
//! fractures have real contact areas): where `a < 0` the aperture is 0 and the upper wall
//! follows the lower one, so the solid is continuous and no fluid can enter or pass;
//! [`Contact::Clamp`] raises the upper wall so the aperture never falls below a minimum.
//! Either way the reported minimum is the aperture after the rule, and the fraction of closed
//! (zero-aperture) footprint is part of the statistics.

use super::surface::{SelfAffine, Surface, SurfaceError};

/// What happens where the replica would touch or cross the surface.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Contact {
    /// Keep contact spots as closed regions (aperture 0, continuous solid).
    Closed,
    /// Clamp the aperture to at least this value (raising the upper wall).
    Clamp(f64),
}

/// How to build a fracture.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ApertureSpec {
    /// Hurst exponent of the surface (the paper: 0.7).
    pub hurst: f64,
    /// Footprint along x (flow direction), in units of `3h`.
    pub lx: f64,
    /// Footprint along y.
    pub ly: f64,
    /// Surface grid points per unit length.
    pub resolution: usize,
    /// Lateral shift of the replica `(sx, sy)`, in units of length (rounded to grid steps).
    pub shift: (f64, f64),
    /// Requested aperture range `(a_min, a_max)`.
    pub aperture: (f64, f64),
    /// The contact rule.
    pub contact: Contact,
    /// Height of the box (the paper: 16); the walls are centred in it.
    pub thickness: f64,
    /// Seed of the surface.
    pub seed: u64,
    /// A measured fracture read from files ([`super::import`]) in place of the synthetic
    /// walls: `hurst`, `shift`, `aperture` and `seed` are then unused, and `lx` and `ly`
    /// must equal the file's footprint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measured: Option<super::import::Measured>,
}

impl ApertureSpec {
    /// The paper's fracture: H = 0.7, 32 x 32, aperture 0.5 to 9, thickness 16.
    pub fn paper() -> Self {
        ApertureSpec {
            hurst: 0.7,
            lx: 32.0,
            ly: 32.0,
            resolution: 4,
            shift: (8.0, 4.0),
            aperture: (0.5, 9.0),
            contact: Contact::Closed,
            thickness: 16.0,
            seed: 1,
            measured: None,
        }
    }
}

/// Why a fracture cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ApertureError {
    /// The surface generator refused.
    #[error(transparent)]
    Surface(#[from] SurfaceError),
    /// A measured fracture cannot be read.
    #[error(transparent)]
    Import(#[from] super::import::ImportError),
    /// The footprint does not match the measured map's.
    #[error("{key} = {given}: the measured map's footprint is {file} (after its edges are made periodic): set {key} = {file}")]
    Footprint {
        /// `lx` or `ly`.
        key: &'static str,
        /// The value given.
        given: f64,
        /// The map's.
        file: f64,
    },
    /// The surface grids need more memory than the machine has.
    #[error("not enough memory: {0}")]
    Memory(String),
    /// A replica shift that is a whole multiple of the footprint: the replica is the
    /// surface itself and the aperture a constant.
    #[error("shift = [{}, {}] is a whole multiple of the footprint {} x {} (to the grid): the replica equals the surface and the aperture would be constant, not the range asked for; give a shift that is not (smaller than the footprint)", shift.0, shift.1, footprint.0, footprint.1)]
    Shift {
        /// The shift given.
        shift: (f64, f64),
        /// The footprint `(lx, ly)`.
        footprint: (f64, f64),
    },
    /// A bad number.
    #[error("{field} = {value}: {allowed}")]
    Invalid {
        /// Which setting.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
}

fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    allowed: &'static str,
) -> Result<(), ApertureError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ApertureError::Invalid {
            field,
            value,
            allowed,
        })
    }
}

/// Two walls: `lower(x, y) < z < upper(x, y)` is open.
#[derive(Clone, Debug, PartialEq)]
pub struct Fracture {
    /// The lower wall (absolute heights).
    pub lower: Surface,
    /// The upper wall (absolute heights, `>= lower`).
    pub upper: Surface,
    /// Height of the box.
    pub thickness: f64,
    /// The spec it was made from.
    pub spec: ApertureSpec,
    /// Vertical scale applied to the unit-rms surface (its rms height).
    pub roughness: f64,
    /// The replica's shift in grid steps.
    pub shift_steps: (usize, usize),
}

/// Aperture statistics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ApertureStats {
    /// Smallest aperture.
    pub min: f64,
    /// Largest aperture.
    pub max: f64,
    /// Mean aperture.
    pub mean: f64,
    /// Standard deviation of the aperture.
    pub std: f64,
    /// Fraction of the footprint with zero aperture.
    pub closed_fraction: f64,
    /// Open volume `∫ a dx dy`.
    pub volume: f64,
    /// Lowest point of the lower wall.
    pub lower_min: f64,
    /// Highest point of the upper wall.
    pub upper_max: f64,
    /// Rms height of each wall.
    pub roughness: f64,
}

impl Fracture {
    /// Builds the fracture.
    pub fn new(spec: &ApertureSpec) -> Result<Self, ApertureError> {
        check("lx", spec.lx, spec.lx > 0.0, "must be > 0")?;
        check("ly", spec.ly, spec.ly > 0.0, "must be > 0")?;
        check(
            "resolution",
            spec.resolution as f64,
            (1..=64).contains(&spec.resolution),
            "1 to 64 grid points per unit",
        )?;
        let (a_min, a_max) = spec.aperture;
        check("aperture[0]", a_min, true, "must be finite")?;
        check(
            "aperture[1]",
            a_max,
            a_max >= a_min,
            "must be >= the minimum",
        )?;
        check("aperture[1]", a_max, a_max > 0.0, "must be > 0")?;
        check(
            "thickness",
            spec.thickness,
            spec.thickness > 0.0,
            "must be > 0",
        )?;
        if let Contact::Clamp(m) = spec.contact {
            check("contact.clamp", m, m >= 0.0, "must be >= 0")?;
        }
        let points = (spec.lx * spec.resolution as f64).round().max(2.0)
            * (spec.ly * spec.resolution as f64).round().max(2.0);
        let need = points * super::import::BYTES_PER_GRID_POINT;
        if let Some(what) = crate::memory::shortfall(need, 0.0) {
            return Err(ApertureError::Memory(format!(
                "a {} x {} footprint at resolution {} ({points:.3e} grid points) needs {what}: \
                 a smaller footprint (lx, ly) or resolution",
                spec.lx, spec.ly, spec.resolution
            )));
        }
        let nx = (spec.lx * spec.resolution as f64).round().max(2.0) as usize;
        let ny = (spec.ly * spec.resolution as f64).round().max(2.0) as usize;
        if let Some(m) = &spec.measured {
            return Self::measured(spec, m, nx, ny);
        }
        let h = SelfAffine {
            hurst: spec.hurst,
            nx,
            ny,
            lx: spec.lx,
            ly: spec.ly,
            seed: spec.seed,
        }
        .generate()?;
        let step = |s: f64, n: usize, l: f64| -> usize {
            ((s / l * n as f64).round() as i64).rem_euclid(n as i64) as usize
        };
        let (sx, sy) = (
            step(spec.shift.0, nx, spec.lx),
            step(spec.shift.1, ny, spec.ly),
        );
        if (sx, sy) == (0, 0) && a_max > a_min {
            return Err(ApertureError::Shift {
                shift: spec.shift,
                footprint: (spec.lx, spec.ly),
            });
        }
        let d: Vec<f64> = (0..ny as i64)
            .flat_map(|j| (0..nx as i64).map(move |i| (i, j)))
            .map(|(i, j)| h.at(i + sx as i64, j + sy as i64) - h.at(i, j))
            .collect();
        let (d_min, d_max) = d
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        let s = if a_max > a_min && d_max > d_min {
            (a_max - a_min) / (d_max - d_min)
        } else {
            0.0
        };
        let dz = a_min - s * d_min;
        let floor = match spec.contact {
            Contact::Closed => 0.0,
            Contact::Clamp(m) => m,
        };
        let ap: Vec<f64> = d.iter().map(|&v| (s * v + dz).max(floor)).collect();
        let mean_a = ap.iter().sum::<f64>() / ap.len() as f64;
        let base = 0.5 * spec.thickness - 0.5 * mean_a;
        let lower_h: Vec<f64> = h.heights.iter().map(|&v| base + s * v).collect();
        let upper_h: Vec<f64> = lower_h.iter().zip(&ap).map(|(l, a)| l + a).collect();
        let surf = |heights| Surface {
            nx,
            ny,
            lx: spec.lx,
            ly: spec.ly,
            heights,
        };
        Ok(Fracture {
            lower: surf(lower_h),
            upper: surf(upper_h),
            thickness: spec.thickness,
            spec: spec.clone(),
            roughness: s,
            shift_steps: (sx, sy),
        })
    }

    fn measured(
        spec: &ApertureSpec,
        m: &super::import::Measured,
        nx: usize,
        ny: usize,
    ) -> Result<Self, ApertureError> {
        let (lx, ly) = super::import::footprint(m)?;
        for (key, given, file) in [("lx", spec.lx, lx), ("ly", spec.ly, ly)] {
            if (given - file).abs() > 1e-9 * file {
                return Err(ApertureError::Footprint { key, given, file });
            }
        }
        let (lower, upper) = super::import::walls(m, nx, ny, spec.thickness)?;
        let surf = |heights| Surface {
            nx,
            ny,
            lx: spec.lx,
            ly: spec.ly,
            heights,
        };
        let lower = surf(lower);
        Ok(Fracture {
            roughness: lower.rms(),
            lower,
            upper: surf(upper),
            thickness: spec.thickness,
            spec: spec.clone(),
            shift_steps: (0, 0),
        })
    }

    /// The lower wall's height at `(x, y)` (bilinear, periodic).
    pub fn bottom(&self, x: f64, y: f64) -> f64 {
        self.lower.sample(x, y)
    }

    /// The upper wall's height at `(x, y)`.
    pub fn top(&self, x: f64, y: f64) -> f64 {
        self.upper.sample(x, y)
    }

    /// The aperture at `(x, y)`.
    pub fn aperture(&self, x: f64, y: f64) -> f64 {
        (self.top(x, y) - self.bottom(x, y)).max(0.0)
    }

    /// The aperture at grid point `(i, j)`.
    pub fn aperture_at(&self, i: usize, j: usize) -> f64 {
        let k = j * self.lower.nx + i;
        (self.upper.heights[k] - self.lower.heights[k]).max(0.0)
    }

    /// Grid spacing `(dx, dy)`.
    pub fn spacing(&self) -> (f64, f64) {
        (
            self.lower.lx / self.lower.nx as f64,
            self.lower.ly / self.lower.ny as f64,
        )
    }

    /// Whether `(x, y, z)` lies in the open aperture.
    pub fn is_open(&self, x: f64, y: f64, z: f64) -> bool {
        let (b, t) = (self.bottom(x, y), self.top(x, y));
        z > b && z < t
    }

    /// Where `(x, y, z)` sits across the aperture: 0 on the lower wall, 1 on the upper
    /// (outside `[0, 1]` in the solid; `NaN` where closed).
    pub fn across(&self, x: f64, y: f64, z: f64) -> f64 {
        let (b, t) = (self.bottom(x, y), self.top(x, y));
        if t > b {
            (z - b) / (t - b)
        } else {
            f64::NAN
        }
    }

    /// The distance from a point on the solid side to the nearest wall point (0 in the open
    /// aperture). Exact to the sampling: the wall is sampled on a lateral lattice
    /// of spacing `step` within `reach` of the point; points farther than `reach` from every
    /// wall report `f64::INFINITY`.
    pub fn solid_distance(&self, x: f64, y: f64, z: f64, reach: f64, step: f64) -> f64 {
        let (b, t) = (self.bottom(x, y), self.top(x, y));
        let below = z <= b;
        let above = z >= t;
        if !below && !above {
            return 0.0;
        }
        // Below the lower wall the nearest wall point is on the lower wall; above the upper,
        // on the upper. (At closed spots both coincide.)
        let wall = if below { &self.lower } else { &self.upper };
        let vertical = if below { b - z } else { z - t };
        let mut best = vertical;
        let k = (reach / step).ceil() as i64;
        for jj in -k..=k {
            for ii in -k..=k {
                let (ox, oy) = (ii as f64 * step, jj as f64 * step);
                let r2 = ox * ox + oy * oy;
                if r2 > reach * reach || r2 >= best * best {
                    continue;
                }
                let w = wall.sample(x + ox, y + oy);
                let dzw = if below { w - z } else { z - w };
                // Only wall points on the far side of the point count (the wall bends over it).
                let dzw = dzw.max(0.0);
                let d = (r2 + dzw * dzw).sqrt();
                best = best.min(d);
            }
        }
        if best > reach {
            f64::INFINITY
        } else {
            best
        }
    }

    /// Open volume in `x0 <= x < x1` (the whole width), by the grid.
    pub fn volume_between(&self, x0: f64, x1: f64) -> f64 {
        let (dx, dy) = self.spacing();
        let mut v = 0.0;
        for i in 0..self.lower.nx {
            // Cell i covers [i dx, (i+1) dx); weight by its overlap with [x0, x1).
            let (c0, c1) = (i as f64 * dx, (i + 1) as f64 * dx);
            let w = (c1.min(x1) - c0.max(x0)).max(0.0);
            if w == 0.0 {
                continue;
            }
            for j in 0..self.lower.ny {
                v += self.aperture_at(i, j) * w * dy;
            }
        }
        v
    }

    /// The statistics of the aperture field.
    pub fn stats(&self) -> ApertureStats {
        let n = self.lower.heights.len();
        let ap: Vec<f64> = (0..n)
            .map(|k| (self.upper.heights[k] - self.lower.heights[k]).max(0.0))
            .collect();
        let mean = ap.iter().sum::<f64>() / n as f64;
        let std = (ap.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        let (dx, dy) = self.spacing();
        ApertureStats {
            min: ap.iter().copied().fold(f64::INFINITY, f64::min),
            max: ap.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            mean,
            std,
            closed_fraction: ap.iter().filter(|&&a| a <= 0.0).count() as f64 / n as f64,
            volume: ap.iter().sum::<f64>() * dx * dy,
            lower_min: self.lower.range().0,
            upper_max: self.upper.range().1,
            roughness: self.lower.rms(),
        }
    }
}

impl std::fmt::Display for ApertureStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "aperture min      {:.4}", self.min)?;
        writeln!(f, "aperture max      {:.4}", self.max)?;
        writeln!(f, "aperture mean     {:.4}", self.mean)?;
        writeln!(f, "aperture std      {:.4}", self.std)?;
        writeln!(f, "closed fraction   {:.4}", self.closed_fraction)?;
        writeln!(f, "open volume       {:.2}", self.volume)?;
        writeln!(f, "wall rms height   {:.4}", self.roughness)?;
        writeln!(f, "lower wall min z  {:.4}", self.lower_min)?;
        write!(f, "upper wall max z  {:.4}", self.upper_max)
    }
}
