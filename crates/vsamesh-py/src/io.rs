//! Mesh files and load-time repair: `vsamesh.load`, `vsamesh.save`, `vsamesh.repair`.

use crate::convert;
use crate::errors::{self, Error, Kind};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use vsamesh::mesh::io::{self, Encoding, FaceOutput, WriteOptions};
use vsamesh::mesh::repair::{RepairOptions, RepairReport, Repaired};
use vsamesh::mesh::stats::MeshInfo;
use vsamesh::mesh::PolyMesh;
use vsamesh::TriMesh;

/// Index arrays are handed to Python as int64, numpy's (and trimesh's) native index type.
fn indices<'py>(py: Python<'py>, v: impl Iterator<Item = u32>) -> Bound<'py, numpy::PyArray1<i64>> {
    v.map(i64::from).collect::<Vec<_>>().into_pyarray(py)
}

pub(crate) fn triangles<'py>(
    py: Python<'py>,
    mesh: &TriMesh,
) -> PyResult<Bound<'py, numpy::PyArray2<i64>>> {
    let flat: Vec<i64> = mesh
        .triangles()
        .iter()
        .flatten()
        .map(|&i| i64::from(i))
        .collect();
    let array = numpy::ndarray::Array2::from_shape_vec((mesh.num_faces(), 3), flat)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(array.into_pyarray(py))
}

fn report<'py>(py: Python<'py>, r: &RepairReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("welded_vertices", r.welded_vertices)?;
    d.set_item("degenerate_faces", r.degenerate_faces)?;
    d.set_item("duplicate_faces", r.duplicate_faces)?;
    d.set_item("flipped_faces", r.flipped_faces)?;
    d.set_item("non_orientable_components", r.non_orientable_components)?;
    d.set_item("nonmanifold_edges_cut", r.nonmanifold_edges_cut)?;
    d.set_item("nonmanifold_vertices_split", r.nonmanifold_vertices_split)?;
    d.set_item("vertices_added", r.vertices_added)?;
    d.set_item("unreferenced_vertices", r.unreferenced_vertices)?;
    d.set_item("summary", r.to_string())?;
    Ok(d)
}

/// Reads a mesh file and (with `repair`) applies the load-time repair with the given steps
/// (degenerate faces are always dropped, as on the command line). Returns a dict with
/// `vertices` (V, 3) float64, `faces` (F, 3) int64, `source_face` (F,) int64 (the file face
/// each triangle comes from), `face_proxy` (F,) int32 or None, `input_face` (T,) int64 (per
/// triangle read: the face carrying its label, -1 if dropped), `format`, `file_vertices`,
/// `file_faces`, `skipped_faces` and `repair` (a report dict, or None).
#[pyfunction]
#[pyo3(signature = (path, *, repair, weld_vertices, drop_duplicate_faces, orient, cut_nonmanifold))]
pub(crate) fn load(
    py: Python<'_>,
    path: PathBuf,
    repair: bool,
    weld_vertices: bool,
    drop_duplicate_faces: bool,
    orient: bool,
    cut_nonmanifold: bool,
) -> PyResult<Bound<'_, PyDict>> {
    let mut options = RepairOptions::default();
    options.weld_vertices = weld_vertices;
    options.drop_duplicate_faces = drop_duplicate_faces;
    options.orient = orient;
    options.cut_nonmanifold = cut_nonmanifold;
    let (loaded, repaired) = errors::detach(py, move || -> Result<_, Error> {
        let loaded = io::read_mesh(&path)?;
        let repaired = if repair {
            Some(vsamesh::mesh::repair::repair(&loaded.mesh, &options)?)
        } else {
            None
        };
        Ok((loaded, repaired))
    })?;
    let proxies = loaded.triangle_proxies();
    let identity = || (0..loaded.mesh.num_faces() as u32).collect::<Vec<_>>();
    // per output face: the loaded triangle it comes from, and back
    let (mesh, from, input_face): (&TriMesh, Vec<u32>, Vec<i64>) = match &repaired {
        Some(r) => (&r.mesh, r.face_map.clone(), input_faces(&r.input_face)),
        None => (
            &loaded.mesh,
            identity(),
            identity().into_iter().map(i64::from).collect(),
        ),
    };
    let out = PyDict::new(py);
    out.set_item("vertices", convert::vec3s(py, mesh.positions())?)?;
    out.set_item("faces", triangles(py, mesh)?)?;
    out.set_item(
        "source_face",
        indices(py, from.iter().map(|&t| loaded.source_face[t as usize])),
    )?;
    out.set_item(
        "face_proxy",
        proxies.map(|p| convert::labels(py, from.iter().map(|&t| p[t as usize]).collect())),
    )?;
    out.set_item("input_face", input_face.into_pyarray(py))?;
    out.set_item("format", loaded.format.name())?;
    out.set_item("file_vertices", loaded.file_vertices)?;
    out.set_item("file_faces", loaded.file_faces)?;
    out.set_item("skipped_faces", loaded.skipped_faces)?;
    out.set_item(
        "repair",
        repaired
            .as_ref()
            .map(|r| report(py, &r.report))
            .transpose()?,
    )?;
    Ok(out)
}

/// [`Repaired::input_face`] with `-1` for dropped faces.
fn input_faces(input_face: &[u32]) -> Vec<i64> {
    input_face
        .iter()
        .map(|&o| if o == u32::MAX { -1 } else { i64::from(o) })
        .collect()
}

/// Repairs arrays with the given steps. Returns a dict with `vertices`, `faces`, `face_map`
/// (F_out,), `input_face` (F_in,; -1 for dropped degenerate faces), `vertex_source` (V_out,)
/// — all int64 but the vertices — and `report`.
#[pyfunction(name = "repair")]
#[pyo3(signature = (
    vertices, faces, *, weld_vertices, drop_degenerate_faces, drop_duplicate_faces, orient,
    cut_nonmanifold
))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn repair_mesh<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, u32>,
    weld_vertices: bool,
    drop_degenerate_faces: bool,
    drop_duplicate_faces: bool,
    orient: bool,
    cut_nonmanifold: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let mesh = convert::mesh(&vertices, &faces)?;
    let mut options = RepairOptions::default();
    options.weld_vertices = weld_vertices;
    options.drop_degenerate_faces = drop_degenerate_faces;
    options.drop_duplicate_faces = drop_duplicate_faces;
    options.orient = orient;
    options.cut_nonmanifold = cut_nonmanifold;
    let r: Repaired = errors::detach(py, move || vsamesh::mesh::repair::repair(&mesh, &options))?;
    let out = PyDict::new(py);
    out.set_item("vertices", convert::vec3s(py, r.mesh.positions())?)?;
    out.set_item("faces", triangles(py, &r.mesh)?)?;
    out.set_item("face_map", indices(py, r.face_map.iter().copied()))?;
    out.set_item("input_face", input_faces(&r.input_face).into_pyarray(py))?;
    out.set_item(
        "vertex_source",
        indices(py, r.vertex_source.iter().copied()),
    )?;
    out.set_item("report", report(py, &r.report)?)?;
    Ok(out)
}

/// Writes a polygon mesh (`vertices` (V, 3) float64, flat uint32 `indices` and `offsets`
/// (F + 1,), optional uint32 `face_proxy` (F,)) in the format of the path's extension. Returns
/// the format's name.
#[pyfunction]
#[pyo3(signature = (
    path, vertices, indices, offsets, face_proxy, *, ply_encoding, obj_groups, colors, triangles
))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn save(
    py: Python<'_>,
    path: PathBuf,
    vertices: PyReadonlyArray2<'_, f64>,
    indices: PyReadonlyArray1<'_, u32>,
    offsets: PyReadonlyArray1<'_, u32>,
    face_proxy: Option<PyReadonlyArray1<'_, u32>>,
    ply_encoding: &str,
    obj_groups: bool,
    colors: bool,
    triangles: Option<bool>,
) -> Result<&'static str, Error> {
    let ply_encoding = match ply_encoding {
        "binary_little_endian" => Encoding::BinaryLittleEndian,
        "binary_big_endian" => Encoding::BinaryBigEndian,
        "ascii" => Encoding::Ascii,
        other => {
            return Err(Error::new(
                Kind::Option,
                format!(
                    "unknown ply_encoding {other:?}: expected \"binary_little_endian\", \
                     \"binary_big_endian\" or \"ascii\""
                ),
            ))
        }
    };
    let mesh = PolyMesh {
        positions: convert::rows3("vertices", &vertices)?,
        indices: indices.as_array().to_vec(),
        offsets: offsets.as_array().to_vec(),
        face_proxy: face_proxy.map(|p| p.as_array().to_vec()),
    };
    let mut options = WriteOptions::default();
    options.faces = match triangles {
        None => FaceOutput::Auto,
        Some(true) => FaceOutput::Triangles,
        Some(false) => FaceOutput::Polygons,
    };
    options.ply_encoding = ply_encoding;
    options.obj_groups = obj_groups;
    options.colors = colors;
    let format = errors::detach(py, move || io::write_mesh(&path, &mesh, &options))?;
    Ok(format.name())
}

/// `vsamesh info` of arrays: counts, bounding box, components, boundary, non-manifold
/// elements, duplicates, degenerate faces, orientation, Euler characteristic and genus.
#[pyfunction]
pub(crate) fn info<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, u32>,
) -> PyResult<Bound<'py, PyDict>> {
    let mesh = convert::mesh(&vertices, &faces)?;
    let i = errors::detach(py, move || Ok::<_, Error>(MeshInfo::compute(&mesh)))?;
    let d = PyDict::new(py);
    d.set_item("vertices", i.vertices)?;
    d.set_item("faces", i.faces)?;
    d.set_item("referenced_vertices", i.referenced_vertices)?;
    d.set_item("unreferenced_vertices", i.unreferenced_vertices)?;
    d.set_item("bbox_min", i.bbox_min.to_vec().into_pyarray(py))?;
    d.set_item("bbox_max", i.bbox_max.to_vec().into_pyarray(py))?;
    d.set_item("diagonal", i.diagonal)?;
    d.set_item("area", i.area)?;
    d.set_item("edges", i.edges)?;
    d.set_item("components", i.components)?;
    d.set_item("boundary_edges", i.boundary_edges)?;
    d.set_item("boundary_loops", i.boundary_loops)?;
    d.set_item("nonmanifold_edges", i.nonmanifold_edges)?;
    d.set_item("nonmanifold_vertices", i.nonmanifold_vertices)?;
    d.set_item("duplicate_vertices", i.duplicate_vertices)?;
    d.set_item("duplicate_faces", i.duplicate_faces)?;
    d.set_item("degenerate_faces", i.degenerate_faces)?;
    d.set_item("zero_area_faces", i.zero_area_faces)?;
    d.set_item("inconsistent_edges", i.inconsistent_edges)?;
    d.set_item("consistently_oriented", i.consistently_oriented)?;
    d.set_item("non_orientable_components", i.non_orientable_components)?;
    d.set_item("closed", i.closed)?;
    d.set_item("manifold", i.is_manifold())?;
    d.set_item("euler", i.euler)?;
    d.set_item("genus", i.genus)?;
    Ok(d)
}

/// `(triangles (T, 3) int64, polygon (T,) int64)`.
type Triangulation<'py> = (
    Bound<'py, numpy::PyArray2<i64>>,
    Bound<'py, numpy::PyArray1<i64>>,
);

/// Triangulates polygons (flat `indices`, `offsets`; a fan when convex, ear clipping
/// otherwise): `(triangles (T, 3) int64, polygon (T,) int64)`, the polygon of each triangle.
#[pyfunction]
pub(crate) fn triangulate<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    indices: PyReadonlyArray1<'py, u32>,
    offsets: PyReadonlyArray1<'py, u32>,
) -> PyResult<Triangulation<'py>> {
    let positions = convert::rows3("vertices", &vertices)?;
    let (indices, offsets) = (indices.as_array(), offsets.as_array());
    let n = positions.len();
    let bad = |m: String| PyErr::from(Error::new(Kind::Mesh, m));
    if offsets.first() != Some(&0)
        || offsets.last().map(|&o| o as usize) != Some(indices.len())
        || offsets.windows(2).into_iter().any(|w| w[0] > w[1])
    {
        return Err(bad(
            "offsets must rise from 0 to the number of indices".into()
        ));
    }
    if let Some(&i) = indices.iter().find(|&&i| i as usize >= n) {
        return Err(bad(format!("vertex index {i} out of range ({n} vertices)")));
    }
    let mut t = io::polygon::Triangulator::new();
    let (mut tris, mut source) = (Vec::new(), Vec::new());
    for (p, w) in offsets.windows(2).into_iter().enumerate() {
        let poly: Vec<u32> = indices
            .slice(numpy::ndarray::s![w[0] as usize..w[1] as usize])
            .to_vec();
        t.triangulate(&positions, &poly, &mut tris);
        source.resize(tris.len(), p as i64);
    }
    let flat: Vec<i64> = tris.iter().flatten().map(|&i| i64::from(i)).collect();
    let array = numpy::ndarray::Array2::from_shape_vec((tris.len(), 3), flat)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok((array.into_pyarray(py), source.into_pyarray(py)))
}

/// `(n, 3)` uint8 colours of proxy ids, the palette of the PLY, OFF and GLB writers.
#[pyfunction]
pub(crate) fn proxy_colors<'py>(
    py: Python<'py>,
    ids: PyReadonlyArray1<'py, u32>,
) -> PyResult<Bound<'py, numpy::PyArray2<u8>>> {
    let ids = ids.as_array();
    let flat: Vec<u8> = ids.iter().flat_map(|&i| io::proxy_color(i)).collect();
    let array = numpy::ndarray::Array2::from_shape_vec((ids.len(), 3), flat)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(array.into_pyarray(py))
}
