//! The host's typed errors as Python exceptions. The exception classes live in
//! `meniscus/_errors.py` (so that they can inherit from both `MeniscusError` and a built-in
//! such as `ValueError`); this module makes instances of them with their attributes set.

use meniscus::error::{CheckpointError, Fault, HostError, ScenarioError};
use pyo3::prelude::*;
use pyo3::IntoPyObjectExt;

/// An exception of class `class` (a name in `meniscus._errors`) with message `msg` and the
/// attributes `attrs`.
pub fn raise(py: Python<'_>, class: &str, msg: &str, attrs: &[(&str, Option<Py<PyAny>>)]) -> PyErr {
    let make = || -> PyResult<PyErr> {
        let cls = py.import("meniscus._errors")?.getattr(class)?;
        let e = cls.call1((msg,))?;
        for (k, v) in attrs {
            e.setattr(*k, v.as_ref().map(|v| v.bind(py).clone()))?;
        }
        Ok(PyErr::from_value(e))
    };
    make().unwrap_or_else(|e| e)
}

fn obj<'py, T: IntoPyObject<'py>>(py: Python<'py>, v: T) -> Option<Py<PyAny>> {
    v.into_py_any(py).ok()
}

/// The dotted key a parse message names (`at `kinds[0].viscosity`: ...`), if any.
fn key_of_parse(m: &str) -> Option<String> {
    let rest = m.strip_prefix("at `")?;
    rest.split('`').next().map(str::to_string)
}

/// `meniscus.ScenarioError`, with `key` (the dotted key path, or `None`), `value` and
/// `allowed` where the check names them. `key` overrides the key found in the error.
pub fn scenario(py: Python<'_>, e: &ScenarioError, key: Option<&str>) -> PyErr {
    let (k, value, allowed) = match e {
        ScenarioError::Invalid {
            key,
            value,
            allowed,
        } => (
            Some(key.clone()),
            Some(value.clone()),
            Some(allowed.clone()),
        ),
        ScenarioError::Missing { key, needed } => (Some(key.clone()), None, Some(needed.clone())),
        ScenarioError::Parse(m) => (key_of_parse(m), None, None),
        _ => (None, None, None),
    };
    let k = key.map(str::to_string).or(k);
    raise(
        py,
        "ScenarioError",
        &e.to_string(),
        &[
            ("key", obj(py, k)),
            ("value", obj(py, value)),
            ("allowed", obj(py, allowed)),
        ],
    )
}

/// `meniscus.StepError` with `fault` (the message), `step`, `particle` (an index, where the
/// fault names one) and `checkpoint` (the last good one of a run, or `None`).
pub fn fault(py: Python<'_>, f: &Fault, checkpoint: Option<&std::path::Path>) -> PyErr {
    let (step, particle) = match f {
        Fault::Step { step, .. } | Fault::Operator { step, .. } => (*step, None),
        Fault::LeftDomain { step, particle, .. } | Fault::Density { step, particle, .. } => {
            (*step, Some(*particle))
        }
        _ => (0, None),
    };
    let mut msg = f.to_string();
    if let Some(c) = checkpoint {
        msg.push_str(&format!("\nthe last good checkpoint is {}", c.display()));
    }
    raise(
        py,
        "StepError",
        &msg,
        &[
            ("fault", obj(py, f.to_string())),
            ("step", obj(py, step)),
            ("particle", obj(py, particle)),
            (
                "checkpoint",
                obj(py, checkpoint.map(|c| c.display().to_string())),
            ),
        ],
    )
}

/// `meniscus.CheckpointError` with `path`.
pub fn checkpoint(py: Python<'_>, e: &CheckpointError) -> PyErr {
    let path = match e {
        CheckpointError::Io { path, .. }
        | CheckpointError::NotACheckpoint { path }
        | CheckpointError::WrongVersion { path, .. }
        | CheckpointError::Truncated { path, .. }
        | CheckpointError::Corrupted { path, .. }
        | CheckpointError::Malformed { path, .. } => Some(path.display().to_string()),
        _ => None,
    };
    raise(
        py,
        "CheckpointError",
        &e.to_string(),
        &[("path", obj(py, path))],
    )
}

/// Any host error as the matching exception (`RunError` for those with no class of their
/// own: output folders, files, the thread pool, a fracture that cannot be made).
pub fn host(py: Python<'_>, e: &HostError) -> PyErr {
    match e {
        HostError::Scenario(s) => scenario(py, s, None),
        HostError::Checkpoint(c) => checkpoint(py, c),
        HostError::Fault {
            fault: f,
            checkpoint,
        } => fault(py, f, checkpoint.as_deref()),
        other => raise(py, "RunError", &other.to_string(), &[]),
    }
}

/// `meniscus.InputError` (a `ValueError`): bad arrays or arguments, named.
pub fn input(py: Python<'_>, msg: impl AsRef<str>) -> PyErr {
    raise(py, "InputError", msg.as_ref(), &[])
}

/// Runs `f`, turning a panic into `meniscus.InternalError` (never a crash of the
/// interpreter, and an `Exception`, unlike PyO3's own `PanicException`).
pub fn guard<T>(py: Python<'_>, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic".into());
            Err(raise(
                py,
                "InternalError",
                &format!("meniscus panicked (a bug, please report it): {what}"),
                &[],
            ))
        }
    }
}
