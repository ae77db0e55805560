//! The fracture invasion as a driver [`Protocol`]: the [`Invasion`] type (the scenario, the
//! fracture, its reflecting surfaces, the phases with their operators and observers, the
//! set-up's state) and the driver's hooks, each a few lines of wiring: the set-up's phases
//! come from [`super::setup`], the operators from [`crate::ops`], the observers from
//! [`crate::observe`], the named checkpoint state from [`crate::experiment::state`].

use super::*;

/// The version of the protocol's own named state (`setup`, `clock`).
pub(super) const STATE_VERSION: u32 = 1;

/// The fracture invasion experiment as a driver protocol: the set-up (fill, relax, impose
/// the fracture) and the phases' operators and observers.
#[derive(Debug)]
pub struct Invasion {
    pub(super) s: InvasionScenario,
    pub(super) site: Site,
    /// The reflecting surfaces' heights, lower and upper: the fracture's surfaces moved
    /// `bounce_depth` into the solid along their normals.
    pub(super) reflect: (Vec<f64>, Vec<f64>),
    pub(super) walls: Vec<WallDef>,
    pub(super) phases: Vec<PhaseSpec>,
    /// The phase that imposes the fracture on leaving it.
    pub(super) imposes: usize,
    pub(super) ops: Vec<Vec<Box<dyn Operator>>>,
    pub(super) obs: Vec<Vec<Box<dyn Observer>>>,
    /// Each phase's end condition so far (`until`).
    pub(super) settle: Vec<Settling>,
    /// The fill's random generator.
    pub(super) rng: SplitMix64,
    pub(super) setup: Setup,
    /// The step the current phase started at (a phase that continues the previous one's
    /// particles starts at its step count).
    pub(super) start: u64,
    /// The phase whose observers have their files open in this invocation.
    pub(super) opened: Option<usize>,
    /// A resumed run's checkpoint: its phase and step (the tables are cut back to it).
    pub(super) cut: Option<(usize, u64)>,
    pub(super) records: Vec<Record>,
    pub(super) started: Instant,
    pub(super) relax_seconds: f64,
    pub(super) fill_spread: f64,
    pub(super) invade_started: Option<Instant>,
}

impl Invasion {
    /// The protocol of a checked invasion scenario (the fracture is built here).
    pub fn new(s: InvasionScenario) -> Result<Self, HostError> {
        let f = s.validate()?;
        let c = s.invasion.clone();
        let sink = c.fracture.lx - c.outflow_length;
        let fronts = Fronts::new(&f, c.pool_length, sink, c.bin);
        let open_volume = f.volume_between(c.pool_length, sink);
        let reflect = (
            f.lower.moved_along_normal(-c.bounce_depth),
            f.upper.moved_along_normal(c.bounce_depth),
        );
        let phases = s.phases();
        let imposes = phases
            .iter()
            .position(|p| p.leave == Leave::ImposeFracture)
            .unwrap_or(0);
        let site = Site {
            c,
            f,
            fronts,
            open_volume,
            sink,
        };
        let title = format!(
            "{}: s_ff = {}, s_fb = {}, g = {}",
            s.name, site.c.fluid.fluid, site.c.fluid.boundary, site.c.g
        );
        let pictured = phases.iter().any(|p| {
            p.observers.iter().any(|o| match o {
                ObserverSpec::Pictures { steps } => steps.iter().any(|&k| k <= p.steps),
                _ => false,
            })
        });
        let ops = phases
            .iter()
            .map(|p| experiment::operators(p, &site))
            .collect();
        let obs = phases
            .iter()
            .map(|p| experiment::observers(p, &title, pictured))
            .collect();
        Ok(Invasion {
            settle: vec![Settling::default(); phases.len()],
            reflect,
            rng: SplitMix64::new(site.c.seed),
            walls: if site.c.periodic_x {
                Vec::new()
            } else {
                vec![WallDef::Plane {
                    plane: Plane::new(DVec3::ZERO, DVec3::X),
                    until: None,
                }]
            },
            site,
            phases,
            imposes,
            ops,
            obs,
            s,
            setup: Setup::default(),
            start: 0,
            opened: None,
            cut: None,
            records: Vec::new(),
            started: Instant::now(),
            relax_seconds: 0.0,
            fill_spread: 0.0,
            invade_started: None,
        })
    }

    pub(super) fn c(&self) -> &InvasionConfig {
        &self.site.c
    }

    /// Whether the fracture is imposed in `phase` (a phase after the one that imposes it).
    pub(super) fn imposed(&self, phase: usize) -> bool {
        phase > self.imposes
    }

    /// The title of the run's figure: name, fluid strengths and gravity.
    pub fn title(&self) -> String {
        let c = self.c();
        format!(
            "{}: s_ff = {}, s_fb = {}, g = {}",
            self.s.name, c.fluid.fluid, c.fluid.boundary, c.g
        )
    }

    /// The operators' counters so far, over every phase (a phase's operators count from
    /// zero, so those of phases not yet run add nothing).
    pub(super) fn tally(&self) -> Tally {
        let mut t = Tally::default();
        for o in self.ops.iter().flatten() {
            o.count(&mut t);
        }
        t
    }

    /// The most particles at once that the books saw.
    pub(super) fn max_particles(&self) -> u64 {
        self.tally().max_particles.max(self.setup.particles)
    }

    /// What the run did, for this invocation.
    pub fn report(&self) -> InvasionReport {
        InvasionReport {
            records: self.records.clone(),
            filled: self.setup.filled as usize,
            boundary: self.setup.boundary as usize,
            pool: self.setup.pool as usize,
            max_particles: self.max_particles() as usize,
            relax_seconds: self.relax_seconds,
            fill_spread: self.fill_spread,
            invade_seconds: self
                .invade_started
                .map_or(0.0, |t| t.elapsed().as_secs_f64()),
        }
    }

    /// The last step of `phase`: where it settled, or its `steps`.
    pub(super) fn last_step(&self, phase: usize) -> u64 {
        self.settle[phase]
            .settled
            .unwrap_or(self.phases[phase].steps)
    }

    /// Whether an observer on schedule `when` fires at `step` of `phase`: on its schedule,
    /// and where the phase settles early whatever it would have done at the phase's `steps`
    /// (the pictures and profile of its end).
    pub(super) fn fires(&self, phase: usize, when: &When, step: u64) -> bool {
        let (last, steps) = (self.last_step(phase), self.phases[phase].steps);
        when.fires(step, last) || (step == last && last < steps && when.fires(steps, steps))
    }

    /// Opens the observers' files of `phase` once in this invocation (a resumed run's cut
    /// back to its checkpoint).
    pub(super) fn open(&mut self, phase: usize, out: &mut Outputs) -> Result<(), HostError> {
        if self.opened == Some(phase) {
            return Ok(());
        }
        let cut = self.cut.filter(|&(p, _)| p == phase).map(|(_, s)| s);
        for o in &mut self.obs[phase] {
            o.open(out, cut)?;
        }
        self.opened = Some(phase);
        Ok(())
    }

    /// The observers of `phase` that fire at this step (a collective call).
    pub(super) fn fire(
        &mut self,
        phase: usize,
        sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
    ) -> Result<(), HostError> {
        self.open(phase, out)?;
        let (step, last) = (sim.steps() - self.start, self.last_step(phase));
        let mut tally = Tally::default();
        for o in self.ops.iter().flatten() {
            o.count(&mut tally);
        }
        let fire: Vec<bool> = self.obs[phase]
            .iter()
            .map(|o| self.fires(phase, o.when(), step))
            .collect();
        let mut seen = Seen {
            site: &self.site,
            tally,
            records: &mut self.records,
            step,
            last,
        };
        for (o, fire) in self.obs[phase].iter_mut().zip(fire) {
            if fire {
                o.observe(sim, eng, out, &mut seen)?;
            }
        }
        Ok(())
    }
}

impl Protocol for Invasion {
    fn name(&self) -> &str {
        &self.s.name
    }

    fn scenario_toml(&self) -> String {
        self.s.to_toml()
    }

    fn phases(&self) -> Vec<String> {
        self.phases.iter().map(|p| p.name.clone()).collect()
    }

    fn kind_names(&self, phase: usize) -> Vec<String> {
        let mut names = vec!["fluid".to_string()];
        if self.imposed(phase) {
            names.push("wall".to_string());
            if self.c().resident.is_some() {
                names.push("resident".to_string());
            }
        }
        names
    }

    fn output_plan(&self) -> OutputPlan {
        OutputPlan {
            snapshot_every: u64::MAX,
            diagnostics_every: self.c().record_every,
            checkpoint_every: self.c().checkpoint_every,
            vtu: true,
            png: false,
            png_width: 0,
            view: 1,
            shape_every: 0,
            shape_density: None,
        }
    }

    fn initial(&mut self) -> Result<State, HostError> {
        let c = self.site.c.clone();
        // The whole box, or the block that will be copied over it.
        let (edges, _) = c.fill_block();
        let hi = DVec3::from_array(edges);
        let mut config = Config::periodic_box(Dim::Three, DVec3::ZERO, hi);
        config.domain.periodic = [true, true, true];
        config.dt = self.phases[0].dt;
        let spec = config
            .validate()
            .map_err(|e| HostError::Core(format!("the relaxation box: {e}")))?;
        let n = (c.density * edges[0] * edges[1] * edges[2]).round() as usize;
        let rng = &mut self.rng;
        let mut pos: Vec<DVec3> = (0..n)
            .map(|_| DVec3::new(uniform(rng), uniform(rng), uniform(rng)) * hi)
            .collect();
        // In the grid's cell order: neighbours then sit close in memory (a random order makes
        // large fills several times slower through cache misses). The fill stays uniform.
        pos.sort_by_key(|&p| spec.cell_of(p));
        let mut kinds = KindTable::new();
        let core = |e: &dyn std::fmt::Display| HostError::Core(format!("the fill's kind: {e}"));
        let fluid = kinds
            .add(Kind::fluid(1.0, c.viscosity))
            .map_err(|e| core(&e))?;
        kinds
            .set_interaction(fluid, fluid, c.fluid.fluid)
            .map_err(|e| core(&e))?;
        Ok(State {
            config,
            kinds,
            walls: Vec::new(),
            beta_max: 1.5,
            vel: vec![DVec3::ZERO; n],
            acc: None,
            kind: vec![fluid.0; n],
            id: (0..n as u32).collect(),
            next_id: n as u32,
            pos,
            time: 0.0,
            steps: 0,
            skin: 0.0,
            list_origin: None,
            lists_overflowed: false,
        })
    }

    fn spare(&self, phase: usize, state: &State) -> usize {
        if !self.imposed(phase) {
            return 0;
        }
        let (c, f, b) = (self.c(), &self.site.f, &self.setup);
        // Room for the pool's fluid filling the whole open fracture, with a margin.
        let capacity = b.boundary as usize
            + ((self.site.open_volume + f.volume_between(0.0, c.pool_length)) * c.density * 1.6)
                as usize
            + 1024
            + if c.resident.is_some() {
                (b.mobile0 - b.pool) as usize
            } else {
                0
            };
        capacity.saturating_sub(state.len())
    }

    fn walls(&self, phase: usize) -> (&[WallDef], f64) {
        if self.imposed(phase) {
            (&self.walls, 1.5)
        } else {
            (&[], 1.5)
        }
    }

    fn enter(
        &mut self,
        phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
    ) -> Result<(), HostError> {
        self.start = sim.steps();
        let dt = self.phases[phase].dt;
        if sim.config().dt != dt {
            sim.set_dt(dt).map_err(|e| {
                HostError::Core(format!("phase `{}`: {e}", self.phases[phase].name))
            })?;
        }
        if self.imposed(phase) {
            let g = DVec3::new(self.phases[phase].g.unwrap_or(self.c().g), 0.0, 0.0);
            sim.set_gravity(g).map_err(|e| {
                HostError::Core(format!("phase `{}`: gravity: {e}", self.phases[phase].name))
            })?;
        }
        for o in &mut self.ops[phase] {
            o.begin(&self.setup);
        }
        // A phase that continues the previous one's particles starts from the state its last
        // step was observed in: its observers first fire after its first step.
        if phase > 0 && self.phases[phase - 1].leave == Leave::Continue {
            return self.open(phase, out);
        }
        let last = self.phases[phase].steps;
        let evaluate = self.obs[phase]
            .iter()
            .any(|o| o.when().fires(0, last) && o.needs_densities());
        if evaluate {
            eng.evaluate(sim)?;
        }
        self.fire(phase, sim, eng, out)
    }

    fn done(&self, phase: usize, sim: &Simulation<Buffers<'_>>) -> bool {
        sim.steps() - self.start >= self.phases[phase].steps || self.settle[phase].settled.is_some()
    }

    fn fraction(&self, phase: usize, sim: &Simulation<Buffers<'_>>) -> f64 {
        (sim.steps() - self.start) as f64 / self.phases[phase].steps.max(1) as f64
    }

    fn after_step(
        &mut self,
        phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
    ) -> Result<(), Fault> {
        if self.imposed(phase) && self.invade_started.is_none() {
            self.invade_started = Some(Instant::now());
        }
        let step = sim.steps() - self.start;
        let mut removed = 0;
        // A rank's own failure waits until every operator's collective calls are done.
        let mut mine: Option<Fault> = None;
        for k in 0..self.ops[phase].len() {
            if !step.is_multiple_of(self.ops[phase][k].every()) {
                continue;
            }
            let mut t = self.tally();
            t.removed = removed;
            let acted = self.ops[phase][k].apply(sim, eng, &self.site, &mut t);
            removed = t.removed;
            match acted {
                Ok(None) => {}
                Ok(Some(f)) => {
                    mine.get_or_insert(f);
                }
                Err(f) => return Err(mine.unwrap_or(f)),
            }
        }
        if let Some(f) = mine {
            return Err(f);
        }
        // The end condition, after the operators: the saturation the observers see.
        if let Some(until) = &self.phases[phase].until {
            let p = &self.phases[phase];
            let settled = self.settle[phase].check(until, step, sim, eng, &self.site)?;
            let change = self.settle[phase].change().unwrap_or(f64::NAN);
            if eng.is_root() {
                if settled {
                    crate::note!(
                        "phase `{}` settled at its step {step}: the saturation changed by \
                         {change:.5} over the last {} steps (until {})",
                        p.name,
                        until.every,
                        until.saturation_change
                    );
                } else if step == p.steps {
                    crate::note!(
                        "phase `{}` ran its {} steps without settling: the saturation changed \
                         by {change:.5} over the last {} (until {}); give it more steps",
                        p.name,
                        p.steps,
                        until.every,
                        until.saturation_change
                    );
                }
            }
        }
        Ok(())
    }

    fn observe(
        &mut self,
        phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
    ) -> Result<(), HostError> {
        // An observer that reads the pair structure (the virial) after the operators added
        // or removed particles has it brought up to date first.
        let step = sim.steps() - self.start;
        if self.obs[phase]
            .iter()
            .any(|o| self.fires(phase, o.when(), step) && o.needs_fresh_pairs())
        {
            eng.evaluate(sim)?;
        }
        self.fire(phase, sim, eng, out)
    }

    fn leave(
        &mut self,
        phase: usize,
        sim: &mut Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
    ) -> Result<Next, HostError> {
        if self.phases[phase].leave == Leave::Continue {
            return Ok(Next::Same);
        }
        self.relax_seconds = self.started.elapsed().as_secs_f64();
        // The whole relaxed fill in id order, on every rank: its statistics and the copies
        // over the box are the same for every rank count.
        let all = eng.gather_particles(sim, |_| true)?;
        let rho = &all.rho;
        let mean = rho.iter().sum::<f64>() / rho.len().max(1) as f64;
        let spread =
            (rho.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / rho.len().max(1) as f64).sqrt();
        self.fill_spread = spread / mean;
        let root = eng.is_root();
        if root {
            crate::note!(
                "relaxed fill: density {mean:.2}, spread (rms) {spread:.2} ({:.1}%)",
                100.0 * self.fill_spread
            );
        }
        let filled = self.tiled(&all.pos)?;
        let dt = self.phases[phase + 1].dt;
        Ok(Next::Rebuild(Box::new(self.impose(&filled, root, dt)?)))
    }

    fn finish(
        &mut self,
        phase: usize,
        _sim: &Simulation<Buffers<'_>>,
        eng: &mut Engine<'_>,
        out: &mut Outputs,
        interrupted: bool,
    ) -> Result<(), HostError> {
        self.open(phase, out)?;
        out.flush()?;
        for o in &mut self.obs[phase] {
            o.finish(eng, out, interrupted)?;
        }
        Ok(())
    }

    fn save(&self) -> Vec<u8> {
        state::write(&self.entries())
    }

    fn restore(&mut self, bytes: &[u8], path: &Path) -> Result<(), CheckpointError> {
        let bad = |what: String| CheckpointError::Malformed {
            path: path.to_path_buf(),
            what,
        };
        match state::read(bytes) {
            Some(entries) => self.restore_entries(&entries.map_err(bad)?).map_err(bad),
            None => self.restore_legacy(bytes, path),
        }
    }

    fn surfaces(
        &self,
        phase: usize,
    ) -> Option<(meniscus_core::surfaces::SurfaceGrid, &[f64], &[f64])> {
        let bounce = self.c().bounce.core()?;
        self.imposed(phase).then(|| {
            (
                self.site.f.lower.grid(bounce),
                self.reflect.0.as_slice(),
                self.reflect.1.as_slice(),
            )
        })
    }

    fn boundary_pressure_floor(&self, phase: usize) -> Option<f64> {
        if self.imposed(phase) {
            self.c().wall_pressure.floor()
        } else {
            None
        }
    }

    fn check_restored(&self, phase: usize, state: &State) -> Result<(), String> {
        if !self.imposed(phase) {
            return Ok(());
        }
        let b = &self.setup;
        let c = self.c();
        let len = state.len() as u64;
        let walls = state.kind.iter().filter(|&&k| k == WALL.0).count() as u64;
        let max_particles = self.max_particles();
        // The most the pool can hold: its open volume at the fill density, with a margin.
        // Periodic along the flow, the whole aperture is filled with the invader ("pool").
        let pool_end = if c.periodic_x {
            self.site.f.lower.lx
        } else {
            c.pool_length
        };
        let pool_room = (self.site.f.volume_between(0.0, pool_end) * c.density * 1.6) as u64 + 1024;
        let bad = [
            (
                b.boundary != walls,
                format!("{} boundary particles, the state holds {walls}", b.boundary),
            ),
            (
                b.pool > pool_room,
                format!(
                    "a pool of {} particles, more than the {pool_room} its open volume holds",
                    b.pool
                ),
            ),
            (
                b.pool > b.mobile0,
                format!(
                    "a pool of {} particles of {} mobile ones",
                    b.pool, b.mobile0
                ),
            ),
            (
                max_particles < len,
                format!("at most {max_particles} particles at once, the state holds {len}"),
            ),
        ];
        match bad.into_iter().find(|(b, _)| *b) {
            Some((_, what)) => Err(format!("the invasion's counts: {what}")),
            None => Ok(()),
        }
    }

    fn keeps_rows(&self, phase: usize) -> bool {
        // Steps count on from the fracture's imposition: every phase after it writes rows.
        self.imposed(phase)
    }

    fn skin(&self, _phase: usize) -> f64 {
        // A length (the kernel range 3h is 1).
        self.c().skin
    }

    fn density_checked(&self, phase: usize, pos: DVec3) -> bool {
        // The random fill overlaps until the relaxation parts it, and the constant head puts
        // particles into the pool wherever it has most room, which may still overlap: the
        // EOS continues its tangent there, and the fluid parts within a few steps.
        // Periodic along the flow there is no pool: every particle is checked.
        let c = self.c();
        self.imposed(phase) && (c.periodic_x || pos.x >= c.pool_length + 3.0 * H)
    }

    fn summary(&self) -> String {
        let b = &self.setup;
        let Some(r) = self.records.last() else {
            if b.boundary > 0 {
                return format!(
                    "fracture imposed: {} boundary and {} fluid particles at its start; no \
                     fronts recorded (no `fronts` observer)",
                    b.boundary, b.mobile0
                );
            }
            return "still relaxing the fill: the invasion has not started".to_string();
        };
        format!(
            "invasion at step {} (t = {:.1}): saturation {:.3}, front leading {:.2} mean {:.2}, \
             mid {:.2} wall {:.2}, curvature {:+.3} (per section {:+.3}); inflow {}, outflow {}, \
             leaked {}; {} boundary particles, pool {}, at most {} particles; files: \
             invasion.csv, diagnostics.csv, {}.pvd, snapshots/*.vtu, pictures/*.png, \
             figure.png, aperture.png",
            r.step,
            r.time,
            r.saturation,
            r.front_leading,
            r.front_mean,
            r.front_mid,
            r.front_wall,
            r.curvature,
            r.curvature_sections,
            r.inflow,
            r.outflow,
            r.leaked,
            b.boundary,
            b.pool,
            self.max_particles(),
            self.s.name
        )
    }

    fn resume_files(&mut self, _dir: &Path, phase: usize, step: u64) -> Result<(), HostError> {
        // The tables are cut back when the phase's observers open them.
        self.cut = Some((phase, step));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::state::Entry;
    use crate::scenario::ScenarioFile;

    fn quickstart() -> Invasion {
        let text = crate::scenario::builtin::text("quickstart").unwrap();
        match ScenarioFile::from_toml(text).unwrap() {
            ScenarioFile::Invasion(s) => Invasion::new(s).unwrap(),
            ScenarioFile::Particles(_) => unreachable!("the quickstart is an invasion"),
        }
    }

    /// The skin note the run would print for `p`'s skin in the phase of `config` (`None`:
    /// the skin fits).
    fn skin_note(p: &Invasion, phase: usize, config: Config) -> Option<String> {
        let mut store = crate::run::storage::HostStorage::for_config(&config, 0).unwrap();
        let sim = Simulation::new(config, store.buffers()).unwrap();
        crate::run::state::fit_skin(p.skin(phase), &sim).1
    }

    /// Every built-in invasion (the default `meniscus run` among them) sets a skin its
    /// periodic axes take, in the relaxation's block and in the slab: it prints no note about
    /// its own configuration. A skin set too large for the box still gets the note.
    #[test]
    fn the_built_in_invasions_fit_their_skins_without_a_note() {
        let mut seen = 0;
        for (name, _, text) in crate::scenario::builtin::BUILTINS {
            let ScenarioFile::Invasion(s) = ScenarioFile::from_toml(text).unwrap() else {
                continue;
            };
            let mut p = Invasion::new(s).unwrap();
            assert!(p.skin(1) > 0.0, "{name} keeps pair lists");
            let relax = p.initial().unwrap().config;
            assert_eq!(skin_note(&p, 0, relax), None, "{name}, relaxation");
            let slab = run_config(&p.s.invasion);
            assert_eq!(skin_note(&p, 1, slab), None, "{name}, invasion");
            seen += 1;
        }
        assert!(seen >= 4, "{seen} built-in invasions");
        let mut p = quickstart();
        assert_eq!(p.site.c.skin, 0.19);
        p.site.c.skin = 0.3;
        let note = skin_note(&p, 1, run_config(&p.site.c)).expect("0.3 does not fit y = 3");
        assert!(
            note.contains("skin of 0.3") && note.contains("0.198 is used"),
            "{note}"
        );
    }

    /// The books' checks on a state of the fill: a balance that closes passes; one particle
    /// unaccounted for, or more removals in a step than a kernel-range slab holds, is a fault.
    #[test]
    fn books_that_do_not_balance_are_a_fault() {
        use crate::ops::balance::Balance;
        let mut p = quickstart();
        let st = p.initial().unwrap();
        let mut store = st.storage(0).unwrap();
        let mut sim = st.instantiate(&mut store).unwrap();
        let mut eng = Engine::single(crate::exec::AnyExecutor::with_threads(1).unwrap());
        let mut b = Balance {
            every: 1,
            mobile0: sim.len() as u64,
            max_particles: 0,
        };
        let mut t = Tally::default();
        assert!(b
            .apply(&mut sim, &mut eng, &p.site, &mut t)
            .unwrap()
            .is_none());
        assert_eq!(b.max_particles, sim.len() as u64);
        t.inflow = 1;
        let e = b.apply(&mut sim, &mut eng, &p.site, &mut t).unwrap_err();
        assert!(e.to_string().contains("mass balance"), "{e}");
        t.inflow = 0;
        t.removed = 1_000_000;
        let e = b.apply(&mut sim, &mut eng, &p.site, &mut t).unwrap_err();
        assert!(e.to_string().contains("removed in one step"), "{e}");
    }

    /// A resumed run cuts `invasion.csv` back to its step (through [`Outputs::open_table`],
    /// the one resume logic of every table); rows of an older build, without the later
    /// columns, get them empty, so every row has the header's columns.
    #[test]
    fn a_resume_cuts_the_records_back_and_pads_older_rows() {
        let dir = std::env::temp_dir().join(format!("meniscus-resume-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let csv = crate::observe::fronts::CSV;
        let old_header = Record::HEADER.rsplit_once(',').unwrap().0;
        let old_row = |step: u64| format!("{step},0.5,0.1,1,1,1,1,0,10,0,0,0,0,0,0");
        std::fs::write(
            dir.join(csv),
            format!(
                "{old_header}\n{}\n{}\n{}\n",
                old_row(20),
                old_row(40),
                old_row(60)
            ),
        )
        .unwrap();
        let p = quickstart();
        let mut out = Outputs::open(
            &dir,
            (0, 1),
            "quickstart",
            p.kind_names(1),
            p.output_plan(),
            String::new(),
            "id".into(),
            None,
        )
        .unwrap();
        out.open_table(csv, Record::HEADER, Some(40)).unwrap();
        drop(out);
        let text = std::fs::read_to_string(dir.join(csv)).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3, "{text}");
        assert_eq!(lines[0], Record::HEADER);
        let columns = Record::HEADER.split(',').count();
        for l in &lines[1..] {
            assert_eq!(l.split(',').count(), columns, "{l}");
            assert!(l.ends_with(','), "{l}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The protocol's state survives a save and a restore by name; a truncated one, a
    /// missing piece, one nothing of the scenario owns or a piece of a version this build
    /// does not read is an error naming it, not a panic; an older build's state by position is still read.
    #[test]
    fn protocol_state_round_trips() {
        use rand_core::RngCore;
        let mut p = quickstart();
        let mut e = p.entries();
        for x in &mut e {
            match x.name.as_str() {
                "invade/pool" => {
                    x.state = serde_json::json!({ "target": 9, "inflow": -3, "rng": 5 })
                }
                "invade/leaks" => x.state = serde_json::json!(7),
                _ => {}
            }
        }
        p.restore_entries(&e).unwrap();
        let _ = p.rng.next_u64();
        let bytes = p.save();
        let mut q = quickstart();
        q.restore(&bytes, Path::new("x")).unwrap();
        assert_eq!(q.entries(), p.entries());
        assert_eq!(q.tally().inflow, -3);
        assert_eq!(q.tally().leaked, 7);
        assert_eq!(q.rng, p.rng);
        assert!(q
            .restore(&bytes[..bytes.len() - 1], Path::new("x"))
            .is_err());
        let mut newer = p.entries();
        newer
            .iter_mut()
            .find(|x| x.name == "invade/sink")
            .unwrap()
            .version = 2;
        let err = q
            .restore(&state::write(&newer), Path::new("x"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("`sink` state of version 2"), "{err}");
        let fewer: Vec<Entry> = p
            .entries()
            .into_iter()
            .filter(|x| x.name != "setup")
            .collect();
        let err = q
            .restore(&state::write(&fewer), Path::new("x"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("no state named `setup`"), "{err}");
        let mut more = p.entries();
        more.push(Entry {
            name: "invade/skimmer".into(),
            version: 1,
            state: serde_json::json!(0),
        });
        let err = q
            .restore(&state::write(&more), Path::new("x"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("the state of `invade/skimmer`"), "{err}");
        // Format 5: the generator, ten counters, an empty snapshot list.
        let mut old = crate::run::checkpoint::Out::default();
        for v in [11u64, 335, 335, 2724, 4000, 4, 1, 0, 2, 3, 3100, 0] {
            old.u64(v);
        }
        let mut r = quickstart();
        r.restore(&old.0, Path::new("x")).unwrap();
        assert_eq!((r.setup.pool, r.setup.boundary), (335, 2724));
        let t = r.tally();
        assert_eq!(
            (t.inflow, t.outflow, t.bounced, t.max_particles),
            (4, 1, 3, 3100)
        );
        assert_eq!(r.rng, SplitMix64::new(11));
    }
}
