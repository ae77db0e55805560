//! `meniscus.fracture` and `meniscus.Fracture`.

use crate::errors;
use meniscus::fracture::aperture::{ApertureSpec, Contact, Fracture};
use meniscus::fracture::import::{footprint, Edges, Measured};
use meniscus::fracture::surface::Surface;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// A fracture: two walls ``lower(x, y) < z < upper(x, y)`` on a periodic grid. The arrays
/// are ``(ny, nx)`` float64 copies, row ``j`` at ``y = j·dy``, column ``i`` at ``x = i·dx``
/// (``x`` is the flow direction).
#[pyclass(name = "Fracture", module = "meniscus", frozen)]
pub struct PyFracture {
    f: Fracture,
}

fn grid<'py>(py: Python<'py>, s: &Surface, f: impl Fn(usize) -> f64) -> Bound<'py, PyArray2<f64>> {
    let v: Vec<f64> = (0..s.nx * s.ny).map(f).collect();
    Array2::from_shape_vec((s.ny, s.nx), v)
        .expect("nx * ny values")
        .into_pyarray(py)
}

fn make(py: Python<'_>, spec: &ApertureSpec) -> PyResult<PyFracture> {
    errors::guard(py, || {
        py.detach(|| Fracture::new(spec))
            .map(|f| PyFracture { f })
            .map_err(|e| errors::input(py, e.to_string()))
    })
}

/// A self-affine fracture (MODEL.md experiment 3): a surface of Hurst exponent ``hurst``
/// over ``size = (lx, ly)`` (units of ``3h``), its replica shifted by ``shift``, scaled so
/// that the aperture spans ``aperture = (a_min, a_max)``; contact spots stay closed, or
/// ``clamp`` raises the upper wall to keep at least that aperture. ``resolution``: grid
/// points per unit length. As ``meniscus fracture`` makes them.
#[pyfunction]
#[pyo3(signature = (*, hurst=0.7, size=(32.0, 32.0), aperture=(0.5, 9.0), seed=1, resolution=4, shift=(8.0, 4.0), thickness=16.0, clamp=None))]
#[allow(clippy::too_many_arguments)]
pub fn fracture(
    py: Python<'_>,
    hurst: f64,
    size: (f64, f64),
    aperture: (f64, f64),
    seed: u64,
    resolution: usize,
    shift: (f64, f64),
    thickness: f64,
    clamp: Option<f64>,
) -> PyResult<PyFracture> {
    let spec = ApertureSpec {
        hurst,
        lx: size.0,
        ly: size.1,
        resolution,
        shift,
        aperture,
        contact: clamp.map_or(Contact::Closed, Contact::Clamp),
        thickness,
        seed,
        measured: None,
    };
    make(py, &spec)
}

#[pymethods]
impl PyFracture {
    /// A measured fracture from files (CSV grids or ESRI ASCII ``.asc``): an aperture field
    /// ``aperture``, or the wall pair ``lower`` and ``upper``. ``spacing``: the grid spacing
    /// in the file's unit (CSV; ``.asc`` files carry ``cellsize``); ``unit``: one model unit
    /// (``3h``) in the file's unit; ``edges``: ``"mirror"`` or ``"periodic"``, how the edges
    /// across the flow are made periodic.
    #[staticmethod]
    #[pyo3(signature = (aperture=None, *, lower=None, upper=None, spacing=None, unit=1.0, edges="mirror", thickness=16.0, resolution=4))]
    #[allow(clippy::too_many_arguments)]
    fn from_file(
        py: Python<'_>,
        aperture: Option<PathBuf>,
        lower: Option<PathBuf>,
        upper: Option<PathBuf>,
        spacing: Option<f64>,
        unit: f64,
        edges: &str,
        thickness: f64,
        resolution: usize,
    ) -> PyResult<Self> {
        let edges = match edges {
            "mirror" => Edges::Mirror,
            "periodic" => Edges::Periodic,
            other => {
                return Err(errors::input(
                    py,
                    format!("edges = {other:?}: give \"mirror\" or \"periodic\""),
                ))
            }
        };
        let m = Measured {
            aperture,
            lower,
            upper,
            spacing,
            unit,
            edges,
        };
        let (lx, ly) = footprint(&m).map_err(|e| errors::input(py, e.to_string()))?;
        let spec = ApertureSpec {
            lx,
            ly,
            resolution,
            thickness,
            measured: Some(m),
            ..ApertureSpec::paper()
        };
        make(py, &spec)
    }

    /// The aperture ``max(upper - lower, 0)``, ``(ny, nx)``.
    #[getter]
    fn aperture<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let f = &self.f;
        let nx = f.lower.nx;
        grid(py, &f.lower, |k| f.aperture_at(k % nx, k / nx))
    }

    /// The lower wall's heights, ``(ny, nx)``.
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        grid(py, &self.f.lower, |k| self.f.lower.heights[k])
    }

    /// The upper wall's heights, ``(ny, nx)``.
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        grid(py, &self.f.upper, |k| self.f.upper.heights[k])
    }

    /// The grid's ``x`` coordinates, ``(nx,)``.
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let (dx, _) = self.f.spacing();
        (0..self.f.lower.nx)
            .map(|i| i as f64 * dx)
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }

    /// The grid's ``y`` coordinates, ``(ny,)``.
    #[getter]
    fn y<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let (_, dy) = self.f.spacing();
        (0..self.f.lower.ny)
            .map(|j| j as f64 * dy)
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }

    /// ``(lx, ly)``: the footprint.
    #[getter]
    fn size(&self) -> (f64, f64) {
        (self.f.lower.lx, self.f.lower.ly)
    }

    /// The height of the box the walls are centred in.
    #[getter]
    fn thickness(&self) -> f64 {
        self.f.thickness
    }

    /// Aperture statistics: ``min``, ``max``, ``mean``, ``std``, ``closed_fraction``,
    /// ``volume``, ``lower_min``, ``upper_max``, ``roughness``.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.f.stats();
        let d = PyDict::new(py);
        d.set_item("min", s.min)?;
        d.set_item("max", s.max)?;
        d.set_item("mean", s.mean)?;
        d.set_item("std", s.std)?;
        d.set_item("closed_fraction", s.closed_fraction)?;
        d.set_item("volume", s.volume)?;
        d.set_item("lower_min", s.lower_min)?;
        d.set_item("upper_max", s.upper_max)?;
        d.set_item("roughness", s.roughness)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let s = self.f.stats();
        format!(
            "Fracture({} x {} grid over {} x {}, aperture {:.3} to {:.3})",
            self.f.lower.nx, self.f.lower.ny, self.f.lower.lx, self.f.lower.ly, s.min, s.max
        )
    }
}
