//! The named, versioned state of an experiment's pieces in a checkpoint (the protocol's
//! bytes of [`crate::run::checkpoint`], format 6 on): a magic line, then JSON, a list of
//! `{ name, version, state }` looked up by name, not by position. A piece's state of a
//! version this build does not read is refused with its name and version, and so is a piece
//! the checkpoint lacks or holds beyond what the scenario has, with its name.

use serde::{Deserialize, Serialize};

/// The first bytes of named state.
pub const MAGIC: &[u8] = b"meniscus named state\n";

/// One piece's state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// The piece's name (`setup`, `PHASE/OPERATOR`).
    pub name: String,
    /// Its state's version.
    pub version: u32,
    /// The state.
    pub state: serde_json::Value,
}

/// The bytes of `entries`.
pub fn write(entries: &[Entry]) -> Vec<u8> {
    let mut b = MAGIC.to_vec();
    b.extend(serde_json::to_vec(entries).unwrap_or_default());
    b
}

/// The entries of named-state bytes; `None` for bytes of another form (an older build's
/// state by position).
pub fn read(bytes: &[u8]) -> Option<Result<Vec<Entry>, String>> {
    let json = bytes.strip_prefix(MAGIC)?;
    Some(serde_json::from_slice(json).map_err(|e| format!("the named state: {e}")))
}

/// The entry named `name`.
pub fn find<'a>(entries: &'a [Entry], name: &str) -> Option<&'a Entry> {
    entries.iter().find(|e| e.name == name)
}
