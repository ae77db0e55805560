//! XY plots as PNG for the validation studies: measured points against a theory curve, with
//! the tolerance drawn as a band around it. Drawn on [`Canvas`] with its built-in font; axes
//! get "nice" ticks.

use crate::output::font;
use crate::output::picture::{Canvas, Rgb};
use std::io;
use std::path::Path;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// Dots.
    Points,
    /// A polyline.
    Line,
    /// A filled band between this series (lower) and the next one (upper), light.
    BandLower,
    /// The upper edge of a band (drawn by the preceding [`Style::BandLower`]).
    BandUpper,
}

/// One series.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Colour.
    pub colour: Rgb,
    /// Style.
    pub style: Style,
    /// The points.
    pub points: Vec<(f64, f64)>,
}

/// A plot.
#[derive(Clone, Debug, Default)]
pub struct Plot {
    /// Title line.
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// The series, drawn in order.
    pub series: Vec<Series>,
    /// Up to two lines of text under the title (the verdict, say).
    pub notes: Vec<String>,
}

/// Colours for plots.
pub const MEASURED: Rgb = [31, 119, 180];
/// Theory curves.
pub const THEORY: Rgb = [20, 20, 20];
/// Tolerance bands.
pub const BAND: Rgb = [200, 225, 200];
/// A second measured series.
pub const SECOND: Rgb = [214, 39, 40];

const W: usize = 900;
const H: usize = 600;
const LEFT: i64 = 90;
const RIGHT: i64 = 30;
const TOP: i64 = 76;
const BOTTOM: i64 = 70;

fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).abs().max(1e-300);
    let raw = span / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step {
        out.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        t += step;
    }
    out
}

fn fmt_tick(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e4 || x.abs() < 1e-3 {
        format!("{x:.1e}")
    } else {
        let s = format!("{x:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn line(c: &mut Canvas, (x0, y0): (f64, f64), (x1, y1): (f64, f64), col: Rgb) {
    let n = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1);
    for k in 0..=n {
        let t = k as f64 / n as f64;
        let x = x0 + t * (x1 - x0);
        let y = y0 + t * (y1 - y0);
        c.rect(x as i64, y as i64, x as i64 + 2, y as i64 + 2, col);
    }
}

impl Plot {
    /// Renders the plot.
    pub fn render(&self) -> Canvas {
        let mut c = Canvas::new(W, H);
        let all: Vec<(f64, f64)> = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &(x, y) in &all {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        if all.is_empty() {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        let pad = |a: f64, b: f64| {
            let d = (b - a).abs().max(1e-12 * a.abs().max(1.0));
            (a - 0.05 * d, b + 0.05 * d)
        };
        let (x0, x1) = pad(x0, x1);
        let (y0, y1) = pad(y0, y1);
        let (pw, ph) = (W as i64 - LEFT - RIGHT, H as i64 - TOP - BOTTOM);
        let sx = |x: f64| LEFT as f64 + (x - x0) / (x1 - x0) * pw as f64;
        let sy = |y: f64| (TOP + ph) as f64 - (y - y0) / (y1 - y0) * ph as f64;
        // Bands first.
        for (k, s) in self.series.iter().enumerate() {
            if s.style == Style::BandLower {
                if let Some(up) = self.series.get(k + 1) {
                    for (lo, hi) in s.points.windows(2).zip(up.points.windows(2)) {
                        let (xa, xb) = (sx(lo[0].0), sx(lo[1].0));
                        let steps = (xb - xa).abs().ceil().max(1.0) as usize;
                        for i in 0..=steps {
                            let t = i as f64 / steps as f64;
                            let x = xa + t * (xb - xa);
                            let yl = sy(lo[0].1 + t * (lo[1].1 - lo[0].1));
                            let yh = sy(hi[0].1 + t * (hi[1].1 - hi[0].1));
                            c.rect(
                                x as i64,
                                yh.min(yl) as i64,
                                x as i64 + 1,
                                yh.max(yl) as i64,
                                s.colour,
                            );
                        }
                    }
                }
            }
        }
        // Frame, ticks and labels.
        let grey = [150, 150, 150];
        c.rect(LEFT, TOP, LEFT + pw, TOP + 1, grey);
        c.rect(LEFT, TOP + ph, LEFT + pw, TOP + ph + 1, grey);
        c.rect(LEFT, TOP, LEFT + 1, TOP + ph, grey);
        c.rect(LEFT + pw, TOP, LEFT + pw + 1, TOP + ph + 1, grey);
        for t in nice_ticks(x0, x1) {
            let x = sx(t) as i64;
            c.rect(x, TOP + ph, x + 1, TOP + ph + 6, grey);
            let s = fmt_tick(t);
            let w = font::text_width(&s, 2) as i64;
            c.text(x - w / 2, TOP + ph + 10, &s, 2, THEORY);
        }
        for t in nice_ticks(y0, y1) {
            let y = sy(t) as i64;
            c.rect(LEFT - 6, y, LEFT, y + 1, grey);
            let s = fmt_tick(t);
            let w = font::text_width(&s, 2) as i64;
            c.text(LEFT - 10 - w, y - 7, &s, 2, THEORY);
        }
        let w = font::text_width(&self.x_label, 2) as i64;
        c.text(
            LEFT + pw / 2 - w / 2,
            H as i64 - 28,
            &self.x_label,
            2,
            THEORY,
        );
        c.text(8, TOP - 15, &self.y_label, 2, THEORY);
        c.text(LEFT, 8, &self.title, 2, THEORY);
        for (k, n) in self.notes.iter().take(2).enumerate() {
            c.text(LEFT, 25 + 16 * k as i64, n, 2, [90, 90, 90]);
        }
        // Series.
        for s in &self.series {
            match s.style {
                Style::Points => {
                    for &(x, y) in &s.points {
                        if x.is_finite() && y.is_finite() {
                            c.disc(sx(x), sy(y), 4.0, s.colour);
                        }
                    }
                }
                Style::Line => {
                    for w in s.points.windows(2) {
                        line(
                            &mut c,
                            (sx(w[0].0), sy(w[0].1)),
                            (sx(w[1].0), sy(w[1].1)),
                            s.colour,
                        );
                    }
                }
                Style::BandLower | Style::BandUpper => {}
            }
        }
        // Legend, top right inside the frame.
        let mut ly = TOP + 10;
        for s in self.series.iter().filter(|s| s.style != Style::BandUpper) {
            if s.label.is_empty() {
                continue;
            }
            let w = font::text_width(&s.label, 2) as i64;
            let lx = LEFT + pw - w - 40;
            c.rect(lx + w + 8, ly + 2, lx + w + 28, ly + 12, s.colour);
            c.text(lx, ly, &s.label, 2, THEORY);
            ly += 20;
        }
        c
    }

    /// Renders and writes a PNG.
    pub fn write_png(&self, path: &Path) -> io::Result<()> {
        self.render().write_png(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        let t = nice_ticks(0.13, 0.91);
        assert!(t.len() >= 4 && t.len() <= 10, "{t:?}");
        assert!(t[0] >= 0.13 && *t.last().unwrap() <= 0.91);
        assert_eq!(fmt_tick(0.25), "0.25");
    }

    #[test]
    fn a_plot_draws_its_points() {
        let p = Plot {
            title: "t".into(),
            series: vec![Series {
                label: "m".into(),
                colour: MEASURED,
                style: Style::Points,
                points: vec![(0.0, 0.0), (1.0, 1.0)],
            }],
            ..Plot::default()
        };
        let c = p.render();
        let coloured = c.rgb.chunks(3).filter(|px| *px == MEASURED).count();
        assert!(coloured > 20);
    }
}
