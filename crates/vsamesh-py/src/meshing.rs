//! Meshing (paper §4) of an approximator's partition: `Approximator.extract_mesh`.

use crate::convert;
use crate::errors::{Error, Kind};
use crate::run;
use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;
use vsamesh::meshing::{
    extract_mesh, extract_mesh_within, ChordCriterion, Meshing, MeshingOptions, OutputKind,
    TargetMeshing, UnknownPlacement,
};
use vsamesh::{Approximator, TriMesh};

/// Meshing options from the Python names: `chord_criterion` `"balanced"`, `"deviation"`,
/// `"paper"` or `"distance"`, `chord_threshold` (None: the library's default of the criterion),
/// `polygon_angle` in degrees, `placement` `"anchors"` or `"quadric"`.
pub(crate) fn options(
    chord_criterion: &str,
    chord_threshold: Option<f64>,
    polygon_angle: f64,
    flip_edges: bool,
    placement: &str,
) -> Result<MeshingOptions, Error> {
    let chord: ChordCriterion = chord_criterion.parse().map_err(
        |e: vsamesh::meshing::UnknownChordCriterion| {
            Error::new(
                Kind::Option,
                format!(
                    "unknown chord_criterion {:?}: expected \"balanced\", \"deviation\", \"paper\" or \"distance\"",
                    e.0
                ),
            )
        },
    )?;
    let chord = match chord_threshold {
        Some(t) => chord.with_threshold(t),
        None => chord,
    };
    let mut meshing = MeshingOptions::default();
    meshing.chord = chord;
    // both are returned: the triangles are kept next to the polygons
    meshing.output = OutputKind::Polygons;
    meshing.polygon_angle_degrees = polygon_angle;
    meshing.flip_edges = flip_edges;
    meshing.placement = placement
        .parse()
        .map_err(|e: UnknownPlacement| Error::new(Kind::Option, e.to_string()))?;
    Ok(meshing)
}

/// Runs the meshing of `ap`'s current partition of `mesh` with the GIL released, on a worker
/// that a Ctrl-C abandons (meshing does not poll a cancellation token yet).
pub(crate) fn run(
    py: Python<'_>,
    mesh: &Arc<TriMesh>,
    ap: &Approximator,
    options: &MeshingOptions,
    threads: Option<usize>,
) -> PyResult<Meshing> {
    if !ap.is_seeded() {
        return Err(Error::from(vsamesh::ApproxError::NotSeeded).into());
    }
    let (mesh, labels, proxies, options) =
        (Arc::clone(mesh), ap.labels(), ap.proxies(), options.clone());
    run::abandonable(py, threads, move || {
        extract_mesh(&mesh, &labels, &proxies, &options).map_err(Error::from)
    })
}

/// Runs the meshing of `ap`'s current partition of `mesh` to a deviation target
/// (`max_deviation`, fraction of the diagonal) with the GIL released.
pub(crate) fn run_within(
    py: Python<'_>,
    mesh: &Arc<TriMesh>,
    ap: &Approximator,
    options: &MeshingOptions,
    max_deviation: f64,
    threads: Option<usize>,
) -> PyResult<TargetMeshing> {
    if !ap.is_seeded() {
        return Err(Error::from(vsamesh::ApproxError::NotSeeded).into());
    }
    let (mesh, labels, proxies, options) =
        (Arc::clone(mesh), ap.labels(), ap.proxies(), options.clone());
    run::abandonable(py, threads, move || {
        extract_mesh_within(&mesh, &labels, &proxies, &options, max_deviation).map_err(Error::from)
    })
}

fn int64s<'py>(py: Python<'py>, v: &[u32]) -> Bound<'py, numpy::PyArray1<i64>> {
    v.iter()
        .map(|&i| i64::from(i))
        .collect::<Vec<_>>()
        .into_pyarray(py)
}

/// The meshing result as a dict of arrays and reports (see `vsamesh.OutputMesh`).
pub(crate) fn to_dict<'py>(py: Python<'py>, m: Meshing) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("vertices", convert::vec3s(py, &m.mesh.positions)?)?;
    out.set_item("indices", int64s(py, &m.mesh.indices))?;
    out.set_item("offsets", int64s(py, &m.mesh.offsets))?;
    out.set_item(
        "face_proxy",
        convert::labels(py, m.mesh.face_proxy.unwrap_or_default()),
    )?;
    let flat: Vec<i64> = m
        .triangles
        .iter()
        .flatten()
        .map(|&i| i64::from(i))
        .collect();
    let triangles = Array2::from_shape_vec((m.triangles.len(), 3), flat)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    out.set_item("triangles", triangles.into_pyarray(py))?;
    out.set_item("triangle_proxy", convert::labels(py, m.triangle_proxy))?;
    out.set_item("input_labels", convert::labels(py, m.labels))?;
    out.set_item("relabelled_faces", m.relabelled_faces)?;
    out.set_item("anchors", m.anchors)?;
    out.set_item("max_anchor_displacement", m.max_anchor_displacement)?;
    out.set_item(
        "max_anchor_displacement_relative",
        m.max_anchor_displacement_relative,
    )?;
    out.set_item("flatness_relative", m.flatness_relative)?;

    let v = &m.validation;
    let d = PyDict::new(py);
    d.set_item("ok", v.ok)?;
    d.set_item("problems", &v.problems)?;
    d.set_item("vertices", v.vertices)?;
    d.set_item("faces", v.faces)?;
    d.set_item("closed", v.closed)?;
    d.set_item("manifold", v.manifold)?;
    d.set_item("oriented", v.oriented)?;
    d.set_item("invalid_faces", v.invalid_faces)?;
    d.set_item("nonmanifold_edges", v.nonmanifold_edges)?;
    d.set_item("nonmanifold_vertices", v.nonmanifold_vertices)?;
    d.set_item("inconsistent_edges", v.inconsistent_edges)?;
    d.set_item("boundary_edges", v.boundary_edges)?;
    d.set_item("boundary_loops", v.boundary_loops)?;
    d.set_item("components", v.components)?;
    d.set_item("duplicate_faces", v.duplicate_faces)?;
    d.set_item("zero_area_faces", v.zero_area_faces)?;
    d.set_item("flipped_faces", v.flipped_faces)?;
    d.set_item("faces_without_proxy", v.faces_without_proxy)?;
    d.set_item("unreferenced_vertices", v.unreferenced_vertices)?;
    d.set_item("signed_volume", v.signed_volume)?;
    out.set_item("validation", d)?;

    let d = PyDict::new(py);
    for (name, n) in m.refinement.named() {
        d.set_item(name, n)?;
    }
    out.set_item("refinement", d)?;

    out.set_item("meshing_s", m.timings.total_s)?;
    let stages = PyDict::new(py);
    stages.set_item("anchors_s", m.timings.anchors_s)?;
    stages.set_item("triangulation_s", m.timings.triangulation_s)?;
    stages.set_item("polygons_s", m.timings.polygons_s)?;
    stages.set_item("validation_s", m.timings.validation_s)?;
    out.set_item("meshing_stages", stages)?;
    Ok(out)
}
