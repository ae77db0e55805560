//! What a run leaves: a `.pvd` whose entries name existing VTU files with their times,
//! `diagnostics.csv` with the documented columns (momentum conserved to round-off in a
//! periodic box without gravity or walls, particle counts constant), and decodable PNGs.

mod common;

use meniscus::run::progress::ProgressMode;
use meniscus::run::{run, RunOptions, Start};
use meniscus::Scenario;
use quick_xml::events::Event;
use quick_xml::Reader;
use std::sync::atomic::AtomicBool;

static NO_STOP: AtomicBool = AtomicBool::new(false);

const PERIODIC: &str = r#"
name = "box"
description = "periodic box, no walls, no gravity"
dim = 3
[domain]
lo = [0.0, 0.0, 0.0]
hi = [3.0, 3.0, 3.0]
periodic = [true, true, true]
[eos]
kt = 0.067
attraction = 0.0052
covolume = 0.014
[time]
dt = 0.005
steps = 40
[output]
snapshot_every = 10
diagnostics_every = 5
png_width = 200
[[kinds]]
name = "a"
viscosity = 0.3
mobile = true
[[kinds]]
name = "b"
viscosity = 0.3
mobile = true
[[interactions]]
between = ["a", "b"]
strength = 0.01
[[particles]]
kind = "a"
fill = "random"
count = 200
seed = 3
velocity = [0.1, 0.0, -0.05]
shape = { type = "slab", axis = "x", from = 0.0, to = 1.5 }
[[particles]]
kind = "b"
fill = "random"
count = 150
seed = 4
velocity = [-0.1, 0.05, 0.0]
shape = { type = "slab", axis = "x", from = 1.5, to = 3.0 }
"#;

fn time_value(vtu: &[u8]) -> f64 {
    // The first appended block is TimeValue (offset 0): 8 bytes of length, then the f64.
    let marker = b"<AppendedData encoding=\"raw\">";
    let at = vtu.windows(marker.len()).position(|w| w == marker).unwrap();
    let start = at + vtu[at..].iter().position(|&b| b == b'_').unwrap() + 1;
    assert_eq!(
        u64::from_le_bytes(vtu[start..start + 8].try_into().unwrap()),
        8
    );
    f64::from_le_bytes(vtu[start + 8..start + 16].try_into().unwrap())
}

#[test]
fn collection_diagnostics_and_pictures() {
    let dir = common::temp_dir("outputs");
    let exp = Scenario::from_toml(PERIODIC).unwrap().validate().unwrap();
    let o = RunOptions {
        out_dir: dir.clone(),
        threads: 2,
        progress: ProgressMode::Quiet,
        stop: &NO_STOP,
        stop_at: None,
        force: true,
    };
    let r = run(Start::Fresh(Box::new(exp)), &o).unwrap();
    assert_eq!((r.steps, r.snapshots), (40, 5));

    // The collection.
    let pvd = std::fs::read_to_string(dir.join("box.pvd")).unwrap();
    let mut reader = Reader::from_str(&pvd);
    let mut entries = Vec::new();
    loop {
        match reader.read_event().unwrap() {
            Event::Empty(e) if e.name().as_ref() == b"DataSet" => {
                let get = |k: &[u8]| {
                    let a = e
                        .attributes()
                        .map(|a| a.unwrap())
                        .find(|a| a.key.as_ref() == k)
                        .unwrap();
                    String::from_utf8(a.value.to_vec()).unwrap()
                };
                entries.push((get(b"timestep").parse::<f64>().unwrap(), get(b"file")));
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert_eq!(entries.len(), 5);
    assert!(entries.windows(2).all(|w| w[0].0 < w[1].0));
    for (t, file) in &entries {
        let bytes = std::fs::read(dir.join(file)).unwrap();
        assert_eq!(time_value(&bytes), *t, "{file}");
    }

    // The diagnostics.
    let csv = std::fs::read_to_string(dir.join("diagnostics.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "time,step,dt,kinetic_energy,momentum_x,momentum_y,momentum_z,count_a,count_b,max_speed"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 9, "steps 0, 5, ..., 40");
    let p0 = [rows[0][4], rows[0][5], rows[0][6]];
    for row in &rows {
        assert_eq!(row[2], 0.005);
        assert_eq!((row[7], row[8]), (200.0, 150.0));
        for k in 0..3 {
            assert!(
                (row[4 + k] - p0[k]).abs() < 1e-12,
                "momentum drifts: {row:?}"
            );
        }
        assert!(row[3] > 0.0 && row[9] > 0.0);
    }

    // The pictures.
    let pics: Vec<_> = std::fs::read_dir(dir.join("pictures"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(pics.len(), 5);
    for p in pics {
        let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&p).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.width, 200);
        let coloured = buf
            .chunks(3)
            .filter(|c| c[0] != c[1] || c[1] != c[2])
            .count();
        assert!(
            coloured > 100,
            "{}: particles are drawn in colour",
            p.display()
        );
    }
}
