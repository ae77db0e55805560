//! `meniscus.Scenario` and `meniscus.run`.

use crate::convert;
use crate::errors;
use meniscus::run::progress::ProgressMode;
use meniscus::run::{RunOptions, RunReport, Start};
use meniscus::scenario::ScenarioFile;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

/// A checked scenario of either form: particles, or a fracture invasion (a file with an
/// ``[invasion]`` table). Every way of making or changing one runs the same checks as
/// ``meniscus check``/``meniscus run``; a rejection raises ``ScenarioError`` whose ``key`` is
/// the dotted key path (``"kinds[0].viscosity"``), and leaves the scenario unchanged.
#[pyclass(name = "Scenario", module = "meniscus")]
#[derive(Clone, Debug)]
pub struct PyScenario {
    pub file: ScenarioFile,
}

fn checked(py: Python<'_>, file: ScenarioFile) -> PyResult<PyScenario> {
    file.check().map_err(|e| errors::scenario(py, &e, None))?;
    Ok(PyScenario { file })
}

#[pymethods]
impl PyScenario {
    /// Reads and checks a scenario file (either form). Relative paths inside it (a
    /// measured fracture's maps) are taken relative to the file.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        if !path.is_file() {
            return Err(errors::raise(
                py,
                "ScenarioError",
                &format!("cannot read {}: no such file", path.display()),
                &[],
            ));
        }
        let arg = path.to_string_lossy().into_owned();
        let file =
            meniscus::load_scenario_with(&arg, &[]).map_err(|e| errors::scenario(py, &e, None))?;
        checked(py, file)
    }

    /// A built-in scenario by name (``Scenario.builtins()`` lists them).
    #[staticmethod]
    fn builtin(py: Python<'_>, name: &str) -> PyResult<Self> {
        let text = meniscus::scenario::builtin::text(name).ok_or_else(|| {
            errors::raise(
                py,
                "ScenarioError",
                &format!(
                    "`{name}` is not a built-in scenario: choose one of {}",
                    meniscus::scenario::builtin::names()
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                &[],
            )
        })?;
        Self::from_toml(py, text)
    }

    /// Reads and checks scenario TOML text.
    #[staticmethod]
    fn from_toml(py: Python<'_>, text: &str) -> PyResult<Self> {
        let file = ScenarioFile::from_toml(text).map_err(|e| errors::scenario(py, &e, None))?;
        checked(py, file)
    }

    /// The names of the built-in scenarios.
    #[staticmethod]
    fn builtins() -> Vec<&'static str> {
        meniscus::scenario::builtin::names().collect()
    }

    /// Sets one key, as ``meniscus run --set KEY=VALUE`` does: ``KEY`` is a dotted path as
    /// the file spells it (``"invasion.g"``, ``"time.end_time"``, ``"kinds[0].viscosity"``);
    /// ``value`` a bool, int, float, str, list or dict. The result is checked like a file;
    /// a rejection raises ``ScenarioError`` (``key`` names the key) and changes nothing.
    /// Returns the scenario, so calls chain.
    fn set<'py>(
        mut slf: PyRefMut<'py, Self>,
        key: &str,
        value: &Bound<'py, PyAny>,
    ) -> PyResult<PyRefMut<'py, Self>> {
        let py = slf.py();
        let v = convert::to_toml(value, key)?;
        let set = format!("{key}={v}");
        let text = meniscus::scenario::with_overrides(&slf.file.to_toml(), &[set])
            .map_err(|e| errors::scenario(py, &e, Some(key)))?;
        let file =
            ScenarioFile::from_toml(&text).map_err(|e| errors::scenario(py, &e, Some(key)))?;
        file.check()
            .map_err(|e| errors::scenario(py, &e, Some(key)))?;
        slf.file = file;
        Ok(slf)
    }

    /// The scenario's name (its default output folder is ``out/NAME``).
    #[getter]
    fn name(&self) -> String {
        self.file.name().to_string()
    }

    /// ``"particles"`` or ``"invasion"``.
    #[getter]
    fn form(&self) -> &'static str {
        match self.file {
            ScenarioFile::Particles(_) => "particles",
            ScenarioFile::Invasion(_) => "invasion",
        }
    }

    /// The scenario as TOML text (``Scenario.from_toml`` reads it back equal).
    fn to_toml(&self) -> String {
        self.file.to_toml()
    }

    /// The scenario as nested dicts and lists (a copy: change it with ``set``).
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let t: toml::Value = toml::from_str::<toml::Table>(&self.file.to_toml())
            .map(toml::Value::Table)
            .map_err(|e| errors::input(py, e.to_string()))?;
        convert::from_toml(py, &t)
    }

    /// A copy.
    fn copy(&self) -> Self {
        self.clone()
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.file == other.file
    }

    fn __repr__(&self) -> String {
        format!("Scenario({:?}, form={:?})", self.file.name(), self.form())
    }
}

/// The scenario argument of ``run``: a ``Scenario``, or a file path or built-in name.
fn scenario_arg(py: Python<'_>, s: &Bound<'_, PyAny>) -> PyResult<ScenarioFile> {
    if let Ok(s) = s.cast::<PyScenario>() {
        return Ok(s.borrow().file.clone());
    }
    let name: String = s.extract().map_err(|_| {
        errors::input(
            py,
            "scenario: give a meniscus.Scenario, a file path or a built-in name",
        )
    })?;
    let f = meniscus::load_scenario_with(&name, &[]).map_err(|e| errors::scenario(py, &e, None))?;
    Ok(f)
}

fn progress_mode(py: Python<'_>, p: Option<&Bound<'_, PyAny>>) -> PyResult<ProgressMode> {
    let terminal = std::io::stderr().is_terminal();
    Ok(match p {
        None => {
            if terminal {
                ProgressMode::Auto
            } else {
                ProgressMode::Quiet
            }
        }
        Some(v) => {
            if let Ok(b) = v.extract::<bool>() {
                if b {
                    ProgressMode::Auto
                } else {
                    ProgressMode::Quiet
                }
            } else {
                match v.extract::<String>().as_deref() {
                    Ok("bar") => ProgressMode::Auto,
                    Ok("lines") => ProgressMode::Lines,
                    Ok("none") => ProgressMode::Quiet,
                    _ => {
                        return Err(errors::input(
                            py,
                            "progress: give None (a bar on a terminal, nothing otherwise), \
                             True, False, \"bar\", \"lines\" or \"none\"",
                        ))
                    }
                }
            }
        }
    })
}

fn report_dict<'py>(py: Python<'py>, r: &RunReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", &r.name)?;
    d.set_item("out_dir", r.out_dir.display().to_string())?;
    d.set_item("phase", &r.phase)?;
    d.set_item("steps", r.steps)?;
    d.set_item("time", r.time)?;
    d.set_item("particles", r.particles)?;
    d.set_item("threads", r.threads)?;
    d.set_item("seconds", r.seconds)?;
    d.set_item("steps_run", r.steps_run)?;
    d.set_item("particle_steps", r.particle_steps)?;
    d.set_item("snapshots", r.snapshots)?;
    d.set_item("checkpoint", r.checkpoint.display().to_string())?;
    d.set_item("interrupted", r.interrupted)?;
    d.set_item("kinetic_energy", r.kinetic_energy)?;
    d.set_item("max_speed", r.max_speed)?;
    d.set_item("detail", &r.detail)?;
    d.set_item("summary", r.summary_line())?;
    Ok(d)
}

/// Runs a scenario to its end through the host's run driver, exactly as ``meniscus run``
/// (the same outputs, checkpoints and faults), and returns its report as a dict
/// (``name``, ``out_dir``, ``phase``, ``steps``, ``time``, ``particles``, ``threads``,
/// ``seconds``, ``steps_run``, ``particle_steps``, ``snapshots``, ``checkpoint``,
/// ``interrupted``, ``kinetic_energy``, ``max_speed``, ``detail``, ``summary``).
///
/// ``scenario``: a ``Scenario``, a file path or a built-in name (default ``quickstart``).
/// ``out``: the run's folder (default ``out/NAME``, or ``out/NAME-2``, ... when that one is
/// used); a folder holding another run raises ``RunError`` unless ``force``. ``threads``: 0
/// for every core. ``resume``: a checkpoint to continue (bit for bit) instead of a fresh
/// run. ``progress``: ``None`` draws a bar when standard error is a terminal and nothing
/// otherwise (a notebook), ``True``/``"bar"``, ``"lines"`` (a log line every few seconds),
/// ``False``/``"none"``. ``stop_at = (phase, steps)`` stops as if asked once phase number
/// ``phase`` has taken ``steps`` steps (staged runs; the report says ``interrupted``).
///
/// The GIL is released while it runs. Ctrl-C stops the run after the current step with a
/// checkpoint (``run(resume=...)`` continues it), then raises ``KeyboardInterrupt``. A fault
/// raises ``StepError`` (``checkpoint`` names the last good one).
#[pyfunction]
#[pyo3(signature = (scenario=None, *, out=None, threads=0, resume=None, force=false, progress=None, stop_at=None))]
#[allow(clippy::too_many_arguments)]
pub fn run<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyAny>>,
    out: Option<PathBuf>,
    threads: usize,
    resume: Option<PathBuf>,
    force: bool,
    progress: Option<&Bound<'py, PyAny>>,
    stop_at: Option<(usize, u64)>,
) -> PyResult<Bound<'py, PyDict>> {
    let mode = progress_mode(py, progress)?;
    let (start, default_out) = match &resume {
        Some(ck) => {
            let (_, s) = meniscus::run::load_checkpoint(ck).map_err(|e| errors::host(py, &e))?;
            if let Some(given) = scenario {
                let given = scenario_arg(py, given)?;
                if given.name() != s.name() {
                    return Err(errors::input(
                        py,
                        format!(
                            "the checkpoint holds scenario `{}`, not `{}`; leave out the \
                             scenario to resume it",
                            s.name(),
                            given.name()
                        ),
                    ));
                }
            }
            let dir = ck
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .map_or_else(|| PathBuf::from("."), PathBuf::from);
            (Start::Resume(ck.clone()), dir)
        }
        None => {
            let s = match scenario {
                Some(s) => scenario_arg(py, s)?,
                None => meniscus::load_scenario_file("quickstart")
                    .map_err(|e| errors::scenario(py, &e, None))?,
            };
            let dir = PathBuf::from("out").join(s.name());
            let start = Start::fresh(s).map_err(|e| errors::host(py, &e))?;
            (start, dir)
        }
    };
    let out_dir = match out {
        Some(d) => d,
        None if resume.is_none() && !force => meniscus::run::manifest::first_free(&default_out),
        None => default_out,
    };
    let stop = AtomicBool::new(false);
    let opts = RunOptions {
        out_dir,
        threads,
        progress: mode,
        stop: &stop,
        stop_at,
        force,
    };
    // The run goes on in a thread of its own, without the GIL; this thread looks at
    // Python's signals every 50 ms, and a Ctrl-C stops the run with a checkpoint (as
    // SIGINT does `meniscus run`), after which KeyboardInterrupt is raised.
    let (result, signal) = py.detach(|| {
        std::thread::scope(|s| {
            let h = s.spawn(|| {
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    meniscus::run::run(start, &opts)
                }))
            });
            let mut signal = None;
            while !h.is_finished() {
                std::thread::sleep(std::time::Duration::from_millis(50));
                if signal.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        signal = Some(e);
                        stop.store(true, Ordering::Relaxed);
                    }
                }
            }
            (h.join(), signal)
        })
    });
    let result = match result {
        Ok(Ok(r)) => r,
        _ => {
            return Err(errors::raise(
                py,
                "InternalError",
                "meniscus panicked during the run (a bug, please report it)",
                &[],
            ))
        }
    };
    let report = result.map_err(|e| errors::host(py, &e))?;
    if let Some(e) = signal {
        return Err(e);
    }
    report_dict(py, &report)
}
