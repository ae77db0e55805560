//! `fronts`: a row of `invasion.csv` ([`Record`]): the saturation, the leading and mean
//! fronts, the front curvature across the aperture, and the operators' counters (inflow,
//! outflow, leaks, bounces), from counts summed over the ranks (integers: the file is byte
//! for byte that of one process). The measures are defined in
//! [`crate::fracture::invasion`] (its "Measures").

use super::{Observer, Seen, When};
use crate::error::HostError;
use crate::fracture::invasion::{Record, FLUID};
use crate::ops::Sees;
use crate::output::Outputs;
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;

/// The table's file.
pub const CSV: &str = "invasion.csv";

/// Saturation and fronts.
#[derive(Clone, Debug, PartialEq)]
pub struct Fronts {
    /// Its schedule.
    pub when: When,
}

impl Fronts {
    /// The row now: counts of the whole set (summed over the ranks, exact).
    pub fn record(
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        seen: &Seen<'_>,
    ) -> Result<Record, HostError> {
        let (site, t) = (seen.site, &seen.tally);
        let (c, f) = (&site.c, &site.f);
        let (pos, kind) = (sim.positions(), sim.kind_indices());
        let surfaces = sim.surfaces();
        let (mut in_walls, mut in_layer, mut in_fracture, mut fluid) = (0u64, 0u64, 0u64, 0u64);
        for (p, &k) in pos.iter().zip(kind) {
            if k != FLUID.0 {
                continue;
            }
            fluid += 1;
            let among = p.z < f.bottom(p.x, p.y) || p.z > f.top(p.x, p.y);
            in_layer += u64::from(among);
            // Beyond the solid's face: the reflecting surfaces where the step has them.
            in_walls += u64::from(match &surfaces {
                Some(s) => s.outside(*p),
                None => among,
            });
            in_fracture += u64::from(p.x >= c.pool_length && p.x < site.sink);
        }
        let mut counts = site.fronts.counts(f, pos, kind);
        counts.extend([in_walls, in_layer, in_fracture, fluid]);
        eng.sum_u64(&mut counts)?;
        let m = site.fronts.count_len();
        let (in_walls, in_layer, in_fracture, fluid) =
            (counts[m], counts[m + 1], counts[m + 2], counts[m + 3]);
        let [front_leading, front_mean, front_mid, front_wall] =
            site.fronts.from_counts(&counts[..m], c.density);
        Ok(Record {
            step: sim.steps(),
            time: sim.time(),
            saturation: in_fracture as f64 / (c.density * site.open_volume),
            front_leading,
            front_mean,
            front_mid,
            front_wall,
            curvature: front_mid - front_wall,
            curvature_sections: site.fronts.sections(&counts[..m], c.density),
            fluid: fluid as usize,
            inflow: t.inflow,
            outflow: t.outflow,
            outflow_resident: t.outflow_resident,
            leaked: t.leaked,
            in_walls: in_walls as usize,
            in_layer: in_layer as usize,
            bounced: t.bounced,
        })
    }
}

impl Observer for Fronts {
    fn name(&self) -> &'static str {
        "fronts"
    }

    fn sees(&self) -> Sees {
        Sees::Rank
    }

    fn when(&self) -> &When {
        &self.when
    }

    fn open(&mut self, out: &mut Outputs, cut: Option<u64>) -> Result<(), HostError> {
        out.open_table(CSV, Record::HEADER, cut)
    }

    fn observe(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
        seen: &mut Seen<'_>,
    ) -> Result<(), HostError> {
        let r = Self::record(sim, eng, seen)?;
        out.table_row(CSV, &r.csv())?;
        seen.records.push(r);
        Ok(())
    }
}
