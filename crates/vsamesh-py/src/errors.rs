//! Core errors as Python exceptions.
//!
//! The exception classes are defined in Python (`vsamesh/_errors.py`), where their hierarchy
//! and docstrings are readable and typed; this module maps every core error enum to one of
//! them and raises it with the core's message.

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyType;
use std::panic::{catch_unwind, AssertUnwindSafe};
use vsamesh::eval::{EvalError, UnknownSampling};
use vsamesh::lloyd::{UnknownAssignment, UnknownComponents, UnknownSeeding};
use vsamesh::mesh::io::IoError;
use vsamesh::mesh::repair::RepairError;
use vsamesh::mesh::MeshError;
use vsamesh::meshing::MeshingError;
use vsamesh::metric::UnknownMetric;
use vsamesh::ApproxError;

/// The Python exception class an error is raised as (names in `vsamesh._errors`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// Invalid mesh arrays ([`MeshError`]).
    Mesh,
    /// An option out of its range or of the wrong size (from any core error enum).
    Option,
    /// An operation the current state of the approximator does not allow.
    Approx,
    /// A mesh file cannot be read or written ([`IoError`]).
    Io,
    /// A mesh file does not exist (an [`IoError`] that is also a `FileNotFoundError`).
    NotFound,
    /// A computation was cancelled (raised as `KeyboardInterrupt`).
    Interrupted,
    /// Load-time repair leaves no mesh ([`RepairError`]).
    Repair,
    /// The partition cannot be meshed ([`MeshingError`]).
    Meshing,
    /// An evaluation cannot be carried out ([`EvalError`]).
    Eval,
    /// The core panicked: a bug.
    Internal,
}

impl Kind {
    fn class_name(self) -> &'static str {
        match self {
            Kind::Mesh => "MeshError",
            Kind::Option => "OptionError",
            Kind::Approx => "ApproxError",
            Kind::Io => "IoError",
            Kind::NotFound => "MeshFileNotFoundError",
            Kind::Interrupted => "KeyboardInterrupt",
            Kind::Repair => "RepairError",
            Kind::Meshing => "MeshingError",
            Kind::Eval => "EvalError",
            Kind::Internal => "InternalError",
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

impl From<IoError> for Error {
    fn from(e: IoError) -> Self {
        let kind = match &e {
            IoError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
                Kind::NotFound
            }
            _ => Kind::Io,
        };
        Self::new(kind, e.to_string())
    }
}

impl From<RepairError> for Error {
    fn from(e: RepairError) -> Self {
        let kind = match &e {
            RepairError::AllFacesDegenerate { .. } => Kind::Repair,
            RepairError::Mesh(_) => Kind::Mesh,
        };
        Self::new(kind, e.to_string())
    }
}

impl From<MeshingError> for Error {
    fn from(e: MeshingError) -> Self {
        let kind = match &e {
            MeshingError::InvalidOption { .. } => Kind::Option,
            MeshingError::LabelsLength { .. }
            | MeshingError::LabelOutOfRange { .. }
            | MeshingError::InvalidProxy { .. }
            | MeshingError::ClosedRegion { .. }
            | MeshingError::NoUsableFace
            | MeshingError::Internal { .. } => Kind::Meshing,
        };
        Self::new(kind, e.to_string())
    }
}

impl From<EvalError> for Error {
    fn from(e: EvalError) -> Self {
        let kind = match &e {
            EvalError::InvalidOption { .. } => Kind::Option,
            EvalError::ZeroArea { .. }
            | EvalError::NoEdgeLength { .. }
            | EvalError::LabelCount { .. }
            | EvalError::BadLabel { .. } => Kind::Eval,
        };
        Self::new(kind, e.to_string())
    }
}

impl From<UnknownMetric> for Error {
    fn from(e: UnknownMetric) -> Self {
        Self::new(Kind::Option, e.to_string())
    }
}

impl From<UnknownSampling> for Error {
    fn from(e: UnknownSampling) -> Self {
        Self::new(Kind::Option, e.to_string())
    }
}

impl From<UnknownSeeding> for Error {
    fn from(e: UnknownSeeding) -> Self {
        Self::new(Kind::Option, e.to_string())
    }
}

impl From<UnknownAssignment> for Error {
    fn from(e: UnknownAssignment) -> Self {
        Self::new(Kind::Option, e.to_string())
    }
}

impl From<UnknownComponents> for Error {
    fn from(e: UnknownComponents) -> Self {
        Self::new(Kind::Option, e.to_string())
    }
}

impl From<ApproxError> for Error {
    fn from(e: ApproxError) -> Self {
        let kind = match &e {
            ApproxError::Mesh(_)
            | ApproxError::UnrepresentableScale { .. }
            | ApproxError::InvalidElements(_) => Kind::Mesh,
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
            | ApproxError::NotSeeded
            | ApproxError::NotAMesh => Kind::Approx,
            ApproxError::Cancelled => Kind::Interrupted,
        };
        Self::new(kind, e.to_string())
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> Self {
        if e.kind == Kind::Interrupted {
            return pyo3::exceptions::PyKeyboardInterrupt::new_err(e.message);
        }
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

/// Runs `f` with the GIL released. A panic in the core (a bug, never expected on any input)
/// becomes an `InternalError` carrying its message, as the CLI reports it, rather than pyo3's
/// `PanicException`, which `except Exception` does not catch.
pub(crate) fn detach<T, E, F>(py: Python<'_>, f: F) -> Result<T, Error>
where
    T: Send,
    E: Into<Error> + Send,
    F: FnOnce() -> Result<T, E> + Send,
{
    py.detach(move || match catch_unwind(AssertUnwindSafe(f)) {
        Ok(result) => result.map_err(Into::into),
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_owned());
            Err(Error::new(
                Kind::Internal,
                format!(
                    "internal error in vsamesh (a bug: please report it with the input): {what}"
                ),
            ))
        }
    })
}
