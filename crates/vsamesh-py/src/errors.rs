//! Core errors as Python exceptions.
//!
//! The exception classes are defined in Python (`vsamesh/_errors.py`), where their hierarchy
//! and docstrings are readable and typed; this module maps every core error enum to one of
//! them and raises it with the core's message.

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyType;
use vsamesh::lloyd::UnknownSeeding;
use vsamesh::mesh::MeshError;
use vsamesh::metric::UnknownMetric;
use vsamesh::ApproxError;

/// The Python exception class an error is raised as (names in `vsamesh._errors`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// Invalid mesh arrays ([`MeshError`]).
    Mesh,
    /// An option out of its range or of the wrong size.
    Option,
    /// An operation the current state of the approximator does not allow.
    Approx,
}

impl Kind {
    fn class_name(self) -> &'static str {
        match self {
            Kind::Mesh => "MeshError",
            Kind::Option => "OptionError",
            Kind::Approx => "ApproxError",
        }
    }
}

/// A core error on its way to Python: the exception class and the message.
#[derive(Debug)]
pub(crate) struct Error {
    kind: Kind,
    message: String,
}

impl Error {
    pub(crate) fn new(kind: Kind, message: impl Into<String>) -> Self {
        Self {
            kind,
            message: message.into(),
        }
    }
}

impl From<MeshError> for Error {
    fn from(e: MeshError) -> Self {
        Self::new(Kind::Mesh, e.to_string())
    }
}

impl From<UnknownMetric> for Error {
    fn from(e: UnknownMetric) -> Self {
        Self::new(Kind::Option, e.to_string())
    }
}

impl From<UnknownSeeding> for Error {
    fn from(e: UnknownSeeding) -> Self {
        Self::new(Kind::Option, e.to_string())
    }
}

impl From<ApproxError> for Error {
    fn from(e: ApproxError) -> Self {
        let kind = match &e {
            ApproxError::Mesh(_) => Kind::Mesh,
            ApproxError::ZeroK
            | ApproxError::KExceedsFaces { .. }
            | ApproxError::KBelowComponents { .. }
            | ApproxError::WeightsLength { .. }
            | ApproxError::InvalidWeight { .. }
            | ApproxError::InvalidOption { .. } => Kind::Option,
            ApproxError::NoSuchProxy { .. }
            | ApproxError::NoSuchFace { .. }
            | ApproxError::InvalidSeeds(_)
            | ApproxError::NotAdjacent(..)
            | ApproxError::CannotSplit(_)
            | ApproxError::NotSeeded => Kind::Approx,
        };
        Self::new(kind, e.to_string())
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> Self {
        Python::attach(|py| match class(py, e.kind) {
            Ok(cls) => PyErr::from_type(cls, e.message),
            // the package is installed without its Python layer: still say what went wrong
            Err(_) => PyRuntimeError::new_err(format!("{}: {}", e.kind.class_name(), e.message)),
        })
    }
}

fn class(py: Python<'_>, kind: Kind) -> PyResult<Bound<'_, PyType>> {
    Ok(py
        .import("vsamesh._errors")?
        .getattr(kind.class_name())?
        .cast_into::<PyType>()?)
}
