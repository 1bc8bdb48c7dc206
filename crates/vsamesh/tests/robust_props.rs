//! Property tests of robustness (issue 6):
//! * random truncations and byte flips of valid OBJ, OFF, PLY (ASCII, binary both byte
//!   orders) and STL (ASCII, binary) files of random meshes never panic; each either loads a
//!   consistent mesh or returns a typed error naming the file, and a truncated file with
//!   declared counts never loads with fewer faces than declared;
//! * random valid-but-messy meshes (soups, duplicate faces, fins, flipped faces, zero-area faces,
//!   repeated-index faces, isolated vertices, several components, shuffled faces) go through
//!   repair → partition → meshing without a panic or a NaN; the meshing of a repaired result
//!   that is closed, manifold and consistently oriented validates, and every meshing error is
//!   one of the documented input limitations.
//!
//! `PROPTEST_CASES=N` sets the number of cases (default 256 per property), `PROPTEST_RNG_SEED`
//! the seed (default fixed).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use proptest::prelude::*;
use proptest::test_runner::{RngSeed, TestRunner};
use vsamesh::mesh::io::{
    read_mesh_bytes, write_mesh_to, Encoding, FaceOutput, Format, WriteOptions,
};
use vsamesh::mesh::repair::{repair, RepairError, RepairOptions};
use vsamesh::mesh::stats::MeshInfo;
use vsamesh::mesh::{PolyMesh, TriMesh};
use vsamesh::meshing::{extract_mesh, MeshingError, MeshingOptions};
use vsamesh::{shapes, ApproxError, MetricKind, PartitionOptions};

/// `PROPTEST_CASES` cases (default 256) from a fixed seed, so that the suite is reproducible
/// (`PROPTEST_RNG_SEED=N` explores other cases).
fn config() -> ProptestConfig {
    let mut c = ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(256),
    );
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        c.rng_seed = RngSeed::Fixed(0x7a5e_11e5);
    }
    c
}

// ---------------------------------------------------------------------------------------------
// malformed files

/// The encodings a file can be written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum FileKind {
    Obj,
    Off,
    PlyAscii,
    PlyLe,
    PlyBe,
    StlAscii,
    StlBinary,
}

const KINDS: [FileKind; 7] = [
    FileKind::Obj,
    FileKind::Off,
    FileKind::PlyAscii,
    FileKind::PlyLe,
    FileKind::PlyBe,
    FileKind::StlAscii,
    FileKind::StlBinary,
];

impl FileKind {
    fn format(self) -> Format {
        match self {
            FileKind::Obj => Format::Obj,
            FileKind::Off => Format::Off,
            FileKind::PlyAscii | FileKind::PlyLe | FileKind::PlyBe => Format::Ply,
            FileKind::StlAscii | FileKind::StlBinary => Format::Stl,
        }
    }

    /// Whether the file declares its counts, so that losing data must be an error.
    fn counted(self) -> bool {
        !matches!(self, FileKind::Obj | FileKind::StlAscii)
    }
}

/// A small random polygon mesh: positions on a coarse lattice (so some coincide) and faces of
/// 3 to 6 vertices, indices anywhere (repeats allowed: the readers keep them).
fn poly_mesh() -> impl Strategy<Value = PolyMesh> {
    (3usize..16).prop_flat_map(|nv| {
        (
            prop::collection::vec(prop::array::uniform3(-4i32..5), nv),
            prop::collection::vec(prop::collection::vec(0..nv as u32, 3..7), 1..12),
            any::<bool>(),
        )
            .prop_map(|(p, faces, labelled)| {
                let positions = p
                    .iter()
                    .map(|c| c.map(|x| f64::from(x) * 0.25 + 0.125))
                    .collect();
                let mut indices = Vec::new();
                let mut offsets = vec![0u32];
                for f in &faces {
                    indices.extend_from_slice(f);
                    offsets.push(indices.len() as u32);
                }
                let face_proxy = labelled.then(|| (0..faces.len() as u32).map(|f| f % 3).collect());
                PolyMesh {
                    positions,
                    indices,
                    offsets,
                    face_proxy,
                }
            })
    })
}

fn stl_ascii(tris: &[[f64; 9]]) -> Vec<u8> {
    let mut s = String::from("solid random\n");
    for t in tris {
        s.push_str("facet normal 0 0 1\n outer loop\n");
        for c in t.chunks(3) {
            s.push_str(&format!("  vertex {:e} {:e} {:e}\n", c[0], c[1], c[2]));
        }
        s.push_str(" endloop\nendfacet\n");
    }
    s.push_str("endsolid random\n");
    s.into_bytes()
}

fn stl_binary(tris: &[[f64; 9]]) -> Vec<u8> {
    let mut b = vec![b' '; 80];
    b[..6].copy_from_slice(b"binary");
    b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        for x in [0.0f32, 0.0, 1.0] {
            b.extend_from_slice(&x.to_le_bytes());
        }
        for &x in t {
            b.extend_from_slice(&(x as f32).to_le_bytes());
        }
        b.extend_from_slice(&[0, 0]);
    }
    b
}

/// `mesh` as a valid file of `kind`, and its number of faces as the file counts them.
fn write(mesh: &PolyMesh, kind: FileKind) -> (Vec<u8>, usize) {
    let mut bytes = Vec::new();
    let ply = |e| {
        let mut write = WriteOptions::default();
        write.ply_encoding = e;
        // the polygons as generated (by default mixed sizes become triangles)
        write.faces = FaceOutput::Polygons;
        write
    };
    let (tris, _) = mesh.fan_triangles();
    let soup: Vec<[f64; 9]> = tris
        .iter()
        .map(|t| {
            let mut c = [0.0; 9];
            for (i, &v) in t.iter().enumerate() {
                c[3 * i..3 * i + 3].copy_from_slice(&mesh.positions[v as usize]);
            }
            c
        })
        .collect();
    match kind {
        FileKind::Obj => write_mesh_to(&mut bytes, mesh, Format::Obj, &WriteOptions::default()),
        FileKind::Off => write_mesh_to(&mut bytes, mesh, Format::Off, &WriteOptions::default()),
        FileKind::PlyAscii => write_mesh_to(&mut bytes, mesh, Format::Ply, &ply(Encoding::Ascii)),
        FileKind::PlyLe => write_mesh_to(
            &mut bytes,
            mesh,
            Format::Ply,
            &ply(Encoding::BinaryLittleEndian),
        ),
        FileKind::PlyBe => write_mesh_to(
            &mut bytes,
            mesh,
            Format::Ply,
            &ply(Encoding::BinaryBigEndian),
        ),
        FileKind::StlAscii => return (stl_ascii(&soup), soup.len()),
        FileKind::StlBinary => return (stl_binary(&soup), soup.len()),
    }
    .unwrap();
    (bytes, mesh.num_faces())
}

/// Reads `bytes`; on success checks the mesh against its report, on failure that the error
/// names the file. Returns the number of faces in the file when it loads.
fn load(bytes: &[u8], format: Option<Format>) -> Option<usize> {
    match read_mesh_bytes(bytes, format, "mutated.bin") {
        Ok(m) => {
            let mesh = &m.mesh;
            assert_eq!(m.source_face.len(), mesh.num_faces());
            assert!(m.source_face.iter().all(|&f| (f as usize) < m.file_faces));
            assert!(mesh.positions().iter().flatten().all(|c| c.is_finite()));
            let nv = mesh.num_vertices() as u32;
            assert!(mesh.triangles().iter().flatten().all(|&v| v < nv));
            Some(m.file_faces)
        }
        Err(e) => {
            assert_eq!(e.file(), "mutated.bin");
            let msg = e.to_string();
            assert!(msg.starts_with("mutated.bin"), "{msg}");
            None
        }
    }
}

#[test]
fn every_written_file_loads_before_mutation() {
    // the properties below mutate these files: make sure the originals are valid
    let cube = shapes::cube(1);
    let poly = PolyMesh::from_triangles(cube.positions().to_vec(), cube.triangles(), None);
    for kind in KINDS {
        let (bytes, faces) = write(&poly, kind);
        assert_eq!(load(&bytes, Some(kind.format())), Some(faces), "{kind:?}");
        assert_eq!(load(&bytes, None), Some(faces), "{kind:?} sniffed");
    }
}

proptest! {
    #![proptest_config(config())]

    /// Cutting a valid file anywhere never panics; a file that declares its counts never loads
    /// with fewer faces once cut, and a binary one never loads at all.
    #[test]
    fn truncated_files_load_whole_or_fail(
        mesh in poly_mesh(),
        kind in prop::sample::select(KINDS.to_vec()),
        cut in any::<prop::sample::Index>(),
    ) {
        let (bytes, faces) = write(&mesh, kind);
        let Some(loaded) = load(&bytes, Some(kind.format())) else {
            // the reader rejects this mesh as such (e.g. every polygon degenerate in STL):
            // nothing to truncate
            return Ok(());
        };
        prop_assert_eq!(loaded, faces);
        let cut = cut.index(bytes.len());
        let short = &bytes[..cut];
        let got = load(short, Some(kind.format()));
        load(short, None);
        if let Some(f) = got {
            prop_assert!(f <= faces, "{:?}: {} faces from a cut file of {}", kind, f, faces);
            if kind.counted() {
                prop_assert_eq!(f, faces, "{:?}: a cut file lost faces silently", kind);
            }
            if matches!(kind, FileKind::PlyLe | FileKind::PlyBe | FileKind::StlBinary) {
                prop_assert!(false, "{:?}: binary file cut at {} of {} loaded", kind, cut, bytes.len());
            }
        }
    }

    /// Flipping random bits or overwriting random bytes of a valid file never panics: it loads
    /// a consistent mesh or fails with an error naming the file.
    #[test]
    fn flipped_bytes_never_panic(
        mesh in poly_mesh(),
        kind in prop::sample::select(KINDS.to_vec()),
        flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>(), any::<bool>()), 1..6),
    ) {
        let (mut bytes, _) = write(&mesh, kind);
        for (at, b, xor) in flips {
            let i = at.index(bytes.len());
            if xor {
                bytes[i] ^= b | 1;
            } else {
                bytes[i] = b;
            }
        }
        load(&bytes, Some(kind.format()));
        load(&bytes, None);
    }
}

// ---------------------------------------------------------------------------------------------
// messy meshes through the pipeline

/// A clean base shape.
#[derive(Debug, Clone)]
enum Base {
    Cube(usize),
    Sphere(usize),
    Torus(usize, usize),
    Grid(usize),
    Cylinder(usize, usize),
}

impl Base {
    fn mesh(&self) -> TriMesh {
        match *self {
            Base::Cube(n) => shapes::cube(n),
            Base::Sphere(l) => shapes::icosphere(l),
            Base::Torus(u, v) => shapes::torus(1.0, 0.4, u, v),
            Base::Grid(n) => shapes::grid(n),
            Base::Cylinder(u, v) => shapes::open_cylinder(1.0, 1.5, u, v),
        }
    }
}

fn base() -> impl Strategy<Value = Base> {
    prop_oneof![
        (1usize..4).prop_map(Base::Cube),
        (0usize..2).prop_map(Base::Sphere),
        (5usize..9, 3usize..6).prop_map(|(u, v)| Base::Torus(u, v)),
        (1usize..5).prop_map(Base::Grid),
        (3usize..8, 1usize..4).prop_map(|(u, v)| Base::Cylinder(u, v)),
    ]
}

/// A defect applied to a face (index taken modulo the face count).
#[derive(Debug, Clone)]
enum Mess {
    /// Give the face its own copies of its corners (a triangle soup locally).
    Unweld(usize),
    /// Add a copy of the face, reversed or not.
    Duplicate(usize, bool),
    /// Add a triangle on the face's first edge towards a new vertex (a non-manifold fin).
    Fin(usize),
    /// Reverse the face.
    Flip(usize),
    /// Move the face's third corner onto the midpoint of the first two: a zero-area face in a
    /// still closed, manifold surface.
    Flatten(usize),
    /// Add a face repeating one of the face's vertices.
    Repeat(usize),
    /// Add a zero-area face over the first edge and its midpoint.
    Sliver(usize),
    /// Add a vertex no face uses.
    Isolated,
}

fn mess() -> impl Strategy<Value = Mess> {
    let f = any::<usize>();
    prop_oneof![
        f.prop_map(Mess::Unweld),
        (f, any::<bool>()).prop_map(|(f, r)| Mess::Duplicate(f, r)),
        f.prop_map(Mess::Fin),
        f.prop_map(Mess::Flip),
        f.prop_map(Mess::Flatten),
        f.prop_map(Mess::Repeat),
        f.prop_map(Mess::Sliver),
        Just(Mess::Isolated),
    ]
}

fn messy(bases: &[Base], messes: &[Mess], shuffle: u64) -> TriMesh {
    let parts: Vec<TriMesh> = bases
        .iter()
        .enumerate()
        .map(|(i, b)| shapes::translated(&b.mesh(), [4.0 * i as f64, 0.0, 0.0]))
        .collect();
    let (mut p, mut t) = shapes::concat(&parts).into_parts();
    let mid = |a: [f64; 3], b: [f64; 3]| {
        [
            0.5 * (a[0] + b[0]),
            0.5 * (a[1] + b[1]),
            0.5 * (a[2] + b[2]),
        ]
    };
    for m in messes {
        let n = t.len();
        match *m {
            Mess::Unweld(f) => {
                let f = f % n;
                for c in 0..3 {
                    p.push(p[t[f][c] as usize]);
                    t[f][c] = (p.len() - 1) as u32;
                }
            }
            Mess::Duplicate(f, reversed) => {
                let mut d = t[f % n];
                if reversed {
                    d.swap(1, 2);
                }
                t.push(d);
            }
            Mess::Fin(f) => {
                let [a, b, c] = t[f % n].map(|v| p[v as usize]);
                let m = mid(a, b);
                let away = [
                    2.0 * m[0] - c[0],
                    2.0 * m[1] - c[1] + 0.3,
                    2.0 * m[2] - c[2],
                ];
                p.push(away);
                let [a, b, _] = t[f % n];
                t.push([a, b, (p.len() - 1) as u32]);
            }
            Mess::Flip(f) => t[f % n].swap(1, 2),
            Mess::Flatten(f) => {
                let [a, b, c] = t[f % n];
                p[c as usize] = mid(p[a as usize], p[b as usize]);
            }
            Mess::Repeat(f) => {
                let [a, b, _] = t[f % n];
                t.push([a, a, b]);
            }
            Mess::Sliver(f) => {
                let [a, b, _] = t[f % n];
                p.push(mid(p[a as usize], p[b as usize]));
                t.push([a, (p.len() - 1) as u32, b]);
            }
            Mess::Isolated => p.push([9.0, 9.0, 9.0]),
        }
    }
    // deterministic shuffle of the face order (xorshift)
    let mut s = shuffle | 1;
    for i in (1..t.len()).rev() {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        t.swap(i, (s % (i as u64 + 1)) as usize);
    }
    TriMesh::new(p, t).unwrap()
}

/// Repairs, partitions and meshes `mesh`; panics on a panic, NaN or undocumented error, and on
/// an invalid meshing unless the repaired mesh has zero-area faces and `with_zero_area` is off.
fn pipeline(mesh: &TriMesh, k: usize, metric: MetricKind, raise_k: bool, with_zero_area: bool) {
    let repaired = match repair(mesh, &RepairOptions::default()) {
        Ok(r) => r,
        // flattened faces can weld onto each other until nothing is left: a documented error
        Err(RepairError::AllFacesDegenerate { .. }) => return,
        Err(e) => panic!("unexpected repair error: {e}"),
    };
    let m = &repaired.mesh;
    let info = MeshInfo::compute(m);
    assert!(info.is_manifold(), "repair output is manifold");
    assert!(info.consistently_oriented, "repair output is oriented");
    let mut options = PartitionOptions::default();
    options.model.metric = metric;
    options.k = Some(k);
    options.raise_k = raise_k;
    options.iterations = 4;
    let (partition, _) = match vsamesh::partition(m, &options) {
        Ok(r) => r,
        Err(ApproxError::KExceedsFaces { .. }) => {
            assert!(k > m.num_faces());
            return;
        }
        Err(ApproxError::KBelowComponents { .. }) => {
            assert!(!raise_k && k < info.components);
            return;
        }
        Err(e) => panic!("unexpected partition error: {e}"),
    };
    let k = partition.proxies.len();
    assert!(!partition.error.is_nan(), "{metric}: NaN distortion");
    for p in &partition.proxies {
        assert!(
            p.center.iter().chain(&p.normal).all(|c| c.is_finite()),
            "{metric}: proxy not finite: {p:?}"
        );
    }
    match extract_mesh(
        m,
        &partition.labels,
        &partition.proxies,
        &MeshingOptions::default(),
    ) {
        Ok(out) => {
            let v = &out.validation;
            assert_eq!(v.ok, v.problems.is_empty(), "{:?}", v.problems);
            if with_zero_area || info.zero_area_faces == 0 {
                assert!(
                    v.ok,
                    "k = {k}, {metric}: invalid meshing of a repaired mesh ({}, {} zero-area \
                     faces): {:?}",
                    if info.closed { "closed" } else { "open" },
                    info.zero_area_faces,
                    v.problems
                );
            }
        }
        Err(MeshingError::ClosedRegion { .. }) => {}
        Err(e) => panic!("k = {k}, {metric}: unexpected meshing error: {e}"),
    }
}

proptest! {
    #![proptest_config(config())]

    /// Messy meshes: repair, partition (k from 1 to 24, either metric) and meshing never panic
    /// or produce NaN, and every error is a documented one; the repaired mesh is manifold and
    /// oriented, and its meshing validates — unless it has zero-area faces, the known defect
    /// that `messy_meshes_with_zero_area_faces_mesh_validly` pins.
    #[test]
    fn messy_meshes_through_the_pipeline(
        bases in prop::collection::vec(base(), 1..4),
        messes in prop::collection::vec(mess(), 0..10),
        shuffle in any::<u64>(),
        k in 1usize..25,
        l2 in any::<bool>(),
        raise_k in any::<bool>(),
    ) {
        let metric = if l2 { MetricKind::L2 } else { MetricKind::L21 };
        pipeline(&messy(&bases, &messes, shuffle), k, metric, raise_k, false);
    }
}

/// Former meshing defects (found by this suite): the minimal inputs under
/// `tests/data/fuzz-regressions/known-meshing/` (README there), each meshed at the k and metric
/// its name gives, must mesh validly.
#[test]
fn known_meshing_defects_are_fixed() {
    let dir = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/fuzz-regressions/known-meshing"
    );
    let mut failures = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_none_or(|x| x != "off") {
            continue;
        }
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        let parts: Vec<&str> = stem.split('_').collect();
        let k: usize = parts[1].trim_start_matches('k').parse().unwrap();
        let metric: MetricKind = parts[2].parse().unwrap();
        let mesh = vsamesh::mesh::io::read_mesh(&path).unwrap().mesh;
        if let Err(e) = std::panic::catch_unwind(|| pipeline(&mesh, k, metric, true, true)) {
            let msg = e.downcast_ref::<String>().cloned().unwrap_or_default();
            failures.push(format!("{stem}: {msg}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Zero-area input faces never reach the output (a sliver that repair cuts off a non-manifold
/// edge becomes a zero-area component; a flattened face in a closed surface whose corners all
/// become anchors): the random version of the files above. (Known limit, found with
/// `PROPTEST_CASES=400`: a boundary vertex of an open cylinder moved onto the middle of an edge
/// of the other boundary loop pinches the surface there; the zero-area face that keeps the two
/// loops apart cannot go, and the validator rejects the output: exit 5, "1 zero-area faces".)
#[test]
fn messy_meshes_with_zero_area_faces_mesh_validly() {
    let mut runner = TestRunner::new(config());
    let strategy = (
        prop::collection::vec(base(), 1..4),
        prop::collection::vec(mess(), 1..10),
        any::<u64>(),
        1usize..25,
        any::<bool>(),
    );
    runner
        .run(&strategy, |(bases, messes, shuffle, k, l2)| {
            let metric = if l2 { MetricKind::L2 } else { MetricKind::L21 };
            pipeline(&messy(&bases, &messes, shuffle), k, metric, true, true);
            Ok(())
        })
        .unwrap();
}
