//! The section of the initial particles: `[[particles]]` and the shapes they fill.

use super::kinds::KindTable;
use super::{finite, fmt_vec, positive, unused, Ctx, Fill, Method};
use crate::error::ScenarioError;
use crate::scenario::{FillKind, FillSpec, Scenario, ShapeKind, ShapeSpec};
use meniscus_core::domain::{Dim, Domain};
use meniscus_core::placement::Shape;
use meniscus_core::DVec3;

impl Scenario {
    /// `[[particles]]`: each fill of a named kind, a shape inside the domain
    /// ([`shape`]), a lattice or random placement ([`method`]) and a velocity (zero for a
    /// boundary kind).
    pub(super) fn fills(
        &self,
        cx: &Ctx,
        domain: &Domain,
        kinds: &KindTable,
    ) -> Result<Vec<Fill>, ScenarioError> {
        let mut fills = Vec::new();
        for (i, f) in self.particles.iter().enumerate() {
            let key = format!("particles[{i}]");
            let kind = kinds.index(format!("{key}.kind"), &f.kind)?;
            let shape = shape(cx, domain, &format!("{key}.shape"), &f.shape)?;
            let method = method(cx, &key, f)?;
            let velocity = match &f.velocity {
                Some(v) => cx.vector(&format!("{key}.velocity"), v)?,
                None => DVec3::ZERO,
            };
            if velocity != DVec3::ZERO && !kinds.mobile(kind) {
                return Err(ScenarioError::invalid(
                    format!("{key}.velocity"),
                    fmt_vec(f.velocity.as_deref().unwrap_or(&[])),
                    "zero for a boundary (immobile) kind",
                ));
            }
            fills.push(Fill {
                kind,
                shape,
                method,
                velocity,
            });
        }
        Ok(fills)
    }
}

/// `fill` of the fill at `key`: a lattice of `spacing > 0`, or `count >= 1` random points
/// from a `seed`, each without the other's keys.
fn method(cx: &Ctx, key: &str, f: &FillSpec) -> Result<Method, ScenarioError> {
    Ok(match f.fill {
        FillKind::Lattice => {
            unused(&format!("{key}.count"), &f.count, "fill = \"lattice\"")?;
            unused(&format!("{key}.seed"), &f.seed, "fill = \"lattice\"")?;
            let s = *cx.need(
                &format!("{key}.spacing"),
                &f.spacing,
                "fill = \"lattice\" needs a spacing",
            )?;
            Method::Lattice(positive(&format!("{key}.spacing"), s)?)
        }
        FillKind::Random => {
            unused(&format!("{key}.spacing"), &f.spacing, "fill = \"random\"")?;
            let count = *cx.need(
                &format!("{key}.count"),
                &f.count,
                "fill = \"random\" needs a count",
            )?;
            let seed = *cx.need(
                &format!("{key}.seed"),
                &f.seed,
                "fill = \"random\" needs a seed (runs are reproducible)",
            )?;
            if count == 0 {
                return Err(ScenarioError::invalid(
                    format!("{key}.count"),
                    0,
                    "at least 1",
                ));
            }
            Method::Random { count, seed }
        }
    })
}

/// `shape` of the fill at `key`: a box, a sphere (3D) or disc (2D), or a slab across the
/// domain, each without the others' keys and inside the domain on every axis.
fn shape(cx: &Ctx, domain: &Domain, key: &str, s: &ShapeSpec) -> Result<Shape, ScenarioError> {
    let k = |f: &str| format!("{key}.{f}");
    let shape = match s.kind {
        ShapeKind::Box => {
            let what = "type = \"box\"";
            unused(&k("center"), &s.center, what)?;
            unused(&k("radius"), &s.radius, what)?;
            unused(&k("axis"), &s.axis, what)?;
            unused(&k("from"), &s.from, what)?;
            unused(&k("to"), &s.to, what)?;
            let lo = cx.vector(&k("lo"), cx.need(&k("lo"), &s.lo, "a box needs lo")?)?;
            let hi = cx.vector(&k("hi"), cx.need(&k("hi"), &s.hi, "a box needs hi")?)?;
            for a in 0..cx.n {
                if hi[a] <= lo[a] {
                    return Err(ScenarioError::invalid(
                        format!("{key}.hi[{a}]"),
                        hi[a],
                        format!("greater than lo[{a}] = {}", lo[a]),
                    ));
                }
            }
            Shape::Box { lo, hi }
        }
        ShapeKind::Sphere | ShapeKind::Disc => {
            let what = if s.kind == ShapeKind::Sphere {
                "a sphere"
            } else {
                "a disc"
            };
            if s.kind == ShapeKind::Sphere && cx.dim == Dim::Two {
                return Err(ScenarioError::invalid(
                    k("type"),
                    "\"sphere\"",
                    "\"disc\" in 2D",
                ));
            }
            if s.kind == ShapeKind::Disc && cx.dim == Dim::Three {
                return Err(ScenarioError::invalid(
                    k("type"),
                    "\"disc\"",
                    "\"sphere\" in 3D",
                ));
            }
            unused(&k("lo"), &s.lo, what)?;
            unused(&k("hi"), &s.hi, what)?;
            unused(&k("axis"), &s.axis, what)?;
            unused(&k("from"), &s.from, what)?;
            unused(&k("to"), &s.to, what)?;
            let center = cx.vector(
                &k("center"),
                cx.need(&k("center"), &s.center, "a ball needs a center")?,
            )?;
            let radius = positive(
                &k("radius"),
                *cx.need(&k("radius"), &s.radius, "a ball needs a radius")?,
            )?;
            Shape::Ball { center, radius }
        }
        ShapeKind::Slab => {
            let what = "type = \"slab\"";
            unused(&k("lo"), &s.lo, what)?;
            unused(&k("hi"), &s.hi, what)?;
            unused(&k("center"), &s.center, what)?;
            unused(&k("radius"), &s.radius, what)?;
            let axis = cx
                .need(&k("axis"), &s.axis, "a slab needs an axis")?
                .index();
            if axis >= cx.n {
                return Err(ScenarioError::invalid(
                    k("axis"),
                    "\"z\"",
                    "\"x\" or \"y\" in 2D",
                ));
            }
            let from = finite(
                &k("from"),
                *cx.need(&k("from"), &s.from, "a slab needs from")?,
            )?;
            let to = finite(&k("to"), *cx.need(&k("to"), &s.to, "a slab needs to")?)?;
            if to <= from {
                return Err(ScenarioError::invalid(
                    k("to"),
                    to,
                    format!("greater than from = {from}"),
                ));
            }
            let (mut lo, mut hi) = (domain.lo, domain.hi);
            lo[axis] = from;
            hi[axis] = to;
            if cx.dim == Dim::Two {
                lo.z = 0.0;
                hi.z = 0.0;
            }
            Shape::Box { lo, hi }
        }
    };
    // Inside the domain on every axis: on a periodic one the points beyond it would wrap
    // onto those inside (a box to 80.5 in a 12-wide box stacks 45 copies of the fill).
    let (lo, hi) = shape.bounds();
    for a in 0..cx.n {
        let below = lo[a] < domain.lo[a] - 1e-9;
        if below || hi[a] > domain.hi[a] + 1e-9 {
            let (field, value) = match s.kind {
                ShapeKind::Box if below => ("lo", fmt_vec(s.lo.as_deref().unwrap_or(&[]))),
                ShapeKind::Box => ("hi", fmt_vec(s.hi.as_deref().unwrap_or(&[]))),
                ShapeKind::Slab if below => ("from", lo[a].to_string()),
                ShapeKind::Slab => ("to", hi[a].to_string()),
                ShapeKind::Sphere | ShapeKind::Disc => {
                    ("radius", s.radius.unwrap_or_default().to_string())
                }
            };
            return Err(ScenarioError::invalid(
                k(field),
                value,
                format!(
                    "a shape inside the domain: it spans [{}, {}] on {}, the domain [{}, {}]",
                    lo[a],
                    hi[a],
                    ["x", "y", "z"][a],
                    domain.lo[a],
                    domain.hi[a]
                ),
            ));
        }
    }
    Ok(shape)
}
