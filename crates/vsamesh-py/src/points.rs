//! `vsamesh.partition_points`: point clouds as numpy arrays.

use crate::convert;
use crate::engine::partition_options;
use crate::errors::{Error, Kind};
use crate::run;
use numpy::{IntoPyArray, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use vsamesh::points::{
    partition_points_with_cancel, NormalSource, PointCloud, PointError, PointOptions,
};
use vsamesh::report::PointReport;

impl From<PointError> for Error {
    fn from(e: PointError) -> Self {
        match e {
            PointError::Approx(e) => e.into(),
            PointError::Io(e) => e.into(),
            PointError::InvalidNeighbors { .. }
            | PointError::KExceedsPoints { .. }
            | PointError::KBelowComponents { .. }
            | PointError::WeightsLength { .. }
            | PointError::InvalidWeight { .. } => Self::new(Kind::Option, e.to_string()),
            _ => Self::new(Kind::Mesh, e.to_string()),
        }
    }
}

/// Partitions `(P, 3)` float64 points (optionally with `(P, 3)` normals) into planar proxies
/// (`options`: the `_PartitionOptions` dict of `vsamesh.partition`, without smoothing).
#[pyfunction]
#[pyo3(signature = (points, normals, options, *, neighbors, estimate_normals, density_weights,
    threads=None, progress=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn partition_points<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    normals: Option<PyReadonlyArray2<'py, f64>>,
    options: &Bound<'py, PyDict>,
    neighbors: usize,
    estimate_normals: bool,
    density_weights: bool,
    threads: Option<usize>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let positions = convert::rows3("points", &points)?;
    let normals = match &normals {
        Some(n) => Some(convert::rows3("normals", n)?),
        None => None,
    };
    let cloud = PointCloud::new(positions, normals).map_err(Error::from)?;
    let mut po = PointOptions::default();
    po.neighbors = neighbors;
    po.normals = if estimate_normals {
        NormalSource::Estimate
    } else {
        NormalSource::Auto
    };
    po.density_weights = density_weights;
    po.partition = partition_options(options)?;
    let options = po;
    let p = run::interruptible(py, threads, progress, move |cancel, progress| {
        partition_points_with_cancel(&cloud, &options, cancel, progress)
            .map(|p| (p, cloud.len(), options))
            .map_err(Error::from)
    })?;
    let (p, points, options) = p;
    let report = PointReport::new(points, &options, &p);
    let out = PyDict::new(py);
    out.set_item("labels", convert::labels(py, p.labels))?;
    out.set_item("normals", convert::vec3s(py, &p.normals)?)?;
    out.set_item("areas", p.areas.into_pyarray(py))?;
    let q = &p.proxies;
    let centers: Vec<_> = q.iter().map(|x| x.center).collect();
    let pnormals: Vec<_> = q.iter().map(|x| x.normal).collect();
    out.set_item("center", convert::vec3s(py, &centers)?)?;
    out.set_item("normal", convert::vec3s(py, &pnormals)?)?;
    let col = |f: fn(&vsamesh::points::PointProxy) -> f64| q.iter().map(f).collect::<Vec<f64>>();
    out.set_item("area", col(|x| x.area).into_pyarray(py))?;
    out.set_item("proxy_error", col(|x| x.error).into_pyarray(py))?;
    out.set_item("rms", col(|x| x.rms).into_pyarray(py))?;
    out.set_item("max_distance", col(|x| x.max_distance).into_pyarray(py))?;
    out.set_item("extent_area", col(|x| x.extent_area).into_pyarray(py))?;
    out.set_item(
        "point_count",
        q.iter()
            .map(|x| x.points as i64)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    let extents = PyList::empty(py);
    for x in q {
        extents.append(convert::vec3s(py, &x.extent)?)?;
    }
    out.set_item("extent", extents)?;
    out.set_item("error", p.error)?;
    out.set_item("seeding_error", p.seeding_error)?;
    out.set_item("history", p.history.into_pyarray(py))?;
    out.set_item("metric", p.metric.name())?;
    out.set_item("k_raised_from", p.k_raised_from)?;
    out.set_item("target_error", p.target_error)?;
    out.set_item("target_met", p.target_met)?;
    out.set_item("duplicates", p.duplicates)?;
    out.set_item("neighbors", p.neighbors)?;
    out.set_item("components", p.components)?;
    out.set_item("estimated_normals", p.estimated_normals)?;
    out.set_item("degenerate_neighborhoods", p.degenerate_neighborhoods)?;
    out.set_item("prepare_s", p.prepare_s)?;
    out.set_item("seeding_s", p.seeding_s)?;
    out.set_item("iterations_s", p.iterations_s)?;
    out.set_item("report", convert::report(py, &report)?)?;
    Ok(out)
}
