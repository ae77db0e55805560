//! ParaView snapshots: VTK XML `UnstructuredGrid` files (`.vtu`) with the data appended as raw
//! little-endian binary after the XML header (`header_type="UInt64"`: every block starts with
//! its byte count). Each particle is a `VTK_VERTEX` cell so ParaView draws points without a
//! filter. Point data: `velocity`, `density` \[9\], `pressure` \[10\], `kind` and the
//! particle's persistent `id`; the simulated
//! time is the field `TimeValue`.

use meniscus_core::DVec3;
use std::io::{self, Write};
use std::path::Path;

/// The per-particle data of one snapshot.
#[derive(Clone, Copy, Debug)]
pub struct Snapshot<'a> {
    /// Simulated time.
    pub time: f64,
    /// Positions.
    pub pos: &'a [DVec3],
    /// Velocities.
    pub vel: &'a [DVec3],
    /// Densities.
    pub rho: &'a [f64],
    /// Pressures.
    pub pres: &'a [f64],
    /// Kind indices.
    pub kind: &'a [u8],
    /// Persistent particle ids (particles change places between snapshots; the id follows
    /// one particle).
    pub id: &'a [u32],
}

struct Array {
    name: &'static str,
    ty: &'static str,
    components: usize,
    bytes: Vec<u8>,
}

fn vec3s(v: &[DVec3]) -> Vec<u8> {
    let mut b = Vec::with_capacity(v.len() * 24);
    for p in v {
        for x in [p.x, p.y, p.z] {
            b.extend_from_slice(&x.to_le_bytes());
        }
    }
    b
}

fn f64s(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn i64s(v: impl Iterator<Item = i64>) -> Vec<u8> {
    v.flat_map(|x| x.to_le_bytes()).collect()
}

/// Writes `snap` to `w`.
pub fn write<W: Write>(w: &mut W, snap: &Snapshot<'_>) -> io::Result<()> {
    let n = snap.pos.len();
    let time = Array {
        name: "TimeValue",
        ty: "Float64",
        components: 1,
        bytes: snap.time.to_le_bytes().to_vec(),
    };
    let point_data = [
        Array {
            name: "velocity",
            ty: "Float64",
            components: 3,
            bytes: vec3s(snap.vel),
        },
        Array {
            name: "density",
            ty: "Float64",
            components: 1,
            bytes: f64s(snap.rho),
        },
        Array {
            name: "pressure",
            ty: "Float64",
            components: 1,
            bytes: f64s(snap.pres),
        },
        Array {
            name: "kind",
            ty: "UInt8",
            components: 1,
            bytes: snap.kind.to_vec(),
        },
        Array {
            name: "id",
            ty: "UInt32",
            components: 1,
            bytes: snap.id.iter().flat_map(|x| x.to_le_bytes()).collect(),
        },
    ];
    let points = Array {
        name: "Points",
        ty: "Float64",
        components: 3,
        bytes: vec3s(snap.pos),
    };
    let cells = [
        Array {
            name: "connectivity",
            ty: "Int64",
            components: 1,
            bytes: i64s(0..n as i64),
        },
        Array {
            name: "offsets",
            ty: "Int64",
            components: 1,
            bytes: i64s(1..=n as i64),
        },
        Array {
            name: "types",
            ty: "UInt8",
            components: 1,
            bytes: vec![1u8; n],
        },
    ];
    let mut offset = 0usize;
    let tag = |a: &Array, out: &mut String, offset: &mut usize| {
        out.push_str(&format!(
            "        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" offset=\"{}\"/>\n",
            a.ty, a.name, a.components, offset
        ));
        *offset += 8 + a.bytes.len();
    };
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\"?>\n");
    x.push_str("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
    x.push_str("  <UnstructuredGrid>\n    <FieldData>\n");
    x.push_str(&format!(
        "        <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"appended\" offset=\"{offset}\"/>\n"
    ));
    offset += 8 + time.bytes.len();
    x.push_str("    </FieldData>\n");
    x.push_str(&format!(
        "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">\n"
    ));
    x.push_str("      <PointData Scalars=\"density\" Vectors=\"velocity\">\n");
    for a in &point_data {
        tag(a, &mut x, &mut offset);
    }
    x.push_str("      </PointData>\n      <Points>\n");
    tag(&points, &mut x, &mut offset);
    x.push_str("      </Points>\n      <Cells>\n");
    for a in &cells {
        tag(a, &mut x, &mut offset);
    }
    x.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n");
    x.push_str("  <AppendedData encoding=\"raw\">\n   _");
    w.write_all(x.as_bytes())?;
    for a in std::iter::once(&time)
        .chain(&point_data)
        .chain(std::iter::once(&points))
        .chain(&cells)
    {
        w.write_all(&(a.bytes.len() as u64).to_le_bytes())?;
        w.write_all(&a.bytes)?;
    }
    w.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
}

/// Writes `snap` to the file `path` atomically ([`crate::output::atomic::write`]).
pub fn write_file(path: &Path, snap: &Snapshot<'_>) -> io::Result<()> {
    crate::output::atomic::write(path, |f| write(f, snap))
}

/// Writes the parallel file (`.pvtu`) of a snapshot written as one piece per rank: the
/// arrays of [`write()`]'s pieces and the pieces' file names relative to `path`'s folder, so
/// ParaView opens the pieces as one dataset. The time is in each piece's `TimeValue`.
pub fn write_parallel_file(path: &Path, pieces: &[String]) -> io::Result<()> {
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\"?>\n");
    x.push_str("<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
    x.push_str("  <PUnstructuredGrid GhostLevel=\"0\">\n");
    x.push_str("    <PPointData Scalars=\"density\" Vectors=\"velocity\">\n");
    for (ty, name, n) in [
        ("Float64", "velocity", 3),
        ("Float64", "density", 1),
        ("Float64", "pressure", 1),
        ("UInt8", "kind", 1),
        ("UInt32", "id", 1),
    ] {
        x.push_str(&format!(
            "      <PDataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{n}\"/>\n"
        ));
    }
    x.push_str("    </PPointData>\n    <PPoints>\n");
    x.push_str("      <PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n");
    x.push_str("    </PPoints>\n");
    for p in pieces {
        x.push_str(&format!("    <Piece Source=\"{p}\"/>\n"));
    }
    x.push_str("  </PUnstructuredGrid>\n</VTKFile>\n");
    crate::output::atomic::write(path, |f| f.write_all(x.as_bytes()))
}
