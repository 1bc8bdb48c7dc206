//! `vsamesh render` pictures and the usage errors of `render` and `view`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;
use support::{repo, scratch, vsamesh};

/// Width, height and colour type from a PNG's IHDR.
fn png_header(bytes: &[u8]) -> (u32, u32, u8) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    (be(16), be(20), bytes[25])
}

#[test]
fn a_partition_renders_to_the_same_png_every_time() {
    let dir = scratch("same");
    let ply = dir.join("f.ply");
    let mesh = repo().join("data/fandisk.obj");
    let out = vsamesh(&[
        "partition",
        mesh.to_str().unwrap(),
        "-k",
        "20",
        "-o",
        ply.to_str().unwrap(),
        "-q",
    ]);
    assert!(out.status.success());
    let mut pictures = Vec::new();
    for (i, extra) in [&[][..], &[][..], &["--wireframe"][..]].iter().enumerate() {
        let png = dir.join(format!("{i}.png"));
        let mut args = vec![
            "render",
            ply.to_str().unwrap(),
            "-o",
            png.to_str().unwrap(),
            "--size",
            "120x90",
            "-q",
        ];
        args.extend_from_slice(extra);
        let out = vsamesh(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        pictures.push(std::fs::read(&png).unwrap());
    }
    assert_eq!(png_header(&pictures[0]), (120, 90, 2));
    assert_eq!(pictures[0], pictures[1], "render is deterministic");
    assert_ne!(pictures[0], pictures[2], "--wireframe draws more lines");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn render_and_view_usage_and_input_errors() {
    let dir = scratch("errors");
    let mesh = repo().join("data/bunny-small.off");
    let m = mesh.to_str().unwrap();
    let png = dir.join("x.png");
    let p = png.to_str().unwrap();
    let jpg = dir.join("x.jpg");
    let labels = dir.join("l.txt");
    std::fs::write(&labels, "1\n2\n").unwrap();
    for (args, code) in [
        (vec!["render", m, "-o", p, "--size", "5x5"], 2),
        (vec!["render", m, "-o", p, "--size", "big"], 2),
        (vec!["render", m, "-o", jpg.to_str().unwrap()], 2),
        (vec!["render", "/nonexistent/mesh.obj", "-o", p], 3),
        (
            vec!["render", m, "-o", p, "--labels", labels.to_str().unwrap()],
            3,
        ),
        (vec!["view", m, "--labels", "x.txt", "--no-browser"], 2),
        (vec!["view", "/nonexistent/mesh.obj", "--no-browser"], 3),
        (vec!["view", m, "-k", "0", "--no-browser"], 2),
        (vec!["view", m, "-k", "99999", "--no-browser"], 2),
    ] {
        let out = vsamesh(&args);
        assert_eq!(
            out.status.code(),
            Some(code),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    assert!(!png.exists());
    let _ = std::fs::remove_dir_all(&dir);
}
