//! A written VTU is read back by an independent parser (quick-xml for the XML header, then
//! the appended raw blocks decoded from the offsets it names) and every value round-trips.

mod common;

use meniscus::output::vtu::{self, Snapshot};
use meniscus_core::DVec3;
use quick_xml::events::Event;
use quick_xml::Reader;
use std::collections::HashMap;

struct ArrayInfo {
    ty: String,
    components: usize,
    offset: usize,
}

/// Parses the XML part (everything before the raw data) and returns the arrays by name plus
/// the piece's point count and the header attributes.
fn parse(
    bytes: &[u8],
) -> (
    HashMap<String, ArrayInfo>,
    usize,
    HashMap<String, String>,
    Vec<u8>,
) {
    let marker = b"<AppendedData encoding=\"raw\">";
    let at = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .expect("AppendedData");
    let underscore = at + bytes[at..].iter().position(|&b| b == b'_').unwrap();
    let data = bytes[underscore + 1..].to_vec();
    // Close the document so the header alone is well-formed XML.
    let mut xml = bytes[..at].to_vec();
    xml.extend_from_slice(b"</VTKFile>");
    let mut reader = Reader::from_reader(&xml[..]);
    let mut arrays = HashMap::new();
    let mut points = 0;
    let mut root = HashMap::new();
    let mut buf = Vec::new();
    loop {
        match reader.read_event_into(&mut buf).expect("well-formed XML") {
            Event::Start(e) | Event::Empty(e) => {
                let attrs: HashMap<String, String> = e
                    .attributes()
                    .map(|a| {
                        let a = a.unwrap();
                        (
                            String::from_utf8(a.key.as_ref().to_vec()).unwrap(),
                            String::from_utf8(a.value.to_vec()).unwrap(),
                        )
                    })
                    .collect();
                match e.name().as_ref() {
                    b"VTKFile" => root = attrs,
                    b"Piece" => points = attrs["NumberOfPoints"].parse().unwrap(),
                    b"DataArray" => {
                        assert_eq!(attrs["format"], "appended");
                        let components = attrs
                            .get("NumberOfComponents")
                            .map_or(1, |c| c.parse().unwrap());
                        arrays.insert(
                            attrs["Name"].clone(),
                            ArrayInfo {
                                ty: attrs["type"].clone(),
                                components,
                                offset: attrs["offset"].parse().unwrap(),
                            },
                        );
                    }
                    _ => {}
                }
            }
            Event::Eof => break,
            _ => {}
        }
        buf.clear();
    }
    (arrays, points, root, data)
}

fn block<'a>(data: &'a [u8], info: &ArrayInfo) -> &'a [u8] {
    let mut n = [0u8; 8];
    n.copy_from_slice(&data[info.offset..info.offset + 8]);
    let n = u64::from_le_bytes(n) as usize;
    &data[info.offset + 8..info.offset + 8 + n]
}

fn f64s(b: &[u8]) -> Vec<f64> {
    b.chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

#[test]
fn values_round_trip_through_an_independent_reader() {
    let n = 57;
    let pos: Vec<DVec3> = (0..n)
        .map(|i| DVec3::new(i as f64 * 0.1, -1.0 / (i as f64 + 1.0), 1e-300 * i as f64))
        .collect();
    let vel: Vec<DVec3> = (0..n)
        .map(|i| DVec3::new((i as f64).sin(), (i as f64).cos(), -0.0))
        .collect();
    let rho: Vec<f64> = (0..n).map(|i| 40.0 + i as f64 / 7.0).collect();
    let pres: Vec<f64> = (0..n).map(|i| -0.25 + (i as f64).sqrt()).collect();
    let kind: Vec<u8> = (0..n).map(|i| (i % 3) as u8).collect();
    let id: Vec<u32> = (0..n)
        .map(|i| (i as u32).wrapping_mul(2_654_435_761))
        .collect();
    let snap = Snapshot {
        time: 12.375,
        pos: &pos,
        vel: &vel,
        rho: &rho,
        pres: &pres,
        kind: &kind,
        id: &id,
    };
    let dir = common::temp_dir("vtu");
    let path = dir.join("s.vtu");
    vtu::write_file(&path, &snap).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert!(bytes.ends_with(b"</AppendedData>\n</VTKFile>\n"));
    let (arrays, points, root, data) = parse(&bytes);
    assert_eq!(root["type"], "UnstructuredGrid");
    assert_eq!(root["byte_order"], "LittleEndian");
    assert_eq!(root["header_type"], "UInt64");
    assert_eq!(points, n);

    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let flat = |v: &[DVec3]| v.iter().flat_map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>();
    let p = &arrays["Points"];
    assert_eq!((p.ty.as_str(), p.components), ("Float64", 3));
    assert_eq!(bits(&f64s(block(&data, p))), bits(&flat(&pos)));
    assert_eq!(
        bits(&f64s(block(&data, &arrays["velocity"]))),
        bits(&flat(&vel))
    );
    assert_eq!(bits(&f64s(block(&data, &arrays["density"]))), bits(&rho));
    assert_eq!(bits(&f64s(block(&data, &arrays["pressure"]))), bits(&pres));
    assert_eq!(arrays["kind"].ty, "UInt8");
    assert_eq!(block(&data, &arrays["kind"]), &kind[..]);
    assert_eq!(arrays["id"].ty, "UInt32");
    let ids: Vec<u32> = block(&data, &arrays["id"])
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(ids, id);
    assert_eq!(f64s(block(&data, &arrays["TimeValue"])), vec![12.375]);
    // One vertex cell per particle.
    let conn = block(&data, &arrays["connectivity"]);
    assert_eq!(conn.len(), 8 * n);
    assert_eq!(block(&data, &arrays["types"]), &vec![1u8; n][..]);
    let offsets: Vec<i64> = block(&data, &arrays["offsets"])
        .chunks_exact(8)
        .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(offsets, (1..=n as i64).collect::<Vec<_>>());
}

/// The parallel file of a snapshot in pieces declares every point array of its pieces with
/// the same type and components, and names the pieces (checked against VTK 9.7's
/// `vtkXMLPUnstructuredGridReader` by hand: it reads a 2-rank snapshot as one dataset of all
/// the particles, ids unique).
#[test]
fn the_parallel_file_declares_the_pieces_arrays() {
    let dir = common::temp_dir("pvtu");
    let (pos, vel) = (vec![DVec3::new(1.0, 2.0, 3.0)], vec![DVec3::ZERO]);
    let piece = Snapshot {
        time: 0.5,
        pos: &pos,
        vel: &vel,
        rho: &[1.0],
        pres: &[0.1],
        kind: &[0],
        id: &[7],
    };
    let mut bytes = Vec::new();
    vtu::write(&mut bytes, &piece).unwrap();
    let (arrays, _, _, _) = parse(&bytes);
    let path = dir.join("s.pvtu");
    vtu::write_parallel_file(&path, &["s_r0.vtu".into(), "s_r1.vtu".into()]).unwrap();
    let text = std::fs::read(&path).unwrap();
    let mut reader = Reader::from_reader(&text[..]);
    let (mut declared, mut sources, mut root) = (HashMap::new(), Vec::new(), String::new());
    let mut buf = Vec::new();
    loop {
        match reader.read_event_into(&mut buf).expect("well-formed XML") {
            Event::Start(e) | Event::Empty(e) => {
                let attr = |k: &str| {
                    e.attributes()
                        .map(|a| a.unwrap())
                        .find(|a| a.key.as_ref() == k.as_bytes())
                        .map(|a| String::from_utf8(a.value.to_vec()).unwrap())
                };
                match e.name().as_ref() {
                    b"VTKFile" => root = attr("type").unwrap(),
                    b"PDataArray" => {
                        let n = attr("NumberOfComponents").map_or(1, |c| c.parse().unwrap());
                        declared.insert(attr("Name").unwrap(), (attr("type").unwrap(), n));
                    }
                    b"Piece" => sources.push(attr("Source").unwrap()),
                    _ => {}
                }
            }
            Event::Eof => break,
            _ => {}
        }
        buf.clear();
    }
    assert_eq!(root, "PUnstructuredGrid");
    assert_eq!(sources, ["s_r0.vtu", "s_r1.vtu"]);
    for (name, info) in &arrays {
        if ["connectivity", "offsets", "types", "TimeValue"].contains(&name.as_str()) {
            continue;
        }
        assert_eq!(
            declared.get(name),
            Some(&(info.ty.clone(), info.components)),
            "{name}"
        );
    }
    assert_eq!(
        declared.len(),
        6,
        "velocity, density, pressure, kind, id and the points"
    );
}
