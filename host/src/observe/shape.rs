//! `shape`: the condensed fluid's centre and gyration tensor, a row of `shape.csv`: what a
//! drop's oscillation is read from (docs/PAPER.md, Figs. 3 and 4).
//!
//! The fluid is the mobile particles whose summation density \[9\] exceeds a threshold (by
//! default half the largest density now, which keeps a liquid drop and leaves its vapour
//! out). Its centre is found per periodic axis as a circular mean (a drop may straddle a
//! periodic face), then refined by the minimum-image mean about it; the gyration tensor is
//! `G_ab = <d_a d_b>` over the same particles, `d` the minimum image from the centre. For a
//! drop squeezed along `z` (plates) or about it (a cylinder), `G_zz - (G_xx + G_yy)/2` is the
//! mode-2 deformation signal: negative oblate, positive prolate.
//!
//! Every sum is over this rank's particles and then over the ranks (three collective calls),
//! so the row is the same for any rank count up to the order of the additions.

use crate::error::HostError;
use crate::output::Outputs;
use crate::run::engine::Engine;
use meniscus_core::storage::Buffers;
use meniscus_core::{DVec3, Simulation};

/// The table's file.
pub const CSV: &str = "shape.csv";
/// Its header.
pub const HEADER: &str = "step,time,count,cx,cy,cz,gxx,gyy,gzz,gxy,gxz,gyz,deformation_z";

/// The condensed fluid's shape at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shape {
    /// Particles counted.
    pub count: u64,
    /// Their centre.
    pub center: DVec3,
    /// `G_ab = <d_a d_b>`.
    pub gyration: [[f64; 3]; 3],
}

impl Shape {
    /// `G_zz - (G_xx + G_yy) / 2` in 3D, `G_yy - G_xx` in 2D (all `z` zero).
    pub fn deformation(&self) -> f64 {
        let g = &self.gyration;
        if g[2][2] == 0.0 {
            g[1][1] - g[0][0]
        } else {
            g[2][2] - 0.5 * (g[0][0] + g[1][1])
        }
    }
}

/// The shape of the mobile particles denser than `threshold` (the whole set's: a collective
/// call).
pub fn measure(
    sim: &Simulation<Buffers<'_>>,
    eng: &mut Engine<'_>,
    threshold: f64,
) -> Result<Shape, HostError> {
    let domain = sim.config().domain;
    let size = domain.size();
    let kinds = sim.kinds();
    let counted: Vec<usize> = (0..sim.len())
        .filter(|&i| kinds.mobile(sim.kind_indices()[i]) && sim.densities()[i] > threshold)
        .collect();
    let pos = sim.positions();
    // Circular means per axis: (count, cos, sin) x 3.
    let mut s = [0.0; 7];
    for &i in &counted {
        s[0] += 1.0;
        for a in 0..3 {
            if size[a] > 0.0 {
                let t = core::f64::consts::TAU * (pos[i][a] - domain.lo[a]) / size[a];
                s[1 + 2 * a] += t.cos();
                s[2 + 2 * a] += t.sin();
            }
        }
    }
    eng.sum_f64(&mut s)?;
    let n = s[0];
    let mut center = DVec3::ZERO;
    for a in 0..3 {
        if size[a] > 0.0 {
            let t = s[2 + 2 * a]
                .atan2(s[1 + 2 * a])
                .rem_euclid(core::f64::consts::TAU);
            center[a] = domain.lo[a] + t / core::f64::consts::TAU * size[a];
        }
    }
    let mut m = [0.0; 3];
    for &i in &counted {
        let d = domain.min_image(pos[i], center);
        for a in 0..3 {
            m[a] += d[a];
        }
    }
    eng.sum_f64(&mut m)?;
    let per = 1.0 / n.max(1.0);
    let center = domain.wrap(center + DVec3::from(m) * per);
    let mut g6 = [0.0; 6];
    for &i in &counted {
        let d = domain.min_image(pos[i], center);
        g6[0] += d.x * d.x;
        g6[1] += d.y * d.y;
        g6[2] += d.z * d.z;
        g6[3] += d.x * d.y;
        g6[4] += d.x * d.z;
        g6[5] += d.y * d.z;
    }
    eng.sum_f64(&mut g6)?;
    let g: Vec<f64> = g6.iter().map(|x| x * per).collect();
    Ok(Shape {
        count: n as u64,
        center,
        gyration: [[g[0], g[3], g[4]], [g[3], g[1], g[5]], [g[4], g[5], g[2]]],
    })
}

/// Appends a row of `shape.csv` for `sim` (threshold: `density`, or half the largest
/// density now; a collective call; rank 0 writes).
pub fn row(
    sim: &Simulation<Buffers<'_>>,
    eng: &mut Engine<'_>,
    out: &mut Outputs,
    density: Option<f64>,
) -> Result<(), HostError> {
    let threshold = match density {
        Some(d) => d,
        None => 0.5 * eng.summary(sim)?.max_density,
    };
    let s = measure(sim, eng, threshold)?;
    let g = &s.gyration;
    out.table_row(
        CSV,
        &format!(
            "{},{:.6},{},{:.6},{:.6},{:.6},{:.8e},{:.8e},{:.8e},{:.8e},{:.8e},{:.8e},{:.8e}",
            sim.steps(),
            sim.time(),
            s.count,
            s.center.x,
            s.center.y,
            s.center.z,
            g[0][0],
            g[1][1],
            g[2][2],
            g[0][1],
            g[0][2],
            g[1][2],
            s.deformation()
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deformation_signs() {
        let oblate = Shape {
            count: 1,
            center: DVec3::ZERO,
            gyration: [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]],
        };
        assert_eq!(oblate.deformation(), -1.0);
        let flat = Shape {
            count: 1,
            center: DVec3::ZERO,
            gyration: [[1.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 0.0]],
        };
        assert_eq!(flat.deformation(), 2.0);
    }
}
