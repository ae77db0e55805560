//! The invasion's state in a checkpoint: its own pieces (`setup`, `clock`) and every
//! operator's, by name and version ([`crate::experiment::state`]); and the state an older
//! build wrote by position (checkpoint formats up to 5), read into the built-in phases.

use super::protocol::STATE_VERSION;
use super::Invasion;
use crate::error::CheckpointError;
use crate::experiment;
use crate::experiment::state::{self, Entry};
use crate::experiment::until;
use crate::rng::SplitMix64;
use crate::run::checkpoint::In;
use std::path::Path;

impl Invasion {
    /// The protocol's own state and every operator's and observer's, by name.
    pub(super) fn entries(&self) -> Vec<Entry> {
        let mut v = vec![
            Entry {
                name: "setup".into(),
                version: STATE_VERSION,
                state: serde_json::to_value(&self.setup).unwrap_or_default(),
            },
            Entry {
                name: "clock".into(),
                version: STATE_VERSION,
                state: serde_json::json!({ "rng": self.rng.state(), "start": self.start }),
            },
        ];
        for (p, ops) in self.phases.iter().zip(&self.ops) {
            for o in ops {
                if let Some((version, state)) = o.save() {
                    v.push(Entry {
                        name: format!("{}/{}", p.name, o.name()),
                        version,
                        state,
                    });
                }
            }
        }
        for (p, obs) in self.phases.iter().zip(&self.obs) {
            for o in obs {
                if let Some((version, state)) = o.save() {
                    v.push(Entry {
                        name: format!("{}/{}", p.name, o.name()),
                        version,
                        state,
                    });
                }
            }
        }
        for (p, s) in self.phases.iter().zip(&self.settle) {
            if p.until.is_some() {
                v.push(Entry {
                    name: format!("{}/until", p.name),
                    version: until::STATE_VERSION,
                    state: s.save(),
                });
            }
        }
        v
    }

    /// Restores the entries of [`Invasion::entries`]: what is wrong, if anything. An entry
    /// that nothing of this scenario owns is an error too: it is the state of an operator or
    /// observer that the checkpoint's run had and this one does not (another scenario file,
    /// or its phases edited), which would otherwise be dropped without a word.
    pub(super) fn restore_entries(&mut self, entries: &[Entry]) -> Result<(), String> {
        let owned = self.entries();
        if let Some(e) = entries
            .iter()
            .find(|e| !owned.iter().any(|o| o.name == e.name))
        {
            return Err(format!(
                "the checkpoint holds the state of `{}`, which no operator, observer or phase \
                 of this scenario owns: resume with the scenario file the run was started with",
                e.name
            ));
        }
        self.restore_known(entries)
    }

    /// Restores the entries this scenario owns from `entries`, each looked up by name.
    fn restore_known(&mut self, entries: &[Entry]) -> Result<(), String> {
        let get = |name: &str| {
            state::find(entries, name).ok_or_else(|| format!("no state named `{name}`"))
        };
        let e = get("setup")?;
        self.setup = crate::ops::read_state("setup", e.version, STATE_VERSION, &e.state)?;
        #[derive(serde::Deserialize)]
        struct Clock {
            rng: u64,
            start: u64,
        }
        let e = get("clock")?;
        let k: Clock = crate::ops::read_state("clock", e.version, STATE_VERSION, &e.state)?;
        self.rng = SplitMix64::new(k.rng);
        self.start = k.start;
        for (p, ops) in self.phases.iter().zip(&mut self.ops) {
            for o in ops {
                if o.save().is_some() {
                    let e = get(&format!("{}/{}", p.name, o.name()))?;
                    o.restore(e.version, &e.state)?;
                }
            }
        }
        for (p, obs) in self.phases.iter().zip(&mut self.obs) {
            for o in obs {
                if o.save().is_some() {
                    let e = get(&format!("{}/{}", p.name, o.name()))?;
                    o.restore(e.version, &e.state)?;
                }
            }
        }
        for (p, s) in self.phases.iter().zip(&mut self.settle) {
            if p.until.is_some() {
                let e = get(&format!("{}/until", p.name))?;
                *s = until::Settling::restore(e.version, &e.state)?;
            }
        }
        Ok(())
    }

    /// Reads the state an older build wrote by position (checkpoint formats up to 5: the
    /// random generator, ten counters, the snapshot list) into the built-in phases'
    /// operators. Its snapshots (`snapshot_STEP.vtu` in the folder's root) are no longer
    /// listed: the resumed run writes its own through [`Outputs`].
    pub(super) fn restore_legacy(
        &mut self,
        bytes: &[u8],
        path: &Path,
    ) -> Result<(), CheckpointError> {
        let mut r = In::new(bytes, path);
        let rng = r.u64("random generator")?;
        let mut v = [0u64; 10];
        for x in &mut v {
            *x = r.u64("invasion counters")?;
        }
        let n = r.count("snapshot list", 16)?;
        for _ in 0..n {
            r.f64("snapshot time")?;
            let len = r.count("snapshot name", 1)?;
            r.take(len, "snapshot name")?;
        }
        r.finish("invasion state")?;
        if n > 0 {
            crate::note!(
                "checkpoint of an older build: its {n} snapshots (snapshot_STEP.vtu in the \
                 folder's root) stay where they are, but the collection now lists only the \
                 snapshots written from here on (snapshots/NAME_STEP.vtu)"
            );
        }
        let [target, mobile0, boundary, filled, inflow, outflow, outflow_resident, leaked, bounced, max_particles] =
            v;
        let default = experiment::expand(&self.site.c);
        if self.phases != default {
            return Err(r.bad(
                "a checkpoint of an older build (its state by position) resumes only the \
                 built-in phases of its [invasion] table, not a [[phases]] list",
            ));
        }
        let named = |name: &str, state: serde_json::Value| Entry {
            name: name.to_string(),
            version: 1,
            state,
        };
        let entries = vec![
            named(
                "setup",
                serde_json::json!({ "rng": rng, "pool": target, "mobile0": mobile0,
                    "boundary": boundary, "filled": filled, "particles": max_particles }),
            ),
            named("clock", serde_json::json!({ "rng": rng, "start": 0 })),
            named("invade/bounces", serde_json::json!(bounced)),
            named(
                "invade/sink",
                serde_json::json!({ "outflow": outflow, "outflow_resident": outflow_resident }),
            ),
            named("invade/leaks", serde_json::json!(leaked)),
            named(
                "invade/pool",
                serde_json::json!({ "target": target, "inflow": inflow as i64, "rng": rng }),
            ),
            named(
                "invade/balance",
                serde_json::json!({ "mobile0": mobile0, "max_particles": max_particles }),
            ),
        ];
        // An older build kept counters that the built-in phases' operators may no longer all
        // own: those are left out, not refused.
        self.restore_known(&entries).map_err(|what| r.bad(what))
    }
}
