//! Files for a fracture: the aperture field as CSV, and the two walls as VTK XML
//! `UnstructuredGrid` files of quadrilaterals (ASCII, small) for ParaView, with the height and
//! the aperture as point data. The periodic edge is closed by repeating the first row and
//! column, so the quads tile the whole footprint.

use super::aperture::Fracture;
use super::surface::Surface;
use std::io::{self, Write};
use std::path::Path;

/// Writes `x,y,aperture,lower,upper` for every grid point.
pub fn write_aperture_csv(path: &Path, f: &Fracture) -> io::Result<()> {
    let mut w = io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "x,y,aperture,lower,upper")?;
    let (dx, dy) = f.spacing();
    for j in 0..f.lower.ny {
        for i in 0..f.lower.nx {
            let k = j * f.lower.nx + i;
            writeln!(
                w,
                "{},{},{},{},{}",
                i as f64 * dx,
                j as f64 * dy,
                f.aperture_at(i, j),
                f.lower.heights[k],
                f.upper.heights[k]
            )?;
        }
    }
    w.flush()
}

/// Writes one wall as a quad mesh with `height` and `aperture` point data.
pub fn write_surface_vtu(path: &Path, s: &Surface, f: &Fracture) -> io::Result<()> {
    let mut w = io::BufWriter::new(std::fs::File::create(path)?);
    let (nx, ny) = (s.nx, s.ny);
    let (dx, dy) = (s.lx / nx as f64, s.ly / ny as f64);
    let points = (nx + 1) * (ny + 1);
    let cells = nx * ny;
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">"
    )?;
    writeln!(w, "<UnstructuredGrid>")?;
    writeln!(
        w,
        "<Piece NumberOfPoints=\"{points}\" NumberOfCells=\"{cells}\">"
    )?;
    writeln!(w, "<PointData Scalars=\"height\">")?;
    for (name, val) in [("height", 0), ("aperture", 1)] {
        writeln!(
            w,
            "<DataArray type=\"Float64\" Name=\"{name}\" format=\"ascii\">"
        )?;
        for j in 0..=ny {
            for i in 0..=nx {
                let v = if val == 0 {
                    s.at(i as i64, j as i64)
                } else {
                    f.aperture_at(i % nx, j % ny)
                };
                write!(w, "{v} ")?;
            }
            writeln!(w)?;
        }
        writeln!(w, "</DataArray>")?;
    }
    writeln!(w, "</PointData>")?;
    writeln!(w, "<Points>")?;
    writeln!(
        w,
        "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">"
    )?;
    for j in 0..=ny {
        for i in 0..=nx {
            writeln!(
                w,
                "{} {} {}",
                i as f64 * dx,
                j as f64 * dy,
                s.at(i as i64, j as i64)
            )?;
        }
    }
    writeln!(w, "</DataArray>")?;
    writeln!(w, "</Points>")?;
    writeln!(w, "<Cells>")?;
    writeln!(
        w,
        "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">"
    )?;
    let id = |i: usize, j: usize| j * (nx + 1) + i;
    for j in 0..ny {
        for i in 0..nx {
            writeln!(
                w,
                "{} {} {} {}",
                id(i, j),
                id(i + 1, j),
                id(i + 1, j + 1),
                id(i, j + 1)
            )?;
        }
    }
    writeln!(w, "</DataArray>")?;
    writeln!(
        w,
        "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">"
    )?;
    for c in 1..=cells {
        write!(w, "{} ", 4 * c)?;
    }
    writeln!(w)?;
    writeln!(w, "</DataArray>")?;
    writeln!(
        w,
        "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">"
    )?;
    for _ in 0..cells {
        write!(w, "9 ")?;
    }
    writeln!(w)?;
    writeln!(w, "</DataArray>")?;
    writeln!(w, "</Cells>")?;
    writeln!(w, "</Piece>")?;
    writeln!(w, "</UnstructuredGrid>")?;
    writeln!(w, "</VTKFile>")?;
    w.flush()
}
