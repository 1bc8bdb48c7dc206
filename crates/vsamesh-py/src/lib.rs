//! Python bindings of vsamesh: the compiled module `vsamesh._vsamesh`.
//!
//! This crate only converts and delegates: numpy arrays in (already normalized to float64 /
//! uint32 by the pure-Python layer in `python/vsamesh`), core calls with the GIL released,
//! numpy arrays out, core errors mapped to the exception classes of `vsamesh._errors`. The
//! documented user-facing API (`vsamesh.approximate`, `vsamesh.Approximator`) lives in the
//! Python layer; `python/vsamesh/_vsamesh.pyi` types this module.

mod convert;
mod engine;
mod errors;
mod eval;
mod io;
mod meshing;
mod points;
mod run;

use pyo3::prelude::*;

#[pymodule]
fn _vsamesh(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // the library's defaults, read by the Python signatures
    m.add("DEFAULT_K", vsamesh::DEFAULT_K)?;
    m.add("DEFAULT_ITERATIONS", vsamesh::DEFAULT_ITERATIONS)?;
    m.add(
        "DEFAULT_REFINE_ITERATIONS",
        vsamesh::DEFAULT_REFINE_ITERATIONS,
    )?;
    m.add("DEFAULT_TELEPORT_EVERY", vsamesh::DEFAULT_TELEPORT_EVERY)?;
    m.add("DEFAULT_TELEPORT_MAX", vsamesh::DEFAULT_TELEPORT_MAX)?;
    m.add("DEFAULT_SEED", vsamesh::DEFAULT_SEED)?;
    m.add(
        "DEFAULT_SMOOTH_ANGLE",
        vsamesh::smoothing::DEFAULT_ANGLE_DEGREES,
    )?;
    m.add(
        "DEFAULT_SMOOTH_FACES",
        vsamesh::smoothing::DEFAULT_MAX_FACES,
    )?;
    m.add(
        "DEFAULT_CHORD_THRESHOLD",
        vsamesh::meshing::DEFAULT_CHORD_THRESHOLD,
    )?;
    m.add_class::<engine::Engine>()?;
    m.add_function(wrap_pyfunction!(engine::partition, m)?)?;
    m.add_function(wrap_pyfunction!(io::load, m)?)?;
    m.add_function(wrap_pyfunction!(io::save, m)?)?;
    m.add_function(wrap_pyfunction!(io::repair_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(io::info, m)?)?;
    m.add_function(wrap_pyfunction!(io::triangulate, m)?)?;
    m.add_function(wrap_pyfunction!(io::proxy_colors, m)?)?;
    m.add_function(wrap_pyfunction!(eval::hausdorff, m)?)?;
    m.add_function(wrap_pyfunction!(eval::distortion, m)?)?;
    m.add_function(wrap_pyfunction!(points::partition_points, m)?)?;
    m.add_function(wrap_pyfunction!(run::start_threads, m)?)?;
    m.add("DEFAULT_NEIGHBORS", vsamesh::points::DEFAULT_NEIGHBORS)?;
    Ok(())
}
