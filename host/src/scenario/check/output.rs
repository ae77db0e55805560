//! The sections of what a run writes and how it starts: `[output]` and `[relax]`.

use super::{Ctx, OutputPlan};
use crate::error::ScenarioError;
use crate::scenario::{AxisName, Scenario};
use meniscus_core::domain::Dim;

impl Scenario {
    /// `[output]`: snapshots and diagnostics every at least 1 step (diagnostics default to
    /// the snapshots' period), pictures 16 to 8192 pixels wide (default 640) along an axis
    /// (default z, the only one in 2D).
    pub(super) fn output(&self, cx: &Ctx) -> Result<OutputPlan, ScenarioError> {
        let o = &self.output;
        if o.snapshot_every == 0 {
            return Err(ScenarioError::invalid(
                "output.snapshot_every",
                0,
                "at least 1 step",
            ));
        }
        let diagnostics_every = o.diagnostics_every.unwrap_or(o.snapshot_every);
        if diagnostics_every == 0 {
            return Err(ScenarioError::invalid(
                "output.diagnostics_every",
                0,
                "at least 1 step",
            ));
        }
        let png_width = o.png_width.unwrap_or(640);
        if !(16..=8192).contains(&png_width) {
            return Err(ScenarioError::invalid(
                "output.png_width",
                png_width,
                "16 to 8192 pixels",
            ));
        }
        let view = o.view.map_or(2, AxisName::index);
        if cx.dim == Dim::Two && view != 2 {
            return Err(ScenarioError::invalid(
                "output.view",
                format!("{:?}", o.view),
                "\"z\" in 2D (the picture is the x-y plane)",
            ));
        }
        let shape_every = o.shape_every.unwrap_or(0);
        if o.shape_every == Some(0) {
            return Err(ScenarioError::invalid(
                "output.shape_every",
                0,
                "at least 1 step (leave it out for no shape.csv)",
            ));
        }
        if let Some(d) = o.shape_density {
            if !(d.is_finite() && d > 0.0) {
                return Err(ScenarioError::invalid(
                    "output.shape_density",
                    d,
                    "a positive density (leave it out for half the largest density)",
                ));
            }
        }
        Ok(OutputPlan {
            snapshot_every: o.snapshot_every,
            diagnostics_every,
            checkpoint_every: o.checkpoint_every,
            vtu: o.vtu,
            png: o.png,
            png_width,
            view,
            shape_every,
            shape_density: o.shape_density,
        })
    }

    /// `[relax]` (optional): at least 1 step, velocities zeroed every at least 1 step; the
    /// section itself is kept as given.
    pub(super) fn relax(&self) -> Result<(), ScenarioError> {
        if let Some(r) = &self.relax {
            if r.steps == 0 {
                return Err(ScenarioError::invalid(
                    "relax.steps",
                    0,
                    "at least 1 (or remove [relax])",
                ));
            }
            if r.damp_every == 0 {
                return Err(ScenarioError::invalid(
                    "relax.damp_every",
                    0,
                    "at least 1 step",
                ));
            }
        }
        Ok(())
    }
}
