//! Small procedural test shapes with known answers (closed, manifold, outward-oriented unless
//! said otherwise).
//!
//! The constructors build their arrays themselves, so `TriMesh::new` cannot fail on them: the
//! `expect`s below state that invariant (no user input reaches them).
#![allow(clippy::expect_used)]

use crate::geometry::Vec3;
use crate::mesh::TriMesh;
use std::collections::HashMap;

/// Welds exactly equal positions and builds the mesh (shapes are generated per face).
fn welded(points: Vec<Vec3>, tris: Vec<[u32; 3]>) -> TriMesh {
    let mut index: HashMap<[u64; 3], u32> = HashMap::new();
    let mut positions = Vec::new();
    let mut remap = Vec::with_capacity(points.len());
    for p in points {
        // +0.0 so that -0.0 and 0.0 weld
        let key = p.map(|c| (c + 0.0).to_bits());
        let id = *index.entry(key).or_insert_with(|| {
            positions.push(p);
            (positions.len() - 1) as u32
        });
        remap.push(id);
    }
    let triangles = tris
        .into_iter()
        .map(|t| t.map(|v| remap[v as usize]))
        .collect();
    TriMesh::new(positions, triangles).expect("procedural shapes are valid")
}

/// Axis-aligned box `[0, sx] × [0, sy] × [0, sz]`, each side split into `n × n` squares, two
/// triangles each (`12 n²` faces). Outward normals.
pub fn box_mesh(sx: f64, sy: f64, sz: f64, n: usize) -> TriMesh {
    let n = n.max(1);
    let mut points = Vec::new();
    let mut tris = Vec::new();
    // each side: origin corner, two edge vectors (u × v points outward)
    let sides: [(Vec3, Vec3, Vec3); 6] = [
        ([0.0, 0.0, 0.0], [0.0, sy, 0.0], [sx, 0.0, 0.0]), // z = 0, normal -z
        ([0.0, 0.0, sz], [sx, 0.0, 0.0], [0.0, sy, 0.0]),  // z = sz, +z
        ([0.0, 0.0, 0.0], [sx, 0.0, 0.0], [0.0, 0.0, sz]), // y = 0, -y
        ([0.0, sy, 0.0], [0.0, 0.0, sz], [sx, 0.0, 0.0]),  // y = sy, +y
        ([0.0, 0.0, 0.0], [0.0, 0.0, sz], [0.0, sy, 0.0]), // x = 0, -x
        ([sx, 0.0, 0.0], [0.0, sy, 0.0], [0.0, 0.0, sz]),  // x = sx, +x
    ];
    for (o, u, v) in sides {
        let base = points.len() as u32;
        for i in 0..=n {
            for j in 0..=n {
                let (a, b) = (i as f64 / n as f64, j as f64 / n as f64);
                points.push([
                    o[0] + a * u[0] + b * v[0],
                    o[1] + a * u[1] + b * v[1],
                    o[2] + a * u[2] + b * v[2],
                ]);
            }
        }
        grid_triangles(base, n, &mut tris);
    }
    welded(points, tris)
}

/// Appends the `2 n²` triangles of an `(n + 1) × (n + 1)` vertex grid stored row by row from
/// vertex `base`.
fn grid_triangles(base: u32, n: usize, tris: &mut Vec<[u32; 3]>) {
    let id = |i: usize, j: usize| base + (i * (n + 1) + j) as u32;
    for i in 0..n {
        for j in 0..n {
            tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
}

/// Unit cube `[0,1]³` with `12 n²` faces.
pub fn cube(n: usize) -> TriMesh {
    box_mesh(1.0, 1.0, 1.0, n)
}

/// Flat square `[0,1]² × {0}` split into `n × n` squares (`2 n²` faces), normal +z. Open.
pub fn grid(n: usize) -> TriMesh {
    let n = n.max(1);
    let mut points = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            points.push([i as f64 / n as f64, j as f64 / n as f64, 0.0]);
        }
    }
    let mut tris = Vec::new();
    grid_triangles(0, n, &mut tris);
    welded(points, tris)
}

/// Unit sphere as a subdivided icosahedron: `20 · 4^level` faces.
pub fn icosphere(level: usize) -> TriMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut points: Vec<Vec3> = vec![
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let unit = |p: Vec3| {
        let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        [p[0] / l, p[1] / l, p[2] / l]
    };
    for p in points.iter_mut() {
        *p = unit(*p);
    }
    for _ in 0..level {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::with_capacity(tris.len() * 4);
        let mut midpoint = |a: u32, b: u32, points: &mut Vec<Vec3>| {
            let key = (a.min(b), a.max(b));
            *mid.entry(key).or_insert_with(|| {
                let (p, q) = (points[a as usize], points[b as usize]);
                points.push(unit([
                    (p[0] + q[0]) / 2.0,
                    (p[1] + q[1]) / 2.0,
                    (p[2] + q[2]) / 2.0,
                ]));
                (points.len() - 1) as u32
            })
        };
        for [a, b, c] in tris {
            let ab = midpoint(a, b, &mut points);
            let bc = midpoint(b, c, &mut points);
            let ca = midpoint(c, a, &mut points);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    TriMesh::new(points, tris).expect("procedural shapes are valid")
}

/// Torus around the z axis with radii `major > minor`, `nu × nv` quads (`2 nu nv` faces).
pub fn torus(major: f64, minor: f64, nu: usize, nv: usize) -> TriMesh {
    let (nu, nv) = (nu.max(3), nv.max(3));
    let mut points = Vec::new();
    for i in 0..nu {
        let u = i as f64 / nu as f64 * std::f64::consts::TAU;
        for j in 0..nv {
            let v = j as f64 / nv as f64 * std::f64::consts::TAU;
            let r = major + minor * v.cos();
            points.push([r * u.cos(), r * u.sin(), minor * v.sin()]);
        }
    }
    let id = |i: usize, j: usize| ((i % nu) * nv + (j % nv)) as u32;
    let mut tris = Vec::new();
    for i in 0..nu {
        for j in 0..nv {
            tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    TriMesh::new(points, tris).expect("procedural shapes are valid")
}

/// Open cylinder (no caps) of radius `r` and height `h` around z: `2 nu nv` faces, outward.
pub fn open_cylinder(r: f64, h: f64, nu: usize, nv: usize) -> TriMesh {
    let (nu, nv) = (nu.max(3), nv.max(1));
    let mut points = Vec::new();
    for i in 0..nu {
        let u = i as f64 / nu as f64 * std::f64::consts::TAU;
        for j in 0..=nv {
            points.push([r * u.cos(), r * u.sin(), h * j as f64 / nv as f64]);
        }
    }
    let id = |i: usize, j: usize| ((i % nu) * (nv + 1) + j) as u32;
    let mut tris = Vec::new();
    for i in 0..nu {
        for j in 0..nv {
            tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    TriMesh::new(points, tris).expect("procedural shapes are valid")
}

/// Concatenates meshes (as separate components).
pub fn concat(meshes: &[TriMesh]) -> TriMesh {
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for m in meshes {
        let base = positions.len() as u32;
        positions.extend_from_slice(m.positions());
        triangles.extend(m.triangles().iter().map(|t| t.map(|v| v + base)));
    }
    TriMesh::new(positions, triangles).expect("concatenation of valid meshes is valid")
}

/// Translates a mesh by `d`.
pub fn translated(mesh: &TriMesh, d: Vec3) -> TriMesh {
    let positions = mesh
        .positions()
        .iter()
        .map(|p| [p[0] + d[0], p[1] + d[1], p[2] + d[2]])
        .collect();
    TriMesh::new(positions, mesh.triangles().to_vec()).expect("translation keeps validity")
}
