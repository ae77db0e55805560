//! A PNG per snapshot so a person can look without ParaView: particles projected along one
//! axis (3D) or the x-y plane (2D), coloured by kind (fluids in colours, boundary kinds in
//! greys; in 3D nearer particles are drawn last and brighter), with the time, a scale bar in
//! the paper's unit of length (the kernel range `3h`, MODEL.md "Units") and a legend. The
//! rasterizer is a few filled rectangles and discs on an RGB buffer; text uses [`crate::output::font`].

use crate::output::font;
use meniscus_core::domain::{Dim, Domain};
use meniscus_core::kinds::KindTable;
use meniscus_core::walls::Walls;
use meniscus_core::DVec3;
use std::io;
use std::path::Path;

/// An RGB image.
#[derive(Clone, Debug, PartialEq)]
pub struct Canvas {
    /// Width.
    pub width: usize,
    /// Height.
    pub height: usize,
    /// Row-major RGB bytes.
    pub rgb: Vec<u8>,
}

/// An RGB colour.
pub type Rgb = [u8; 3];

const WHITE: Rgb = [255, 255, 255];
const BLACK: Rgb = [20, 20, 20];
const FRAME: Rgb = [150, 150, 150];
const FLUIDS: [Rgb; 6] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [148, 103, 189],
    [214, 39, 40],
    [23, 190, 207],
];
const WALL: Rgb = [60, 60, 60];
const NO_SLIP: Rgb = [200, 60, 60];
const SOLIDS: [Rgb; 3] = [[110, 110, 110], [160, 140, 120], [80, 80, 100]];

impl Canvas {
    /// A white canvas.
    pub fn new(width: usize, height: usize) -> Self {
        Canvas {
            width,
            height,
            rgb: vec![255; width * height * 3],
        }
    }

    /// The pictures one above the other (left-aligned, white where one is narrower).
    pub fn stack(parts: &[&Canvas]) -> Canvas {
        let width = parts.iter().map(|c| c.width).max().unwrap_or(0);
        let height = parts.iter().map(|c| c.height).sum();
        let mut out = Canvas::new(width, height);
        let mut y0 = 0;
        for c in parts {
            for y in 0..c.height {
                let row = &c.rgb[y * c.width * 3..(y + 1) * c.width * 3];
                let at = (y0 + y) * width * 3;
                out.rgb[at..at + row.len()].copy_from_slice(row);
            }
            y0 += c.height;
        }
        out
    }

    /// Sets one pixel (outside: ignored).
    pub fn put(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = (y as usize * self.width + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    /// The pixel at `(x, y)`.
    pub fn get(&self, x: usize, y: usize) -> Rgb {
        let i = (y * self.width + x) * 3;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Fills `[x0, x1) × [y0, y1)`.
    pub fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb) {
        for y in y0.max(0)..y1.min(self.height as i64) {
            for x in x0.max(0)..x1.min(self.width as i64) {
                self.put(x, y, c);
            }
        }
    }

    /// A filled disc of radius `r` pixels centred at `(cx, cy)`.
    pub fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Rgb) {
        let r2 = r * r;
        let (x0, x1) = ((cx - r).floor() as i64, (cx + r).ceil() as i64);
        let (y0, y1) = ((cy - r).floor() as i64, (cy + r).ceil() as i64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                if dx * dx + dy * dy <= r2.max(0.25) {
                    self.put(x, y, c);
                }
            }
        }
    }

    /// Draws `text` with its top-left corner at `(x, y)`, each font pixel `scale` pixels.
    pub fn text(&mut self, x: i64, y: i64, text: &str, scale: usize, c: Rgb) {
        let s = scale as i64;
        for (k, ch) in text.chars().enumerate() {
            let g = font::glyph(ch);
            let gx = x + (k * font::ADVANCE) as i64 * s;
            for (row, bits) in g.iter().enumerate() {
                for col in 0..font::WIDTH {
                    if bits & (0x10 >> col) != 0 {
                        let px = gx + col as i64 * s;
                        let py = y + row as i64 * s;
                        self.rect(px, py, px + s, py + s, c);
                    }
                }
            }
        }
    }

    /// Encodes as an 8-bit RGB PNG, written atomically ([`crate::output::atomic::write`]).
    pub fn write_png(&self, path: &Path) -> io::Result<()> {
        crate::output::atomic::write(path, |file| {
            let mut enc = png::Encoder::new(file, self.width as u32, self.height as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header().map_err(io::Error::other)?;
            w.write_image_data(&self.rgb).map_err(io::Error::other)?;
            w.finish().map_err(io::Error::other)
        })
    }
}

/// The colour of kind `k`: the n-th fluid or boundary kind gets the n-th colour of its family.
pub fn kind_colour(kinds: &KindTable, k: u8) -> Rgb {
    let mobile = kinds.mobile(k);
    let rank = (0..k).filter(|&j| kinds.mobile(j) == mobile).count();
    if mobile {
        FLUIDS[rank % FLUIDS.len()]
    } else {
        SOLIDS[rank % SOLIDS.len()]
    }
}

/// The largest of 1, 2 or 5 × 10^k that is at most `x`.
pub fn nice_length(x: f64) -> f64 {
    if !(x > 0.0 && x.is_finite()) {
        return 1.0;
    }
    let p = 10f64.powf(x.log10().floor());
    let m = x / p;
    let f = if m >= 5.0 {
        5.0
    } else if m >= 2.0 {
        2.0
    } else {
        1.0
    };
    f * p
}

/// What to draw.
#[derive(Clone, Copy, Debug)]
pub struct View<'a> {
    /// Dimension.
    pub dim: Dim,
    /// The box drawn.
    pub domain: &'a Domain,
    /// The axis looked along (2 in 2D).
    pub along: usize,
    /// Image width.
    pub width: usize,
    /// Kernel smoothing length (sets the dot size).
    pub h: f64,
    /// Kinds, for colours.
    pub kinds: &'a KindTable,
    /// Kind names, for the legend.
    pub names: &'a [String],
    /// Walls to draw (planes and no-slip walls seen edge-on, cylinders seen along the axis).
    pub walls: Option<&'a Walls>,
}

/// Renders particles with the time and step in the corner.
pub fn render(view: &View<'_>, pos: &[DVec3], kind: &[u8], time: f64, step: u64) -> Canvas {
    let (u, v) = match view.along {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    };
    let (lo, hi) = (view.domain.lo, view.domain.hi);
    let (wu, wv) = (hi[u] - lo[u], hi[v] - lo[v]);
    let top = 26usize;
    let bottom = 30usize;
    let margin = 8usize;
    let inner_w = view.width.saturating_sub(2 * margin).max(8);
    let scale = inner_w as f64 / wu;
    let inner_h = ((wv * scale).round() as usize).clamp(8, 4 * view.width);
    let height = top + inner_h + bottom;
    let mut c = Canvas::new(view.width, height);
    let (x0, y0) = (margin as i64, top as i64);
    // Frame.
    c.rect(x0 - 1, y0 - 1, x0 + inner_w as i64 + 1, y0, FRAME);
    c.rect(
        x0 - 1,
        y0 + inner_h as i64,
        x0 + inner_w as i64 + 1,
        y0 + inner_h as i64 + 1,
        FRAME,
    );
    c.rect(x0 - 1, y0 - 1, x0, y0 + inner_h as i64 + 1, FRAME);
    c.rect(
        x0 + inner_w as i64,
        y0 - 1,
        x0 + inner_w as i64 + 1,
        y0 + inner_h as i64 + 1,
        FRAME,
    );

    let mut idx: Vec<usize> = (0..pos.len()).collect();
    let depth_axis = view.along;
    let three = view.dim == Dim::Three;
    if three {
        idx.sort_by(|&a, &b| pos[a][depth_axis].total_cmp(&pos[b][depth_axis]));
    }
    let (dlo, dspan) = (
        lo[depth_axis],
        (hi[depth_axis] - lo[depth_axis]).max(1e-300),
    );
    // Dots of 0.3 h, but never wider than the mean spacing would allow.
    let d = view.dim.count() as f64;
    let spacing = (view.domain.measure(view.dim) / pos.len().max(1) as f64).powf(1.0 / d);
    let r = ((0.3 * view.h).min(0.45 * spacing) * scale).max(0.8);
    for i in idx {
        let p = pos[i];
        let px = x0 as f64 + (p[u] - lo[u]) * scale;
        let py = y0 as f64 + (hi[v] - p[v]) * scale;
        let mut col = kind_colour(view.kinds, kind[i]);
        if three {
            let f = 0.55 + 0.45 * ((p[depth_axis] - dlo) / dspan).clamp(0.0, 1.0);
            col = col.map(|ch| (ch as f64 * f + 255.0 * 0.0) as u8);
        }
        c.disc(px, py, r, col);
    }
    if let Some(walls) = view.walls {
        let diag = (wu * wu + wv * wv).sqrt();
        let step = 0.5 / scale;
        let plot = |c: &mut Canvas, x: f64, y: f64, col: Rgb| {
            if x >= lo[u] && x <= hi[u] && y >= lo[v] && y <= hi[v] {
                let px = x0 as f64 + (x - lo[u]) * scale;
                let py = y0 as f64 + (hi[v] - y) * scale;
                c.rect(px as i64, py as i64, px as i64 + 2, py as i64 + 2, col);
            }
        };
        let edge_on = |c: &mut Canvas, point: DVec3, n: DVec3, col: Rgb, dashed: bool| {
            if n[view.along].abs() > 1e-9 {
                return;
            }
            let dir = (-n[v], n[u]);
            let mut s = -diag;
            while s <= diag {
                let on = !dashed || ((s / (6.0 / scale)).floor() as i64) % 2 == 0;
                if on {
                    plot(c, point[u] + s * dir.0, point[v] + s * dir.1, col);
                }
                s += step;
            }
        };
        for p in walls.planes() {
            let at = p.point + p.motion.displacement(time) * p.normal;
            edge_on(&mut c, at, p.normal, WALL, false);
        }
        for w in walls.no_slip() {
            edge_on(&mut c, w.point, w.normal, NO_SLIP, true);
        }
        for cy in walls.cylinders() {
            if view.dim == Dim::Three && (cy.axis[view.along].abs() - 1.0).abs() > 1e-9 {
                continue;
            }
            let r = cy.radius_at(time);
            let n = ((2.0 * std::f64::consts::PI * r) / step).ceil().max(8.0) as usize;
            for k in 0..n {
                let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                plot(
                    &mut c,
                    cy.center[u] + r * a.cos(),
                    cy.center[v] + r * a.sin(),
                    WALL,
                );
            }
        }
    }
    // Keep dots inside the frame's margins tidy: repaint the top band.
    c.rect(0, 0, view.width as i64, y0 - 1, WHITE);
    c.rect(
        0,
        y0 + inner_h as i64 + 1,
        view.width as i64,
        height as i64,
        WHITE,
    );
    c.text(
        margin as i64,
        8,
        &format!("t = {time:.3}   step {step}"),
        2,
        BLACK,
    );

    // Legend, right-aligned in the top band.
    let mut lx = view.width as i64 - margin as i64;
    for (k, name) in view.names.iter().enumerate().rev() {
        let w = font::text_width(name, 1) as i64;
        lx -= w;
        c.text(lx, 10, name, 1, BLACK);
        lx -= 10;
        c.rect(lx, 10, lx + 7, 17, kind_colour(view.kinds, k as u8));
        lx -= 10;
    }

    // Scale bar, bottom left.
    let len = nice_length(0.25 * wu);
    let bar = (len * scale).round() as i64;
    let by = y0 + inner_h as i64 + 12;
    c.rect(x0, by, x0 + bar, by + 4, BLACK);
    c.rect(x0, by - 3, x0 + 2, by + 7, BLACK);
    c.rect(x0 + bar - 2, by - 3, x0 + bar, by + 7, BLACK);
    c.text(
        x0 + bar + 8,
        by - 2,
        &format!("{len} (kernel range 3h = 1)"),
        1,
        BLACK,
    );
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_lengths() {
        assert_eq!(nice_length(3.0), 2.0);
        assert_eq!(nice_length(0.7), 0.5);
        assert_eq!(nice_length(12.0), 10.0);
    }

    #[test]
    fn particles_land_where_they_should() {
        let mut kinds = KindTable::new();
        kinds
            .add(meniscus_core::kinds::Kind::fluid(1.0, 0.0))
            .unwrap();
        let domain = Domain {
            lo: DVec3::ZERO,
            hi: DVec3::new(10.0, 10.0, 0.0),
            periodic: [true; 3],
        };
        let names = vec!["water".to_string()];
        let view = View {
            dim: Dim::Two,
            domain: &domain,
            along: 2,
            width: 200,
            h: 1.0 / 3.0,
            kinds: &kinds,
            names: &names,
            walls: None,
        };
        let c = render(&view, &[DVec3::new(5.0, 5.0, 0.0)], &[0], 1.5, 10);
        // The centre of the plot area holds the fluid colour.
        let scale = 184.0 / 10.0;
        let (x, y) = ((8.0 + 5.0 * scale) as usize, (26.0 + 5.0 * scale) as usize);
        assert_eq!(c.get(x, y), FLUIDS[0]);
        assert_eq!(c.get(x + 20, y), WHITE);
    }
}
