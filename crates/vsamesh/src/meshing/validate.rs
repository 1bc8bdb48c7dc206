//! The output validator: checks a polygon mesh for every defect the meshing promises to avoid.
//!
//! [`validate`] reports, for a [`PolyMesh`] and optional reference facts about the input:
//! * invalid faces (fewer than three vertices, an index out of range, a repeated vertex);
//! * edges used by more than two faces (non-manifold edges), vertices whose faces form more
//!   than one fan (non-manifold vertices), edges whose two faces run the same way
//!   (inconsistent orientation), boundary edges and boundary loops;
//! * duplicate faces (same vertex set), zero-area faces (area ≤ [`DEGENERATE_RATIO`] × the
//!   squared longest edge), flipped faces (area vector against the face's proxy normal);
//! * faces without a valid proxy id, unreferenced vertices, connected components (across
//!   shared edges), signed volume;
//! * against the reference: boundary loop count, component count, orientation (sign of the
//!   volume of a closed output equals the input's).
//!
//! `ok` is true when none of the defects occurs and every reference fact matches; `problems`
//! lists the failures in words.
//!
//! Cost: O(N + V) for N face corners and bounded vertex degrees (the counting sort of the edges
//! of [`halfedge`](crate::mesh::halfedge)), near-linear union–finds.

use crate::geometry::{self, Vec3};
use crate::mesh::halfedge::{half_edge, HalfEdges};
use crate::mesh::PolyMesh;
use crate::union_find::UnionFind;

/// Faces whose area is at most this fraction of their squared longest edge count as zero-area.
pub const DEGENERATE_RATIO: f64 = 1e-12;

/// Facts about the input that the output must preserve. Every field is optional (default: not
/// checked).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ValidationReference {
    /// Unit normal of each proxy, indexed by proxy id: faces whose area vector points against
    /// their proxy's normal are flipped, and proxy ids must be `< len`.
    pub proxy_normals: Option<Vec<Vec3>>,
    /// Expected orientation of each face (`#F` vectors): when given, flips are checked against
    /// these instead of `proxy_normals`.
    pub face_normals: Option<Vec<Vec3>>,
    /// Expected number of boundary loops (0: the output must be closed).
    pub boundary_loops: Option<usize>,
    /// Expected number of connected components.
    pub components: Option<usize>,
    /// Signed volume of the (closed) input: a closed output must have the same sign.
    pub signed_volume: Option<f64>,
}

/// What [`validate`] found.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[non_exhaustive]
pub struct ValidationReport {
    /// Number of vertices.
    pub vertices: usize,
    /// Number of faces.
    pub faces: usize,
    /// No boundary edge.
    pub closed: bool,
    /// No non-manifold edge and no non-manifold vertex.
    pub manifold: bool,
    /// Every interior edge is used once in each direction.
    pub oriented: bool,
    /// Faces with fewer than three vertices, an out-of-range index or a repeated vertex.
    pub invalid_faces: usize,
    /// Edges used by three or more faces.
    pub nonmanifold_edges: usize,
    /// Vertices whose incident faces form more than one fan.
    pub nonmanifold_vertices: usize,
    /// Edges whose two faces traverse it in the same direction.
    pub inconsistent_edges: usize,
    /// Edges used by exactly one face.
    pub boundary_edges: usize,
    /// Connected loops of boundary edges.
    pub boundary_loops: usize,
    /// Connected components (faces joined across shared edges).
    pub components: usize,
    /// Faces whose vertex set equals an earlier face's.
    pub duplicate_faces: usize,
    /// Faces of (numerically) zero area.
    pub zero_area_faces: usize,
    /// Faces whose normal points against their proxy's normal.
    pub flipped_faces: usize,
    /// Faces without a valid proxy id.
    pub faces_without_proxy: usize,
    /// Vertices used by no face.
    pub unreferenced_vertices: usize,
    /// Signed volume (meaningful for closed outputs).
    pub signed_volume: f64,
    /// True when no defect was found and every reference fact matches.
    pub ok: bool,
    /// The failures, in words.
    pub problems: Vec<String>,
}

/// Geometric state of one face.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FaceState {
    /// Non-degenerate and facing its normal.
    Ok,
    /// Zero area.
    Degenerate,
    /// Area vector against the normal.
    Flipped,
}

/// Area vector of a polygon (Newell, fanned from its first corner).
#[inline]
pub(crate) fn area_vector(p: &[Vec3]) -> Vec3 {
    let mut s = [0.0; 3];
    for i in 1..p.len().saturating_sub(1) {
        s = geometry::add(
            s,
            geometry::cross(geometry::sub(p[i], p[0]), geometry::sub(p[i + 1], p[0])),
        );
    }
    geometry::scale(s, 0.5)
}

/// Degenerate/flipped state of a face given its corner positions and optional reference
/// normal. The meshing accepts a face only when this is [`FaceState::Ok`]; a face exactly
/// edge-on to its proxy counts as flipped here, so the meshing's faces have a strictly
/// positive projected area while the validator only flags strictly negative ones.
pub(crate) fn face_state(p: &[Vec3], normal: Option<Vec3>) -> FaceState {
    // a triangle, the common case, with its length known to the compiler (the same arithmetic)
    match <&[Vec3; 3]>::try_from(p) {
        Ok(t) => state_of(t, normal),
        Err(_) => state_of(p, normal),
    }
}

/// [`face_state`]'s body.
#[inline(always)]
fn state_of(p: &[Vec3], normal: Option<Vec3>) -> FaceState {
    let a = area_vector(p);
    let n = p.len();
    let longest = (0..n)
        .map(|i| geometry::norm2(geometry::sub(p[(i + 1) % n], p[i])))
        .fold(0.0, f64::max);
    let area = geometry::norm(a);
    if area.is_nan() || area <= DEGENERATE_RATIO * longest {
        return FaceState::Degenerate;
    }
    match normal {
        Some(nr) if geometry::dot(a, nr) <= 0.0 => FaceState::Flipped,
        _ => FaceState::Ok,
    }
}

/// Index `i` of the longest edge `p[i] → p[i + 1]` of a triangle (the last one on ties).
pub(crate) fn longest_edge(p: &[Vec3; 3]) -> usize {
    let len = |i: usize| geometry::norm2(geometry::sub(p[(i + 1) % 3], p[i]));
    (0..3)
        .max_by(|&x, &y| len(x).total_cmp(&len(y)))
        .unwrap_or(0)
}

/// Number of faces of `mesh` whose area vector points against their proxy's normal.
pub(crate) fn count_against(mesh: &PolyMesh, proxies: &[crate::proxy::Proxy]) -> usize {
    let Some(fp) = &mesh.face_proxy else {
        return 0;
    };
    let mut buf = Vec::new();
    mesh.faces()
        .zip(fp)
        .filter(|(face, &p)| {
            buf.clear();
            buf.extend(face.iter().map(|&v| mesh.positions[v as usize]));
            proxies
                .get(p as usize)
                .is_some_and(|pr| geometry::dot(area_vector(&buf), pr.normal) < 0.0)
        })
        .count()
}

/// Validates `mesh` against `reference` (see the module documentation).
pub fn validate(mesh: &PolyMesh, reference: &ValidationReference) -> ValidationReport {
    let nv = mesh.positions.len();
    let nf = mesh.num_faces();
    let mut r = ValidationReport {
        vertices: nv,
        faces: nf,
        ..Default::default()
    };

    // faces: validity, geometry, proxies
    let mut face_valid = vec![true; nf];
    let mut corners: Vec<Vec3> = Vec::new();
    for (f, face) in mesh.faces().enumerate() {
        let mut sorted = face.to_vec();
        sorted.sort_unstable();
        let repeated = sorted.windows(2).any(|w| w[0] == w[1]);
        if face.len() < 3 || face.iter().any(|&v| v as usize >= nv) || repeated {
            face_valid[f] = false;
            r.invalid_faces += 1;
            continue;
        }
        corners.clear();
        corners.extend(face.iter().map(|&v| mesh.positions[v as usize]));
        let proxy = mesh.face_proxy.as_ref().and_then(|fp| fp.get(f)).copied();
        let normal = match (&reference.face_normals, &reference.proxy_normals, proxy) {
            (Some(fs), _, _) => fs.get(f).copied(),
            (None, Some(ns), Some(p)) => ns.get(p as usize).copied(),
            _ => None,
        };
        let proxy_ok = match (proxy, &reference.proxy_normals) {
            (None, _) => false,
            (Some(p), Some(ns)) => (p as usize) < ns.len(),
            (Some(_), None) => true,
        };
        if !proxy_ok {
            r.faces_without_proxy += 1;
        }
        let a = area_vector(&corners);
        for i in 1..corners.len() - 1 {
            r.signed_volume +=
                geometry::dot(corners[0], geometry::cross(corners[i], corners[i + 1])) / 6.0;
        }
        match face_state(&corners, None) {
            FaceState::Degenerate => r.zero_area_faces += 1,
            _ => {
                if let Some(n) = normal {
                    if geometry::dot(a, n) < 0.0 {
                        r.flipped_faces += 1;
                    }
                }
            }
        }
    }
    if let Some(fs) = &reference.face_normals {
        if fs.len() != nf {
            r.problems.push(format!(
                "reference has {} face normals for {nf} faces",
                fs.len()
            ));
        }
    }
    if let Some(fp) = &mesh.face_proxy {
        if fp.len() != nf {
            r.problems.push(format!(
                "face_proxy has {} entries for {nf} faces",
                fp.len()
            ));
        }
    }

    // duplicate faces
    let mut keys: Vec<(Vec<u32>, usize)> = mesh
        .faces()
        .enumerate()
        .filter(|&(f, _)| face_valid[f])
        .map(|(f, face)| {
            let mut k = face.to_vec();
            k.sort_unstable();
            (k, f)
        })
        .collect();
    keys.sort_unstable();
    r.duplicate_faces = keys.windows(2).filter(|w| w[0].0 == w[1].0).count();

    // edges: the corners (half-edges to the next corner) of the valid faces grouped by
    // undirected edge, by the counting sort of the connectivity layer
    let mut face_of_corner = vec![0u32; mesh.indices.len()];
    for f in 0..nf {
        face_of_corner[mesh.offsets[f] as usize..mesh.offsets[f + 1] as usize].fill(f as u32);
    }
    let face_of = |c: u32| face_of_corner[c as usize] as usize;
    let next_corner = |c: u32| {
        // corner after c in its face
        let f = face_of(c);
        if c + 1 == mesh.offsets[f + 1] {
            mesh.offsets[f]
        } else {
            c + 1
        }
    };
    let half = HalfEdges::from_half_edges(nv, |emit| {
        for (f, face) in mesh.faces().enumerate() {
            if face_valid[f] {
                let base = mesh.offsets[f];
                for i in 0..face.len() {
                    emit(face[i], face[(i + 1) % face.len()], base + i as u32);
                }
            }
        }
    });
    // (from, to) of the edge leaving corner c
    let ends = |c: u32| {
        (
            mesh.indices[c as usize],
            mesh.indices[next_corner(c) as usize],
        )
    };
    let mut corner_dsu = UnionFind::new(mesh.indices.len());
    let mut face_dsu = UnionFind::new(nf);
    let mut boundary_dsu = UnionFind::new(nv);
    let mut on_boundary = vec![false; nv];
    for edge in half.edges() {
        match *edge {
            [h] => {
                r.boundary_edges += 1;
                let (a, b) = ends(half_edge(h));
                boundary_dsu.union(a, b);
                on_boundary[a as usize] = true;
                on_boundary[b as usize] = true;
            }
            [h0, h1] => {
                let (h0, h1) = (half_edge(h0), half_edge(h1));
                let same_way = ends(h0).0 == ends(h1).0;
                if same_way {
                    r.inconsistent_edges += 1;
                }
                face_dsu.union(face_of(h0) as u32, face_of(h1) as u32);
                // join the corners of each endpoint across the edge
                let (a0, b0) = (h0, next_corner(h0));
                let (a1, b1) = (h1, next_corner(h1));
                if same_way {
                    corner_dsu.union(a0, a1);
                    corner_dsu.union(b0, b1);
                } else {
                    corner_dsu.union(a0, b1);
                    corner_dsu.union(b0, a1);
                }
            }
            _ => {
                r.nonmanifold_edges += 1;
                let first = face_of(half_edge(edge[0])) as u32;
                for &h in edge {
                    face_dsu.union(first, face_of(half_edge(h)) as u32);
                }
            }
        }
    }
    // vertex fans: distinct corner classes per vertex
    let mut root_of_vertex = vec![u32::MAX; nv];
    let mut bad_vertex = vec![false; nv];
    let mut referenced = vec![false; nv];
    for (f, face) in mesh.faces().enumerate() {
        if !face_valid[f] {
            continue;
        }
        for (i, &v) in face.iter().enumerate() {
            referenced[v as usize] = true;
            let root = corner_dsu.find(mesh.offsets[f] + i as u32);
            let slot = &mut root_of_vertex[v as usize];
            if *slot == u32::MAX {
                *slot = root;
            } else if *slot != root {
                bad_vertex[v as usize] = true;
            }
        }
    }
    r.nonmanifold_vertices = bad_vertex.iter().filter(|&&b| b).count();
    r.unreferenced_vertices = referenced.iter().filter(|&&b| !b).count();
    let mut loop_roots: Vec<u32> = (0..nv as u32)
        .filter(|&v| on_boundary[v as usize])
        .map(|v| boundary_dsu.find(v))
        .collect();
    loop_roots.sort_unstable();
    loop_roots.dedup();
    r.boundary_loops = loop_roots.len();
    let mut comp_roots: Vec<u32> = (0..nf)
        .filter(|&f| face_valid[f])
        .map(|f| face_dsu.find(f as u32))
        .collect();
    comp_roots.sort_unstable();
    comp_roots.dedup();
    r.components = comp_roots.len();

    r.closed = r.boundary_edges == 0;
    r.manifold = r.nonmanifold_edges == 0 && r.nonmanifold_vertices == 0;
    r.oriented = r.inconsistent_edges == 0;

    // verdict
    let mut p = std::mem::take(&mut r.problems);
    let counts = [
        (r.invalid_faces, "invalid faces"),
        (r.nonmanifold_edges, "non-manifold edges"),
        (r.nonmanifold_vertices, "non-manifold vertices"),
        (r.inconsistent_edges, "inconsistently oriented edges"),
        (r.duplicate_faces, "duplicate faces"),
        (r.zero_area_faces, "zero-area faces"),
        (r.flipped_faces, "flipped faces"),
        (r.faces_without_proxy, "faces without a valid proxy id"),
        (r.unreferenced_vertices, "unreferenced vertices"),
    ];
    for (n, what) in counts {
        if n > 0 {
            p.push(format!("{n} {what}"));
        }
    }
    if nf == 0 {
        p.push("no faces".to_string());
    }
    if let Some(b) = reference.boundary_loops {
        if b != r.boundary_loops {
            p.push(format!("{} boundary loops, expected {b}", r.boundary_loops));
        }
    }
    if let Some(c) = reference.components {
        if c != r.components {
            p.push(format!("{} components, expected {c}", r.components));
        }
    }
    if let Some(v) = reference.signed_volume {
        if r.closed && v != 0.0 && r.signed_volume.signum() != v.signum() {
            p.push(format!(
                "signed volume {:.3e} has the opposite sign of the input's {v:.3e}",
                r.signed_volume
            ));
        }
    }
    r.ok = p.is_empty();
    r.problems = p;
    r
}
