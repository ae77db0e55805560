//! The Python class over [`crate::sim::Stepper`].

use crate::convert;
use crate::errors;
use crate::scenario::PyScenario;
use crate::sim::{self, StepFail, Stepper};
use meniscus::scenario::ScenarioFile;
use meniscus_core::DVec3;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// A particle simulation driven step by step.
///
/// Make one from a particle scenario (``Simulation(scenario)``: at the start of its run
/// phase, as ``meniscus run`` gets there), from arrays (``Simulation.from_arrays``) or from a
/// checkpoint (``Simulation.load``). ``step(n)`` runs ``n`` steps of the run driver (the core
/// step, the fault checks, the scenario's automatic time step and timed walls) with the GIL
/// released, so other Python threads go on meanwhile.
///
/// Every array property returns a new numpy array (a copy, writable, yours to keep): the
/// particles are re-sorted by neighbour cell at every step, so a view would change meaning
/// under you. Rows are in the simulation's current order; ``ids`` follow a particle across
/// steps. Positions and velocities are ``(n, 3)`` float64 (``z = 0`` in 2D).
///
/// While ``step`` runs in one thread, the simulation itself is busy: using it from another
/// thread then raises ``RuntimeError`` (already borrowed) instead of waiting.
#[pyclass(name = "Simulation", module = "meniscus")]
pub struct PySimulation {
    s: Stepper,
}

fn dvec_array<'py>(py: Python<'py>, v: &[DVec3]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = v.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    Array2::from_shape_vec((v.len(), 3), flat)
        .expect("3 per row")
        .into_pyarray(py)
}

/// `obj` as an `(n, 3)` float array of finite values (`n` given, or any), named `what` in
/// errors. Float dtypes of any width are accepted (converted to float64 exactly); integers,
/// booleans and objects are refused.
fn rows3(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    what: &str,
    n: Option<usize>,
    planar: bool,
) -> PyResult<Vec<DVec3>> {
    let np = py.import("numpy")?;
    let a = np.call_method1("asarray", (obj,))?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    let dtype: String = a.getattr("dtype")?.str()?.extract()?;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    if kind != "f" {
        return Err(errors::input(
            py,
            format!("{what}: expected a float array of shape (n, 3), got dtype {dtype} (convert with .astype(float))"),
        ));
    }
    if shape.len() != 2 || shape[1] != 3 || n.is_some_and(|n| shape[0] != n) {
        let rows = n.map_or("n".to_string(), |n| n.to_string());
        return Err(errors::input(
            py,
            format!("{what}: expected shape ({rows}, 3), got {shape:?} (2D runs give z = 0)"),
        ));
    }
    let a = a.call_method1("astype", ("float64",))?;
    let a: PyReadonlyArray2<f64> = a.extract()?;
    let a = a.as_array();
    let mut out = Vec::with_capacity(shape[0]);
    for (i, r) in a.rows().into_iter().enumerate() {
        let p = DVec3::new(r[0], r[1], r[2]);
        if !p.is_finite() {
            return Err(errors::input(
                py,
                format!("{what}: row {i} is not finite ({}, {}, {})", p.x, p.y, p.z),
            ));
        }
        if planar && p.z != 0.0 {
            return Err(errors::input(
                py,
                format!(
                    "{what}: row {i} has z = {} in a 2D simulation (give z = 0)",
                    p.z
                ),
            ));
        }
        out.push(p);
    }
    Ok(out)
}

/// Kinds given as kind indices (an integer array) or kind names (strings).
fn kind_column(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    n: usize,
    names: &[String],
) -> PyResult<Vec<u8>> {
    let np = py.import("numpy")?;
    let a = np.call_method1("asarray", (obj,))?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    let dtype: String = a.getattr("dtype")?.str()?.extract()?;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    if shape != [n] {
        return Err(errors::input(
            py,
            format!("kinds: expected shape ({n},), one kind per particle, got {shape:?}"),
        ));
    }
    let known = names.join(", ");
    match kind.as_str() {
        "i" | "u" => {
            let a = a.call_method1("astype", ("int64",))?;
            let a: PyReadonlyArray1<i64> = a.extract()?;
            a.as_array()
                .iter()
                .enumerate()
                .map(|(i, &k)| {
                    if k >= 0 && (k as usize) < names.len() {
                        Ok(k as u8)
                    } else {
                        Err(errors::input(
                            py,
                            format!(
                                "kinds: particle {i} has kind {k}, but the simulation has {} kinds (0 to {}: {known})",
                                names.len(),
                                names.len().saturating_sub(1)
                            ),
                        ))
                    }
                })
                .collect()
        }
        "U" | "O" => {
            let list: Vec<String> = a.call_method0("tolist")?.extract().map_err(|_| {
                errors::input(py, "kinds: give kind indices (integers) or kind names (strings)")
            })?;
            list.iter()
                .enumerate()
                .map(|(i, k)| {
                    names.iter().position(|n| n == k).map(|k| k as u8).ok_or_else(|| {
                        errors::input(
                            py,
                            format!("kinds: particle {i} has kind `{k}`, which is not one of: {known}"),
                        )
                    })
                })
                .collect()
        }
        _ => Err(errors::input(
            py,
            format!("kinds: expected integers (kind indices) or strings (kind names), got dtype {dtype}"),
        )),
    }
}

fn step_err(py: Python<'_>, done: u64, f: StepFail) -> PyErr {
    let e = match f {
        StepFail::Fault(f) => errors::fault(py, &f, None),
        StepFail::Host(h) => errors::host(py, &h),
    };
    let _ = e.value(py).setattr("steps_done", done);
    e
}

#[pymethods]
impl PySimulation {
    /// The simulation of a particle scenario where ``meniscus run`` starts its run phase:
    /// after the ``[relax]`` phase if the scenario has one (``relax=False``: the initial fill
    /// as it is), at ``t = 0``, with the scenario's time step. Stepping it then follows
    /// ``meniscus run`` bit for bit. ``threads = 0`` uses every core, ``1`` the serial step;
    /// the results are the same bits either way.
    #[new]
    #[pyo3(signature = (scenario, *, threads=0, relax=true))]
    fn new(
        py: Python<'_>,
        scenario: PyRef<'_, PyScenario>,
        threads: usize,
        relax: bool,
    ) -> PyResult<Self> {
        let s = match &scenario.file {
            ScenarioFile::Particles(s) => s.clone(),
            ScenarioFile::Invasion(_) => {
                return Err(errors::raise(
                    py,
                    "ScenarioError",
                    "a fracture invasion is an experiment of several phases with its own \
                     operators: run it with meniscus.run(scenario); Simulation takes a \
                     particle scenario",
                    &[],
                ))
            }
        };
        let st = errors::guard(py, || {
            py.detach(|| sim::from_scenario(&s, threads, relax))
                .map_err(|f| step_err(py, 0, f))
        })?;
        Ok(PySimulation { s: st })
    }

    /// A simulation from arrays.
    ///
    /// ``positions``: ``(n, 3)`` floats; ``kinds``: ``n`` kind indices or kind names;
    /// ``velocities``: ``(n, 3)`` (default rest). ``kind_table``: a list of dicts
    /// ``{"name", "viscosity", "mobile", "mass" (default 1)}``; ``interactions``: the
    /// symmetric ``(k, k)`` matrix ``s_ij`` [11]. ``lo``, ``hi``, ``periodic``: the box (2 or 3
    /// numbers each, by ``dim``). ``eos``: ``{"kt", "attraction", "covolume"}``
    /// [10]; ``walls``: a list of dicts in the scenario file's ``[[walls]]`` form
    /// (``{"type": "plane", "point": [...], "normal": [...]}``, ``"no-slip"``,
    /// ``"cylinder"``, ``"layer"``). Everything is checked as a scenario file would be
    /// (``ScenarioError`` names the key); the particles by the core (``InputError``).
    #[staticmethod]
    #[pyo3(signature = (positions, kinds, *, velocities=None, kind_table, interactions=None, dim, lo, hi, periodic, eos, dt, gravity=None, walls=None, kernel_range=1.0, threads=0))]
    #[allow(clippy::too_many_arguments)]
    fn from_arrays(
        py: Python<'_>,
        positions: &Bound<'_, PyAny>,
        kinds: &Bound<'_, PyAny>,
        velocities: Option<&Bound<'_, PyAny>>,
        kind_table: &Bound<'_, PyAny>,
        interactions: Option<&Bound<'_, PyAny>>,
        dim: u8,
        lo: &Bound<'_, PyAny>,
        hi: &Bound<'_, PyAny>,
        periodic: &Bound<'_, PyAny>,
        eos: &Bound<'_, PyAny>,
        dt: f64,
        gravity: Option<&Bound<'_, PyAny>>,
        walls: Option<&Bound<'_, PyAny>>,
        kernel_range: f64,
        threads: usize,
    ) -> PyResult<Self> {
        // The settings as a scenario document, checked by the scenario checks.
        let mut doc = toml::Table::new();
        let put = |doc: &mut toml::Table, k: &str, v: toml::Value| {
            doc.insert(k.to_string(), v);
        };
        put(&mut doc, "name", toml::Value::String("arrays".into()));
        put(
            &mut doc,
            "description",
            toml::Value::String("made with meniscus.Simulation.from_arrays".into()),
        );
        put(&mut doc, "dim", toml::Value::Integer(dim.into()));
        let mut domain = toml::Table::new();
        domain.insert("lo".into(), convert::to_toml(lo, "lo")?);
        domain.insert("hi".into(), convert::to_toml(hi, "hi")?);
        domain.insert("periodic".into(), convert::to_toml(periodic, "periodic")?);
        put(&mut doc, "domain", toml::Value::Table(domain));
        let mut kernel = toml::Table::new();
        kernel.insert("range".into(), toml::Value::Float(kernel_range));
        put(&mut doc, "kernel", toml::Value::Table(kernel));
        put(&mut doc, "eos", convert::to_toml(eos, "eos")?);
        if let Some(g) = gravity {
            put(&mut doc, "gravity", convert::to_toml(g, "gravity")?);
        }
        let mut time = toml::Table::new();
        time.insert("dt".into(), toml::Value::Float(dt));
        time.insert("steps".into(), toml::Value::Integer(1));
        put(&mut doc, "time", toml::Value::Table(time));
        let mut output = toml::Table::new();
        output.insert("snapshot_every".into(), toml::Value::Integer(1));
        put(&mut doc, "output", toml::Value::Table(output));
        let table = convert::to_toml(kind_table, "kinds")?;
        let names: Vec<String> = match &table {
            toml::Value::Array(a) => a
                .iter()
                .map(|k| {
                    k.get("name")
                        .and_then(|n| n.as_str())
                        .map(str::to_string)
                        .unwrap_or_default()
                })
                .collect(),
            _ => Vec::new(),
        };
        put(&mut doc, "kinds", table);
        let mut pairs = Vec::new();
        if let Some(m) = interactions {
            let np = py.import("numpy")?;
            let m = np.call_method1("asarray", (m, "float64"))?;
            let shape: Vec<usize> = m.getattr("shape")?.extract()?;
            let k = names.len();
            if shape != [k, k] {
                return Err(errors::input(
                    py,
                    format!("interactions: expected a ({k}, {k}) matrix, one row and column per kind, got {shape:?}"),
                ));
            }
            let m: PyReadonlyArray2<f64> = m.extract()?;
            let m = m.as_array();
            for a in 0..k {
                for b in a..k {
                    if m[[a, b]].to_bits() != m[[b, a]].to_bits() {
                        return Err(errors::input(
                            py,
                            format!(
                                "interactions: s_ij must be symmetric, but [{a}, {b}] = {} and [{b}, {a}] = {}",
                                m[[a, b]],
                                m[[b, a]]
                            ),
                        ));
                    }
                    if m[[a, b]] != 0.0 {
                        let mut t = toml::Table::new();
                        t.insert(
                            "between".into(),
                            toml::Value::Array(vec![
                                toml::Value::String(names[a].clone()),
                                toml::Value::String(names[b].clone()),
                            ]),
                        );
                        t.insert("strength".into(), toml::Value::Float(m[[a, b]]));
                        pairs.push(toml::Value::Table(t));
                    }
                }
            }
        }
        put(&mut doc, "interactions", toml::Value::Array(pairs));
        put(&mut doc, "particles", toml::Value::Array(Vec::new()));
        if let Some(w) = walls {
            put(&mut doc, "walls", convert::to_toml(w, "walls")?);
        }
        let text = toml::to_string(&doc).map_err(|e| errors::input(py, e.to_string()))?;
        let scenario =
            meniscus::Scenario::from_toml(&text).map_err(|e| errors::scenario(py, &e, None))?;
        let exp = scenario
            .validate_setup()
            .map_err(|e| errors::scenario(py, &e, None))?;
        let planar = dim == 2;
        let pos = rows3(py, positions, "positions", None, planar)?;
        let n = pos.len();
        let vel = match velocities {
            Some(v) => rows3(py, v, "velocities", Some(n), planar)?,
            None => vec![DVec3::ZERO; n],
        };
        let kind = kind_column(py, kinds, n, &exp.kind_names)?;
        // Boundary layers among the walls are particles of the experiment, first.
        let base = if exp.fills.is_empty() {
            let kinds = exp.kind_table().map_err(|e| errors::host(py, &e))?;
            meniscus::run::state::State {
                config: exp.config,
                kinds,
                walls: exp.walls.clone(),
                beta_max: exp.beta_max,
                pos: Vec::new(),
                vel: Vec::new(),
                acc: None,
                kind: Vec::new(),
                id: Vec::new(),
                next_id: 0,
                time: 0.0,
                steps: 0,
                skin: 0.0,
                list_origin: None,
                lists_overflowed: false,
            }
        } else {
            exp.initial_state().map_err(|e| errors::host(py, &e))?
        };
        let names = exp.kind_names.clone();
        let toml = scenario.to_toml();
        let mut st = errors::guard(py, || {
            py.detach(|| Stepper::new(base, names, Some(exp), toml, threads, false))
                .map_err(|e| errors::host(py, &e))
        })?;
        st.add(&pos, &vel, &kind)
            .map_err(|m| errors::input(py, m))?;
        Ok(PySimulation { s: st })
    }

    /// The simulation of a checkpoint (written by ``save`` or by ``meniscus run``), bit for
    /// bit: stepping it continues the run it came from.
    #[staticmethod]
    #[pyo3(signature = (path, *, threads=0))]
    fn load(py: Python<'_>, path: PathBuf, threads: usize) -> PyResult<Self> {
        let st = errors::guard(py, || {
            py.detach(|| sim::from_checkpoint(&path, threads))
                .map_err(|e| errors::host(py, &e))
        })?;
        Ok(PySimulation { s: st })
    }

    /// Writes a checkpoint (atomically). ``Simulation.load`` reads it back bit for bit;
    /// ``meniscus run --resume`` continues a scenario's checkpoint into an empty folder.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        self.s
            .checkpoint()
            .write(&path)
            .map_err(|e| errors::checkpoint(py, &e))
    }

    /// Runs ``n`` steps with the GIL released. A fault (a non-finite value, a particle
    /// escaped, a crushed fluid) raises ``StepError`` (``fault``, ``step``, ``particle``,
    /// ``steps_done``) and leaves the simulation as it was before the call.
    #[pyo3(signature = (n=1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        let s = &mut self.s;
        errors::guard(py, || {
            py.detach(|| s.step(n))
                .map_err(|(done, f)| step_err(py, done, f))
        })
    }

    /// Appends particles (``positions`` ``(m, 3)``, ``kinds`` indices or names,
    /// ``velocities`` default rest); they get new ids. Checked first: on error nothing
    /// changes.
    #[pyo3(signature = (positions, kinds, velocities=None))]
    fn add_particles(
        &mut self,
        py: Python<'_>,
        positions: &Bound<'_, PyAny>,
        kinds: &Bound<'_, PyAny>,
        velocities: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let planar = self.s.is_2d();
        let pos = rows3(py, positions, "positions", None, planar)?;
        let vel = match velocities {
            Some(v) => rows3(py, v, "velocities", Some(pos.len()), planar)?,
            None => vec![DVec3::ZERO; pos.len()],
        };
        let kind = kind_column(py, kinds, pos.len(), &self.s.names)?;
        self.s
            .add(&pos, &vel, &kind)
            .map_err(|m| errors::input(py, m))
    }

    /// Replaces every velocity (``(n, 3)``, rows in the current order). Checked first: on
    /// error nothing changes.
    fn set_velocities(&mut self, py: Python<'_>, velocities: &Bound<'_, PyAny>) -> PyResult<()> {
        let vel = rows3(
            py,
            velocities,
            "velocities",
            Some(self.s.state.len()),
            self.s.is_2d(),
        )?;
        self.s
            .set_velocities(&vel)
            .map_err(|m| errors::input(py, m))
    }

    /// Sets a fracture's two reflecting surfaces: ``lower`` and ``upper`` are ``(ny, nx)``
    /// float64 height grids (``nx, ny >= 4``), point ``(i, j)`` at
    /// ``origin + (i dx, j dy)`` with ``spacing = (dx, dy)``, periodic over the grid; from
    /// the next step every mobile particle below ``lower`` or above ``upper`` is put back
    /// along the local normal inside the step (``bounce``: ``"specular"`` or ``"no-slip"``).
    /// ``lower=None`` removes them. Checked first: on error nothing changes. Not saved in
    /// checkpoints (set them again after ``load``).
    #[pyo3(signature = (lower, upper=None, *, spacing=(1.0, 1.0), origin=(0.0, 0.0), bounce="specular"))]
    fn set_surfaces(
        &mut self,
        py: Python<'_>,
        lower: Option<&Bound<'_, PyAny>>,
        upper: Option<&Bound<'_, PyAny>>,
        spacing: (f64, f64),
        origin: (f64, f64),
        bounce: &str,
    ) -> PyResult<()> {
        let Some(lower) = lower else {
            return self.s.set_surfaces(None).map_err(|m| errors::input(py, m));
        };
        let Some(upper) = upper else {
            return Err(errors::input(
                py,
                "upper: the upper surface's heights are needed",
            ));
        };
        let grid2 = |a: &Bound<'_, PyAny>, name: &str| -> PyResult<(usize, usize, Vec<f64>)> {
            let a: PyReadonlyArray2<f64> = a
                .extract()
                .map_err(|_| errors::input(py, format!("{name}: a 2D float64 array (ny, nx)")))?;
            let v = a.as_array();
            let (ny, nx) = v.dim();
            Ok((nx, ny, v.iter().copied().collect()))
        };
        let (nx, ny, lo) = grid2(lower, "lower")?;
        let (ux, uy, hi) = grid2(upper, "upper")?;
        if (ux, uy) != (nx, ny) {
            return Err(errors::input(
                py,
                format!("upper: shape ({uy}, {ux}) differs from lower's ({ny}, {nx})"),
            ));
        }
        let bounce = match bounce {
            "specular" => meniscus_core::surfaces::Bounce::Specular,
            "no-slip" => meniscus_core::surfaces::Bounce::NoSlip,
            other => {
                return Err(errors::input(
                    py,
                    format!("bounce: {other:?} is not \"specular\" or \"no-slip\""),
                ))
            }
        };
        let grid = meniscus_core::surfaces::SurfaceGrid {
            nx,
            ny,
            origin: [origin.0, origin.1],
            spacing: [spacing.0, spacing.1],
            bounce,
        };
        self.s
            .set_surfaces(Some((grid, lo, hi)))
            .map_err(|m| errors::input(py, m))
    }

    /// Mobile particles the reflecting surfaces put back in the last step.
    #[getter]
    fn surface_bounces(&self) -> u64 {
        self.s.bounces
    }

    /// Floors boundary particles' pressure at ``floor`` (0 keeps a wall from pulling fluid
    /// in through the pressure term); ``None`` is the plain summation.
    #[pyo3(signature = (floor))]
    fn set_boundary_pressure_floor(&mut self, py: Python<'_>, floor: Option<f64>) -> PyResult<()> {
        self.s.set_floor(floor).map_err(|m| errors::input(py, m))
    }

    /// Positions, ``(n, 3)`` float64 (a copy).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        dvec_array(py, &self.s.state.pos)
    }

    /// Velocities, ``(n, 3)`` float64 (a copy).
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        dvec_array(py, &self.s.state.vel)
    }

    /// Accelerations ``a(t)``, ``(n, 3)`` float64 (a copy), or ``None`` before the first step
    /// (or after a change of particles or velocities).
    #[getter]
    fn accelerations<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.s.state.acc.as_ref().map(|a| dvec_array(py, a))
    }

    /// Densities [9] at the current positions, ``(n,)`` float64 (a copy).
    #[getter]
    fn densities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.s.rho.clone().into_pyarray(py)
    }

    /// Pressures [10] at the current densities, ``(n,)`` float64 (a copy).
    #[getter]
    fn pressures<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.s.pres.clone().into_pyarray(py)
    }

    /// Kind index per particle, ``(n,)`` uint8 (a copy); ``kind_names`` names them.
    #[getter]
    fn kinds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u8>> {
        self.s.state.kind.clone().into_pyarray(py)
    }

    /// Persistent id per particle, ``(n,)`` uint32 (a copy): the order of rows changes at
    /// every step, ids do not.
    #[getter]
    fn ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        self.s.state.id.clone().into_pyarray(py)
    }

    /// Masses per particle, ``(n,)`` float64 (from the kinds).
    #[getter]
    fn masses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let k = &self.s.state.kinds;
        let m: Vec<f64> = self.s.state.kind.iter().map(|&i| k.mass(i)).collect();
        m.into_pyarray(py)
    }

    /// Whether each particle is mobile (fluid) or an immobile boundary particle.
    #[getter]
    fn mobile<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let k = &self.s.state.kinds;
        let m: Vec<bool> = self.s.state.kind.iter().map(|&i| k.mobile(i)).collect();
        m.into_pyarray(py)
    }

    /// The kind names, in kind-index order.
    #[getter]
    fn kind_names(&self) -> Vec<String> {
        self.s.names.clone()
    }

    /// Simulated time.
    #[getter]
    fn time(&self) -> f64 {
        self.s.state.time
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.s.state.steps
    }

    /// The current time step.
    #[getter]
    fn dt(&self) -> f64 {
        self.s.state.config.dt
    }

    /// 2 or 3.
    #[getter]
    fn dim(&self) -> u8 {
        self.s.state.config.dim.count() as u8
    }

    /// Threads of the pool the steps run on.
    #[getter]
    fn threads(&self) -> usize {
        self.s.ex.threads()
    }

    /// The scenario the simulation carries (what its checkpoints hold), as TOML.
    #[getter]
    fn scenario_toml(&self) -> String {
        self.s.scenario.clone()
    }

    /// Diagnostics of the current state: ``kinetic_energy`` (``Σ ½ m v²``, mobile
    /// particles), ``momentum`` (``Σ m v``, a 3-tuple), ``max_speed``, ``max_density``,
    /// ``count_per_kind`` (by name), ``particles``, ``time``, ``steps``, ``dt``.
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.s.summary;
        let d = PyDict::new(py);
        d.set_item("kinetic_energy", s.kinetic_energy)?;
        d.set_item("momentum", (s.momentum.x, s.momentum.y, s.momentum.z))?;
        d.set_item("max_speed", s.max_speed)?;
        d.set_item("max_density", s.max_density)?;
        let c = PyDict::new(py);
        for (k, name) in self.s.names.iter().enumerate() {
            c.set_item(name, s.count_per_kind[k])?;
        }
        d.set_item("count_per_kind", c)?;
        d.set_item("particles", self.s.state.len())?;
        d.set_item("time", self.s.state.time)?;
        d.set_item("steps", self.s.state.steps)?;
        d.set_item("dt", self.s.state.config.dt)?;
        Ok(d)
    }

    fn __len__(&self) -> usize {
        self.s.state.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation({} particles, {}D, t = {}, {} steps, kinds {:?})",
            self.s.state.len(),
            self.dim(),
            self.s.state.time,
            self.s.state.steps,
            self.s.names
        )
    }
}
