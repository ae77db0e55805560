//! The ParaView collection (`.pvd`): one `DataSet` per snapshot with its simulated time, so
//! ParaView opens the whole run as one time series.

use std::io::{self, Write};
use std::path::Path;

/// Writes a collection of `(time, relative file)` entries to `path` (atomically: a temporary
/// file, then rename, so ParaView never sees half a file).
pub fn write_file(path: &Path, entries: &[(f64, String)]) -> io::Result<()> {
    let mut x = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <Collection>\n");
    for (t, file) in entries {
        x.push_str(&format!(
            "    <DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{file}\"/>\n"
        ));
    }
    x.push_str("  </Collection>\n</VTKFile>\n");
    crate::output::atomic::write(path, |f| f.write_all(x.as_bytes()))
}
