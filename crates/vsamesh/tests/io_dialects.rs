//! Valid files in the dialects real exporters write (`tests/data/ok`, made by
//! `tests/data/malformed/generate.py`): each loads with the exact vertices and faces expected.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;
use vsamesh::geometry::{self, Vec3};
use vsamesh::mesh::io::{read_mesh, read_mesh_bytes, Encoding, Format, LoadedMesh};

fn load(name: &str) -> LoadedMesh {
    let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/ok")).join(name);
    read_mesh(&path).unwrap_or_else(|e| panic!("{e}"))
}

const CUBE: [Vec3; 8] = [
    [0., 0., 0.],
    [1., 0., 0.],
    [1., 1., 0.],
    [0., 1., 0.],
    [0., 0., 1.],
    [1., 0., 1.],
    [1., 1., 1.],
    [0., 1., 1.],
];

/// Every triangle's normal points away from the centre of the unit cube.
fn assert_outward_cube(m: &LoadedMesh) {
    let mesh = &m.mesh;
    let area: f64 = (0..mesh.num_faces()).map(|f| mesh.face_area(f)).sum();
    assert!((area - 6.0).abs() < 1e-12, "area {area}");
    for f in 0..mesh.num_faces() {
        let [a, b, c] = mesh.corners(f);
        let n = geometry::triangle_area_vector(a, b, c);
        let centroid = geometry::scale(geometry::add(geometry::add(a, b), c), 1.0 / 3.0);
        let out = geometry::sub(centroid, [0.5; 3]);
        assert!(geometry::dot(n, out) > 0.0, "face {f} points inward");
    }
}

#[test]
fn ply_big_endian_with_shuffled_extra_properties_and_elements() {
    let m = load("cube_big_endian_extras.ply");
    assert_eq!(m.format, Format::Ply);
    assert_eq!(m.encoding, Encoding::BinaryBigEndian);
    assert_eq!(m.mesh.positions(), &CUBE);
    assert_eq!(m.file_faces, 6);
    assert_eq!(m.mesh.num_faces(), 12);
    assert_eq!(m.source_face, vec![0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5]);
    assert_eq!(m.face_proxy, None);
    assert_outward_cube(&m);
}

#[test]
fn ply_tristrips_with_restart_keep_one_orientation() {
    let m = load("strips.ply");
    assert_eq!(m.mesh.num_vertices(), 6);
    assert_eq!(
        m.mesh.triangles(),
        &[[3, 0, 4], [4, 0, 1], [4, 1, 5], [5, 1, 2], [0, 1, 3]]
    );
    assert_eq!(m.file_faces, 5);
    assert_eq!(m.source_face, vec![0, 1, 2, 3, 4]);
    for f in 0..m.mesh.num_faces() {
        let [a, b, c] = m.mesh.corners(f);
        assert!(
            geometry::triangle_area_vector(a, b, c)[2] > 0.0,
            "strip triangle {f}"
        );
    }
}

#[test]
fn ply_ascii_extra_elements_vertex_index_and_proxy() {
    let m = load("extra_elements.ply");
    assert_eq!(m.encoding, Encoding::Ascii);
    assert_eq!(m.mesh.num_vertices(), 5);
    assert_eq!(m.mesh.triangles(), &[[0, 1, 2], [0, 2, 3], [0, 1, 4]]);
    assert_eq!(m.source_face, vec![0, 0, 1]);
    assert_eq!(m.face_proxy, Some(vec![7, 2]));
    assert_eq!(m.triangle_proxies(), Some(vec![7, 7, 2]));
}

#[test]
fn off_variants() {
    let m = load("colored.off");
    assert_eq!(m.mesh.num_vertices(), 5);
    assert_eq!(m.file_faces, 2);
    assert_eq!(m.source_face, vec![0, 0, 1, 1, 1]);
    // square + (square + roof triangle of area 1/4)
    assert!((m.mesh.area() - 2.25).abs() < 1e-12);
    assert_eq!(m.mesh.positions()[4], [0.5, 1.5, 0.0]);

    for name in ["normals_sameline.off", "headerless.off"] {
        let m = load(name);
        assert_eq!(m.mesh.triangles(), &[[0, 1, 2]], "{name}");
        assert_eq!(m.mesh.positions()[1], [1.0, 0.0, 0.0], "{name}");
    }
}

#[test]
fn obj_slashes_negative_indices_and_non_convex_polygon() {
    let m = load("dialect.obj");
    assert_eq!(m.mesh.num_vertices(), 8);
    assert_eq!(m.file_faces, 2);
    assert_eq!(m.mesh.num_faces(), 4 + 2);
    assert_eq!(m.source_face, vec![0, 0, 0, 0, 1, 1]);
    // the L-shaped hexagon (area 3) must not be fanned across its notch
    let l_area: f64 = (0..4).map(|f| m.mesh.face_area(f)).sum();
    assert!((l_area - 3.0).abs() < 1e-12, "L area {l_area}");
    for f in 0..m.mesh.num_faces() {
        let [a, b, c] = m.mesh.corners(f);
        assert!(
            geometry::triangle_area_vector(a, b, c)[2] > 0.0,
            "triangle {f} flipped"
        );
    }
    // `f -7 -2 -1 3/2` after 8 vertices is the quad 2 7 8 3 (1-based)
    let quad: Vec<u32> = m.mesh.triangles()[4..].iter().flatten().copied().collect();
    for v in [1, 6, 7, 2] {
        assert!(quad.contains(&v), "quad uses vertex {v}: {quad:?}");
    }
}

#[test]
fn obj_with_bom_and_crlf() {
    let m = load("bom_crlf.obj");
    assert_eq!(m.mesh.triangles(), &[[0, 1, 2]]);
    assert_eq!(m.mesh.positions()[2], [0.0, 1.0, 0.0]);
}

#[test]
fn stl_ascii_and_binary_with_solid_header_weld_to_the_cube() {
    for (name, enc) in [
        ("cube_ascii.stl", Encoding::Ascii),
        ("cube_solid_header.stl", Encoding::BinaryLittleEndian),
    ] {
        let m = load(name);
        assert_eq!(m.encoding, enc, "{name}");
        assert_eq!(m.mesh.num_vertices(), 8, "{name}");
        assert_eq!(m.file_vertices, 36, "{name}");
        assert_eq!(m.welded_vertices, 28, "{name}");
        assert_eq!(m.file_faces, 12, "{name}");
        assert_outward_cube(&m);
    }
}

#[test]
fn repeated_index_faces_are_kept_and_short_faces_skipped() {
    let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2\nf 1 2\nf 1 2 3\n";
    let m = read_mesh_bytes(obj, Some(Format::Obj), "mem.obj").unwrap();
    assert_eq!(m.mesh.triangles(), &[[0, 1, 1], [0, 1, 2]]);
    assert_eq!(m.file_faces, 3);
    assert_eq!(m.skipped_faces, 1);
    assert_eq!(m.source_face, vec![0, 2]);
}

#[test]
fn stl_welds_negative_zero_with_zero() {
    let stl =
        b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n\
endloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex -0.0 0 0\nvertex 0 -1 0\nvertex 1 0 0\n\
endloop\nendfacet\nendsolid t\n";
    let m = read_mesh_bytes(stl, Some(Format::Stl), "mem.stl").unwrap();
    assert_eq!(m.mesh.num_vertices(), 4);
    assert_eq!(m.welded_vertices, 2);
    assert_eq!(m.mesh.triangles(), &[[0, 1, 2], [0, 3, 1]]);
}

/// ASCII STL read in one pass per `vertex` line or token by token across lines (coordinates
/// split over lines, a NaN normal, CRLF ends, long decimals) gives the same mesh; a bad normal
/// or coordinate is still the error it was.
#[test]
fn stl_ascii_line_layouts_read_alike() {
    let one = "solid t\nfacet normal 0 0 1\nouter loop\nvertex -0.050337500870227814 0 0\n\
vertex 1 0 0\nvertex 0 1.00000000000000011102230246251565 0\nendloop\nendfacet\nendsolid t\n";
    let split = "solid t\nfacet normal nan 0\n1 outer loop vertex\n-0.050337500870227814\n0 0\n\
vertex 1\n0 0 vertex 0 1.00000000000000011102230246251565\n0\nendloop endfacet\nendsolid t\n";
    let crlf = one.replace('\n', "\r\n");
    let read = |s: &str| read_mesh_bytes(s.as_bytes(), Some(Format::Stl), "mem.stl").unwrap();
    let want = read(one);
    assert_eq!(want.mesh.positions()[0][0], -0.050337500870227814);
    let long: f64 = "1.00000000000000011102230246251565".parse().unwrap();
    assert_eq!(want.mesh.positions()[2][1].to_bits(), long.to_bits());
    for other in [split, crlf.as_str()] {
        let got = read(other);
        assert_eq!(got.mesh.positions(), want.mesh.positions(), "{other:?}");
        assert_eq!(got.mesh.triangles(), want.mesh.triangles(), "{other:?}");
    }
    for (bad, what) in [
        (
            one.replace("normal 0 0 1", "normal 0 x 1"),
            "a normal component",
        ),
        (one.replace("vertex 1 0 0", "vertex 1 0 0x"), "a coordinate"),
    ] {
        let err = read_mesh_bytes(bad.as_bytes(), Some(Format::Stl), "mem.stl").unwrap_err();
        assert!(err.to_string().contains(what), "{err}");
        assert_eq!(
            err.location().and_then(|l| l.line),
            Some(if what == "a coordinate" { 5 } else { 2 })
        );
    }
}

#[test]
fn format_from_extension_is_case_insensitive_and_content_is_sniffed() {
    assert_eq!(Format::from_path(Path::new("a/B.PlY")), Some(Format::Ply));
    assert_eq!(Format::from_path(Path::new("x.Obj")), Some(Format::Obj));
    assert_eq!(Format::from_path(Path::new("noext")), None);
    let ok = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/ok"));
    for (name, f) in [
        ("cube_big_endian_extras.ply", Format::Ply),
        ("colored.off", Format::Off),
        ("dialect.obj", Format::Obj),
        ("cube_ascii.stl", Format::Stl),
        ("cube_solid_header.stl", Format::Stl),
    ] {
        let bytes = std::fs::read(ok.join(name)).unwrap();
        assert_eq!(Format::sniff(&bytes), Some(f), "{name}");
        let m = read_mesh_bytes(&bytes, None, name).unwrap();
        assert_eq!(m.format, f);
    }
}

/// An ASCII PLY grid of `n × n` vertices (two triangles per cell), over 1 MB for n ≥ 150: the
/// size at which its body is read in parallel chunks.
fn grid_ply(n: usize) -> String {
    let mut s = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        n * n,
        2 * (n - 1) * (n - 1)
    );
    for i in 0..n * n {
        let (x, y) = (i % n, i / n);
        s += &format!(
            "{} {} {}\n",
            x as f64 * 0.0137,
            y as f64 * -0.0291,
            (x * y) as f64 * 1e-5
        );
    }
    for y in 0..n - 1 {
        for x in 0..n - 1 {
            let a = y * n + x;
            s += &format!(
                "3 {} {} {}\n3 {} {} {}\n",
                a,
                a + 1,
                a + n,
                a + 1,
                a + n + 1,
                a + n
            );
        }
    }
    s
}

/// Reads `text` as `format` on a pool of `threads` threads.
fn read_on(
    threads: usize,
    text: &str,
    format: Format,
) -> Result<LoadedMesh, vsamesh::mesh::io::IoError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| read_mesh_bytes(text.as_bytes(), Some(format), "grid"))
}

/// `base` with the line starting after byte `at` (moved to the next line start) replaced.
fn replace_line(base: &str, at: usize, with: &str) -> String {
    let start = at + base[at..].find('\n').unwrap() + 1;
    let end = start + base[start..].find('\n').unwrap();
    format!("{}{with}{}", &base[..start], &base[end..])
}

/// Every variant reads alike (same mesh, or same error message) on 1, 2, 3, 4 and 7 threads.
fn assert_threads_agree(variants: &[String], format: Format) {
    for text in variants {
        let one = read_on(1, text, format);
        for threads in [2, 3, 4, 7] {
            match (&one, &read_on(threads, text, format)) {
                (Ok(a), Ok(b)) => assert_eq!(a, b, "{threads} threads"),
                (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
                (a, b) => panic!("{threads} threads: {a:?} against {b:?}"),
            }
        }
    }
}

/// The OFF body read in parallel chunks gives what one thread reads: plain, CRLF, no final
/// newline, and the files the chunks cannot take whole (comments, a blank line, a bad index,
/// a short face, data after the faces) give the one-thread result or error.
#[test]
fn off_parallel_chunks_read_like_one_thread() {
    let ply = grid_ply(160);
    let body = &ply[ply.find("end_header\n").unwrap() + 11..];
    let base = format!("OFF\n{} {} 0\n{body}", 160 * 160, 2 * 159 * 159);
    assert!(base.len() > 1 << 20);
    let mut variants = vec![
        base.clone(),
        base.replace('\n', "\r\n"),
        base.trim_end().to_owned(),
        format!("{base}# the end\n"),
        format!("{base}\n\n"),
        format!("{base}3 0 1 2\n"),
    ];
    for (at, with) in [
        (base.len() / 7, "0.5 0.25 1 # a comment"),
        (base.len() / 7, ""),
        (base.len() / 7, "0.5 0.25"),
        (base.len() * 3 / 5, "3 0 1 99999999"),
        (base.len() * 3 / 5, "3 0 1"),
        (base.len() * 3 / 5, "3 0 1 2 255 0 0"),
        (base.len() * 3 / 5, "# a face less"),
    ] {
        variants.push(replace_line(&base, at, with));
    }
    assert_threads_agree(&variants, Format::Off);
    assert_eq!(
        read_on(2, &base, Format::Off).unwrap().file_faces,
        2 * 159 * 159
    );
}

/// The ASCII PLY body read in parallel chunks gives what one thread reads, on any number of
/// threads (chunk cuts at different lines), with CRLF line ends, without a final newline;
/// files the chunks cannot take whole (a blank line, a bad index, a short line, data after the
/// last element, a signed index) give the one-thread result or error.
#[test]
fn ply_ascii_parallel_chunks_read_like_one_thread() {
    let base = grid_ply(160);
    assert!(base.len() > 1 << 20);
    let mut variants = vec![
        base.clone(),
        base.replace('\n', "\r\n"),
        base.trim_end().to_owned(),
        format!("{base}3 0 1 2\n"),
        format!("{base}\n\n"),
    ];
    // a face line changed in the middle (a chunk cut falls near it on 2 threads)
    for bad in [
        "3 0 1 99999999",
        "3 0 1",
        "",
        "3 +0 1 2",
        "3 0 1 2 7",
        "4 0 1 2 3",
    ] {
        variants.push(replace_line(&base, base.len() / 2, bad));
    }
    variants.push(replace_line(&base, base.len() / 9, "0.5 nan 1"));
    assert_threads_agree(&variants, Format::Ply);
    assert_eq!(
        read_on(2, &base, Format::Ply).unwrap().file_faces,
        2 * 159 * 159
    );
}
