//! Evaluation: `vsamesh.eval.hausdorff` and `vsamesh.eval.distortion`.

use crate::convert;
use crate::errors::Error;
use crate::run;
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use vsamesh::eval::{self, DistanceOptions, Sampling};
use vsamesh::report::DistanceSummary;
use vsamesh::MetricKind;

/// Symmetric and one-sided surface distances between meshes A and B.
#[pyfunction]
#[pyo3(signature = (
    vertices_a, faces_a, vertices_b, faces_b, *, samples, seed, include_vertices, sampling,
    upper_bound, threads=None
))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn hausdorff<'py>(
    py: Python<'py>,
    vertices_a: PyReadonlyArray2<'py, f64>,
    faces_a: PyReadonlyArray2<'py, u32>,
    vertices_b: PyReadonlyArray2<'py, f64>,
    faces_b: PyReadonlyArray2<'py, u32>,
    samples: usize,
    seed: u64,
    include_vertices: bool,
    sampling: &str,
    upper_bound: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let sampling = sampling.parse::<Sampling>().map_err(Error::from)?;
    let a = convert::mesh(&vertices_a, &faces_a)?;
    let b = convert::mesh(&vertices_b, &faces_b)?;
    let mut options = DistanceOptions::default();
    options.samples = samples;
    options.seed = seed;
    options.include_vertices = include_vertices;
    options.sampling = sampling;
    options.upper_bound = upper_bound;
    let r = run::abandonable(py, threads, move || {
        eval::hausdorff(&a, &b, &options).map_err(Error::from)
    })?;
    // the CLI's `eval --json` report, without the file names
    let report = convert::report(py, &DistanceSummary::new(&r, &options))?;
    Ok(report.cast_into::<PyDict>()?)
}

/// Distortion of the partition given by per-face labels.
#[pyfunction]
#[pyo3(signature = (vertices, faces, labels, metric, threads=None))]
pub(crate) fn distortion<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, u32>,
    labels: PyReadonlyArray1<'py, u32>,
    metric: &str,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let mesh = convert::mesh(&vertices, &faces)?;
    let metric = metric.parse::<MetricKind>().map_err(Error::from)?;
    let labels = labels.as_array().to_vec();
    let r = run::abandonable(py, threads, move || {
        eval::distortion(&mesh, &labels, metric).map_err(Error::from)
    })?;
    let d = PyDict::new(py);
    d.set_item("metric", r.metric.name())?;
    d.set_item("error", r.error)?;
    d.set_item("area", r.area)?;
    let regions = &r.regions;
    d.set_item(
        "labels",
        regions
            .iter()
            .map(|g| i64::from(g.label))
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "faces",
        regions
            .iter()
            .map(|g| g.faces as i64)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "areas",
        regions
            .iter()
            .map(|g| g.area)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "errors",
        regions
            .iter()
            .map(|g| g.error)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    let centers: Vec<_> = regions.iter().map(|g| g.proxy.point).collect();
    let normals: Vec<_> = regions.iter().map(|g| g.proxy.normal).collect();
    d.set_item("centers", convert::vec3s(py, &centers)?)?;
    d.set_item("normals", convert::vec3s(py, &normals)?)?;
    Ok(d)
}
