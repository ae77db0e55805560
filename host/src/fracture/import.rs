//! Measured fractures: an aperture field or a pair of wall surfaces read from a file
//! (profilometer or CT height maps) and resampled onto the model's grid, in place of the
//! synthetic self-affine walls of [`super::surface`].
//!
//! **Formats.** A *CSV grid*: one row of numbers per line, rows along `y` (the first line is
//! `y = 0`), columns along `x`, comma- or whitespace-separated; lines starting with `#` are
//! comments; its grid spacing is [`Measured::spacing`]. An *ESRI ASCII grid* (`.asc`): the
//! header `ncols`, `nrows`, `xllcorner`/`xllcenter`, `yllcorner`/`yllcenter`, `cellsize` and
//! an optional `NODATA_value`, then `nrows` rows from north (largest `y`) to south; its
//! spacing is `cellsize` (a `spacing` in the scenario must then agree).
//!
//! **Units.** Lengths in the file (spacing and heights) are in the file's unit; `unit` is
//! the length of one model unit (the kernel range `3h`) in that unit, so a model length is a
//! file length divided by `unit` (a profilometer map in mm with `unit = 0.1` makes a
//! 3.2 mm footprint 32 model units).
//!
//! **Walls.** A surface pair gives both walls (heights relative to any datum; the pair is
//! centred in the box's thickness); where the upper wall is below the lower one the
//! aperture is closed (zero), as [`super::aperture::Contact::Closed`]. An aperture field
//! alone gives no wall shape: the lower wall is flat at the box's middle minus half the mean
//! aperture, the upper one is the lower plus the aperture.
//!
//! **Edges.** The model is periodic across the fracture (`y`); a measured map is not.
//! `edges = "mirror"` (the default) appends the map mirrored across its last row, so the
//! width doubles and the walls join continuously at the seam; `edges = "periodic"` takes the
//! map as periodic as it is (a step at the seam if its edges differ). Along the flow (`x`)
//! the invasion is not periodic, so no mirroring is needed there.
//!
//! **Bad input.** A missing or ragged row, a cell that is not a number, NaN or the
//! `NODATA_value`, a pair of different sizes, a spacing or unit that is not positive: each
//! is an [`ImportError`] naming the file and, for a cell, its row and column.

use super::surface::Surface;
use std::path::{Path, PathBuf};

/// How the map's edges across the flow are made periodic.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Edges {
    /// Mirrored across the last row: the width doubles, the walls join continuously.
    #[default]
    Mirror,
    /// Taken as periodic as they are.
    Periodic,
}

/// A measured fracture, `[invasion.fracture.measured]` of a scenario.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Measured {
    /// An aperture field (give this, or `lower` and `upper`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub aperture: Option<PathBuf>,
    /// The lower wall's heights.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower: Option<PathBuf>,
    /// The upper wall's heights.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub upper: Option<PathBuf>,
    /// The grid spacing in the file's unit (required for CSV; `.asc` files carry their own
    /// `cellsize`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing: Option<f64>,
    /// One model unit (`3h`) in the file's unit.
    #[serde(default = "one")]
    pub unit: f64,
    /// How the edges across the flow are made periodic.
    #[serde(default)]
    pub edges: Edges,
}

fn one() -> f64 {
    1.0
}

/// Why a measured fracture cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ImportError {
    /// The file cannot be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        message: String,
    },
    /// A cell, a row or the header is wrong.
    #[error("{path}: {what}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong, where (row and column), and the fix.
        what: String,
    },
    /// A setting of `measured` is wrong.
    #[error("`measured.{key}`: {what}")]
    Setting {
        /// The key.
        key: &'static str,
        /// What is wrong and the fix.
        what: String,
    },
}

/// The largest map file read, in bytes.
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// The most rows or columns a map's header may announce.
pub const MAX_CELLS: usize = 100_000;

/// The largest magnitude of a value in a map, in the file's unit: anything past it is a
/// fill value or garbage, not a height.
pub const MAX_VALUE: f64 = 1e12;

/// The largest footprint side and height in model units (as `meniscus fracture`'s
/// lengths: the paper's fracture is 32 long).
pub const MAX_LENGTH: f64 = 1000.0;

/// A grid read from a file: `values[j * nx + i]`, `j` along y from `y = 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Columns (along x).
    pub nx: usize,
    /// Rows (along y).
    pub ny: usize,
    /// Grid spacing in the file's unit, if the file states it.
    pub spacing: Option<f64>,
    /// The values.
    pub values: Vec<f64>,
}

fn format_err(path: &Path, what: impl Into<String>) -> ImportError {
    ImportError::Format {
        path: path.to_path_buf(),
        what: what.into(),
    }
}

fn numbers(
    path: &Path,
    line: &str,
    row: usize,
    nodata: Option<f64>,
) -> Result<Vec<f64>, ImportError> {
    line.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .enumerate()
        .map(|(col, s)| {
            let v: f64 = s.parse().map_err(|_| {
                format_err(
                    path,
                    format!("row {row}, column {col}: `{s}` is not a number"),
                )
            })?;
            if v.is_finite() && v.abs() > MAX_VALUE && nodata != Some(v) {
                return Err(format_err(
                    path,
                    format!(
                        "row {row}, column {col}: {s} is not a height or aperture (beyond \
                         ±{MAX_VALUE:e} in the file's unit): mark gaps with the NODATA_value \
                         and fill or crop them"
                    ),
                ));
            }
            if !v.is_finite() || nodata == Some(v) {
                return Err(format_err(
                    path,
                    format!(
                        "row {row}, column {col}: no data ({s}): fill or crop the gaps of the \
                         map before importing it"
                    ),
                ));
            }
            Ok(v)
        })
        .collect()
}

/// Reads a CSV grid or, for a `.asc` name, an ESRI ASCII grid.
pub fn read_grid(path: &Path) -> Result<Grid, ImportError> {
    let io = |e: std::io::Error| ImportError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    // A device or a pipe (`/dev/zero`) would be read forever, a huge file into memory:
    // only a regular file of a bounded size is read.
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(format_err(path, "not a regular file: give the map's file"));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(format_err(
            path,
            format!(
                "{} bytes, more than the {MAX_FILE_BYTES} a map may have: resample it coarser",
                meta.len()
            ),
        ));
    }
    let text = std::fs::read_to_string(path).map_err(io)?;
    let asc = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("asc"));
    parse_grid(&text, path, asc)
}

/// Parses the text of a CSV grid or, with `asc`, an ESRI ASCII grid (`path` names it in
/// errors): what [`read_grid`] does after reading the file.
pub fn parse_grid(text: &str, path: &Path, asc: bool) -> Result<Grid, ImportError> {
    let mut lines = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'));
    let (mut spacing, mut nodata, mut shape) = (None, None, None);
    let mut first_data = None;
    if asc {
        let (mut ncols, mut nrows) = (None, None);
        let mut seen: Vec<String> = Vec::new();
        for line in lines.by_ref() {
            let mut parts = line.split_whitespace();
            let key = parts.next().unwrap_or("").to_ascii_lowercase();
            if key.parse::<f64>().is_ok() {
                first_data = Some(line);
                break;
            }
            let value: f64 = parts
                .next()
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| format_err(path, format!("header line `{line}` has no number")))?;
            if !value.is_finite() {
                return Err(format_err(
                    path,
                    format!("header `{key}` is {value}: give a finite number"),
                ));
            }
            if seen.contains(&key) {
                return Err(format_err(
                    path,
                    format!("header `{key}` is given twice: keep one"),
                ));
            }
            let count = |v: f64| -> Result<usize, ImportError> {
                if v.fract() != 0.0 || !(2.0..=MAX_CELLS as f64).contains(&v) {
                    return Err(format_err(
                        path,
                        format!("header `{key}` is {v}: give a whole number from 2 to {MAX_CELLS}"),
                    ));
                }
                Ok(v as usize)
            };
            match key.as_str() {
                "ncols" => ncols = Some(count(value)?),
                "nrows" => nrows = Some(count(value)?),
                "cellsize" => spacing = Some(value),
                "nodata_value" => nodata = Some(value),
                "xllcorner" | "yllcorner" | "xllcenter" | "yllcenter" => {}
                other => {
                    return Err(format_err(
                        path,
                        format!("unknown ESRI ASCII header key `{other}`"),
                    ))
                }
            }
            seen.push(key);
        }
        match (ncols, nrows) {
            (Some(c), Some(r)) => shape = Some((c, r)),
            _ => {
                return Err(format_err(
                    path,
                    "the header needs ncols and nrows (each at least 2)",
                ))
            }
        }
        match spacing {
            None => {
                return Err(format_err(
                    path,
                    "the ESRI ASCII header has no `cellsize`: add the grid spacing (in the \
                     file's unit) to the header",
                ))
            }
            Some(c) if c <= 0.0 => {
                return Err(format_err(
                    path,
                    format!("header `cellsize` is {c}: give the grid spacing, a number > 0"),
                ))
            }
            Some(_) => {}
        }
    }
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for (r, line) in first_data.into_iter().chain(lines).enumerate() {
        let row = numbers(path, line, r, nodata)?;
        if let Some(first) = rows.first() {
            if row.len() != first.len() {
                return Err(format_err(
                    path,
                    format!(
                        "row {r} has {} values, row 0 has {}: every row must be complete",
                        row.len(),
                        first.len()
                    ),
                ));
            }
        }
        rows.push(row);
        if rows.len() * rows[0].len() > MAX_CELLS * MAX_CELLS / 64 {
            return Err(format_err(
                path,
                format!(
                    "more than {} values: resample the map coarser before importing it",
                    MAX_CELLS * MAX_CELLS / 64
                ),
            ));
        }
    }
    let nx = rows.first().map_or(0, Vec::len);
    let ny = rows.len();
    if let Some((c, r)) = shape {
        if (nx, ny) != (c, r) {
            return Err(format_err(
                path,
                format!("the header says {c} x {r} values, the file holds {nx} x {ny}"),
            ));
        }
        // ESRI rows run from north to south: the first row is the largest y.
        rows.reverse();
    }
    if nx < 2 || ny < 2 {
        return Err(format_err(path, "a grid needs at least 2 x 2 values"));
    }
    Ok(Grid {
        nx,
        ny,
        spacing,
        values: rows.into_iter().flatten().collect(),
    })
}

impl Grid {
    fn mirrored(mut self, edges: Edges) -> Grid {
        if edges == Edges::Mirror {
            let rows: Vec<f64> = (0..self.ny)
                .rev()
                .flat_map(|j| self.values[j * self.nx..(j + 1) * self.nx].to_vec())
                .collect();
            self.values.extend(rows);
            self.ny *= 2;
        }
        self
    }

    /// The grid as a periodic surface in grid units (for its bilinear
    /// [`Surface::sample`]).
    fn surface(self) -> Surface {
        Surface {
            nx: self.nx,
            ny: self.ny,
            lx: self.nx as f64,
            ly: self.ny as f64,
            heights: self.values,
        }
    }
}

/// The footprint `(lx, ly)` in model units of a measured fracture, after its edges are
/// made periodic.
pub fn footprint(m: &Measured) -> Result<(f64, f64), ImportError> {
    let (g, spacing) = first_grid(m)?;
    let g = g.mirrored(m.edges);
    let (lx, ly) = (
        g.nx as f64 * spacing / m.unit,
        g.ny as f64 * spacing / m.unit,
    );
    if !(lx.is_finite() && ly.is_finite() && lx <= MAX_LENGTH && ly <= MAX_LENGTH) {
        return Err(ImportError::Setting {
            key: "unit",
            what: format!(
                "{}: the map's {} x {} cells of spacing {spacing:e} at one model unit = {:e} make \
                 a footprint of {lx:.4e} x {ly:.4e} model units, past {MAX_LENGTH} a side \
                 (its surface grids alone would need about {:.3e} GiB): give a larger unit \
                 or check the spacing (`cellsize`)",
                m.aperture
                    .as_ref()
                    .or(m.lower.as_ref())
                    .map_or_else(String::new, |p| p.display().to_string()),
                g.nx,
                g.ny,
                m.unit,
                crate::memory::gib(lx * ly * 16.0 * BYTES_PER_GRID_POINT),
            ),
        });
    }
    Ok((lx, ly))
}

/// About the bytes `meniscus fracture` and the invasion's set-up hold per point of the
/// model's surface grid (the walls, the aperture, the generator's or the resampling's
/// scratch, the picture).
pub const BYTES_PER_GRID_POINT: f64 = 100.0;

fn first_grid(m: &Measured) -> Result<(Grid, f64), ImportError> {
    let path = match (&m.aperture, &m.lower, &m.upper) {
        (Some(a), None, None) => a,
        (None, Some(l), Some(_)) => l,
        _ => {
            return Err(ImportError::Setting {
                key: "aperture",
                what: "give either `aperture` (an aperture field) or both `lower` and `upper` \
                       (a surface pair)"
                    .into(),
            })
        }
    };
    if !(m.unit.is_finite() && m.unit > 0.0) {
        return Err(ImportError::Setting {
            key: "unit",
            what: format!("{} must be a finite number > 0", m.unit),
        });
    }
    let g = read_grid(path)?;
    let spacing = match (g.spacing, m.spacing) {
        (Some(a), Some(b)) if (a - b).abs() > 1e-9 * a.abs() => {
            return Err(ImportError::Setting {
                key: "spacing",
                what: format!(
                    "{b} disagrees with the cellsize {a} of {}: leave it out",
                    path.display()
                ),
            })
        }
        (Some(a), _) => a,
        (None, Some(b)) => b,
        (None, None) => {
            return Err(ImportError::Setting {
                key: "spacing",
                what: format!(
                    "{} is a CSV grid: give its grid spacing (in the file's unit)",
                    path.display()
                ),
            })
        }
    };
    if !(spacing.is_finite() && spacing > 0.0) {
        return Err(ImportError::Setting {
            key: "spacing",
            what: format!("{spacing} must be a finite number > 0"),
        });
    }
    Ok((g, spacing))
}

/// The two walls of a measured fracture on the model's grid (`nx x ny` points over the
/// footprint `lx x ly`), centred in `thickness`: `(lower, upper)` heights.
pub fn walls(
    m: &Measured,
    nx: usize,
    ny: usize,
    thickness: f64,
) -> Result<(Vec<f64>, Vec<f64>), ImportError> {
    let (first, _) = first_grid(m)?;
    // Each model grid point from the map's bilinear interpolation, heights in model units.
    let resample = |g: Grid| -> Vec<f64> {
        let s = g.surface();
        (0..ny)
            .flat_map(|j| (0..nx).map(move |i| (i, j)))
            .map(|(i, j)| {
                let fx = i as f64 / nx as f64 * s.lx;
                let fy = j as f64 / ny as f64 * s.ly;
                s.sample(fx, fy) / m.unit
            })
            .collect()
    };
    let (lower, aperture) = match (&m.aperture, &m.upper) {
        (Some(_), _) => {
            let a = resample(first.mirrored(m.edges));
            let mean = a.iter().sum::<f64>() / a.len() as f64;
            (vec![0.5 * thickness - 0.5 * mean; a.len()], a)
        }
        (None, Some(up)) => {
            let upper = read_grid(up)?;
            if (upper.nx, upper.ny) != (first.nx, first.ny) {
                return Err(format_err(
                    up,
                    format!(
                        "{} x {} values, the lower wall has {} x {}: the pair must share one grid",
                        upper.nx, upper.ny, first.nx, first.ny
                    ),
                ));
            }
            let lo = resample(first.mirrored(m.edges));
            let hi = resample(upper.mirrored(m.edges));
            let a: Vec<f64> = lo.iter().zip(&hi).map(|(l, h)| h - l).collect();
            let centre =
                lo.iter().zip(&hi).map(|(l, h)| 0.5 * (l + h)).sum::<f64>() / lo.len() as f64;
            let shift = 0.5 * thickness - centre;
            (lo.iter().map(|l| l + shift).collect(), a)
        }
        (None, None) => unreachable!("first_grid checked the files"),
    };
    let file = m.aperture.as_ref().or(m.lower.as_ref());
    if let Some(v) = lower
        .iter()
        .chain(&aperture)
        .find(|v| !(v.is_finite() && v.abs() <= MAX_LENGTH))
    {
        return Err(ImportError::Setting {
            key: "unit",
            what: format!(
                "{}: a value of {v:e} model units (a file value over unit = {}), past \
                 {MAX_LENGTH}: give the unit of the file's heights, or check the map",
                file.map_or_else(String::new, |p| p.display().to_string()),
                m.unit
            ),
        });
    }
    if aperture.iter().all(|&a| a <= 0.0) {
        return Err(ImportError::Setting {
            key: if m.aperture.is_some() {
                "aperture"
            } else {
                "upper"
            },
            what: format!(
                "{}: the aperture is zero or negative everywhere (largest {:e}): the fracture \
                 is closed, nothing can invade it{}",
                file.map_or_else(String::new, |p| p.display().to_string()),
                aperture.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
                if m.aperture.is_some() {
                    ""
                } else {
                    "; are `lower` and `upper` swapped?"
                }
            ),
        });
    }
    if m.aperture.is_none() {
        let crossed = aperture.iter().filter(|&&a| a < 0.0).count() as f64 / aperture.len() as f64;
        let mean = aperture.iter().sum::<f64>() / aperture.len() as f64;
        if mean < 0.0 {
            return Err(ImportError::Setting {
                key: "upper",
                what: format!(
                    "the upper wall is below the lower one over {:.0}% of the map (mean \
                     aperture {mean:.4}): `lower` and `upper` look swapped",
                    100.0 * crossed
                ),
            });
        }
        if crossed > 0.0 {
            crate::note!(
                "warning: the measured upper wall is below the lower one over {:.1}% of the \
                 map: taken as contact (closed) there; if the walls were measured apart, \
                 check that `lower` and `upper` share one datum",
                100.0 * crossed
            );
        }
    }
    let upper = lower
        .iter()
        .zip(&aperture)
        .map(|(l, a)| l + a.max(0.0))
        .collect();
    Ok((lower, upper))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("meniscus-import-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn esri_rows_run_north_to_south_and_nodata_is_named() {
        let p = write(
            "a.asc",
            "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 0.5\nNODATA_value -9999\n\
             1 2 3\n4 5 6\n",
        );
        let g = read_grid(&p).unwrap();
        assert_eq!((g.nx, g.ny, g.spacing), (3, 2, Some(0.5)));
        // The last row of the file is y = 0.
        assert_eq!(g.values, vec![4.0, 5.0, 6.0, 1.0, 2.0, 3.0]);
        let p = write(
            "b.asc",
            "ncols 2\nnrows 2\ncellsize 1\nNODATA_value -9999\n1 -9999\n3 4\n",
        );
        let e = read_grid(&p).unwrap_err().to_string();
        assert!(
            e.contains("row 0, column 1") && e.contains("no data"),
            "{e}"
        );
    }

    #[test]
    fn ragged_and_nan_csv_rows_are_named() {
        let e = read_grid(&write("r.csv", "1,2,3\n4,5\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 1 has 2 values"), "{e}");
        let e = read_grid(&write("n.csv", "1,2\nNaN,4\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 1, column 0"), "{e}");
    }

    #[test]
    fn mirrored_edges_double_the_width_and_join_continuously() {
        let p = write("m.csv", "# y = 0\n0,0\n1,1\n2,2\n");
        let m = Measured {
            aperture: Some(p),
            lower: None,
            upper: None,
            spacing: Some(0.5),
            unit: 0.25,
            edges: Edges::Mirror,
        };
        // 2 x 3 values at spacing 0.5 / unit 0.25 = 2 model units per cell; mirrored: 2 x 6.
        assert_eq!(footprint(&m).unwrap(), (4.0, 12.0));
        let (lo, up) = walls(&m, 2, 6, 10.0).unwrap();
        let a: Vec<f64> = lo.iter().zip(&up).map(|(l, u)| u - l).collect();
        // Rows 0, 1, 2, then 2, 1, 0 (heights / unit).
        assert_eq!(
            a,
            vec![0.0, 0.0, 4.0, 4.0, 8.0, 8.0, 8.0, 8.0, 4.0, 4.0, 0.0, 0.0]
        );
        let m = Measured { spacing: None, ..m };
        let e = footprint(&m).unwrap_err().to_string();
        assert!(e.contains("measured.spacing"), "{e}");
    }
}
