//! The stateful approximator and the one-call pipeline, with the GIL released during work and
//! the long calls interruptible (see [`crate::run`]).

use crate::convert::{self, ProxyArrays};
use crate::errors::{self, Error};
use crate::meshing;
use crate::run;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::conversion::FromPyObjectOwned;
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;
use vsamesh::report::{InputCounts, Report};
use vsamesh::smoothing::SmoothingOptions;
use vsamesh::{
    ApproxError, Approximator, Assignment, Components, MetricKind, ModelOptions, PartitionOptions,
    Seeding, TriMesh,
};

/// `smoothing`: `(angle_degrees, max_faces)` when normal smoothing is on.
fn model_options(
    metric: &str,
    weights: Option<PyReadonlyArray1<'_, f64>>,
    smoothing: Option<(f64, usize)>,
    components: &str,
) -> Result<ModelOptions, Error> {
    let mut options = ModelOptions::default();
    options.components = components.parse::<Components>()?;
    options.metric = metric.parse::<MetricKind>()?;
    options.weights = convert::weights(weights);
    options.smoothing = smoothing.map(|(angle_degrees, max_faces)| {
        let mut smoothing = SmoothingOptions::default();
        smoothing.angle_degrees = angle_degrees;
        smoothing.max_faces = max_faces;
        smoothing
    });
    options.validate()?;
    Ok(options)
}

/// `options[key]`, converted.
fn item<'py, T: FromPyObjectOwned<'py>>(options: &Bound<'py, PyDict>, key: &str) -> PyResult<T> {
    match options.get_item(key)? {
        Some(v) => v.extract::<T>().map_err(Into::into),
        None => Err(PyKeyError::new_err(format!(
            "partition options: no {key:?} (see _vsamesh.pyi, _PartitionOptions)"
        ))),
    }
}

/// The partition options of `vsamesh.partition`, `vsamesh.approximate` and
/// `vsamesh.partition_points`: one dict of the Python names (`_vsamesh.pyi`'s
/// `_PartitionOptions`), one mapping, checked by the library.
pub(crate) fn partition_options(options: &Bound<'_, PyDict>) -> PyResult<PartitionOptions> {
    let o = options;
    let metric: String = item(o, "metric")?;
    let components: String = item(o, "components")?;
    let seeding: String = item(o, "seeding")?;
    let assign: String = item(o, "assign")?;
    let mut options = PartitionOptions::default();
    options.model = model_options(
        &metric,
        item(o, "weights")?,
        item(o, "smoothing")?,
        &components,
    )?;
    options.k = item(o, "k")?;
    options.max_error = item(o, "max_error")?;
    options.max_relative_error = item(o, "max_relative_error")?;
    options.refine_iterations = item(o, "refine_iterations")?;
    options.seeding = seeding.parse::<Seeding>().map_err(Error::from)?;
    options.seed = item(o, "seed")?;
    options.iterations = item(o, "iterations")?;
    options.assignment = assign.parse::<Assignment>().map_err(Error::from)?;
    options.tolerance = item(o, "tolerance")?;
    options.teleport_every = item(o, "teleport_every")?;
    options.teleport_max = item(o, "teleport_max")?;
    options.raise_k = item(o, "raise_k")?;
    options.validate().map_err(Error::from)?;
    Ok(options)
}

/// `vsamesh.Approximator`'s engine: a core [`Approximator`] and the mesh it partitions (for
/// meshing). See `vsamesh/_api.py` for the documented Python surface.
#[pyclass(module = "vsamesh._vsamesh", name = "Engine")]
pub(crate) struct Engine {
    inner: Approximator,
    /// Shared with meshing runs that may outlive an interrupted call.
    mesh: Arc<TriMesh>,
    /// Worker threads of the long calls (`None`: rayon's global pool).
    threads: Option<usize>,
    /// The report of the one-call partition that made this engine, until a meshing with
    /// `report=True` completes it (`vsamesh.approximate`).
    report: Option<Report>,
}

impl Engine {
    /// Runs `f` on the approximator, interruptibly (see [`run::interruptible`]).
    fn long<T: Send>(
        &mut self,
        py: Python<'_>,
        progress: Option<Py<PyAny>>,
        f: impl FnOnce(&mut Approximator, &mut dyn FnMut(vsamesh::Progress)) -> Result<T, ApproxError>
            + Send,
    ) -> PyResult<T> {
        let (inner, threads) = (&mut self.inner, self.threads);
        run::interruptible(py, threads, progress, move |cancel, progress| {
            inner.set_cancel(cancel.clone());
            let r = f(inner, progress);
            inner.set_cancel(vsamesh::Cancel::default());
            r.map_err(Error::from)
        })
    }
}

#[pymethods]
impl Engine {
    #[new]
    #[pyo3(signature = (vertices, faces, metric, weights, smoothing, threads=None, components="auto"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        vertices: PyReadonlyArray2<'_, f64>,
        faces: PyReadonlyArray2<'_, u32>,
        metric: &str,
        weights: Option<PyReadonlyArray1<'_, f64>>,
        smoothing: Option<(f64, usize)>,
        threads: Option<usize>,
        components: &str,
    ) -> PyResult<Self> {
        let mesh = convert::mesh(&vertices, &faces)?;
        let options = model_options(metric, weights, smoothing, components)?;
        run::interruptible(py, threads, None, move |_, _| {
            Approximator::new(&mesh, &options)
                .map(|inner| Self {
                    inner,
                    mesh: Arc::new(mesh),
                    threads,
                    report: None,
                })
                .map_err(Error::from)
        })
    }

    /// A copy with its own state (`copy.copy` and `copy.deepcopy` of an `Approximator`).
    fn copy(&self) -> Self {
        Self {
            inner: self.inner.clone(),
            mesh: Arc::clone(&self.mesh),
            threads: self.threads,
            report: self.report.clone(),
        }
    }

    #[getter]
    fn threads(&self) -> Option<usize> {
        self.threads
    }

    fn set_threads(&mut self, threads: Option<usize>) -> Result<(), Error> {
        run::check_threads(threads)?;
        self.threads = threads;
        Ok(())
    }

    fn seed(&mut self, py: Python<'_>, k: usize, method: &str, seed: u64) -> PyResult<()> {
        let method = method.parse::<Seeding>().map_err(Error::from)?;
        self.long(py, None, move |ap, _| ap.seed(k, method, seed))
    }

    fn seed_faces(&mut self, py: Python<'_>, faces: Vec<usize>) -> Result<(), Error> {
        let inner = &mut self.inner;
        errors::detach(py, move || inner.seed_faces(&faces))
    }

    fn iterate(&mut self, py: Python<'_>) -> PyResult<f64> {
        self.long(py, None, |ap, _| ap.iterate())
    }

    #[pyo3(signature = (n, progress=None))]
    fn run(&mut self, py: Python<'_>, n: usize, progress: Option<Py<PyAny>>) -> PyResult<f64> {
        self.long(py, progress, move |ap, progress| {
            ap.run_observed(n, None, false, &mut |iteration, error| {
                progress(vsamesh::Progress::Iteration {
                    iteration,
                    of: n,
                    error,
                })
            })
        })
    }

    #[pyo3(signature = (tolerance, max_iterations, progress=None))]
    fn run_to_convergence(
        &mut self,
        py: Python<'_>,
        tolerance: f64,
        max_iterations: usize,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<f64> {
        self.long(py, progress, move |ap, progress| {
            ap.run_observed(
                max_iterations,
                Some(tolerance),
                false,
                &mut |iteration, error| {
                    progress(vsamesh::Progress::Iteration {
                        iteration,
                        of: max_iterations,
                        error,
                    })
                },
            )
        })
    }

    #[pyo3(signature = (max_iterations, tolerance, progress=None))]
    fn run_keep_best(
        &mut self,
        py: Python<'_>,
        max_iterations: usize,
        tolerance: Option<f64>,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<f64> {
        self.long(py, progress, move |ap, progress| {
            ap.run_keep_best(max_iterations, tolerance, &mut |iteration, error| {
                progress(vsamesh::Progress::Iteration {
                    iteration,
                    of: max_iterations,
                    error,
                })
            })
        })
    }

    fn add_proxies(&mut self, py: Python<'_>, n: usize) -> Result<usize, Error> {
        let inner = &mut self.inner;
        errors::detach(py, move || inner.add_proxies(n))
    }

    fn merge(&mut self, py: Python<'_>, i: usize, j: usize) -> Result<(), Error> {
        let inner = &mut self.inner;
        errors::detach(py, move || inner.merge(i, j))
    }

    fn best_merge(&self, py: Python<'_>) -> Result<Option<(usize, usize, f64)>, Error> {
        let inner = &self.inner;
        Ok(
            errors::detach(py, move || Ok::<_, Error>(inner.best_merge()))?
                .map(|c| (c.i, c.j, c.cost)),
        )
    }

    fn merge_best(&mut self, py: Python<'_>) -> Result<Option<(usize, usize, f64)>, Error> {
        let inner = &mut self.inner;
        Ok(errors::detach(py, move || inner.merge_best())?.map(|c| (c.i, c.j, c.cost)))
    }

    fn split(&mut self, py: Python<'_>, i: usize) -> Result<(), Error> {
        let inner = &mut self.inner;
        errors::detach(py, move || inner.split(i))
    }

    fn split_regions(&mut self, py: Python<'_>, regions: Vec<usize>) -> Result<usize, Error> {
        let count = self.inner.num_proxies();
        if count == 0 {
            return Err(ApproxError::NotSeeded.into());
        }
        // the core indexes before it checks the range
        if let Some(&index) = regions.iter().find(|&&i| i >= count) {
            return Err(ApproxError::NoSuchProxy { index, count }.into());
        }
        let inner = &mut self.inner;
        errors::detach(py, move || Ok::<_, Error>(inner.split_regions(&regions)))
    }

    fn teleport(&mut self, py: Python<'_>) -> Result<bool, Error> {
        let inner = &mut self.inner;
        errors::detach(py, move || inner.teleport())
    }

    #[pyo3(signature = (weights))]
    fn set_weights(
        &mut self,
        py: Python<'_>,
        weights: Option<PyReadonlyArray1<'_, f64>>,
    ) -> Result<(), Error> {
        let weights = convert::weights(weights);
        let inner = &mut self.inner;
        errors::detach(py, move || inner.set_weights(weights.as_deref()))
    }

    /// With `report`, the dict's `"report"` is the one-call partition's report completed with
    /// this output (`None` for an engine made otherwise); the partition report is used up.
    #[pyo3(signature = (chord_criterion, chord_threshold, polygon_angle, flip_edges, max_deviation=None, report=false, placement="anchors"))]
    #[allow(clippy::too_many_arguments)]
    fn extract_mesh<'py>(
        &mut self,
        py: Python<'py>,
        chord_criterion: &str,
        chord_threshold: Option<f64>,
        polygon_angle: f64,
        flip_edges: bool,
        max_deviation: Option<f64>,
        report: bool,
        placement: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let options = meshing::options(
            chord_criterion,
            chord_threshold,
            polygon_angle,
            flip_edges,
            placement,
        )?;
        let mut partition_report = if report { self.report.take() } else { None };
        let (out, completed) = match max_deviation {
            None => {
                let m = meshing::run(py, &self.mesh, &self.inner, &options, self.threads)?;
                if let Some(r) = &mut partition_report {
                    r.set_meshing(&m, true, None, m.timings.total_s);
                }
                (meshing::to_dict(py, m)?, partition_report)
            }
            Some(d) => {
                let t =
                    meshing::run_within(py, &self.mesh, &self.inner, &options, d, self.threads)?;
                if let Some(r) = &mut partition_report {
                    r.set_meshing(&t.meshing, true, Some((&t, d)), t.meshing.timings.total_s);
                }
                let (hausdorff_relative, target_met) = (t.hausdorff_relative, t.target_met);
                let out = meshing::to_dict(py, t.meshing)?;
                out.set_item("hausdorff_relative", hausdorff_relative)?;
                out.set_item("target_met", target_met)?;
                (out, partition_report)
            }
        };
        if report {
            let r = match &completed {
                Some(r) => Some(convert::report(py, r)?),
                None => None,
            };
            out.set_item("report", r)?;
        }
        Ok(out)
    }

    fn set_teleport_every(&mut self, n: usize) {
        self.inner.set_teleport_every(n);
    }

    fn set_teleport_max(&mut self, n: usize) {
        self.inner.set_teleport_max(n);
    }

    fn set_assignment(&mut self, assignment: &str) -> Result<(), Error> {
        self.inner
            .set_assignment(assignment.parse::<Assignment>().map_err(Error::from)?);
        Ok(())
    }

    #[getter]
    fn assignment(&self) -> &'static str {
        self.inner.assignment().name()
    }

    fn teleport_batch(&mut self, py: Python<'_>, max: usize) -> Result<usize, Error> {
        let inner = &mut self.inner;
        errors::detach(py, move || inner.teleport_batch(max))
    }

    fn adjacent_regions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let inner = &self.inner;
        let pairs = errors::detach(py, move || Ok::<_, Error>(inner.adjacent_regions()))?;
        let flat: Vec<i64> = pairs
            .iter()
            .flat_map(|&(i, j)| [i as i64, j as i64])
            .collect();
        let array = Array2::from_shape_vec((pairs.len(), 2), flat)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        Ok(array.into_pyarray(py))
    }

    #[getter]
    fn labels<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i32>> {
        convert::labels(py, self.inner.labels())
    }

    #[getter]
    fn proxies<'py>(&self, py: Python<'py>) -> PyResult<ProxyArrays<'py>> {
        convert::proxies(py, &self.inner.proxies())
    }

    #[getter]
    fn face_normals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        convert::vec3s(py, &self.inner.face_normals())
    }

    #[getter]
    fn error(&self) -> f64 {
        self.inner.error()
    }

    #[getter]
    fn history<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.history())
    }

    #[getter]
    fn seeding_error(&self) -> f64 {
        self.inner.seeding_error()
    }

    #[getter]
    fn num_proxies(&self) -> usize {
        self.inner.num_proxies()
    }

    #[getter]
    fn num_faces(&self) -> usize {
        self.inner.num_faces()
    }

    #[getter]
    fn num_components(&self) -> usize {
        self.inner.num_components()
    }

    #[getter]
    fn metric(&self) -> &'static str {
        self.inner.metric().name()
    }
}

/// `vsamesh.partition` and `vsamesh.approximate`'s core: [`vsamesh::partition_with_cancel`]
/// with the options of the CLI (`options`: the `_PartitionOptions` dict). Returns the engine
/// and a dict with `labels`, `proxies`, `error`, `seeding_error`, `history`, `k_raised_from`,
/// `seeding_s`, `iterations_s`, `target_error`, `target_met` and `report` (the core's
/// [`Report`], the keys of `vsamesh partition --json`).
#[pyfunction]
#[pyo3(signature = (vertices, faces, options, *, threads=None, progress=None))]
pub(crate) fn partition<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, u32>,
    options: &Bound<'py, PyDict>,
    threads: Option<usize>,
    progress: Option<Py<PyAny>>,
) -> PyResult<(Engine, Bound<'py, PyDict>)> {
    let mesh = convert::mesh(&vertices, &faces)?;
    let options = partition_options(options)?;
    let counts = InputCounts::unrepaired(&mesh);
    let (result, mut inner, mesh, options) =
        run::interruptible(py, threads, progress, move |cancel, progress| {
            vsamesh::partition_with_cancel(&mesh, &options, cancel, progress)
                .map(|(p, ap)| (p, ap, mesh, options))
                .map_err(Error::from)
        })?;
    let report = Report::new(&counts, &options, &result);
    inner.set_cancel(vsamesh::Cancel::default());
    let out = PyDict::new(py);
    out.set_item("target_warning", result.target_warning())?;
    out.set_item("labels", convert::labels(py, result.labels))?;
    out.set_item("proxies", convert::proxies(py, &result.proxies)?)?;
    out.set_item("error", result.error)?;
    out.set_item("seeding_error", result.seeding_error)?;
    out.set_item("history", result.history.into_pyarray(py))?;
    out.set_item("k_raised_from", result.k_raised_from)?;
    out.set_item("proximity_links", result.proximity_links)?;
    out.set_item("seeding_s", result.seeding_s)?;
    out.set_item("iterations_s", result.iterations_s)?;
    out.set_item("target_error", result.target_error)?;
    out.set_item("target_met", result.target_met)?;
    out.set_item("report", convert::report(py, &report)?)?;
    Ok((
        Engine {
            inner,
            mesh: Arc::new(mesh),
            threads,
            report: Some(report),
        },
        out,
    ))
}
