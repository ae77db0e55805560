//! Binary checkpoints: the whole [`State`] plus the scenario and the run's snapshot list, so
//! `meniscus run --resume FILE` continues bit for bit (every `f64` is stored by its bits).
//!
//! Layout, little-endian:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `MENISCUS` |
//! | 4 | format version ([`FORMAT_VERSION`]) |
//! | 8 | payload length `n` |
//! | n | payload: scenario TOML, run id, phase, the protocol's own state (operator counters, random generator states, its snapshot list), snapshots, config, kinds and `s_ij`, walls, clock, particles (positions, velocities, accelerations, kinds, ids) and the next id |
//! | 4 | CRC-32 (IEEE) of the payload |
//!
//! Writing is atomic: the bytes go to `NAME.tmp`, are synced, then renamed over `NAME`, so a
//! crash leaves the previous checkpoint whole. Reading checks magic, version, length and
//! checksum before decoding anything, and decoding checks every count against what remains, so a
//! truncated, corrupted or foreign file is a [`CheckpointError`] and changes nothing.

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
/// The format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 3;
const HEADER: usize = 8 + 4 + 8;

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
    /// The file's bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut o = Out(Vec::with_capacity(256 + self.state.len() * 80));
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
        o.u64(st.len() as u64);
        o.u8(st.acc.is_some() as u8);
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
        o.u32(st.next_id);

        let payload = o.0;
        let mut file = Vec::with_capacity(HEADER + payload.len() + 4);
        file.extend_from_slice(MAGIC);
        file.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        file.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        file.extend_from_slice(&payload);
        file.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
        file
    }

    /// Decodes a file's bytes (`path` only names the file in errors).
    pub fn decode(bytes: &[u8], path: &Path) -> Result<Self, CheckpointError> {
        let p = || path.to_path_buf();
        if bytes.len() < 8 || &bytes[..8] != MAGIC {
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
        if version != FORMAT_VERSION {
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
        let mut r = In {
            b: payload,
            at: 0,
            path,
        };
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
        let np = r.count("particles", 53)?;
        let primed = r.bool("primed")?;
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
        let next_id = r.u32("next id")?;
        if r.at != payload.len() {
            return Err(r.bad(format!("{} unread bytes at the end", payload.len() - r.at)));
        }
        if let Some(&k) = kind.iter().find(|&&k| k as usize >= nk) {
            return Err(r.bad(format!("particle kind {k} but only {nk} kinds")));
        }
        Ok(Checkpoint {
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
            },
        })
    }

    /// Writes atomically ([`crate::output::atomic::write`]: `PATH.tmp`, sync, rename; a failed
    /// write removes `PATH.tmp` and keeps the previous checkpoint).
    pub fn write(&self, path: &Path) -> Result<(), CheckpointError> {
        let bytes = self.encode();
        crate::output::atomic::write(path, |f| f.write_all(&bytes)).map_err(|source| {
            CheckpointError::Io {
                path: path.to_path_buf(),
                source,
            }
        })
    }

    /// Reads and checks a file.
    pub fn read(path: &Path) -> Result<Self, CheckpointError> {
        let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::decode(&bytes, path)
    }
}
