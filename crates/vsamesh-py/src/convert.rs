//! numpy arrays ⇄ core types.
//!
//! The Python layer normalizes dtypes (any lossless float/int input becomes float64 / uint32);
//! these functions take exactly those dtypes, any memory layout, and check the shapes.

use crate::errors::{Error, Kind};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use vsamesh::geometry::Vec3;
use vsamesh::{Proxy, TriMesh};

/// Copies `(V, 3)` float64 vertices and `(F, 3)` uint32 faces into a validated [`TriMesh`].
pub(crate) fn mesh(
    vertices: &PyReadonlyArray2<'_, f64>,
    faces: &PyReadonlyArray2<'_, u32>,
) -> Result<TriMesh, Error> {
    let positions = rows3("vertices", vertices)?;
    let triangles = rows3("faces", faces)?;
    Ok(TriMesh::new(positions, triangles)?)
}

pub(crate) fn rows3<T: numpy::Element + Copy>(
    what: &str,
    array: &PyReadonlyArray2<'_, T>,
) -> Result<Vec<[T; 3]>, Error> {
    let view = array.as_array();
    if view.ncols() != 3 {
        return Err(Error::new(
            Kind::Mesh,
            format!("{what} must have shape (n, 3), got {:?}", view.shape()),
        ));
    }
    Ok(view
        .rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2]])
        .collect())
}

/// Copies an optional `(F,)` float64 array.
pub(crate) fn weights(weights: Option<PyReadonlyArray1<'_, f64>>) -> Option<Vec<f64>> {
    weights.map(|w| w.as_array().to_vec())
}

/// `(n, 3)` float64 array from `n` triples.
pub(crate) fn vec3s<'py>(py: Python<'py>, v: &[Vec3]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = v.iter().flatten().copied().collect();
    let array = Array2::from_shape_vec((v.len(), 3), flat)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(array.into_pyarray(py))
}

/// Labels as an `(F,)` int32 array (labels are `< k ≤ F < 2³⁰`, so they fit).
pub(crate) fn labels<'py>(py: Python<'py>, labels: Vec<u32>) -> Bound<'py, PyArray1<i32>> {
    labels
        .into_iter()
        .map(|l| l as i32)
        .collect::<Vec<_>>()
        .into_pyarray(py)
}

/// Proxy arrays: centers `(k, 3)`, normals `(k, 3)`, areas `(k,)`, errors `(k,)` float64 and
/// face counts `(k,)` int64.
pub(crate) type ProxyArrays<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<i64>>,
);

pub(crate) fn proxies<'py>(py: Python<'py>, proxies: &[Proxy]) -> PyResult<ProxyArrays<'py>> {
    let centers: Vec<Vec3> = proxies.iter().map(|p| p.center).collect();
    let normals: Vec<Vec3> = proxies.iter().map(|p| p.normal).collect();
    Ok((
        vec3s(py, &centers)?,
        vec3s(py, &normals)?,
        proxies
            .iter()
            .map(|p| p.area)
            .collect::<Vec<_>>()
            .into_pyarray(py),
        proxies
            .iter()
            .map(|p| p.error)
            .collect::<Vec<_>>()
            .into_pyarray(py),
        proxies
            .iter()
            .map(|p| p.faces as i64)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    ))
}

/// A core report as a Python dict: its JSON text (what the CLI prints with `--json`) parsed by
/// Python's `json`, so both front ends carry exactly the same keys and values.
pub(crate) fn report<'py, T: serde::Serialize>(
    py: Python<'py>,
    report: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(report)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}
