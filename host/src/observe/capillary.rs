//! `capillary`: the liquid's pressure along the fracture and the capillary pressure at its
//! meniscus, for the capillary pressure-saturation experiments (`pc-slit`, docs/CURVES.md).
//!
//! A wetting liquid held in a fracture above a reservoir, under gravity `g` along `x`
//! towards it, is at rest when its pressure falls hydrostatically up the column,
//! `dp/dx = ρ g`, to `-Pc` just below the meniscus (the gas, here empty space, is at zero
//! pressure): Pc is read there, not from the reservoir's set-up. The pressure is the
//! mechanical one, the diagonal of the pressure tensor of docs/MODEL.md (the virial of the
//! SPH pressure term \[8\] and of the pairwise force \[11\], plus the kinetic part), which is the
//! pressure of the Laplace and Kirkwood-Buff validations, measured in a band `band` thick
//! about the aperture's mid-plane: beyond a kernel range of the walls the liquid is a bulk
//! liquid, its tensor isotropic, and its pressure the thermodynamic one.
//!
//! It samples every `every` steps and writes a row at the end of every `window` steps and
//! of its phase, the means of the window's samples (one sample's band pressure in a bin of
//! 0.25 holds some 30 particles and scatters by more than the capillary pressure itself; a
//! window of a few hundred samples brings it below a tenth of it). The running sums go into
//! the checkpoint. In bins of `invasion.bin` along `x` from the pool's end to the sink:
//!
//! * `capillary_profile.csv`: each bin's fill (its invading fluid over the liquid density
//!   times its open volume: the saturation of that slice of the fracture), the mid-band's
//!   fill (the same over the band's own density in the full bins), the band's pressure `p`
//!   (the mean of the diagonal) and `p_xx`, and the slice's capillary pressure
//!   `Pc(x) = -(p̄ + ρ g (x - x̄))`: the hydrostatic line through the centroid `(x̄, p̄)` of
//!   the full bins the meniscus's line goes through. At rest the liquid's gradient is `ρ g`
//!   exactly; the fitted slope scatters by tens of percent over a few bins and is not
//!   extrapolated up the column. The slices' `(fill, Pc)` pairs of one window at rest are a
//!   capillary pressure-saturation curve (the hanging-column method; `meniscus retention`
//!   fits it);
//! * `capillary.csv`: the saturation; the meniscus `x_m`, the mid-band's filled length from
//!   the pool (the bins' fills, each capped at 1, summed up to the first nearly empty one:
//!   the height of the meniscus's lowest part, where the continuum's `-Pc` is); the
//!   least-squares line `p(x)` through the full bins more than a kernel range from the
//!   pool and from `x_m`, its slope against `ρ g`, and its value at `x_m`:
//!   `capillary_pressure = -p(x_m)`. Between parallel plates of aperture `a` Young-Laplace
//!   gives `2 σ cos θ / a`.
//!
//! The virial needs every neighbour of a particle: the observer runs in one process (it
//! refuses a decomposed run).

use super::{Observer, Seen, When};
use crate::error::HostError;
use crate::fracture::invasion::FLUID;
use crate::ops::Sees;
use crate::output::Outputs;
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::{DVec3, Simulation};

/// The per-bin table.
pub const PROFILE_CSV: &str = "capillary_profile.csv";
/// Its header.
pub const PROFILE_HEADER: &str =
    "step,x,fill,band_fill,band_count,pressure,pressure_xx,capillary_pressure";
/// The meniscus table.
pub const CSV: &str = "capillary.csv";
/// Its header.
pub const HEADER: &str = "step,time,g,samples,saturation,meniscus,height,bins_fitted,slope,\
hydrostatic_slope,pressure_at_meniscus,capillary_pressure";

/// A bin counts as full above this fill.
const FULL: f64 = 0.9;
/// The filled length stops at the first bin below this fill.
pub const EMPTY: f64 = 0.1;
/// The fit keeps this far from the pool's end and from the meniscus: a kernel range.
pub const MARGIN: f64 = 1.0;

/// The liquid's pressure and the meniscus's capillary pressure.
#[derive(Clone, Debug, PartialEq)]
pub struct Capillary {
    /// Its samples' schedule.
    pub when: When,
    /// Steps of samples averaged into one row.
    pub window: u64,
    /// Thickness of the band about the mid-plane.
    pub band: f64,
    /// The window's sums so far.
    sums: Sums,
}

/// Per-bin sums over a window's samples.
#[derive(Clone, Debug, Default, PartialEq)]
struct Sums {
    /// Samples summed.
    samples: u64,
    /// Fluid particles per bin.
    count: Vec<f64>,
    /// Of them in the band.
    band_count: Vec<f64>,
    /// The band's summed virial.
    band_virial: Vec<DVec3>,
}

/// The version of its checkpoint state.
const STATE_VERSION: u32 = 1;

impl Capillary {
    /// Samples every `every` steps, a row every `window` (a multiple of `every`), in a band
    /// `band` thick.
    pub fn new(every: u64, window: u64, band: f64) -> Self {
        Capillary {
            when: When::Every(every),
            window,
            band,
            sums: Sums::default(),
        }
    }
}

/// What one firing measures.
#[derive(Clone, Debug, PartialEq)]
pub struct Meniscus {
    /// The mid-band's filled length from the pool's end.
    pub height: f64,
    /// The line's slope `dp/dx`.
    pub slope: f64,
    /// The line's value at the meniscus.
    pub pressure_at_meniscus: f64,
    /// The bins the line went through.
    pub fitted: usize,
    /// Their mean position.
    pub mean_x: f64,
    /// Their mean pressure.
    pub mean_p: f64,
}

/// The meniscus of a column, from bin centres `x`, mid-band fills and pressures: the
/// mid-band's filled length `Σ min(fill, 1) · bin` from `x0` up to the first bin below
/// [`EMPTY`], and the line through the full bins' pressures more than [`MARGIN`] from `x0`
/// and from the meniscus. `None` if fewer than two bins are left for the line.
pub fn meniscus(x0: f64, bin: f64, x: &[f64], fill: &[f64], p: &[f64]) -> Option<Meniscus> {
    let mut height = 0.0;
    for &f in fill {
        if f < EMPTY {
            break;
        }
        height += f.min(1.0) * bin;
    }
    let xm = x0 + height;
    let keep: Vec<usize> = (0..x.len())
        .filter(|&b| fill[b] > FULL && x[b] > x0 + MARGIN && x[b] < xm - MARGIN)
        .collect();
    if keep.len() < 2 {
        return None;
    }
    let n = keep.len() as f64;
    let mx = keep.iter().map(|&b| x[b]).sum::<f64>() / n;
    let mp = keep.iter().map(|&b| p[b]).sum::<f64>() / n;
    let sxx: f64 = keep.iter().map(|&b| (x[b] - mx).powi(2)).sum();
    let sxp: f64 = keep.iter().map(|&b| (x[b] - mx) * (p[b] - mp)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxp / sxx;
    Some(Meniscus {
        height,
        slope,
        pressure_at_meniscus: mp + slope * (xm - mx),
        fitted: keep.len(),
        mean_x: mx,
        mean_p: mp,
    })
}

impl Observer for Capillary {
    fn name(&self) -> &'static str {
        "capillary"
    }

    fn sees(&self) -> Sees {
        Sees::Rank
    }

    fn when(&self) -> &When {
        &self.when
    }

    fn needs_fresh_pairs(&self) -> bool {
        true
    }

    fn save(&self) -> Option<(u32, serde_json::Value)> {
        // The sums as bit patterns, so a resumed run averages exactly what it would have.
        let s = &self.sums;
        let bits = |v: &mut dyn Iterator<Item = f64>| v.map(f64::to_bits).collect::<Vec<u64>>();
        Some((
            STATE_VERSION,
            serde_json::json!({
                "samples": s.samples,
                "count": bits(&mut s.count.iter().copied()),
                "band_count": bits(&mut s.band_count.iter().copied()),
                "band_virial": bits(&mut s.band_virial.iter().flat_map(|v| v.to_array())),
            }),
        ))
    }

    fn restore(&mut self, version: u32, v: &serde_json::Value) -> Result<(), String> {
        #[derive(serde::Deserialize)]
        struct Saved {
            samples: u64,
            count: Vec<u64>,
            band_count: Vec<u64>,
            band_virial: Vec<u64>,
        }
        let s: Saved = crate::ops::read_state("capillary", version, STATE_VERSION, v)?;
        let n = s.count.len();
        if s.band_count.len() != n || s.band_virial.len() != 3 * n {
            return Err(format!(
                "`capillary` state: {n} bins of counts, {} of band counts and {} virial \
                 components (3 per bin)",
                s.band_count.len(),
                s.band_virial.len()
            ));
        }
        let f = |v: &[u64]| v.iter().map(|&b| f64::from_bits(b)).collect::<Vec<f64>>();
        let virial = f(&s.band_virial);
        self.sums = Sums {
            samples: s.samples,
            count: f(&s.count),
            band_count: f(&s.band_count),
            band_virial: virial
                .chunks_exact(3)
                .map(|c| DVec3::new(c[0], c[1], c[2]))
                .collect(),
        };
        Ok(())
    }

    fn open(&mut self, out: &mut Outputs, cut: Option<u64>) -> Result<(), HostError> {
        out.open_table(PROFILE_CSV, PROFILE_HEADER, cut)?;
        out.open_table(CSV, HEADER, cut)
    }

    fn observe(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
        seen: &mut Seen<'_>,
    ) -> Result<(), HostError> {
        if eng.ranks() > 1 {
            return Err(HostError::Core(
                "the `capillary` observer sums each particle's virial over all its neighbours, \
                 which a decomposed run does not keep after a step: run it in one process \
                 (without mpirun)"
                    .into(),
            ));
        }
        let mut virial = vec![DVec3::ZERO; sim.len()];
        if !sim.particle_virials(&mut virial) {
            return Err(HostError::Core(
                "the `capillary` observer found the densities stale".into(),
            ));
        }
        let (site, c) = (seen.site, &seen.site.c);
        let (x0, x1, bin) = (c.pool_length, site.sink, c.bin);
        let bins = (((x1 - x0) / bin).ceil() as usize).max(1);
        let sums = &mut self.sums;
        if sums.samples == 0 || sums.count.len() != bins {
            *sums = Sums {
                samples: 0,
                count: vec![0.0; bins],
                band_count: vec![0.0; bins],
                band_virial: vec![DVec3::ZERO; bins],
            };
        }
        sums.samples += 1;
        let (pos, kind) = (sim.positions(), sim.kind_indices());
        for i in 0..sim.len() {
            let q = pos[i];
            if kind[i] != FLUID.0 || q.x < x0 || q.x >= x1 || !site.f.is_open(q.x, q.y, q.z) {
                continue;
            }
            let b = (((q.x - x0) / bin) as usize).min(bins - 1);
            sums.count[b] += 1.0;
            let mid = 0.5 * (site.f.bottom(q.x, q.y) + site.f.top(q.x, q.y));
            if (q.z - mid).abs() < 0.5 * self.band {
                sums.band_count[b] += 1.0;
                sums.band_virial[b] += virial[i];
            }
        }
        // A row at the end of each window and of the phase.
        if !(seen.step.is_multiple_of(self.window) && seen.step > 0 || seen.step == seen.last) {
            return Ok(());
        }
        let sums = std::mem::take(&mut self.sums);
        let m = sums.samples as f64;
        let count: Vec<f64> = sums.count.iter().map(|n| n / m).collect();
        let band_count: Vec<f64> = sums.band_count.iter().map(|n| n / m).collect();
        let band_virial: Vec<DVec3> = sums.band_virial.iter().map(|&v| v / m).collect();
        let ly = sim.config().domain.hi.y - sim.config().domain.lo.y;
        let xs: Vec<f64> = (0..bins).map(|b| x0 + (b as f64 + 0.5) * bin).collect();
        let open: Vec<f64> = (0..bins)
            .map(|b| {
                let lo = x0 + b as f64 * bin;
                site.f.volume_between(lo, (lo + bin).min(x1))
            })
            .collect();
        let fill: Vec<f64> = (0..bins)
            .map(|b| count[b] / (c.density * open[b]).max(f64::MIN_POSITIVE))
            .collect();
        // The band's own density in the full bins normalises its fill.
        let band_volume = bin * ly * self.band;
        let full: Vec<usize> = (0..bins).filter(|&b| fill[b] > FULL).collect();
        let band_density = if full.is_empty() {
            c.density
        } else {
            full.iter().map(|&b| band_count[b]).sum::<f64>() / (full.len() as f64 * band_volume)
        };
        let band_fill: Vec<f64> = band_count
            .iter()
            .map(|&n| n / (band_density * band_volume))
            .collect();
        let pressure: Vec<DVec3> = band_virial.iter().map(|&v| v / band_volume).collect();
        let mean: Vec<f64> = pressure.iter().map(|p| (p.x + p.y + p.z) / 3.0).collect();
        let step = sim.steps();
        let g = sim.config().gravity.x;
        let line = meniscus(x0, bin, &xs, &band_fill, &mean);
        for b in 0..bins {
            let pc = match &line {
                Some(m) => format!("{:.6e}", -(m.mean_p + c.density * g * (xs[b] - m.mean_x))),
                None => "NaN".into(),
            };
            out.table_row(
                PROFILE_CSV,
                &format!(
                    "{step},{:.4},{:.5},{:.5},{:.3},{:.6e},{:.6e},{pc}",
                    xs[b], fill[b], band_fill[b], band_count[b], mean[b], pressure[b].x
                ),
            )?;
        }
        let saturation = count.iter().sum::<f64>() / (c.density * site.open_volume);
        let row = match line {
            Some(m) => format!(
                "{step},{:.6},{g},{},{saturation:.6},{:.5},{:.5},{},{:.6e},{:.6e},{:.6e},{:.6e}",
                sim.time(),
                sums.samples,
                x0 + m.height,
                m.height,
                m.fitted,
                m.slope,
                c.density * g,
                m.pressure_at_meniscus,
                -m.pressure_at_meniscus
            ),
            None => format!(
                "{step},{:.6},{g},{},{saturation:.6},NaN,NaN,0,NaN,{:.6e},NaN,NaN",
                sim.time(),
                sums.samples,
                c.density * g
            ),
        };
        out.table_row(CSV, &row)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hydrostatic_column_gives_its_meniscus_pressure() {
        // Bins of 0.5 from x0 = 1: full to x = 6 (ten bins), a half bin, then empty; the
        // pressure p = 0.2 - 0.1 (x - 1), so at the meniscus (x = 6.25) p = -0.325.
        let (x0, bin) = (1.0, 0.5);
        let x: Vec<f64> = (0..20).map(|b| x0 + (b as f64 + 0.5) * bin).collect();
        let fill: Vec<f64> = (0..20)
            .map(|b| match b {
                0..=9 => 1.0,
                10 => 0.5,
                _ => 0.0,
            })
            .collect();
        let p: Vec<f64> = x.iter().map(|x| 0.2 - 0.1 * (x - 1.0)).collect();
        let m = meniscus(x0, bin, &x, &fill, &p).unwrap();
        assert!((m.height - 5.25).abs() < 1e-12);
        assert!((m.slope + 0.1).abs() < 1e-12);
        assert!((m.pressure_at_meniscus + 0.325).abs() < 1e-12);
        // The centroid of the fitted bins (x = 2.25 ... 4.75) lies on the line.
        assert!((m.mean_x - 3.5).abs() < 1e-12);
        assert!((m.mean_p - (0.2 - 0.1 * 2.5)).abs() < 1e-12);
        // Bins within a kernel range of the pool and of the meniscus are left out.
        assert_eq!(m.fitted, 6);
        // A column too short for a line.
        let short: Vec<f64> = (0..20).map(|b| if b < 3 { 1.0 } else { 0.0 }).collect();
        assert!(meniscus(x0, bin, &x, &short, &p).is_none());
    }
}
