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

use pyo3::prelude::*;

#[pymodule]
fn _vsamesh(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<engine::Engine>()?;
    m.add_function(wrap_pyfunction!(engine::partition, m)?)?;
    Ok(())
}
