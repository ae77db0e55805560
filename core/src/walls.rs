//! Walls other than boundary particles (MODEL.md, "Boundaries").
//!
//! * Reflecting [`Plane`]s and [`Cylinder`]s (bounce-back): a fluid particle that crosses the
//!   surface is mirrored back to the fluid side and its normal velocity, relative to the
//!   surface's own normal velocity, is reversed; its acceleration is mirrored too, so the
//!   second half of velocity Verlet stays consistent. Both may move with a [`WallMotion`]
//!   (the drop-shaping plates close in, the cylinder shrinks).
//! * [`NoSlipWall`]s for Morris's artificial velocity \[13\]: in the viscous term of \[8\] only, a
//!   boundary particle `b` seen from fluid particle `i` moves with `v_b = -(d_b/d_i) v_i`, so
//!   `v_ib = β v_i` with `β = min(β_max, 1 + d_b/d_i)` (Morris, Fox & Zhu 1997, β_max = 1.5).
//!   `d` is the normal distance to the wall nearest to the particle.
//!
//! In 2D a cylinder is a circle (take the axis along `z`).

use crate::error::WallError;
use arrayvec::ArrayVec;
use glam::DVec3;

/// Most reflecting planes.
pub const MAX_PLANES: usize = 8;
/// Most reflecting cylinders.
pub const MAX_CYLINDERS: usize = 4;
/// Most no-slip walls.
pub const MAX_NO_SLIP: usize = 8;

/// Uniform motion of a wall between two times: it moves at `speed` from `start` to `stop`
/// and rests before and after. A plane moves along its normal, a cylinder's radius grows
/// (negative speed: shrinks).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct WallMotion {
    /// Speed (length per unit time).
    pub speed: f64,
    /// When the motion starts.
    pub start: f64,
    /// When it stops.
    pub stop: f64,
}

impl WallMotion {
    /// A wall at rest.
    pub const REST: WallMotion = WallMotion {
        speed: 0.0,
        start: 0.0,
        stop: 0.0,
    };

    /// Displacement at time `t`.
    #[inline]
    pub fn displacement(&self, t: f64) -> f64 {
        let span = (t.min(self.stop) - self.start).max(0.0);
        self.speed * span
    }

    /// Speed at time `t`.
    #[inline]
    pub fn speed_at(&self, t: f64) -> f64 {
        if t > self.start && t <= self.stop {
            self.speed
        } else {
            0.0
        }
    }

    fn validate(&self) -> Result<(), WallError> {
        if !(self.speed.is_finite() && self.start.is_finite() && self.stop.is_finite()) {
            return Err(WallError::Invalid {
                field: "motion",
                allowed: "speed, start and stop must be finite",
            });
        }
        if self.stop < self.start {
            return Err(WallError::Invalid {
                field: "motion.stop",
                allowed: "stop must not precede start",
            });
        }
        Ok(())
    }
}

/// A reflecting plane through `point` with unit `normal` pointing into the fluid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// A point of the plane at time 0.
    pub point: DVec3,
    /// Unit normal towards the fluid side.
    pub normal: DVec3,
    /// Motion along the normal.
    pub motion: WallMotion,
}

impl Plane {
    /// A resting plane; `normal` is normalised here.
    pub fn new(point: DVec3, normal: DVec3) -> Self {
        Plane {
            point,
            normal: normal.normalize_or_zero(),
            motion: WallMotion::REST,
        }
    }

    /// Signed distance of `p` at time `t` (positive on the fluid side).
    #[inline]
    pub fn distance(&self, p: DVec3, t: f64) -> f64 {
        self.normal.dot(p - self.point) - self.motion.displacement(t)
    }
}

/// A reflecting cylinder (a circle in 2D) with the fluid inside or outside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    /// A point on the axis.
    pub center: DVec3,
    /// Unit axis direction.
    pub axis: DVec3,
    /// Radius at time 0.
    pub radius: f64,
    /// Fluid inside (true) or outside.
    pub inside: bool,
    /// Motion of the radius.
    pub motion: WallMotion,
}

impl Cylinder {
    /// Radius at time `t` (never negative).
    #[inline]
    pub fn radius_at(&self, t: f64) -> f64 {
        (self.radius + self.motion.displacement(t)).max(0.0)
    }
}

/// A planar no-slip wall for Morris's artificial velocity: the solid lies on the side
/// opposite `normal`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoSlipWall {
    /// A point of the wall.
    pub point: DVec3,
    /// Unit normal towards the fluid.
    pub normal: DVec3,
}

impl NoSlipWall {
    /// Signed distance (positive in the fluid).
    #[inline]
    pub fn distance(&self, p: DVec3) -> f64 {
        self.normal.dot(p - self.point)
    }
}

fn finite(v: DVec3) -> bool {
    v.x.is_finite() && v.y.is_finite() && v.z.is_finite()
}

fn unit(v: DVec3, field: &'static str) -> Result<DVec3, WallError> {
    let l = libm::sqrt(v.dot(v));
    if !(finite(v) && l.is_finite() && l > 0.0) {
        return Err(WallError::Invalid {
            field,
            allowed: "must be a finite, non-zero vector",
        });
    }
    Ok(v / l)
}

/// A wall of any type: what [`WallError::Full`] hands back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Wall {
    /// A reflecting plane.
    Plane(Plane),
    /// A reflecting cylinder.
    Cylinder(Cylinder),
    /// A no-slip wall.
    NoSlip(NoSlipWall),
}

impl Wall {
    /// `plane`, `cylinder` or `no-slip`.
    pub fn type_name(&self) -> &'static str {
        match self {
            Wall::Plane(_) => "plane",
            Wall::Cylinder(_) => "cylinder",
            Wall::NoSlip(_) => "no-slip",
        }
    }
}

/// All walls of a simulation, in fixed capacity. [`Walls::default`] is [`Walls::new`].
#[derive(Clone, Debug, PartialEq)]
pub struct Walls {
    planes: ArrayVec<Plane, MAX_PLANES>,
    cylinders: ArrayVec<Cylinder, MAX_CYLINDERS>,
    no_slip: ArrayVec<NoSlipWall, MAX_NO_SLIP>,
    beta_max: f64,
}

impl Default for Walls {
    /// No walls; `β_max = 1.5` (as [`Walls::new`]).
    fn default() -> Self {
        Walls::new()
    }
}

impl Walls {
    /// No walls; `β_max = 1.5`.
    pub fn new() -> Self {
        Walls {
            planes: ArrayVec::new(),
            cylinders: ArrayVec::new(),
            no_slip: ArrayVec::new(),
            beta_max: 1.5,
        }
    }

    /// Adds a reflecting plane (normal normalised); returns its index.
    pub fn add_plane(&mut self, mut plane: Plane) -> Result<usize, WallError> {
        if !finite(plane.point) {
            return Err(WallError::Invalid {
                field: "plane.point",
                allowed: "must be finite",
            });
        }
        plane.normal = unit(plane.normal, "plane.normal")?;
        plane.motion.validate()?;
        self.planes
            .try_push(plane)
            .map_err(|e| WallError::Full(Wall::Plane(e.element())))?;
        Ok(self.planes.len() - 1)
    }

    /// Adds a reflecting cylinder; returns its index.
    pub fn add_cylinder(&mut self, mut cyl: Cylinder) -> Result<usize, WallError> {
        if !finite(cyl.center) {
            return Err(WallError::Invalid {
                field: "cylinder.center",
                allowed: "must be finite",
            });
        }
        cyl.axis = unit(cyl.axis, "cylinder.axis")?;
        if !(cyl.radius.is_finite() && cyl.radius > 0.0) {
            return Err(WallError::Invalid {
                field: "cylinder.radius",
                allowed: "must be finite and > 0",
            });
        }
        cyl.motion.validate()?;
        self.cylinders
            .try_push(cyl)
            .map_err(|e| WallError::Full(Wall::Cylinder(e.element())))?;
        Ok(self.cylinders.len() - 1)
    }

    /// Adds a no-slip wall for Morris's artificial velocity.
    pub fn add_no_slip(&mut self, mut wall: NoSlipWall) -> Result<usize, WallError> {
        if !finite(wall.point) {
            return Err(WallError::Invalid {
                field: "no_slip.point",
                allowed: "must be finite",
            });
        }
        wall.normal = unit(wall.normal, "no_slip.normal")?;
        self.no_slip
            .try_push(wall)
            .map_err(|e| WallError::Full(Wall::NoSlip(e.element())))?;
        Ok(self.no_slip.len() - 1)
    }

    /// Sets Morris's cap `β_max` (>= 1).
    pub fn set_beta_max(&mut self, beta_max: f64) -> Result<(), WallError> {
        if !(beta_max.is_finite() && beta_max >= 1.0) {
            return Err(WallError::Invalid {
                field: "beta_max",
                allowed: "must be finite and >= 1",
            });
        }
        self.beta_max = beta_max;
        Ok(())
    }

    /// Morris's cap.
    pub fn beta_max(&self) -> f64 {
        self.beta_max
    }

    /// Removes every reflecting plane (releases a squeezed drop).
    pub fn clear_planes(&mut self) {
        self.planes.clear();
    }

    /// Removes every reflecting cylinder.
    pub fn clear_cylinders(&mut self) {
        self.cylinders.clear();
    }

    /// Removes every no-slip wall.
    pub fn clear_no_slip(&mut self) {
        self.no_slip.clear();
    }

    /// The reflecting planes.
    pub fn planes(&self) -> &[Plane] {
        &self.planes
    }

    /// The reflecting cylinders.
    pub fn cylinders(&self) -> &[Cylinder] {
        &self.cylinders
    }

    /// The no-slip walls.
    pub fn no_slip(&self) -> &[NoSlipWall] {
        &self.no_slip
    }

    /// Whether any no-slip wall is set.
    pub fn has_no_slip(&self) -> bool {
        !self.no_slip.is_empty()
    }

    /// Whether any reflecting wall is set.
    pub fn has_reflectors(&self) -> bool {
        !(self.planes.is_empty() && self.cylinders.is_empty())
    }

    /// Bounce-back of one particle at time `t` against every reflecting wall.
    #[inline]
    pub fn reflect(&self, t: f64, x: &mut DVec3, v: &mut DVec3, a: &mut DVec3) {
        for p in &self.planes {
            let d = p.distance(*x, t);
            if d < 0.0 {
                let n = p.normal;
                *x -= 2.0 * d * n;
                let w = p.motion.speed_at(t);
                *v -= 2.0 * (v.dot(n) - w) * n;
                *a -= 2.0 * a.dot(n) * n;
            }
        }
        for c in &self.cylinders {
            let rel = *x - c.center;
            let radial = rel - rel.dot(c.axis) * c.axis;
            let dist = libm::sqrt(radial.dot(radial));
            let r = c.radius_at(t);
            let crossed = if c.inside { dist > r } else { dist < r };
            if crossed && dist > 0.0 {
                let out = radial / dist;
                let new_dist = (2.0 * r - dist).max(0.0);
                *x += (new_dist - dist) * out;
                let w = c.motion.speed_at(t);
                *v -= 2.0 * (v.dot(out) - w) * out;
                *a -= 2.0 * a.dot(out) * out;
            }
        }
    }

    /// Signed distance to the nearest no-slip wall (`+∞` without walls).
    #[inline]
    pub fn no_slip_distance(&self, p: DVec3) -> f64 {
        let mut best = f64::INFINITY;
        for w in &self.no_slip {
            let d = w.distance(p);
            if d.abs() < best.abs() {
                best = d;
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_reflection_mirrors_position_and_normal_velocity() {
        let mut w = Walls::new();
        w.add_plane(Plane::new(DVec3::ZERO, DVec3::new(0.0, 0.0, 2.0)))
            .unwrap();
        let (mut x, mut v, mut a) = (
            DVec3::new(1.0, 2.0, -0.1),
            DVec3::new(0.5, 0.0, -1.0),
            DVec3::new(0.0, 0.0, -3.0),
        );
        w.reflect(0.0, &mut x, &mut v, &mut a);
        assert!((x - DVec3::new(1.0, 2.0, 0.1)).length() < 1e-12);
        assert!((v - DVec3::new(0.5, 0.0, 1.0)).length() < 1e-12);
        assert!((a - DVec3::new(0.0, 0.0, 3.0)).length() < 1e-12);
    }

    #[test]
    fn moving_plane_and_shrinking_cylinder() {
        let mut w = Walls::new();
        let mut p = Plane::new(DVec3::ZERO, DVec3::Z);
        p.motion = WallMotion {
            speed: 0.5,
            start: 0.0,
            stop: 2.0,
        };
        w.add_plane(p).unwrap();
        // At t = 1 the plane is at z = 0.5; a particle at rest at z = 0.4 is pushed to 0.6
        // and picks up twice the wall speed.
        let (mut x, mut v, mut a) = (DVec3::new(0.0, 0.0, 0.4), DVec3::ZERO, DVec3::ZERO);
        w.reflect(1.0, &mut x, &mut v, &mut a);
        assert!((x.z - 0.6).abs() < 1e-12 && (v.z - 1.0).abs() < 1e-12);

        let mut w = Walls::new();
        w.add_cylinder(Cylinder {
            center: DVec3::ZERO,
            axis: DVec3::Z,
            radius: 2.0,
            inside: true,
            motion: WallMotion {
                speed: -0.5,
                start: 0.0,
                stop: 10.0,
            },
        })
        .unwrap();
        let (mut x, mut v, mut a) = (DVec3::new(1.2, 0.0, 3.0), DVec3::ZERO, DVec3::ZERO);
        w.reflect(2.0, &mut x, &mut v, &mut a); // radius 1.0
        assert!((x - DVec3::new(0.8, 0.0, 3.0)).length() < 1e-12);
        assert!((v.x + 1.0).abs() < 1e-12);
    }

    #[test]
    fn invalid_walls_are_rejected() {
        let mut w = Walls::new();
        assert!(matches!(
            w.add_plane(Plane::new(DVec3::ZERO, DVec3::ZERO)),
            Err(WallError::Invalid {
                field: "plane.normal",
                ..
            })
        ));
        for _ in 0..MAX_PLANES {
            w.add_plane(Plane::new(DVec3::ZERO, DVec3::X)).unwrap();
        }
        // The rejected wall comes back, normalised as it would have been stored.
        assert_eq!(
            w.add_plane(Plane::new(DVec3::ZERO, 2.0 * DVec3::X)),
            Err(WallError::Full(Wall::Plane(Plane::new(
                DVec3::ZERO,
                DVec3::X
            ))))
        );
        assert!(w.set_beta_max(0.5).is_err());
    }

    #[test]
    fn default_walls_are_new_walls() {
        let (d, n) = (Walls::default(), Walls::new());
        assert_eq!(d.beta_max(), 1.5);
        assert_eq!(d.beta_max(), n.beta_max());
        let mut d = d;
        assert!(d.set_beta_max(d.beta_max()).is_ok());
    }
}
