//! What the invasion measures: the rows of `invasion.csv` ([`Record`]) and the front
//! measures across columns and across the aperture ([`Fronts`]); see the invasion module's
//! docs for the definitions.

use super::super::aperture::Fracture;
use meniscus_core::kinds::KindId;
use meniscus_core::DVec3;

/// One row of `invasion.csv`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Record {
    /// Step.
    pub step: u64,
    /// Time.
    pub time: f64,
    /// Fraction of the fracture's open volume (pool to sink) filled by the invader.
    pub saturation: f64,
    /// Leading front (largest column front).
    pub front_leading: f64,
    /// Mean front over columns.
    pub front_mean: f64,
    /// Front at mid-aperture.
    pub front_mid: f64,
    /// Front next to the walls.
    pub front_wall: f64,
    /// `front_mid - front_wall` (> 0 convex, < 0 concave).
    pub curvature: f64,
    /// Invading fluid particles in the system.
    pub fluid: usize,
    /// Particles added to the pool so far, net of removals (the inflow).
    pub inflow: i64,
    /// Particles removed in the sink so far.
    pub outflow: u64,
    /// Resident fluid particles removed in the sink so far.
    pub outflow_resident: u64,
    /// Particles leaked through a wall so far.
    pub leaked: u64,
    /// Invading fluid particles inside the solid now: beyond the reflecting surfaces where
    /// the step has them (never, by construction of the bounce-back), else beyond the
    /// fracture surfaces.
    pub in_walls: usize,
    /// The same curvature measured per column across `y` (each column's mid-aperture front
    /// minus its near-wall front), averaged over the columns whose front has left the pool
    /// by a bin; 0 before any has.
    pub curvature_sections: f64,
    /// Bounces of mobile particles at the reflecting surfaces so far ([`super::InvasionConfig::bounce`]).
    pub bounced: u64,
    /// Invading fluid among the boundary particles now: beyond the fracture surfaces (the
    /// front of the frozen layer) but not beyond the reflecting surfaces behind it.
    pub in_layer: usize,
}

impl Record {
    /// The CSV header.
    pub const HEADER: &'static str = "step,time,saturation,front_leading,front_mean,front_mid,front_wall,curvature,fluid,inflow,outflow,outflow_resident,leaked,in_walls,bounced,curvature_sections,in_layer";

    /// The row as CSV, in [`Record::HEADER`]'s order.
    pub fn csv(&self) -> String {
        format!(
            "{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{},{},{},{},{},{},{},{:.6},{}",
            self.step,
            self.time,
            self.saturation,
            self.front_leading,
            self.front_mean,
            self.front_mid,
            self.front_wall,
            self.curvature,
            self.fluid,
            self.inflow,
            self.outflow,
            self.outflow_resident,
            self.leaked,
            self.in_walls,
            self.bounced,
            self.curvature_sections,
            self.in_layer
        )
    }
}

/// The invading fluid's kind in an invasion run.
pub const FLUID: KindId = KindId(0);
/// The walls' (boundary particles') kind.
pub const WALL: KindId = KindId(1);
/// The resident fluid's kind (two-fluid runs).
pub const RESIDENT: KindId = KindId(2);

/// Per-bin open volumes and the front measures of [`Record`] (see the module docs).
#[derive(Clone, Debug)]
pub struct Fronts {
    bin: f64,
    bins: usize,
    cols: usize,
    col_w: f64,
    x0: f64,
    /// Open volume of bin `b` in column `c`: `vol[c * bins + b]`.
    vol: Vec<f64>,
    /// Open volume of bin `b` over all columns.
    vol_all: Vec<f64>,
    pool_volume: f64,
}

const MID: (f64, f64) = (0.3, 0.7);
const NEAR_WALL: f64 = 0.2;

impl Fronts {
    /// For the fracture between the pool's end `x0` and the sink `x1`, bins of `bin`.
    pub fn new(f: &Fracture, x0: f64, x1: f64, bin: f64) -> Self {
        let bins = ((x1 - x0) / bin).ceil().max(1.0) as usize;
        let ly = f.lower.ly;
        let cols = (ly.floor() as usize).max(1);
        let col_w = ly / cols as f64;
        let (dx, dy) = f.spacing();
        let mut vol = vec![0.0; cols * bins];
        let mut vol_all = vec![0.0; bins];
        for j in 0..f.lower.ny {
            for i in 0..f.lower.nx {
                let (x, y) = ((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dy);
                if x < x0 || x >= x1 {
                    continue;
                }
                let b = (((x - x0) / bin) as usize).min(bins - 1);
                let c = ((y / col_w) as usize).min(cols - 1);
                // Aperture at the cell centre (bilinear), times the cell area.
                let v = f.aperture(x, y) * dx * dy;
                vol[c * bins + b] += v;
                vol_all[b] += v;
            }
        }
        Fronts {
            bin,
            bins,
            cols,
            col_w,
            x0,
            vol,
            vol_all,
            pool_volume: f.volume_between(0.0, x0),
        }
    }

    /// The filled length of a row of bins with counts `n` and full counts `full`.
    fn filled(&self, n: &[f64], full: &[f64]) -> f64 {
        let mut len = self.x0;
        for (c, v) in n.iter().zip(full) {
            let fill = if *v > 0.0 { c / v } else { 1.0 };
            if fill < 0.1 {
                break;
            }
            len += fill.min(1.0) * self.bin;
        }
        len
    }

    /// `[leading, mean, mid-aperture, next-to-wall]` fronts of the [`FLUID`] particles;
    /// `density` is the fallback full density where the pool holds none.
    pub fn measure(&self, f: &Fracture, pos: &[DVec3], kind: &[u8], density: f64) -> [f64; 4] {
        self.from_counts(&self.counts(f, pos, kind), density)
    }

    /// The particle counts [`Fronts::measure`] and [`Fronts::sections`] read (per column and
    /// bin, per bin at mid-aperture and next to the walls, the pool's three counts, and per
    /// column and bin at mid-aperture and next to the walls): integers, so the
    /// counts of several sets of particles (the ranks of a decomposed run) add up exactly
    /// to those of their union. [`Fronts::count_len`] long.
    pub fn counts(&self, f: &Fracture, pos: &[DVec3], kind: &[u8]) -> Vec<u64> {
        let (cb, b) = (self.cols * self.bins, self.bins);
        let mut n = vec![0u64; self.count_len()];
        for (p, &k) in pos.iter().zip(kind) {
            if k != FLUID.0 {
                continue;
            }
            let z = f.across(p.x, p.y, p.z);
            let (is_mid, is_wall) = (
                z > MID.0 && z < MID.1,
                (0.0..NEAR_WALL).contains(&z) || (z > 1.0 - NEAR_WALL && z <= 1.0),
            );
            if p.x < self.x0 {
                n[cb + 2 * b] += 1;
                n[cb + 2 * b + 1] += u64::from(is_mid);
                n[cb + 2 * b + 2] += u64::from(is_wall);
                continue;
            }
            let bin = ((p.x - self.x0) / self.bin) as usize;
            if bin >= self.bins {
                continue;
            }
            let y = p.y.rem_euclid(f.lower.ly);
            let c = ((y / self.col_w) as usize).min(self.cols - 1);
            n[c * self.bins + bin] += 1;
            n[cb + bin] += u64::from(is_mid);
            n[cb + b + bin] += u64::from(is_wall);
            let per_col = cb + 2 * b + 3 + c * self.bins + bin;
            n[per_col] += u64::from(is_mid);
            n[per_col + cb] += u64::from(is_wall);
        }
        n
    }

    /// The length of [`Fronts::counts`].
    pub fn count_len(&self) -> usize {
        3 * self.cols * self.bins + 2 * self.bins + 3
    }

    /// The pool's measured densities of all, mid-aperture and near-wall particles (each per
    /// unit of its band's volume), `density` where the pool holds none.
    fn pool_densities(&self, n: &[f64], density: f64) -> (f64, f64, f64) {
        let (cb, b) = (self.cols * self.bins, self.bins);
        let (pool_all, pool_mid, pool_wall) = (n[cb + 2 * b], n[cb + 2 * b + 1], n[cb + 2 * b + 2]);
        let pv = self.pool_volume.max(1e-12);
        let dens = |count: f64, frac: f64| {
            let d = count / (pv * frac);
            if d > 0.0 {
                d
            } else {
                density
            }
        };
        (
            dens(pool_all, 1.0),
            dens(pool_mid, MID.1 - MID.0),
            dens(pool_wall, 2.0 * NEAR_WALL),
        )
    }

    /// The front curvature per column ([`Record::curvature_sections`]) from
    /// [`Fronts::counts`]: each column's mid-aperture filled length minus its near-wall one
    /// (each band against its own pool density and the column's open volume), averaged over
    /// the columns whose front is more than a bin past the pool.
    pub fn sections(&self, counts: &[u64], density: f64) -> f64 {
        let (cb, b) = (self.cols * self.bins, self.bins);
        let n: Vec<f64> = counts.iter().map(|&c| c as f64).collect();
        let (d_all, d_mid, d_wall) = self.pool_densities(&n, density);
        let base = cb + 2 * b + 3;
        let (mut sum, mut count) = (0.0, 0usize);
        for c in 0..self.cols {
            let cols = c * b..(c + 1) * b;
            let vol = &self.vol[cols.clone()];
            let full = |d: f64, frac: f64| vol.iter().map(|v| v * d * frac).collect::<Vec<_>>();
            if self.filled(&n[cols.clone()], &full(d_all, 1.0)) <= self.x0 + self.bin {
                continue;
            }
            let mid = self.filled(
                &n[base + c * b..base + (c + 1) * b],
                &full(d_mid, MID.1 - MID.0),
            );
            let wall = self.filled(
                &n[base + cb + c * b..base + cb + (c + 1) * b],
                &full(d_wall, 2.0 * NEAR_WALL),
            );
            sum += mid - wall;
            count += 1;
        }
        if count == 0 {
            0.0
        } else {
            sum / count as f64
        }
    }

    /// [`Fronts::measure`] from [`Fronts::counts`] (of all the particles).
    pub fn from_counts(&self, counts: &[u64], density: f64) -> [f64; 4] {
        let (cb, b) = (self.cols * self.bins, self.bins);
        let n: Vec<f64> = counts.iter().map(|&c| c as f64).collect();
        let col_n = &n[..cb];
        let (mid_n, wall_n) = (&n[cb..cb + b], &n[cb + b..cb + 2 * b]);
        // Full counts from the pool's measured densities (fall back to the fill density).
        let (d_all, d_mid, d_wall) = self.pool_densities(&n, density);
        let mut fronts = Vec::with_capacity(self.cols);
        for c in 0..self.cols {
            let n = &col_n[c * self.bins..(c + 1) * self.bins];
            let full: Vec<f64> = self.vol[c * self.bins..(c + 1) * self.bins]
                .iter()
                .map(|v| v * d_all)
                .collect();
            fronts.push(self.filled(n, &full));
        }
        let leading = fronts.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mean = fronts.iter().sum::<f64>() / fronts.len() as f64;
        let full_mid: Vec<f64> = self
            .vol_all
            .iter()
            .map(|v| v * d_mid * (MID.1 - MID.0))
            .collect();
        let full_wall: Vec<f64> = self
            .vol_all
            .iter()
            .map(|v| v * d_wall * 2.0 * NEAR_WALL)
            .collect();
        [
            leading,
            mean,
            self.filled(mid_n, &full_mid),
            self.filled(wall_n, &full_wall),
        ]
    }
}
