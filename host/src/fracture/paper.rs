//! A figure of an invasion run composed like the paper's Figs. 8-11 (Tartakovsky & Meakin
//! 2005): the X-Z cross-section over the X-Y top view at three stages, fluid light and walls
//! dark, the time in each panel's title; below them the saturation and the front curvature
//! (`front_mid - front_wall`, > 0 convex) against time from `invasion.csv`. It reads only
//! the run's folder, so it works for a finished run, a stopped one and a resumed one
//! (`meniscus figure DIR`); an invasion that finishes writes it as `figure.png`.

use crate::output::picture::Canvas;
use crate::output::plot::{Plot, Series, Style, MEASURED, SECOND};
use std::io;
use std::path::{Path, PathBuf};

fn decode(path: &Path) -> io::Result<Canvas> {
    let file = io::BufReader::new(std::fs::File::open(path)?);
    let mut dec = png::Decoder::new(file);
    dec.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = dec.read_info().map_err(io::Error::other)?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| io::Error::other(format!("{}: image too large", path.display())))?;
    let mut buf = vec![0; size];
    let info = reader.next_frame(&mut buf).map_err(io::Error::other)?;
    let (w, h) = (info.width as usize, info.height as usize);
    let channels = info.line_size / w.max(1);
    let mut c = Canvas::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let at = y * info.line_size + x * channels;
            let px = if channels >= 3 {
                [buf[at], buf[at + 1], buf[at + 2]]
            } else {
                [buf[at]; 3]
            };
            c.put(x as i64, y as i64, px);
        }
    }
    Ok(c)
}

/// `c` at half size (each pixel the mean of a 2 x 2 block).
fn half(c: &Canvas) -> Canvas {
    let (w, h) = (c.width / 2, c.height / 2);
    let mut out = Canvas::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let mut s = [0u32; 3];
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let p = c.get(2 * x + dx, 2 * y + dy);
                for k in 0..3 {
                    s[k] += u32::from(p[k]);
                }
            }
            out.put(x as i64, y as i64, s.map(|v| (v / 4) as u8));
        }
    }
    out
}

/// The pictures side by side (top-aligned, white where one is shorter).
fn beside(parts: &[&Canvas]) -> Canvas {
    let width = parts.iter().map(|c| c.width).sum();
    let height = parts.iter().map(|c| c.height).max().unwrap_or(0);
    let mut out = Canvas::new(width, height);
    let mut x0 = 0;
    for c in parts {
        for y in 0..c.height {
            let row = &c.rgb[y * c.width * 3..(y + 1) * c.width * 3];
            let at = (y * width + x0) * 3;
            out.rgb[at..at + row.len()].copy_from_slice(row);
        }
        x0 += c.width;
    }
    out
}

/// The stages drawn in `dir/pictures` (`NAME_STEP_views.png`, the pictures observer's,
/// [`crate::observe::pictures`]), by step (none if the folder has no `pictures`).
pub fn stages(dir: &Path) -> io::Result<Vec<(u64, PathBuf)>> {
    let entries = match std::fs::read_dir(dir.join("pictures")) {
        Ok(e) => e,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e),
    };
    let mut v: Vec<(u64, PathBuf)> = entries
        .filter_map(|e| {
            let p = e.ok()?.path();
            let name = p.file_name()?.to_str()?;
            let (_, step) = name.strip_suffix("_views.png")?.rsplit_once('_')?;
            let step = step.parse().ok()?;
            Some((step, p))
        })
        .collect();
    v.sort();
    Ok(v)
}

/// Columns `names` of `dir/invasion.csv`, one vector per row.
pub fn records(dir: &Path, names: &[&str]) -> io::Result<Vec<Vec<f64>>> {
    let text = std::fs::read_to_string(dir.join("invasion.csv"))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let cols: Vec<usize> = names
        .iter()
        .map(|n| {
            header
                .iter()
                .position(|h| h == n)
                .ok_or_else(|| io::Error::other(format!("invasion.csv has no column `{n}`")))
        })
        .collect::<io::Result<_>>()?;
    Ok(lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            cols.iter()
                .map(|&c| v.get(c).and_then(|s| s.parse().ok()).unwrap_or(f64::NAN))
                .collect()
        })
        .collect())
}

/// The composed figure of the run in `dir`, titled `title`: three stages (the first, a
/// middle and the last drawn) over the two curves.
pub fn figure(dir: &Path, title: &str) -> io::Result<Canvas> {
    let all = stages(dir)?;
    // A run resumed into a new folder after its last picture has its curves but no stage
    // there: the figure is the curves alone.
    if all.is_empty() && !dir.join("invasion.csv").is_file() {
        return Err(io::Error::other(format!(
            "{} has no pictures/*_views.png: give the invade phase a `pictures` observer \
             (`--set phases.invade.observers.pictures.steps=[..]`; a compact file: \
             invasion.picture_steps)",
            dir.display()
        )));
    }
    let pick: Vec<&(u64, PathBuf)> = if all.len() <= 3 {
        all.iter().collect()
    } else {
        vec![&all[0], &all[all.len() / 2], &all[all.len() - 1]]
    };
    let panels: Vec<Canvas> = pick
        .iter()
        .map(|(_, p)| decode(p).map(|c| half(&c)))
        .collect::<io::Result<_>>()?;
    let row = beside(&panels.iter().collect::<Vec<_>>());
    let rec = records(
        dir,
        &["time", "saturation", "curvature", "curvature_sections"],
    )
    .or_else(|_| records(dir, &["time", "saturation", "curvature"]))?;
    let curve = |k: usize, label: &str, colour| Series {
        label: label.into(),
        colour,
        style: Style::Line,
        points: rec.iter().map(|r| (r[0], r[k])).collect(),
    };
    let sat = Plot {
        title: "saturation".into(),
        x_label: "t".into(),
        y_label: "saturation".into(),
        series: vec![curve(1, "saturation (pool to sink)", MEASURED)],
        notes: Vec::new(),
    }
    .render();
    let curv = Plot {
        title: "front curvature (+ convex, - concave)".into(),
        x_label: "t".into(),
        y_label: "front_mid - front_wall".into(),
        series: if rec.first().is_some_and(|r| r.len() > 3) {
            vec![
                curve(2, "width-averaged", SECOND),
                curve(3, "per section", MEASURED),
            ]
        } else {
            vec![curve(2, "curvature", SECOND)]
        },
        notes: Vec::new(),
    }
    .render();
    let fit = if row.width == 0 {
        usize::MAX
    } else {
        row.width / 2
    };
    let plots = beside(&[&half_if_wide(&sat, fit), &half_if_wide(&curv, fit)]);
    let mut head = Canvas::new(row.width.max(plots.width), 40);
    head.text(10, 10, title, 2, [20, 20, 20]);
    Ok(Canvas::stack(&[&head, &row, &plots]))
}

fn half_if_wide(c: &Canvas, width: usize) -> Canvas {
    if c.width > width {
        half(c)
    } else {
        c.clone()
    }
}

/// Fig. 7, the set-up, drawn from the fracture `f` (its X-Z section at `y = ly/2`): the two
/// walls with their frozen layers `wall_layer` thick, the inlet pool `x < pool_length` filled,
/// the bounce-back plane at `x = 0`, gravity along `+x`, and the outflow sink
/// `x >= lx - outflow_length`.
pub fn sketch(
    f: &super::aperture::Fracture,
    pool_length: f64,
    outflow_length: f64,
    wall_layer: f64,
) -> Canvas {
    const INK: [u8; 3] = [20, 20, 20];
    const WALL: [u8; 3] = [70, 70, 70];
    const SOLID: [u8; 3] = [200, 200, 200];
    const FLUID: [u8; 3] = [120, 190, 250];
    const SINK: [u8; 3] = [250, 215, 160];
    let (lx, lz) = (f.lower.lx, f.thickness);
    let y0 = 0.5 * f.lower.ly;
    let (ml, mt, w) = (70usize, 100usize, 900usize);
    let h = (w as f64 * lz / lx).round() as usize;
    let mut c = Canvas::new(ml + w + 40, mt + h + 90);
    let px = |x: f64| ml as f64 + x / lx * w as f64;
    for i in 0..w {
        let x = (i as f64 + 0.5) / w as f64 * lx;
        let (b, t) = (f.bottom(x, y0), f.top(x, y0));
        let col = |z: f64| {
            if z < b - wall_layer || z > t + wall_layer {
                SOLID
            } else if z < b || z > t {
                WALL
            } else if x < pool_length {
                FLUID
            } else if x >= lx - outflow_length {
                SINK
            } else {
                [255, 255, 255]
            }
        };
        for j in 0..h {
            let z = (1.0 - (j as f64 + 0.5) / h as f64) * lz;
            c.put((ml + i) as i64, (mt + j) as i64, col(z));
        }
    }
    // The bounce-back plane at x = 0 and the frame.
    c.rect(ml as i64 - 3, mt as i64, ml as i64, (mt + h) as i64, INK);
    c.rect(
        ml as i64,
        (mt + h) as i64,
        (ml + w) as i64,
        (mt + h) as i64 + 1,
        INK,
    );
    c.rect(
        (ml + w) as i64,
        mt as i64,
        (ml + w) as i64 + 1,
        (mt + h) as i64,
        INK,
    );
    c.rect(ml as i64, mt as i64 - 1, (ml + w) as i64, mt as i64, INK);
    // Gravity along +x: an arrow above the box.
    let (ax0, ax1, ay) = (px(0.35 * lx) as i64, px(0.65 * lx) as i64, mt as i64 - 30);
    c.rect(ax0, ay - 1, ax1, ay + 2, INK);
    for k in 0..10 {
        c.rect(ax1 - k, ay - k, ax1 - k + 1, ay + k + 1, INK);
    }
    c.text(ax0 - 30, ay - 8, "g", 2, INK);
    c.text(
        10,
        10,
        "Fig. 7: the set-up (X-Z section at y = ly/2)",
        2,
        INK,
    );
    let below = (mt + h) as i64 + 12;
    c.text(
        ml as i64 - 10,
        below,
        "x = 0: inlet pool (constant head),",
        1,
        INK,
    );
    c.text(ml as i64 - 10, below + 12, "bounce-back plane", 1, INK);
    c.text(
        px(0.4 * lx) as i64,
        below,
        "walls: frozen boundary particles",
        1,
        INK,
    );
    c.text(
        px(lx - outflow_length) as i64 - 150,
        below + 24,
        "outflow sink",
        1,
        INK,
    );
    c.text(
        px(0.4 * lx) as i64,
        below + 12,
        "(dark: one kernel range 3h thick, grey: solid)",
        1,
        INK,
    );
    c
}
