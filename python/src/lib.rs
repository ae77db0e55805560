//! The Python package `meniscus` (module `meniscus._meniscus`): the host library
//! (crate `meniscus`) seen from Python, without subprocesses. See `python/README.md` and the
//! stubs in `python/meniscus/__init__.pyi`.
//!
//! * `Scenario` (load, built-ins, TOML, `set` with the command line's checks) and `run`
//!   (the host's run driver) are in [`scenario`].
//! * `Simulation`, stepped from Python with the GIL released, is [`py_sim`] over [`sim`].
//! * `fracture()` and `Fracture` (synthetic and measured) are in [`fracture`].
//! * `validate` and `contact_angle` run the validation studies, their figures as a dict;
//!   `retention` fits a `capillary` run's Pc(S) curve; `relperm` reads the kr of layered runs.
//! * The host's errors become the exceptions of `meniscus/_errors.py` in [`errors`].

mod convert;
mod errors;
mod fracture;
mod py_sim;
mod scenario;
mod sim;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// Runs a validation study (``"poiseuille"``, ``"laplace"``, ``"oscillation"``,
/// ``"contact-angle"``, ``"contact-angle-3d"``) as ``meniscus validate`` does, writing its CSV
/// and PNG into ``out`` (default ``out/validate/NAME``), and returns what it measured:
/// ``{"study", "quick", "passed", "seconds", "figures": {name: value}, "checks": [{"what",
/// "measured", "limit", "relation", "passed"}], "files": [...]}``. A missed tolerance is
/// reported by ``passed``, not raised.
#[pyfunction]
#[pyo3(signature = (name, *, quick=true, out=None, threads=0))]
fn validate<'py>(
    py: Python<'py>,
    name: &str,
    quick: bool,
    out: Option<PathBuf>,
    threads: usize,
) -> PyResult<Bound<'py, PyDict>> {
    use meniscus::studies::suite::{StudyError, STUDIES};
    if !STUDIES.iter().any(|(n, _)| *n == name) {
        return Err(errors::input(
            py,
            StudyError::Unknown(name.to_string()).to_string(),
        ));
    }
    let out = out.unwrap_or_else(|| PathBuf::from("out").join("validate").join(name));
    let verdict = errors::guard(py, || {
        let r = py.detach(|| -> Result<_, StudyError> {
            let ex =
                meniscus::Rayon::new(threads).map_err(|e| StudyError::Unknown(e.to_string()))?;
            meniscus::studies::suite::run(name, quick, &out, &ex)
        });
        r.map_err(|e| match e {
            StudyError::Fault(f) => errors::fault(py, &f, None),
            other => errors::raise(py, "RunError", &other.to_string(), &[]),
        })
    })?;
    let d = PyDict::new(py);
    d.set_item("study", &verdict.study)?;
    d.set_item("quick", verdict.quick)?;
    d.set_item("passed", verdict.passed)?;
    d.set_item("seconds", verdict.seconds)?;
    let figures = PyDict::new(py);
    for (k, v) in &verdict.figures {
        figures.set_item(k, v)?;
    }
    d.set_item("figures", figures)?;
    let checks = serde_json::to_value(&verdict.checks)
        .map_err(|e| errors::raise(py, "InternalError", &e.to_string(), &[]))?;
    d.set_item("checks", convert::from_json(py, &checks)?)?;
    let files: Vec<String> = verdict
        .files
        .iter()
        .map(|f| f.display().to_string())
        .collect();
    d.set_item("files", files)?;
    Ok(d)
}

/// One sessile drop of the ``contact-angle`` study (``host/src/studies/contact.rs``): a disc
/// (2D) or ball (3D) of ``radius`` on a wall of boundary particles, with the fluid-wall
/// strength ``s_fb = ratio · s_ff``, melted and relaxed, its surface fitted by a circle or
/// sphere. Returns ``{"ratio", "angle_deg", "fit_radius", "fit_center_height",
/// "fit_points", "spread", "particles"}``; a drop that spread over the wall has ``spread``
/// true (its angle is then 0 in the study's figures).
#[pyfunction]
#[pyo3(signature = (ratio, *, dim=2, radius=2.0, threads=0))]
fn contact_angle<'py>(
    py: Python<'py>,
    ratio: f64,
    dim: u8,
    radius: f64,
    threads: usize,
) -> PyResult<Bound<'py, PyDict>> {
    use meniscus::studies::contact;
    use meniscus_core::domain::Dim;
    let dim = match dim {
        2 => Dim::Two,
        3 => Dim::Three,
        d => return Err(errors::input(py, format!("dim = {d}: give 2 or 3"))),
    };
    if !(ratio.is_finite() && ratio >= 0.0) {
        return Err(errors::input(
            py,
            format!("ratio = {ratio}: give a finite s_fb/s_ff >= 0"),
        ));
    }
    if !(radius.is_finite() && (1.0..=6.0).contains(&radius)) {
        return Err(errors::input(
            py,
            format!("radius = {radius}: give 1 to 6 (units of 3h)"),
        ));
    }
    let r = errors::guard(py, || {
        py.detach(|| -> Result<_, String> {
            let ex = meniscus::Rayon::new(threads).map_err(|e| e.to_string())?;
            contact::run(contact::ContactSetup::new(dim, radius, ratio), &ex)
                .map_err(|f| f.to_string())
        })
        .map_err(|m| errors::raise(py, "StepError", &m, &[]))
    })?;
    let d = PyDict::new(py);
    d.set_item("ratio", r.ratio)?;
    d.set_item("angle_deg", r.angle_deg)?;
    d.set_item("fit_radius", r.fit_radius)?;
    d.set_item("fit_center_height", r.fit_center_height)?;
    d.set_item("fit_points", r.fit_points)?;
    d.set_item("spread", r.spread)?;
    d.set_item("particles", r.particles)?;
    Ok(d)
}

/// The capillary pressure-saturation curve of a ``capillary`` run's folder (``pc-rough``,
/// ``pc-slit``), as ``meniscus retention DIR``: writes ``retention.csv`` and
/// ``retention_fit.csv`` there and returns ``{"stages": [{"g", "drainage", "step",
/// "windows", "change", "settled"}], "points": {"stage", "drainage", "settled", "x",
/// "saturation", "capillary_pressure"} (numpy arrays), "fits": [{"drainage", "points",
/// "van_genuchten": {"alpha", "n", "sr", "alpha_err", "n_err", "sr_err", "rms"} or None,
/// "brooks_corey": {"entry", "lambda", "sr", ..._err, "rms"} or None}]}``.
#[pyfunction]
#[pyo3(signature = (dir, *, settle=0.01, margin=1.0))]
fn retention<'py>(
    py: Python<'py>,
    dir: PathBuf,
    settle: f64,
    margin: f64,
) -> PyResult<Bound<'py, PyDict>> {
    use meniscus::retention::{analyse, Fit};
    use numpy::IntoPyArray;
    let a = errors::guard(py, || {
        analyse(&dir, settle, margin).map_err(|m| errors::input(py, m))
    })?;
    let stages = pyo3::types::PyList::empty(py);
    for st in &a.curve.stages {
        let d = PyDict::new(py);
        d.set_item("g", st.g)?;
        d.set_item("drainage", st.drainage)?;
        d.set_item("step", st.step)?;
        d.set_item("windows", st.windows)?;
        d.set_item("change", st.change)?;
        d.set_item("settled", st.settled)?;
        stages.append(d)?;
    }
    let pts = &a.curve.points;
    let col = |f: &dyn Fn(&meniscus::retention::Point) -> f64| -> Vec<f64> {
        pts.iter().map(f).collect()
    };
    let stage_of = |p: &meniscus::retention::Point| &a.curve.stages[p.stage];
    let points = PyDict::new(py);
    points.set_item("stage", col(&|p| p.stage as f64).into_pyarray(py))?;
    points.set_item(
        "drainage",
        col(&|p| f64::from(u8::from(stage_of(p).drainage))).into_pyarray(py),
    )?;
    points.set_item(
        "settled",
        col(&|p| f64::from(u8::from(stage_of(p).settled))).into_pyarray(py),
    )?;
    points.set_item("x", col(&|p| p.x).into_pyarray(py))?;
    points.set_item("saturation", col(&|p| p.saturation).into_pyarray(py))?;
    points.set_item(
        "capillary_pressure",
        col(&|p| p.capillary_pressure).into_pyarray(py),
    )?;
    let model = |f: &Option<Fit>, names: [&str; 3]| -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(f) = f else { return Ok(None) };
        let d = PyDict::new(py);
        for ((name, v), e) in names.iter().zip(f.params).zip(f.stderr) {
            d.set_item(*name, v)?;
            d.set_item(format!("{name}_err"), e)?;
        }
        d.set_item("rms", f.rms)?;
        Ok(Some(d))
    };
    let fits = pyo3::types::PyList::empty(py);
    for b in &a.fits {
        let d = PyDict::new(py);
        d.set_item("drainage", b.drainage)?;
        d.set_item("points", b.points)?;
        d.set_item(
            "van_genuchten",
            model(&b.van_genuchten, ["alpha", "n", "sr"])?,
        )?;
        d.set_item(
            "brooks_corey",
            model(&b.brooks_corey, ["entry", "lambda", "sr"])?,
        )?;
        fits.append(d)?;
    }
    let d = PyDict::new(py);
    d.set_item("stages", stages)?;
    d.set_item("points", points)?;
    d.set_item("fits", fits)?;
    Ok(d)
}

/// Relative permeabilities of two fluids in layers, as ``meniscus relperm SINGLE RUN...``:
/// each ``relperm-slit`` run folder's fluxes over the single-phase flux of the
/// ``permeability-slit`` folder ``single`` of the same fracture. Returns ``{"single_flux",
/// "points": {"saturation", "kr_resident", "kr_invader", "below", "reference",
/// "viscosity_ratio"} (numpy arrays, in increasing saturation), "runs": [folder, ...],
/// "corey_resident", "corey_invader": {"n", "n_err", "rms"} or None}``; ``reference`` is
/// the local cubic law's layered share below ``below`` (the resident's; the invader's is one
/// minus it).
#[pyfunction]
fn relperm<'py>(
    py: Python<'py>,
    single: PathBuf,
    runs: Vec<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    use meniscus::relperm::{analyse, Corey, Point};
    use numpy::IntoPyArray;
    let c = errors::guard(py, || {
        analyse(&single, &runs).map_err(|m| errors::input(py, m))
    })?;
    let col = |f: &dyn Fn(&Point) -> f64| -> Vec<f64> { c.points.iter().map(f).collect() };
    let points = PyDict::new(py);
    points.set_item("saturation", col(&|p| p.saturation).into_pyarray(py))?;
    points.set_item("kr_resident", col(&|p| p.kr_resident).into_pyarray(py))?;
    points.set_item("kr_invader", col(&|p| p.kr_invader).into_pyarray(py))?;
    points.set_item("below", col(&|p| p.below).into_pyarray(py))?;
    points.set_item("reference", col(&|p| p.reference).into_pyarray(py))?;
    points.set_item(
        "viscosity_ratio",
        col(&|p| p.viscosity_ratio).into_pyarray(py),
    )?;
    let corey = |f: Option<Corey>| -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(f) = f else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item("n", f.n)?;
        d.set_item("n_err", f.stderr)?;
        d.set_item("rms", f.rms)?;
        Ok(Some(d))
    };
    let d = PyDict::new(py);
    d.set_item("single_flux", c.single_flux)?;
    d.set_item("points", points)?;
    let names: Vec<String> = c
        .points
        .iter()
        .map(|p| p.run.display().to_string())
        .collect();
    d.set_item("runs", names)?;
    d.set_item("corey_resident", corey(c.corey_resident)?)?;
    d.set_item("corey_invader", corey(c.corey_invader)?)?;
    Ok(d)
}

/// The names and one-line descriptions of the validation studies.
#[pyfunction]
fn studies() -> Vec<(&'static str, &'static str)> {
    meniscus::studies::suite::STUDIES.to_vec()
}

/// Panics inside Rust (for the test that a panic becomes ``InternalError``).
#[pyfunction]
fn _panic_for_test(py: Python<'_>) -> PyResult<()> {
    errors::guard(py, || -> PyResult<()> { panic!("a deliberate panic") })
}

#[pymodule]
fn _meniscus(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<py_sim::PySimulation>()?;
    m.add_class::<fracture::PyFracture>()?;
    m.add_function(wrap_pyfunction!(scenario::run, m)?)?;
    m.add_function(wrap_pyfunction!(fracture::fracture, m)?)?;
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(studies, m)?)?;
    m.add_function(wrap_pyfunction!(contact_angle, m)?)?;
    m.add_function(wrap_pyfunction!(retention, m)?)?;
    m.add_function(wrap_pyfunction!(relperm, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
