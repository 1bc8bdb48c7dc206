//! Every writer, read back by our readers: positions bit-exact, polygons and proxy ids kept;
//! writes are atomic.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;
use vsamesh::mesh::io::{
    proxy_color, read_mesh, read_mesh_bytes, write_mesh, write_mesh_to, Encoding, FaceOutput,
    Format, IoError, WriteOptions,
};
use vsamesh::mesh::PolyMesh;
use vsamesh::shapes;

fn scratch(test: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("io_roundtrip_{test}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Awkward coordinates (full-precision randoms, subnormal, huge, negative zero) on a convex
/// pentagon, a square and two triangles; proxies 0, 3, 3, 12.
fn awkward_mesh() -> PolyMesh {
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let mut rnd = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut positions: Vec<[f64; 3]> = (0..5)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / 5.0;
            [a.cos(), a.sin(), 0.1 + 0.2]
        })
        .collect();
    positions.extend([
        [2.0 + rnd(), -rnd(), 1.0 / 3.0],
        [3.0 + rnd(), rnd() * 1e-300, 5e-324],
        [3.0 + rnd(), 1.0 + rnd() * 1e300, -0.0],
        [2.0, 1.0, std::f64::consts::PI * 1e-7],
    ]);
    PolyMesh {
        positions,
        indices: vec![0, 1, 2, 3, 4, 5, 6, 7, 8, 0, 1, 5, 1, 6, 5],
        offsets: vec![0, 5, 9, 12, 15],
        face_proxy: Some(vec![0, 3, 3, 12]),
    }
}

fn bits(p: &[[f64; 3]]) -> Vec<[u64; 3]> {
    p.iter().map(|v| v.map(f64::to_bits)).collect()
}

#[test]
fn every_writer_round_trips_positions_polygons_and_proxies() {
    let dir = scratch("all");
    let mesh = awkward_mesh();
    let (fan, fan_src) = mesh.fan_triangles();
    let cases = [
        ("m.obj", Encoding::Ascii),
        ("m.off", Encoding::Ascii),
        ("m.ply", Encoding::BinaryLittleEndian),
        ("m_ascii.PLY", Encoding::Ascii),
        ("m_be.ply", Encoding::BinaryBigEndian),
    ];
    for (name, enc) in cases {
        let path = dir.join(name);
        let mut options = WriteOptions::default();
        options.ply_encoding = enc;
        // the polygons as they are (by default, a PLY of mixed sizes gets triangles)
        options.faces = FaceOutput::Polygons;
        // both ways of finishing the atomic write
        options.sync = name.ends_with(".obj");
        let format = write_mesh(&path, &mesh, &options).unwrap();
        let back = read_mesh(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(back.format, format, "{name}");
        assert_eq!(back.encoding, enc, "{name}");
        assert_eq!(bits(back.mesh.positions()), bits(&mesh.positions), "{name}");
        assert_eq!(back.file_faces, mesh.num_faces(), "{name}");
        // convex polygons come back as the same fans, mapped to their polygons
        assert_eq!(back.mesh.triangles(), fan.as_slice(), "{name}");
        assert_eq!(back.source_face, fan_src, "{name}");
        if format == Format::Ply {
            assert_eq!(back.face_proxy, mesh.face_proxy, "{name}");
        } else {
            assert_eq!(back.face_proxy, None, "{name}");
        }
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn triangle_meshes_round_trip_exactly() {
    let dir = scratch("tri");
    let sphere = shapes::icosphere(3);
    let labels: Vec<u32> = (0..sphere.num_faces() as u32).map(|f| f % 17).collect();
    let poly = PolyMesh::from_triangles(
        sphere.positions().to_vec(),
        sphere.triangles(),
        Some(labels.clone()),
    );
    for name in ["s.obj", "s.off", "s.ply"] {
        let path = dir.join(name);
        write_mesh(&path, &poly, &WriteOptions::default()).unwrap();
        let back = read_mesh(&path).unwrap();
        assert_eq!(back.mesh, sphere, "{name}");
        if name.ends_with(".ply") {
            assert_eq!(back.triangle_proxies(), Some(labels.clone()));
        }
    }
}

#[test]
fn outputs_carry_proxy_groups_and_colours() {
    let mesh = awkward_mesh();
    let mut obj = Vec::new();
    write_mesh_to(&mut obj, &mesh, Format::Obj, &WriteOptions::default()).unwrap();
    let obj = String::from_utf8(obj).unwrap();
    let groups: Vec<&str> = obj.lines().filter(|l| l.starts_with("g ")).collect();
    assert_eq!(groups, vec!["g proxy_0", "g proxy_3", "g proxy_12"]);

    let mut off = Vec::new();
    write_mesh_to(&mut off, &mesh, Format::Off, &WriteOptions::default()).unwrap();
    let off = String::from_utf8(off).unwrap();
    let [r, g, b] = proxy_color(12);
    assert!(off
        .lines()
        .last()
        .unwrap()
        .ends_with(&format!(" {r} {g} {b}")));

    let mut options = WriteOptions::default();
    options.ply_encoding = Encoding::Ascii;
    options.faces = FaceOutput::Polygons;
    let mut ply = Vec::new();
    write_mesh_to(&mut ply, &mesh, Format::Ply, &options).unwrap();
    let ply = String::from_utf8(ply).unwrap();
    for p in [
        "property int proxy",
        "property uchar red",
        "property double x",
    ] {
        assert!(ply.contains(p), "{p}");
    }
    let [r, g, b] = proxy_color(3);
    assert!(ply.contains(&format!("4 5 6 7 8 3 {r} {g} {b}\n")));

    let mut plain = WriteOptions::default();
    plain.faces = FaceOutput::Polygons;
    plain.colors = false;
    plain.obj_groups = false;
    plain.ply_encoding = Encoding::Ascii;
    plain.sync = false;
    let mut ply = Vec::new();
    write_mesh_to(&mut ply, &mesh, Format::Ply, &plain).unwrap();
    let back = read_mesh_bytes(&ply, Some(Format::Ply), "plain.ply").unwrap();
    assert_eq!(back.face_proxy, mesh.face_proxy);
    assert!(!String::from_utf8(ply).unwrap().contains("red"));
}

#[test]
fn large_polygons_use_a_wide_list_count() {
    // 300-gon: more corners than a uchar count can hold
    let n = 300;
    let positions: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / n as f64;
            [a.cos(), a.sin(), 0.0]
        })
        .collect();
    let mesh = PolyMesh {
        positions,
        indices: (0..n as u32).collect(),
        offsets: vec![0, n as u32],
        face_proxy: None,
    };
    let mut ply = Vec::new();
    write_mesh_to(&mut ply, &mesh, Format::Ply, &WriteOptions::default()).unwrap();
    let back = read_mesh_bytes(&ply, Some(Format::Ply), "wide.ply").unwrap();
    assert_eq!(back.mesh.num_faces(), n - 2);
    assert_eq!(back.face_proxy, None);
}

#[test]
fn failed_writes_leave_nothing_half_written() {
    let dir = scratch("atomic");
    let target = dir.join("out.ply");
    let good = awkward_mesh();
    write_mesh(&target, &good, &WriteOptions::default()).unwrap();
    let before = std::fs::read(&target).unwrap();

    let mut broken = good.clone();
    broken.indices[3] = 99;
    let err = write_mesh(&target, &broken, &WriteOptions::default()).unwrap_err();
    assert!(matches!(err, IoError::InvalidOutput { .. }), "{err}");
    let mut nan = good.clone();
    nan.positions[2][1] = f64::NAN;
    assert!(matches!(
        write_mesh(&target, &nan, &WriteOptions::default()),
        Err(IoError::InvalidOutput { .. })
    ));
    let mut short = good.clone();
    short.face_proxy = Some(vec![1]);
    assert!(matches!(
        write_mesh(&target, &short, &WriteOptions::default()),
        Err(IoError::InvalidOutput { .. })
    ));
    assert_eq!(std::fs::read(&target).unwrap(), before, "target changed");

    let err = write_mesh(
        &dir.join("no/such/dir/out.obj"),
        &good,
        &WriteOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, IoError::Io { .. }), "{err}");
    let err = write_mesh(&dir.join("out.stl"), &good, &WriteOptions::default()).unwrap_err();
    assert!(matches!(err, IoError::UnknownFormat { .. }), "{err}");
    let err = write_mesh(&dir.join("out"), &good, &WriteOptions::default()).unwrap_err();
    assert!(matches!(err, IoError::UnknownFormat { .. }), "{err}");

    // replacing an existing file works and leaves no temporary behind
    let mut other = good.clone();
    other.face_proxy = None;
    write_mesh(&target, &other, &WriteOptions::default()).unwrap();
    assert_eq!(read_mesh(&target).unwrap().face_proxy, None);
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["out.ply".to_owned()]);
}
