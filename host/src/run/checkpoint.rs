//! Binary checkpoints: the whole [`State`] plus the scenario and the run's snapshot list, so
//! `meniscus run --resume FILE` continues bit for bit (every `f64` is stored by its bits).
//!
//! Layout, little-endian:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `MENISCUS` |
//! | 4 | format version ([`FORMAT_VERSION`]; versions 3, without the piece list, 4, without the pair list's build positions, and 5, with an invasion's state by position rather than named ([`crate::experiment::state`]), are still read) |
//! | 8 | payload length `n` |
//! | n | payload: scenario TOML, run id, phase, the protocol's own state (from version 6 an invasion's named pieces: `setup`, `clock` and every operator's counters and random generator, [`crate::experiment::state`]), snapshots, config, kinds and `s_ij`, walls, clock, the particle count, then either the particles (positions, velocities, accelerations, kinds, ids) or the list of [`Piece`]s that hold them, the next id, and (version 5) a byte for the pair list (0 none, 1 its build positions follow, particles inline only; 2 the lists had overflowed and were off) |
//! | 4 | CRC-32 (IEEE) of the payload |
//!
//! One process writes the particles inline. A decomposed run writes one piece per rank
//! (its own particles, in id order, magic `MNSPIECE`, the same frame) into
//! `checkpoint-pieces/` beside the file, which is then the manifest: it holds everything
//! else once, and names each piece with its particle count, length and checksum.
//! [`Checkpoint::read`] reads the pieces back into the whole set in id order, so a checkpoint
//! of any rank count resumes on any other, or in one process.
//!
//! Writing is atomic: the bytes go to `NAME.tmp`, are synced, then renamed over `NAME`, so a
//! crash leaves the previous checkpoint whole. Pieces carry their phase, step, rank and
//! checksum in their names (a piece of other content never takes a listed one's name) and
//! the manifest is renamed into place only after every piece is written, so a crash
//! at any moment leaves the previous manifest and its pieces whole. Reading checks magic,
//! version, length and checksum before decoding anything (and each piece against the
//! manifest's entry), and decoding checks every count against what remains, so a truncated,
//! corrupted, mismatched or foreign file is a [`CheckpointError`] and changes nothing.

use crate::error::CheckpointError;
use crate::run::state::State;
use crate::scenario::check::WallDef;
use meniscus_core::domain::{Dim, Domain};
use meniscus_core::eos::VanDerWaals;
use meniscus_core::kinds::{Kind, KindId, KindTable, MAX_KINDS};
use meniscus_core::walls::{Cylinder, NoSlipWall, Plane, WallMotion};
use meniscus_core::{Config, DVec3};
use std::io::Write;
use std::path::Path;

/// The file's magic bytes.
pub const MAGIC: &[u8; 8] = b"MENISCUS";
/// A piece's magic bytes.
pub const PIECE_MAGIC: &[u8; 8] = b"MNSPIECE";
/// The format version this build writes (it reads this one and [`OLDEST_VERSION`]).
pub const FORMAT_VERSION: u32 = 6;
/// The oldest format version this build reads (version 3: particles inline, no piece list).
pub const OLDEST_VERSION: u32 = 3;
const HEADER: usize = 8 + 4 + 8;
/// The folder beside a manifest that holds its pieces.
pub const PIECES_DIR: &str = "checkpoint-pieces";

/// A checkpoint's content.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// The scenario, as TOML (after any `--set` overrides).
    pub scenario: String,
    /// The run this checkpoint belongs to (its output folder's manifest names the same).
    pub run_id: String,
    /// The phase of the experiment the state is in ([`crate::run::Protocol::phases`]).
    pub phase: u32,
    /// The protocol's own state ([`crate::run::Protocol::save`]): its operators' counters
    /// and random generators, so a resumed run continues them bit for bit.
    pub protocol: Vec<u8>,
    /// Snapshots written so far: `(time, step)`.
    pub snapshots: Vec<(f64, u64)>,
    /// The state.
    pub state: State,
    /// The format version the file was written in ([`FORMAT_VERSION`] for one made here):
    /// a resumed run keeps the settings an older meniscus ran with where defaults changed.
    pub version: u32,
}

/// One rank's share of a decomposed run's checkpoint, as its manifest lists it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Piece {
    /// The file, relative to the manifest's folder (`checkpoint-pieces/...`).
    pub file: String,
    /// Particles in it.
    pub particles: u64,
    /// The file's length in bytes.
    pub bytes: u64,
    /// The CRC-32 of its payload (the one stored at its end).
    pub crc: u32,
    /// Whether its accelerations are current.
    pub primed: bool,
}

/// Wraps `payload` in the frame: magic, version, length, payload, CRC-32.
fn frame(magic: &[u8; 8], payload: &[u8]) -> Vec<u8> {
    let mut file = Vec::with_capacity(HEADER + payload.len() + 4);
    file.extend_from_slice(magic);
    file.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    file.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    file.extend_from_slice(payload);
    file.extend_from_slice(&crc32fast::hash(payload).to_le_bytes());
    file
}

/// Checks a frame (magic, a version this build reads, length, CRC-32) and returns the version,
/// the payload and its CRC.
fn unframe<'b>(
    bytes: &'b [u8],
    magic: &[u8; 8],
    path: &Path,
) -> Result<(u32, &'b [u8], u32), CheckpointError> {
    let p = || path.to_path_buf();
    if bytes.len() < 8 || &bytes[..8] != magic {
        return Err(CheckpointError::NotACheckpoint { path: p() });
    }
    if bytes.len() < HEADER {
        return Err(CheckpointError::Truncated {
            path: p(),
            expected: HEADER as u64,
            got: bytes.len() as u64,
        });
    }
    let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
    if !(OLDEST_VERSION..=FORMAT_VERSION).contains(&version) {
        return Err(CheckpointError::WrongVersion {
            path: p(),
            found: version,
            supported: FORMAT_VERSION,
        });
    }
    let mut len = [0u8; 8];
    len.copy_from_slice(&bytes[12..20]);
    let len = u64::from_le_bytes(len);
    let expected = (HEADER as u64).saturating_add(len).saturating_add(4);
    if (bytes.len() as u64) < expected {
        return Err(CheckpointError::Truncated {
            path: p(),
            expected,
            got: bytes.len() as u64,
        });
    }
    if (bytes.len() as u64) > expected {
        return Err(CheckpointError::Malformed {
            path: p(),
            what: format!("{} bytes after the checksum", bytes.len() as u64 - expected),
        });
    }
    let payload = &bytes[HEADER..HEADER + len as usize];
    let tail = &bytes[HEADER + len as usize..];
    let stored = u32::from_le_bytes([tail[0], tail[1], tail[2], tail[3]]);
    let computed = crc32fast::hash(payload);
    if stored != computed {
        return Err(CheckpointError::Corrupted {
            path: p(),
            stored,
            computed,
        });
    }
    Ok((version, payload, stored))
}

/// The particle arrays of `st`: positions, velocities, accelerations if current, kinds, ids.
fn put_particles(o: &mut Out, st: &State) {
    for p in &st.pos {
        o.vec3(*p);
    }
    for v in &st.vel {
        o.vec3(*v);
    }
    if let Some(acc) = &st.acc {
        for a in acc {
            o.vec3(*a);
        }
    }
    o.0.extend_from_slice(&st.kind);
    for &id in &st.id {
        o.u32(id);
    }
}

/// The pair list's build positions, if any: a flag, then one position per particle.
/// The pair list's state: 0 none, 1 and its build positions, 2 the lists had overflowed and
/// were off ([`State::lists_overflowed`]).
fn put_origin(o: &mut Out, st: &State) {
    match (&st.list_origin, st.lists_overflowed) {
        (_, true) => o.u8(2),
        (None, false) => o.u8(0),
        (Some(origin), false) => {
            o.u8(1);
            for p in origin {
                o.vec3(*p);
            }
        }
    }
}

/// Positions, velocities, accelerations, kinds and ids of `np` particles, as
/// [`put_particles`] wrote them.
type Arrays = (
    Vec<DVec3>,
    Vec<DVec3>,
    Option<Vec<DVec3>>,
    Vec<u8>,
    Vec<u32>,
);

fn get_particles(r: &mut In<'_>, np: usize, primed: bool) -> Result<Arrays, CheckpointError> {
    let mut read = |what: &str| -> Result<Vec<DVec3>, CheckpointError> {
        (0..np).map(|_| r.vec3(what)).collect()
    };
    let pos = read("positions")?;
    let vel = read("velocities")?;
    let acc = if primed {
        Some(read("accelerations")?)
    } else {
        None
    };
    let kind = r.take(np, "kinds")?.to_vec();
    let id = (0..np)
        .map(|_| r.u32("ids"))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((pos, vel, acc, kind, id))
}

/// Little-endian encoder of checkpoint payloads (also for a protocol's own state).
#[derive(Debug, Default)]
pub(crate) struct Out(pub(crate) Vec<u8>);

impl Out {
    pub(crate) fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    pub(crate) fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub(crate) fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub(crate) fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    pub(crate) fn vec3(&mut self, v: DVec3) {
        self.f64(v.x);
        self.f64(v.y);
        self.f64(v.z);
    }
    pub(crate) fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.0.extend_from_slice(b);
    }
    pub(crate) fn motion(&mut self, m: WallMotion) {
        self.f64(m.speed);
        self.f64(m.start);
        self.f64(m.stop);
    }
    pub(crate) fn opt_f64(&mut self, v: Option<f64>) {
        match v {
            Some(x) => {
                self.u8(1);
                self.f64(x);
            }
            None => {
                self.u8(0);
                self.f64(0.0);
            }
        }
    }
}

/// The decoder matching [`Out`]: every read checks what remains.
pub(crate) struct In<'a> {
    b: &'a [u8],
    at: usize,
    path: &'a Path,
}

impl<'a> In<'a> {
    /// Reads `b`; `path` names the file in errors.
    pub(crate) fn new(b: &'a [u8], path: &'a Path) -> Self {
        In { b, at: 0, path }
    }
    /// Fails unless every byte was read.
    pub(crate) fn finish(&self, what: &str) -> Result<(), CheckpointError> {
        if self.at != self.b.len() {
            return Err(self.bad(format!("{what}: {} unread bytes", self.b.len() - self.at)));
        }
        Ok(())
    }
    pub(crate) fn bad(&self, what: impl Into<String>) -> CheckpointError {
        CheckpointError::Malformed {
            path: self.path.to_path_buf(),
            what: what.into(),
        }
    }
    pub(crate) fn take(&mut self, n: usize, what: &str) -> Result<&[u8], CheckpointError> {
        if self.b.len() - self.at < n {
            return Err(self.bad(format!("{what} runs past the end of the payload")));
        }
        let s = &self.b[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    pub(crate) fn u8(&mut self, what: &str) -> Result<u8, CheckpointError> {
        Ok(self.take(1, what)?[0])
    }
    pub(crate) fn bool(&mut self, what: &str) -> Result<bool, CheckpointError> {
        match self.u8(what)? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(self.bad(format!("{what}: {v} is not a boolean"))),
        }
    }
    pub(crate) fn u32(&mut self, what: &str) -> Result<u32, CheckpointError> {
        let s = self.take(4, what)?;
        Ok(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
    }
    pub(crate) fn u64(&mut self, what: &str) -> Result<u64, CheckpointError> {
        let s = self.take(8, what)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(s);
        Ok(u64::from_le_bytes(a))
    }
    pub(crate) fn f64(&mut self, what: &str) -> Result<f64, CheckpointError> {
        Ok(f64::from_bits(self.u64(what)?))
    }
    pub(crate) fn vec3(&mut self, what: &str) -> Result<DVec3, CheckpointError> {
        Ok(DVec3::new(
            self.f64(what)?,
            self.f64(what)?,
            self.f64(what)?,
        ))
    }
    pub(crate) fn count(
        &mut self,
        what: &str,
        item_bytes: usize,
    ) -> Result<usize, CheckpointError> {
        let n = self.u64(what)?;
        let left = (self.b.len() - self.at) as u64;
        if item_bytes > 0 && n > left / item_bytes as u64 {
            return Err(self.bad(format!(
                "{what}: count {n} exceeds the remaining {left} bytes"
            )));
        }
        Ok(n as usize)
    }
    pub(crate) fn motion(&mut self) -> Result<WallMotion, CheckpointError> {
        Ok(WallMotion {
            speed: self.f64("motion")?,
            start: self.f64("motion")?,
            stop: self.f64("motion")?,
        })
    }
    pub(crate) fn opt_f64(&mut self, what: &str) -> Result<Option<f64>, CheckpointError> {
        let set = self.bool(what)?;
        let v = self.f64(what)?;
        Ok(set.then_some(v))
    }
}

impl Checkpoint {
    /// Everything but the particles: scenario to clock.
    fn put_common(&self, o: &mut Out) {
        o.bytes(self.scenario.as_bytes());
        o.bytes(self.run_id.as_bytes());
        o.u32(self.phase);
        o.bytes(&self.protocol);
        o.u64(self.snapshots.len() as u64);
        for &(t, s) in &self.snapshots {
            o.f64(t);
            o.u64(s);
        }
        let st = &self.state;
        let c = &st.config;
        o.u8(c.dim.count() as u8);
        o.vec3(c.domain.lo);
        o.vec3(c.domain.hi);
        for p in c.domain.periodic {
            o.u8(p as u8);
        }
        o.f64(c.h);
        o.f64(c.eos.kt);
        o.f64(c.eos.attraction);
        o.f64(c.eos.covolume);
        o.f64(c.eos.limit_fraction);
        o.vec3(c.gravity);
        o.f64(c.dt);
        let n = st.kinds.len();
        o.u8(n as u8);
        for k in 0..n {
            let kind = st
                .kinds
                .get(KindId(k as u8))
                .unwrap_or(Kind::fluid(1.0, 0.0));
            o.f64(kind.mass);
            o.f64(kind.viscosity);
            o.u8(kind.mobile as u8);
        }
        for a in 0..n {
            for b in 0..n {
                o.f64(st.kinds.interaction(a as u8, b as u8));
            }
        }
        o.f64(st.beta_max);
        o.u32(st.walls.len() as u32);
        for w in &st.walls {
            match *w {
                WallDef::Plane { plane, until } => {
                    o.u8(0);
                    o.vec3(plane.point);
                    o.vec3(plane.normal);
                    o.motion(plane.motion);
                    o.opt_f64(until);
                }
                WallDef::Cylinder { cylinder, until } => {
                    o.u8(1);
                    o.vec3(cylinder.center);
                    o.vec3(cylinder.axis);
                    o.f64(cylinder.radius);
                    o.u8(cylinder.inside as u8);
                    o.motion(cylinder.motion);
                    o.opt_f64(until);
                }
                WallDef::NoSlip(nw) => {
                    o.u8(2);
                    o.vec3(nw.point);
                    o.vec3(nw.normal);
                }
            }
        }
        o.f64(st.time);
        o.u64(st.steps);
    }

    /// The file's bytes, the particles inline.
    pub fn encode(&self) -> Vec<u8> {
        let mut o = Out(Vec::with_capacity(256 + self.state.len() * 80));
        self.put_common(&mut o);
        let st = &self.state;
        o.u64(st.len() as u64);
        o.u8(st.acc.is_some() as u8);
        o.u32(0);
        put_particles(&mut o, st);
        o.u32(st.next_id);
        put_origin(&mut o, st);
        frame(MAGIC, &o.0)
    }

    /// The manifest's bytes: everything but the particles, which `pieces` hold (this
    /// checkpoint's own particle arrays are not written; its `next_id` is the whole set's).
    pub fn encode_manifest(&self, pieces: &[Piece]) -> Vec<u8> {
        let mut o = Out(Vec::with_capacity(512 + pieces.len() * 64));
        self.put_common(&mut o);
        o.u64(pieces.iter().map(|p| p.particles).sum());
        o.u8(pieces.iter().all(|p| p.primed) as u8);
        o.u32(pieces.len() as u32);
        for p in pieces {
            o.bytes(p.file.as_bytes());
            o.u64(p.particles);
            o.u64(p.bytes);
            o.u32(p.crc);
            o.u8(p.primed as u8);
        }
        o.u32(self.state.next_id);
        // A decomposed run keeps no pair lists.
        o.u8(0);
        frame(MAGIC, &o.0)
    }

    /// Decodes a file's bytes with the particles inline (`path` only names the file in
    /// errors). A manifest is an error here: [`Checkpoint::read`] reads one with its pieces.
    pub fn decode(bytes: &[u8], path: &Path) -> Result<Self, CheckpointError> {
        let (ck, pieces) = Self::decode_parts(bytes, path)?;
        if !pieces.is_empty() {
            return Err(CheckpointError::Malformed {
                path: path.to_path_buf(),
                what: format!(
                    "it is the manifest of {} pieces; read it from its folder",
                    pieces.len()
                ),
            });
        }
        Ok(ck)
    }

    /// Decodes a file: the checkpoint (without particles if it is a manifest) and its pieces
    /// (none if the particles are inline).
    fn decode_parts(bytes: &[u8], path: &Path) -> Result<(Self, Vec<Piece>), CheckpointError> {
        let (version, payload, _) = unframe(bytes, MAGIC, path)?;
        let mut r = In::new(payload, path);
        let n = r.count("scenario", 1)?;
        let scenario = String::from_utf8(r.take(n, "scenario")?.to_vec())
            .map_err(|_| r.bad("scenario is not UTF-8"))?;
        let n = r.count("run id", 1)?;
        let run_id = String::from_utf8(r.take(n, "run id")?.to_vec())
            .map_err(|_| r.bad("run id is not UTF-8"))?;
        let phase = r.u32("phase")?;
        let n = r.count("protocol state", 1)?;
        let protocol = r.take(n, "protocol state")?.to_vec();
        let ns = r.count("snapshots", 16)?;
        let mut snapshots = Vec::with_capacity(ns);
        for _ in 0..ns {
            snapshots.push((r.f64("snapshot time")?, r.u64("snapshot step")?));
        }
        let dim = match r.u8("dim")? {
            2 => Dim::Two,
            3 => Dim::Three,
            d => return Err(r.bad(format!("dimension {d}"))),
        };
        let lo = r.vec3("domain.lo")?;
        let hi = r.vec3("domain.hi")?;
        let periodic = [
            r.bool("periodic")?,
            r.bool("periodic")?,
            r.bool("periodic")?,
        ];
        let h = r.f64("h")?;
        let eos = VanDerWaals {
            kt: r.f64("eos")?,
            attraction: r.f64("eos")?,
            covolume: r.f64("eos")?,
            limit_fraction: r.f64("eos")?,
        };
        let gravity = r.vec3("gravity")?;
        let dt = r.f64("dt")?;
        let config = Config {
            dim,
            domain: Domain { lo, hi, periodic },
            h,
            eos,
            gravity,
            dt,
        };
        let nk = r.u8("kind count")? as usize;
        if nk > MAX_KINDS {
            return Err(r.bad(format!("{nk} kinds (at most {MAX_KINDS})")));
        }
        let mut kinds = KindTable::new();
        for _ in 0..nk {
            let kind = Kind {
                mass: r.f64("kind")?,
                viscosity: r.f64("kind")?,
                mobile: r.bool("kind")?,
            };
            kinds.add(kind).map_err(|e| r.bad(format!("kind: {e}")))?;
        }
        for a in 0..nk {
            for b in 0..nk {
                let s = r.f64("interaction")?;
                if b >= a {
                    kinds
                        .set_interaction(KindId(a as u8), KindId(b as u8), s)
                        .map_err(|e| r.bad(format!("interaction: {e}")))?;
                }
            }
        }
        let beta_max = r.f64("beta_max")?;
        let nw = r.u32("wall count")? as usize;
        if nw > 64 {
            return Err(r.bad(format!("{nw} walls")));
        }
        let mut walls = Vec::with_capacity(nw);
        for _ in 0..nw {
            walls.push(match r.u8("wall type")? {
                0 => WallDef::Plane {
                    plane: Plane {
                        point: r.vec3("plane")?,
                        normal: r.vec3("plane")?,
                        motion: r.motion()?,
                    },
                    until: r.opt_f64("until")?,
                },
                1 => WallDef::Cylinder {
                    cylinder: Cylinder {
                        center: r.vec3("cylinder")?,
                        axis: r.vec3("cylinder")?,
                        radius: r.f64("cylinder")?,
                        inside: r.bool("cylinder")?,
                        motion: r.motion()?,
                    },
                    until: r.opt_f64("until")?,
                },
                2 => WallDef::NoSlip(NoSlipWall {
                    point: r.vec3("no-slip")?,
                    normal: r.vec3("no-slip")?,
                }),
                t => return Err(r.bad(format!("wall type {t}"))),
            });
        }
        let time = r.f64("time")?;
        let steps = r.u64("steps")?;
        let np = r.count("particles", 0)?;
        let primed = r.bool("primed")?;
        let npieces = if version >= 4 {
            r.u32("piece count")?
        } else {
            0
        } as usize;
        let mut pieces = Vec::new();
        let (pos, vel, acc, kind, id) = if npieces == 0 {
            if np > payload.len() / 53 {
                return Err(r.bad(format!("particles: count {np} exceeds the payload")));
            }
            get_particles(&mut r, np, primed)?
        } else {
            if npieces > payload.len() / 29 {
                return Err(r.bad(format!("piece count {npieces} exceeds the payload")));
            }
            for _ in 0..npieces {
                let n = r.count("piece name", 1)?;
                let file = String::from_utf8(r.take(n, "piece name")?.to_vec())
                    .map_err(|_| r.bad("a piece name is not UTF-8"))?;
                pieces.push(Piece {
                    file,
                    particles: r.u64("piece particles")?,
                    bytes: r.u64("piece length")?,
                    crc: r.u32("piece checksum")?,
                    primed: r.bool("piece primed")?,
                });
            }
            let sum = pieces
                .iter()
                .try_fold(0u64, |s, p| s.checked_add(p.particles))
                .ok_or_else(|| r.bad("the pieces' particle counts overflow"))?;
            if sum != np as u64 {
                return Err(r.bad(format!(
                    "the pieces hold {sum} particles, the manifest {np}"
                )));
            }
            if primed != pieces.iter().all(|p| p.primed) {
                return Err(r.bad("the pieces' accelerations disagree with the manifest"));
            }
            (
                Vec::new(),
                Vec::new(),
                primed.then(Vec::new),
                Vec::new(),
                Vec::new(),
            )
        };
        let next_id = r.u32("next id")?;
        // Version 5: 0 no list, 1 the build positions follow, 2 the lists had overflowed.
        let list_flag = if version >= 5 {
            r.u8("pair list origin")?
        } else {
            0
        };
        if list_flag > 2 {
            return Err(r.bad(format!(
                "pair list origin: {list_flag} is not 0 (none), 1 (positions) or 2 (overflowed)"
            )));
        }
        let lists_overflowed = list_flag == 2;
        let list_origin = if list_flag == 1 {
            if npieces > 0 {
                return Err(r.bad("a manifest with a pair list's build positions"));
            }
            Some(
                (0..np)
                    .map(|_| r.vec3("pair list origin"))
                    .collect::<Result<Vec<_>, _>>()?,
            )
        } else {
            None
        };
        r.finish("the end")?;
        if let Some(&k) = kind.iter().find(|&&k| k as usize >= nk) {
            return Err(r.bad(format!("particle kind {k} but only {nk} kinds")));
        }
        let ck = Checkpoint {
            version,
            scenario,
            run_id,
            phase,
            protocol,
            snapshots,
            state: State {
                config,
                kinds,
                walls,
                beta_max,
                pos,
                vel,
                acc,
                kind,
                id,
                next_id,
                time,
                steps,
                skin: 0.0,
                list_origin,
                lists_overflowed,
            },
        };
        Ok((ck, pieces))
    }

    /// Writes atomically ([`crate::output::atomic::write`]: `PATH.tmp`, sync, rename; a failed
    /// write removes `PATH.tmp` and keeps the previous checkpoint), the particles inline.
    pub fn write(&self, path: &Path) -> Result<(), CheckpointError> {
        write_bytes(path, &self.encode())
    }

    /// Writes the manifest of `pieces` atomically (after every piece has been written).
    pub fn write_manifest(&self, path: &Path, pieces: &[Piece]) -> Result<(), CheckpointError> {
        write_bytes(path, &self.encode_manifest(pieces))
    }

    /// Reads and checks a file; a manifest's pieces are read from `checkpoint-pieces/` beside
    /// it, each checked against its entry, and joined into the whole set in id order.
    pub fn read(path: &Path) -> Result<Self, CheckpointError> {
        let bytes = read_bytes(path)?;
        let (mut ck, pieces) = Self::decode_parts(&bytes, path)?;
        if pieces.is_empty() {
            return Ok(ck);
        }
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut parts = Vec::with_capacity(pieces.len());
        for p in &pieces {
            parts.push(read_piece(dir, p, &ck)?);
        }
        join(&mut ck.state, parts, path)?;
        Ok(ck)
    }
}

fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), CheckpointError> {
    crate::output::atomic::write(path, |f| f.write_all(bytes)).map_err(|source| {
        CheckpointError::Io {
            path: path.to_path_buf(),
            source,
        }
    })
}

fn read_bytes(path: &Path) -> Result<Vec<u8>, CheckpointError> {
    std::fs::read(path).map_err(|source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The name of rank `rank`'s piece of the checkpoint of `phase` at `step` whose payload has
/// CRC-32 `crc`, relative to the manifest's folder. Pieces of different content have
/// different names (even at the same phase and step: a resumed run's first checkpoint may
/// fall on its checkpoint's step with other cuts), so writing one never replaces a piece the
/// manifest in place lists by other bytes.
pub fn piece_file(phase: u32, step: u64, (rank, ranks): (usize, usize), crc: u32) -> String {
    format!("{PIECES_DIR}/p{phase}-s{step:010}-r{rank:05}-of-{ranks:05}-c{crc:08x}.bin")
}

/// Writes one rank's piece of a checkpoint into `dir` (the manifest's folder) atomically:
/// `local`'s particles (in the order given: id order, as [`crate::run::Engine`] captures
/// them), tagged with the run, phase, step and rank so that a piece of another checkpoint is
/// recognised. Returns its entry for the manifest.
pub fn write_piece(
    dir: &Path,
    ck: &Checkpoint,
    (rank, ranks): (usize, usize),
) -> Result<Piece, CheckpointError> {
    let st = &ck.state;
    let mut o = Out(Vec::with_capacity(64 + st.len() * 80));
    o.bytes(ck.run_id.as_bytes());
    o.u32(ck.phase);
    o.u64(st.steps);
    o.u32(rank as u32);
    o.u32(ranks as u32);
    o.u64(st.len() as u64);
    o.u8(st.acc.is_some() as u8);
    put_particles(&mut o, st);
    let crc = crc32fast::hash(&o.0);
    let bytes = frame(PIECE_MAGIC, &o.0);
    let file = piece_file(ck.phase, st.steps, (rank, ranks), crc);
    let path = dir.join(&file);
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|source| CheckpointError::Io {
            path: parent.to_path_buf(),
            source,
        })?;
    }
    write_bytes(&path, &bytes)?;
    Ok(Piece {
        file,
        particles: st.len() as u64,
        bytes: bytes.len() as u64,
        crc,
        primed: st.acc.is_some(),
    })
}

/// Reads the piece `p` of manifest `ck` from `dir` and checks it against its entry.
fn read_piece(dir: &Path, p: &Piece, ck: &Checkpoint) -> Result<Arrays, CheckpointError> {
    let rel = Path::new(&p.file);
    // A manifest only names files inside its own pieces folder.
    let inside = rel.components().count() == 2
        && rel.starts_with(PIECES_DIR)
        && rel
            .components()
            .all(|c| matches!(c, std::path::Component::Normal(_)));
    let path = dir.join(rel);
    if !inside {
        return Err(CheckpointError::Malformed {
            path: dir.to_path_buf(),
            what: format!(
                "the manifest names a piece outside {PIECES_DIR}/: {}",
                p.file
            ),
        });
    }
    // Its length before reading it: a piece is a plain file of the listed size.
    let meta = std::fs::metadata(&path).map_err(|source| CheckpointError::Io {
        path: path.clone(),
        source,
    })?;
    if !meta.is_file() || meta.len() != p.bytes {
        return Err(CheckpointError::Malformed {
            path: path.clone(),
            what: format!(
                "{} bytes, the manifest lists {}: the piece belongs to another checkpoint \
                 than its manifest, or was cut short",
                meta.len(),
                p.bytes
            ),
        });
    }
    let bytes = read_bytes(&path)?;
    let (_, payload, crc) = unframe(&bytes, PIECE_MAGIC, &path)?;
    let mismatch = |what: String| CheckpointError::Malformed {
        path: path.clone(),
        what: format!("{what}: the piece belongs to another checkpoint than its manifest"),
    };
    if bytes.len() as u64 != p.bytes || crc != p.crc {
        return Err(mismatch(format!(
            "{} bytes with checksum {crc:08x}, the manifest lists {} bytes with {:08x}",
            bytes.len(),
            p.bytes,
            p.crc
        )));
    }
    let mut r = In::new(payload, &path);
    let n = r.count("run id", 1)?;
    let run_id = r.take(n, "run id")?.to_vec();
    let (phase, step) = (r.u32("phase")?, r.u64("step")?);
    let _rank = r.u32("rank")?;
    let _ranks = r.u32("ranks")?;
    if run_id != ck.run_id.as_bytes() || phase != ck.phase || step != ck.state.steps {
        return Err(mismatch(format!("phase {phase}, step {step}")));
    }
    let np = r.count("particles", 53)?;
    let primed = r.bool("primed")?;
    if np as u64 != p.particles || primed != p.primed {
        return Err(mismatch(format!("{np} particles")));
    }
    let arrays = get_particles(&mut r, np, primed)?;
    r.finish("the end")?;
    let nk = ck.state.kinds.len();
    if let Some(&k) = arrays.3.iter().find(|&&k| k as usize >= nk) {
        return Err(r.bad(format!("particle kind {k} but only {nk} kinds")));
    }
    Ok(arrays)
}

/// Joins the pieces' particles into `st`, in id order; a particle held by two pieces is an
/// error.
fn join(st: &mut State, parts: Vec<Arrays>, path: &Path) -> Result<(), CheckpointError> {
    let primed = st.acc.is_some();
    let mut all: Vec<(u32, DVec3, DVec3, DVec3, u8)> = Vec::new();
    for (pos, vel, acc, kind, id) in parts {
        for i in 0..id.len() {
            let a = acc.as_ref().map_or(DVec3::ZERO, |a| a[i]);
            all.push((id[i], pos[i], vel[i], a, kind[i]));
        }
    }
    all.sort_by_key(|p| p.0);
    if let Some(w) = all.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(CheckpointError::Malformed {
            path: path.to_path_buf(),
            what: format!("particle id {} is in two pieces", w[0].0),
        });
    }
    st.id = all.iter().map(|p| p.0).collect();
    st.pos = all.iter().map(|p| p.1).collect();
    st.vel = all.iter().map(|p| p.2).collect();
    st.acc = primed.then(|| all.iter().map(|p| p.3).collect());
    st.kind = all.iter().map(|p| p.4).collect();
    Ok(())
}
