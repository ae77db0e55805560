//! `pictures`: the X-Z cross-section at mid-`y` and the X-Y top view of the fracture with
//! its particles (`pictures/NAME_STEP_xz.png`, `..._xy.png` and both stacked in
//! `..._views.png`), drawn by rank 0 from the whole set gathered in id order.

use super::{Observer, Seen, When};
use crate::error::HostError;
use crate::fracture::figures::{self, Projection};
use crate::fracture::invasion::{RESIDENT, WALL};
use crate::ops::Sees;
use crate::output::picture::Canvas;
use crate::output::Outputs;
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::Simulation;

/// The fracture's pictures.
#[derive(Clone, Debug, PartialEq)]
pub struct Pictures {
    /// Its schedule.
    pub when: When,
}

impl Observer for Pictures {
    fn name(&self) -> &'static str {
        "pictures"
    }

    fn sees(&self) -> Sees {
        Sees::Whole
    }

    fn when(&self) -> &When {
        &self.when
    }

    fn observe(
        &mut self,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
        seen: &mut Seen<'_>,
    ) -> Result<(), HostError> {
        let all = eng.gather_particles(sim, |_| true)?;
        if !eng.is_root() {
            return Ok(());
        }
        let (f, s) = (&seen.site.f, &seen.site.c.fracture);
        let (lx, ly, lz) = (s.lx, s.ly, s.thickness);
        let (step, t) = (sim.steps(), sim.time());
        let fluid: Vec<bool> = all.kind.iter().map(|&k| k != WALL.0).collect();
        let second: Vec<bool> = all.kind.iter().map(|&k| k == RESIDENT.0).collect();
        let draw = |projection, title: String| {
            figures::particles(f, projection, &all.pos, &fluid, &second, lx, ly, lz, &title)
        };
        let xz = draw(
            Projection::CrossSection {
                y0: 0.5 * ly,
                half_width: (0.5 * ly).min(0.5),
            },
            format!("x-z section, t = {t:.1}"),
        );
        out.picture(step, "xz", &xz)?;
        let xy = draw(Projection::TopView, format!("x-y top view, t = {t:.1}"));
        out.picture(step, "xy", &xy)?;
        out.picture(step, "views", &Canvas::stack(&[&xz, &xy]))
    }
}
