//! Property test: random byte mutations of valid files never panic, and whatever loads is a
//! consistent mesh. (Coverage-guided fuzzing of the same entry point, `read_mesh_bytes`, is
//! issue 6's fuzz target.)
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use proptest::prelude::*;
use vsamesh::mesh::io::{
    read_mesh_bytes, write_mesh_to, Encoding, FaceOutput, Format, WriteOptions,
};
use vsamesh::mesh::PolyMesh;
use vsamesh::shapes;

/// Valid seeds: the dialect samples plus our own writers' output.
fn seeds() -> Vec<(Format, Vec<u8>)> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/ok");
    let mut out: Vec<(Format, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| {
            let path = e.unwrap().path();
            let format = Format::from_path(&path)?;
            Some((format, std::fs::read(&path).unwrap()))
        })
        .collect();
    let cube = shapes::cube(1);
    let labels: Vec<u32> = (0..cube.num_faces() as u32).map(|f| f / 2).collect();
    let poly = PolyMesh::from_triangles(cube.positions().to_vec(), cube.triangles(), Some(labels));
    for (format, enc) in [
        (Format::Obj, Encoding::Ascii),
        (Format::Off, Encoding::Ascii),
        (Format::Ply, Encoding::Ascii),
        (Format::Ply, Encoding::BinaryLittleEndian),
        (Format::Ply, Encoding::BinaryBigEndian),
    ] {
        let mut bytes = Vec::new();
        let mut options = WriteOptions::default();
        options.ply_encoding = enc;
        options.faces = FaceOutput::Polygons;
        write_mesh_to(&mut bytes, &poly, format, &options).unwrap();
        out.push((format, bytes));
    }
    out.sort_by(|a, b| a.1.cmp(&b.1));
    out
}

/// Tokens that hit parser edge cases when spliced in.
const NASTY: &[&[u8]] = &[
    b"4294967295",
    b"-1",
    b"-2147483648",
    b"99999999999999999999",
    b"nan",
    b"1e999",
    b"\n",
    b"\r\n",
    b"#",
    b"/",
    b" ",
    b"\0",
    b"\xff\xff\xff\xff",
    b"end_header\n",
    b"element vertex 1000000000\n",
    b"property list uint int vertex_indices\n",
    b"solid ",
    b"endsolid",
    b"facet normal",
    b"OFF",
    b"f 1 2 3 4 5 6 7 8",
];

#[derive(Debug, Clone)]
enum Mutation {
    Set(usize, u8),
    Flip(usize, u8),
    Delete(usize, usize),
    Insert(usize, usize),
    Truncate(usize),
    Duplicate(usize, usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Set(i, b)),
        (any::<usize>(), 0u8..8).prop_map(|(i, b)| Mutation::Flip(i, b)),
        (any::<usize>(), 1usize..16).prop_map(|(i, n)| Mutation::Delete(i, n)),
        (any::<usize>(), 0..NASTY.len()).prop_map(|(i, k)| Mutation::Insert(i, k)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), 1usize..64, any::<usize>())
            .prop_map(|(i, n, j)| Mutation::Duplicate(i, n, j)),
    ]
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    let len = bytes.len().max(1);
    match *m {
        Mutation::Set(i, b) => {
            if let Some(x) = bytes.get_mut(i % len) {
                *x = b;
            }
        }
        Mutation::Flip(i, bit) => {
            if let Some(x) = bytes.get_mut(i % len) {
                *x ^= 1 << bit;
            }
        }
        Mutation::Delete(i, n) => {
            let i = i % len;
            let end = (i + n).min(bytes.len());
            if i < end {
                bytes.drain(i..end);
            }
        }
        Mutation::Insert(i, k) => {
            let i = i % (bytes.len() + 1);
            bytes.splice(i..i, NASTY[k].iter().copied());
        }
        Mutation::Truncate(i) => bytes.truncate(i % len),
        Mutation::Duplicate(i, n, j) => {
            let i = i % len;
            let end = (i + n).min(bytes.len());
            let chunk: Vec<u8> = bytes.get(i..end).unwrap_or_default().to_vec();
            let j = j % (bytes.len() + 1);
            bytes.splice(j..j, chunk);
        }
    }
}

fn check(bytes: &[u8], format: Option<Format>) {
    if let Ok(m) = read_mesh_bytes(bytes, format, "fuzz") {
        let mesh = &m.mesh;
        assert_eq!(m.source_face.len(), mesh.num_faces());
        assert!(m.source_face.iter().all(|&f| (f as usize) < m.file_faces));
        assert!(m.skipped_faces <= m.file_faces);
        if let Some(p) = &m.face_proxy {
            assert_eq!(p.len(), m.file_faces);
        }
        assert!(mesh.positions().iter().flatten().all(|c| c.is_finite()));
        let nv = mesh.num_vertices() as u32;
        assert!(mesh.triangles().iter().flatten().all(|&v| v < nv));
    }
}

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(768)
}

proptest! {
    // PROPTEST_CASES=100000 for a long run
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn mutated_files_never_panic(
        seed in any::<prop::sample::Index>(),
        mutations in prop::collection::vec(mutation(), 1..8),
    ) {
        let seeds = seeds();
        let (format, mut bytes) = seeds[seed.index(seeds.len())].clone();
        for m in &mutations {
            apply(&mut bytes, m);
        }
        check(&bytes, Some(format));
        check(&bytes, None);
    }

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        for f in [None, Some(Format::Obj), Some(Format::Off), Some(Format::Ply), Some(Format::Stl)] {
            check(&bytes, f);
        }
    }
}
