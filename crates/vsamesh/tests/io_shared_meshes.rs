//! Every mesh of the shared collection loads, with the counts MANIFEST.tsv states.
//!
//! The collection lives in `shared/meshes` beside the repository (`<repo>/../shared/meshes`,
//! or one level further up for a worktree); `VSAMESH_MESHES` overrides the folder. Without it
//! the test prints a note and passes.
//! Run in release mode for the timings (`cargo test --release -p vsamesh --test
//! io_shared_meshes -- --nocapture`).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use std::time::Instant;
use vsamesh::mesh::io::{read_mesh, read_mesh_bytes, write_mesh_to, Format, WriteOptions};
use vsamesh::mesh::PolyMesh;

/// "…, 1796 unique positions …" in the notes of an STL soup.
fn unique_positions(notes: &str) -> Option<usize> {
    let i = notes.find(" unique positions")?;
    notes[..i].rsplit(' ').next()?.parse().ok()
}

#[test]
fn every_shared_mesh_loads_with_the_manifest_counts() {
    let Some(dir) = support::shared_meshes() else {
        return;
    };
    let entries = support::manifest(&dir);
    assert_eq!(entries.len(), 21, "the manifest lists 21 meshes");
    for support::Entry {
        file,
        path,
        vertices,
        faces,
        notes,
        ..
    } in entries
    {
        let t = Instant::now();
        let loaded = read_mesh(&path).unwrap_or_else(|e| panic!("{file}: {e}"));
        let secs = t.elapsed().as_secs_f64();
        let m = &loaded.mesh;
        println!(
            "{file:28} {:?}/{:?} {:>7} V {:>7} F {:>7} T  welded {:>5}  skipped {}  {:.3} s",
            loaded.format,
            loaded.encoding,
            m.num_vertices(),
            loaded.file_faces,
            m.num_faces(),
            loaded.welded_vertices,
            loaded.skipped_faces,
            secs
        );
        assert_eq!(loaded.file_vertices, vertices, "{file}: vertices");
        assert_eq!(loaded.file_faces, faces, "{file}: faces");
        assert_eq!(loaded.source_face.len(), m.num_faces(), "{file}");
        assert!(
            loaded.source_face.windows(2).all(|w| w[0] <= w[1]),
            "{file}: source faces in file order"
        );
        if loaded.format == Format::Stl {
            // STL counts in the manifest are the soup: 3 corners per triangle
            assert_eq!(vertices, 3 * faces, "{file}");
            let unique = unique_positions(&notes).expect("STL notes state unique positions");
            assert_eq!(m.num_vertices(), unique, "{file}: welded vertices");
            assert_eq!(loaded.welded_vertices, vertices - unique, "{file}");
        } else {
            assert_eq!(m.num_vertices(), vertices, "{file}");
            assert_eq!(loaded.welded_vertices, 0, "{file}");
        }
        assert!(m.positions().iter().flatten().all(|c| c.is_finite()));

        // through our writers and back: the same mesh, bit for bit
        let labels: Vec<u32> = loaded.source_face.iter().map(|f| f % 1000).collect();
        let poly = PolyMesh::from_triangles(m.positions().to_vec(), m.triangles(), Some(labels));
        let formats: &[Format] = if m.num_faces() < 100_000 {
            &[Format::Ply, Format::Obj, Format::Off]
        } else {
            &[Format::Ply]
        };
        for &format in formats {
            let mut bytes = Vec::new();
            write_mesh_to(&mut bytes, &poly, format, &WriteOptions::default()).unwrap();
            let back = read_mesh_bytes(&bytes, Some(format), &file).unwrap();
            assert_eq!(&back.mesh, m, "{file} through {format}");
            if format == Format::Ply {
                assert_eq!(back.face_proxy, poly.face_proxy, "{file}");
            }
        }
    }
}
