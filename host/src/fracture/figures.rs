//! Figures like the paper's Figs. 6 and 8-11 (Tartakovsky & Meakin 2005): the aperture field
//! as a colour map with a legend, and particle pictures of an invasion: an X-Z cross-section
//! (a slab of particles around one `y`, perpendicular to the fracture plane along the flow)
//! and an X-Y top view (looking down onto the fracture plane), fluid light, walls dark.
//! Drawing uses the host's [`Canvas`].

use super::aperture::Fracture;
use crate::output::picture::{Canvas, Rgb};
use meniscus_core::DVec3;

const STOPS: [Rgb; 5] = [
    [68, 1, 84],
    [59, 82, 139],
    [33, 145, 140],
    [94, 201, 98],
    [253, 231, 37],
];
const TEXT: Rgb = [20, 20, 20];
const FRAME: Rgb = [150, 150, 150];
/// Wall (boundary) particles.
pub const WALL: Rgb = [55, 55, 60];
/// Wall particles seen from above, beyond the lower wall.
pub const WALL_FAR: Rgb = [120, 120, 125];
/// Fluid particles.
pub const FLUID: Rgb = [120, 190, 255];
/// A second fluid.
pub const FLUID2: Rgb = [255, 190, 110];

/// A perceptual colour map (viridis-like) of `t` in `[0, 1]`.
pub fn colour(t: f64) -> Rgb {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let u = t * (STOPS.len() - 1) as f64;
    let k = (u.floor() as usize).min(STOPS.len() - 2);
    let f = u - k as f64;
    let mut c = [0u8; 3];
    for (a, out) in c.iter_mut().enumerate() {
        *out = (STOPS[k][a] as f64 * (1.0 - f) + STOPS[k + 1][a] as f64 * f).round() as u8;
    }
    c
}

/// The aperture field (the paper's Fig. 6): x to the right (flow), y up, colour by aperture,
/// with a colour bar labelled in units of `3h`.
pub fn aperture_map(f: &Fracture) -> Canvas {
    let (nx, ny) = (f.lower.nx, f.lower.ny);
    let px = (600 / nx.max(ny)).max(1);
    let (w, h) = (nx * px, ny * px);
    let (ml, mt) = (50usize, 40usize);
    let mut c = Canvas::new(ml + w + 130, mt + h + 50);
    let st = f.stats();
    let span = (st.max - st.min).max(1e-12);
    for j in 0..ny {
        for i in 0..nx {
            let col = if f.aperture_at(i, j) <= 0.0 {
                [0, 0, 0]
            } else {
                colour((f.aperture_at(i, j) - st.min) / span)
            };
            let (x0, y0) = (ml + i * px, mt + (ny - 1 - j) * px);
            c.rect(
                x0 as i64,
                y0 as i64,
                (x0 + px) as i64,
                (y0 + px) as i64,
                col,
            );
        }
    }
    frame(&mut c, ml, mt, w, h);
    c.text(ml as i64, 12, "aperture (units of 3h)", 2, TEXT);
    axis_labels(&mut c, ml, mt, w, h, f.lower.lx, f.lower.ly, "x", "y");
    // Colour bar.
    let (bx, bw) = (ml + w + 30, 24usize);
    for y in 0..h {
        let t = 1.0 - y as f64 / (h - 1).max(1) as f64;
        c.rect(
            bx as i64,
            (mt + y) as i64,
            (bx + bw) as i64,
            (mt + y + 1) as i64,
            colour(t),
        );
    }
    frame(&mut c, bx, mt, bw, h);
    for k in 0..=4 {
        let t = k as f64 / 4.0;
        let v = st.min + t * span;
        let y = mt as f64 + (1.0 - t) * (h - 1) as f64;
        c.rect(
            (bx + bw) as i64,
            y as i64,
            (bx + bw + 5) as i64,
            y as i64 + 1,
            TEXT,
        );
        c.text(
            (bx + bw + 8) as i64,
            y as i64 - 7,
            &format!("{v:.2}"),
            2,
            TEXT,
        );
    }
    if st.closed_fraction > 0.0 {
        c.text(
            ml as i64,
            (mt + h + 30) as i64,
            "black: closed (contact)",
            1,
            TEXT,
        );
    }
    c
}

fn frame(c: &mut Canvas, x: usize, y: usize, w: usize, h: usize) {
    let (x, y, w, h) = (x as i64, y as i64, w as i64, h as i64);
    c.rect(x - 1, y - 1, x + w + 1, y, FRAME);
    c.rect(x - 1, y + h, x + w + 1, y + h + 1, FRAME);
    c.rect(x - 1, y, x, y + h, FRAME);
    c.rect(x + w, y, x + w + 1, y + h, FRAME);
}

#[allow(clippy::too_many_arguments)]
fn axis_labels(
    c: &mut Canvas,
    ml: usize,
    mt: usize,
    w: usize,
    h: usize,
    lx: f64,
    ly: f64,
    xname: &str,
    yname: &str,
) {
    let (ml, mt, w, h) = (ml as i64, mt as i64, w as i64, h as i64);
    c.text(ml - 6, mt + h + 6, "0", 1, TEXT);
    let xl = format!("{lx:.0}");
    c.text(ml + w - 6 * xl.len() as i64, mt + h + 6, &xl, 1, TEXT);
    c.text(ml + w / 2 - 3, mt + h + 6, xname, 2, TEXT);
    let yl = format!("{ly:.0}");
    c.text(ml - 8 - 6 * yl.len() as i64, mt, &yl, 1, TEXT);
    c.text(ml - 14, mt + h / 2 - 7, yname, 2, TEXT);
}

/// What a particle picture shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Particles with `|y - y0| < half_width`, seen along y (x right, z up).
    CrossSection {
        /// The slab's centre.
        y0: f64,
        /// Its half width.
        half_width: f64,
    },
    /// Everything seen from above (x right, y up); the upper wall is left out so the fluid
    /// shows against the lower wall.
    TopView,
}

/// A particle picture of the fracture: `fluid[i]` tells fluid from wall; `second[i]` marks a
/// second fluid (two-fluid runs). `lx, ly, lz` is the box.
#[allow(clippy::too_many_arguments)]
pub fn particles(
    f: &Fracture,
    proj: Projection,
    pos: &[DVec3],
    fluid: &[bool],
    second: &[bool],
    lx: f64,
    ly: f64,
    lz: f64,
    title: &str,
) -> Canvas {
    let (ew, eh) = match proj {
        Projection::CrossSection { .. } => (lx, lz),
        Projection::TopView => (lx, ly),
    };
    let scale = (900.0 / ew).min(500.0 / eh);
    let (w, h) = ((ew * scale).ceil() as usize, (eh * scale).ceil() as usize);
    let (ml, mt) = (50usize, 36usize);
    let mut c = Canvas::new(ml + w + 20, mt + h + 36);
    let r = (0.16 * scale).max(1.0);
    let to_px = |a: f64, b: f64| (ml as f64 + a * scale, mt as f64 + (eh - b) * scale);
    let mut order: Vec<usize> = (0..pos.len()).collect();
    match proj {
        Projection::CrossSection { y0, half_width } => {
            order.retain(|&i| {
                let mut d = pos[i].y - y0;
                d -= ly * (d / ly).round();
                d.abs() < half_width
            });
            // Walls first, then fluid.
            order.sort_by_key(|&i| fluid[i]);
            for &i in &order {
                let (x, y) = to_px(pos[i].x, pos[i].z);
                let col = if !fluid[i] {
                    WALL
                } else if second[i] {
                    FLUID2
                } else {
                    FLUID
                };
                c.disc(x, y, r, col);
            }
        }
        Projection::TopView => {
            // Lower wall only (the upper would hide everything), then the fluid, lowest first.
            order.retain(|&i| fluid[i] || pos[i].z < f.bottom(pos[i].x, pos[i].y) + 1e-9);
            order.sort_by(|&a, &b| {
                (fluid[a], pos[a].z)
                    .partial_cmp(&(fluid[b], pos[b].z))
                    .unwrap_or(std::cmp::Ordering::Equal)
            });
            for &i in &order {
                let (x, y) = to_px(pos[i].x, pos[i].y);
                let col = if !fluid[i] {
                    WALL_FAR
                } else if second[i] {
                    FLUID2
                } else {
                    FLUID
                };
                c.disc(x, y, r, col);
            }
        }
    }
    frame(&mut c, ml, mt, w, h);
    c.text(ml as i64, 10, title, 2, TEXT);
    let yname = match proj {
        Projection::CrossSection { .. } => "z",
        Projection::TopView => "y",
    };
    axis_labels(&mut c, ml, mt, w, h, ew, eh, "x", yname);
    c
}
