//! The section of the walls: `[[walls]]`, reflecting planes and cylinders, Morris's no-slip
//! walls and the boundary layers that become fills.

use super::kinds::KindTable;
use super::{finite, fmt_vec, positive, unused, Ctx, Fill, Method, WallDef};
use crate::error::ScenarioError;
use crate::scenario::{Scenario, WallKind, WallSpec};
use meniscus_core::domain::{Dim, Domain};
use meniscus_core::placement::Shape;
use meniscus_core::walls::{Cylinder, NoSlipWall, Plane, WallMotion};
use meniscus_core::DVec3;

/// The checked walls.
pub(super) struct Walls {
    /// The walls the core holds, in order.
    pub(super) walls: Vec<WallDef>,
    /// Morris's cap β_max \[13\] if a no-slip wall gave one.
    pub(super) beta_max: Option<f64>,
    /// The boundary layers as lattice fills, in order.
    pub(super) layers: Vec<Fill>,
}

impl Scenario {
    /// `[[walls]]`: each a reflecting plane or cylinder ([`reflecting`]), a no-slip wall
    /// ([`no_slip`]) or a boundary layer ([`layer`]); then at most
    /// [`MAX_PLANES`](meniscus_core::walls::MAX_PLANES) planes,
    /// [`MAX_CYLINDERS`](meniscus_core::walls::MAX_CYLINDERS) cylinders and
    /// [`MAX_NO_SLIP`](meniscus_core::walls::MAX_NO_SLIP) no-slip walls.
    pub(super) fn walls(
        &self,
        cx: &Ctx,
        domain: &Domain,
        kinds: &KindTable,
    ) -> Result<Walls, ScenarioError> {
        let mut walls = Vec::new();
        let mut layers = Vec::new();
        let mut beta_max: Option<f64> = None;
        for (i, w) in self.walls.iter().enumerate() {
            let key = format!("walls[{i}]");
            match w.kind {
                WallKind::Plane | WallKind::Cylinder => walls.push(reflecting(cx, &key, w)?),
                WallKind::NoSlip => walls.push(no_slip(cx, &key, w, &mut beta_max)?),
                WallKind::Layer => layers.push(layer(cx, domain, kinds, &key, w)?),
            }
        }
        counts(&walls)?;
        Ok(Walls {
            walls,
            beta_max,
            layers,
        })
    }
}

/// A reflecting plane or cylinder at `key`: none of a layer's or a no-slip wall's keys, a
/// finite motion (`speed` from `start` to `stop`, not before `start`) and removal time
/// `until`; then [`plane`] or [`cylinder`].
fn reflecting(cx: &Ctx, key: &str, w: &WallSpec) -> Result<WallDef, ScenarioError> {
    let k = |f: &str| format!("{key}.{f}");
    let what = if w.kind == WallKind::Plane {
        "a plane"
    } else {
        "a cylinder"
    };
    unused(&k("kind"), &w.kind_name, what)?;
    unused(&k("thickness"), &w.thickness, what)?;
    unused(&k("spacing"), &w.spacing, what)?;
    unused(&k("beta_max"), &w.beta_max, what)?;
    let speed = finite(&k("speed"), w.speed.unwrap_or(0.0))?;
    let start = finite(&k("start"), w.start.unwrap_or(0.0))?;
    let stop = match w.stop {
        Some(s) => finite(&k("stop"), s)?,
        None if w.speed.is_some() => f64::MAX,
        None => start,
    };
    if stop < start {
        return Err(ScenarioError::invalid(
            k("stop"),
            stop,
            format!("not before start = {start}"),
        ));
    }
    if let Some(u) = w.until {
        finite(&k("until"), u)?;
    }
    let motion = WallMotion { speed, start, stop };
    if w.kind == WallKind::Plane {
        plane(cx, key, w, what, motion)
    } else {
        cylinder(cx, key, w, what, motion)
    }
}

/// A reflecting plane at `key`: a point and a non-zero normal, none of a cylinder's keys.
fn plane(
    cx: &Ctx,
    key: &str,
    w: &WallSpec,
    what: &str,
    motion: WallMotion,
) -> Result<WallDef, ScenarioError> {
    let k = |f: &str| format!("{key}.{f}");
    unused(&k("center"), &w.center, what)?;
    unused(&k("axis"), &w.axis, what)?;
    unused(&k("radius"), &w.radius, what)?;
    unused(&k("inside"), &w.inside, what)?;
    let point = cx.vector(
        &k("point"),
        cx.need(&k("point"), &w.point, "a plane needs a point")?,
    )?;
    let normal = nonzero(
        &k("normal"),
        cx.vector(
            &k("normal"),
            cx.need(&k("normal"), &w.normal, "a plane needs a normal")?,
        )?,
    )?;
    Ok(WallDef::Plane {
        plane: Plane {
            point,
            normal,
            motion,
        },
        until: w.until,
    })
}

/// A reflecting cylinder at `key`: a center, a non-zero axis in 3D (z in 2D) and a radius
/// `> 0`, none of a plane's keys.
fn cylinder(
    cx: &Ctx,
    key: &str,
    w: &WallSpec,
    what: &str,
    motion: WallMotion,
) -> Result<WallDef, ScenarioError> {
    let k = |f: &str| format!("{key}.{f}");
    unused(&k("point"), &w.point, what)?;
    unused(&k("normal"), &w.normal, what)?;
    let center = cx.vector(
        &k("center"),
        cx.need(&k("center"), &w.center, "a cylinder needs a center")?,
    )?;
    let axis = if cx.dim == Dim::Three {
        nonzero(
            &k("axis"),
            cx.vector(
                &k("axis"),
                cx.need(&k("axis"), &w.axis, "a 3D cylinder needs an axis")?,
            )?,
        )?
    } else {
        unused(&k("axis"), &w.axis, "a 2D circle (its axis is z)")?;
        DVec3::Z
    };
    let radius = positive(
        &k("radius"),
        *cx.need(&k("radius"), &w.radius, "a cylinder needs a radius")?,
    )?;
    Ok(WallDef::Cylinder {
        cylinder: Cylinder {
            center,
            axis,
            radius,
            inside: w.inside.unwrap_or(true),
            motion,
        },
        until: w.until,
    })
}

/// A Morris no-slip wall at `key`: a point and a non-zero normal, and Morris's cap β_max
/// \[13\] at least 1 and the same on every no-slip wall (kept in `beta_max`).
fn no_slip(
    cx: &Ctx,
    key: &str,
    w: &WallSpec,
    beta_max: &mut Option<f64>,
) -> Result<WallDef, ScenarioError> {
    let k = |f: &str| format!("{key}.{f}");
    let what = "a no-slip wall";
    for (f, set) in [
        ("center", w.center.is_some()),
        ("axis", w.axis.is_some()),
        ("radius", w.radius.is_some()),
        ("inside", w.inside.is_some()),
        ("speed", w.speed.is_some()),
        ("start", w.start.is_some()),
        ("stop", w.stop.is_some()),
        ("until", w.until.is_some()),
        ("kind", w.kind_name.is_some()),
        ("thickness", w.thickness.is_some()),
        ("spacing", w.spacing.is_some()),
    ] {
        if set {
            return Err(ScenarioError::invalid(
                k(f),
                "(set)",
                format!("not used by {what}: remove it"),
            ));
        }
    }
    let point = cx.vector(
        &k("point"),
        cx.need(&k("point"), &w.point, "a no-slip wall needs a point")?,
    )?;
    let normal = nonzero(
        &k("normal"),
        cx.vector(
            &k("normal"),
            cx.need(&k("normal"), &w.normal, "a no-slip wall needs a normal")?,
        )?,
    )?;
    if let Some(b) = w.beta_max {
        if !(b.is_finite() && b >= 1.0) {
            return Err(ScenarioError::invalid(
                k("beta_max"),
                b,
                "a number >= 1 (Morris: 1.5)",
            ));
        }
        if beta_max.is_some_and(|old| old != b) {
            return Err(ScenarioError::invalid(
                k("beta_max"),
                b,
                "the same on every no-slip wall",
            ));
        }
        *beta_max = Some(b);
    }
    Ok(WallDef::NoSlip(NoSlipWall { point, normal }))
}

/// A boundary layer at `key`: a boundary kind, a point, a normal along one axis, a
/// thickness and a lattice spacing `> 0`, inside the domain on a non-periodic axis; it
/// becomes a lattice fill of the kind.
fn layer(
    cx: &Ctx,
    domain: &Domain,
    kinds: &KindTable,
    key: &str,
    w: &WallSpec,
) -> Result<Fill, ScenarioError> {
    let k = |f: &str| format!("{key}.{f}");
    let what = "a boundary layer";
    for (f, set) in [
        ("center", w.center.is_some()),
        ("axis", w.axis.is_some()),
        ("radius", w.radius.is_some()),
        ("inside", w.inside.is_some()),
        ("speed", w.speed.is_some()),
        ("start", w.start.is_some()),
        ("stop", w.stop.is_some()),
        ("until", w.until.is_some()),
        ("beta_max", w.beta_max.is_some()),
    ] {
        if set {
            return Err(ScenarioError::invalid(
                k(f),
                "(set)",
                format!("not used by {what}: remove it"),
            ));
        }
    }
    let name = cx.need(
        &k("kind"),
        &w.kind_name,
        "a layer needs the kind of its boundary particles",
    )?;
    let kind = kinds.index(k("kind"), name)?;
    if kinds.mobile(kind) {
        return Err(ScenarioError::invalid(
            k("kind"),
            format!("{name:?}"),
            "a boundary kind (mobile = false)",
        ));
    }
    let point = cx.vector(
        &k("point"),
        cx.need(&k("point"), &w.point, "a layer needs a point")?,
    )?;
    let normal = cx.vector(
        &k("normal"),
        cx.need(&k("normal"), &w.normal, "a layer needs a normal")?,
    )?;
    let axes: Vec<usize> = (0..cx.n).filter(|&a| normal[a] != 0.0).collect();
    if axes.len() != 1 {
        return Err(ScenarioError::invalid(
            k("normal"),
            fmt_vec(w.normal.as_deref().unwrap_or(&[])),
            "along one axis, e.g. [0, 1] or [0, 0, -1]",
        ));
    }
    let a = axes[0];
    let thickness = positive(
        &k("thickness"),
        *cx.need(
            &k("thickness"),
            &w.thickness,
            "a layer needs a thickness (one kernel range fills the support)",
        )?,
    )?;
    let spacing = positive(
        &k("spacing"),
        *cx.need(&k("spacing"), &w.spacing, "a layer needs a lattice spacing")?,
    )?;
    let (mut blo, mut bhi) = (domain.lo, domain.hi);
    if normal[a] > 0.0 {
        blo[a] = point[a] - thickness;
        bhi[a] = point[a];
    } else {
        blo[a] = point[a];
        bhi[a] = point[a] + thickness;
    }
    if cx.dim == Dim::Two {
        blo.z = 0.0;
        bhi.z = 0.0;
    }
    if !domain.periodic[a] && (blo[a] < domain.lo[a] - 1e-9 || bhi[a] > domain.hi[a] + 1e-9) {
        return Err(ScenarioError::invalid(
            k("thickness"),
            thickness,
            format!(
                "a layer inside the domain: it spans [{}, {}) on axis {a}, the domain [{}, {})",
                blo[a], bhi[a], domain.lo[a], domain.hi[a]
            ),
        ));
    }
    let shape = Shape::Box { lo: blo, hi: bhi };
    let method = Method::Lattice(spacing);
    Ok(Fill {
        kind,
        shape,
        method,
        velocity: DVec3::ZERO,
    })
}

/// At most as many planes, cylinders and no-slip walls as the core holds.
fn counts(walls: &[WallDef]) -> Result<(), ScenarioError> {
    if walls
        .iter()
        .filter(|w| matches!(w, WallDef::Plane { .. }))
        .count()
        > meniscus_core::walls::MAX_PLANES
    {
        return Err(ScenarioError::invalid(
            "walls",
            "too many planes",
            format!("at most {} planes", meniscus_core::walls::MAX_PLANES),
        ));
    }
    if walls
        .iter()
        .filter(|w| matches!(w, WallDef::Cylinder { .. }))
        .count()
        > meniscus_core::walls::MAX_CYLINDERS
    {
        return Err(ScenarioError::invalid(
            "walls",
            "too many cylinders",
            format!("at most {} cylinders", meniscus_core::walls::MAX_CYLINDERS),
        ));
    }
    if walls
        .iter()
        .filter(|w| matches!(w, WallDef::NoSlip(_)))
        .count()
        > meniscus_core::walls::MAX_NO_SLIP
    {
        return Err(ScenarioError::invalid(
            "walls",
            "too many no-slip walls",
            format!(
                "at most {} no-slip walls",
                meniscus_core::walls::MAX_NO_SLIP
            ),
        ));
    }
    Ok(())
}

fn nonzero(key: &str, v: DVec3) -> Result<DVec3, ScenarioError> {
    if v.length_squared() > 0.0 {
        Ok(v)
    } else {
        Err(ScenarioError::invalid(
            key,
            "a zero vector",
            "a non-zero direction",
        ))
    }
}
