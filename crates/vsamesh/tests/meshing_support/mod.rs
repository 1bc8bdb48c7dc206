//! Test-only loading of the shared meshes, until the library's readers land on main.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use vsamesh::TriMesh;

/// Directory of the shared meshes, if present.
pub fn shared_meshes() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../../shared/meshes");
    for c in [p, PathBuf::from("/work/shared/meshes")] {
        if c.join("MANIFEST.tsv").exists() {
            return Some(c);
        }
    }
    None
}

fn finish(pos: Vec<[f64; 3]>, tris: Vec<[u32; 3]>) -> TriMesh {
    TriMesh::new(pos, tris).unwrap()
}

fn fan(face: &[u32], tris: &mut Vec<[u32; 3]>) {
    for i in 1..face.len().saturating_sub(1) {
        tris.push([face[0], face[i], face[i + 1]]);
    }
}

/// Loads OFF, OBJ, ASCII PLY or binary STL (STL positions welded exactly); faces with a
/// repeated index are dropped.
pub fn load(path: &Path) -> TriMesh {
    let ext = path.extension().unwrap().to_str().unwrap().to_ascii_lowercase();
    let (pos, mut tris) = match ext.as_str() {
        "off" => {
            let s = std::fs::read_to_string(path).unwrap();
            let mut tok = s
                .lines()
                .map(|l| l.split('#').next().unwrap())
                .flat_map(|l| l.split_whitespace())
                .skip(1);
            let nv: usize = tok.next().unwrap().parse().unwrap();
            let nf: usize = tok.next().unwrap().parse().unwrap();
            tok.next();
            let pos = (0..nv)
                .map(|_| [0; 3].map(|_| tok.next().unwrap().parse::<f64>().unwrap()))
                .collect();
            let mut tris = Vec::new();
            for _ in 0..nf {
                let n: usize = tok.next().unwrap().parse().unwrap();
                let f: Vec<u32> = (0..n).map(|_| tok.next().unwrap().parse().unwrap()).collect();
                fan(&f, &mut tris);
            }
            (pos, tris)
        }
        "obj" => {
            let s = std::fs::read_to_string(path).unwrap();
            let mut pos = Vec::new();
            let mut tris = Vec::new();
            for l in s.lines() {
                let mut it = l.split_whitespace();
                match it.next() {
                    Some("v") => pos.push([0; 3].map(|_| it.next().unwrap().parse::<f64>().unwrap())),
                    Some("f") => {
                        let f: Vec<u32> = it
                            .map(|t| {
                                let i: i64 = t.split('/').next().unwrap().parse().unwrap();
                                if i < 0 { (pos.len() as i64 + i) as u32 } else { (i - 1) as u32 }
                            })
                            .collect();
                        fan(&f, &mut tris);
                    }
                    _ => {}
                }
            }
            (pos, tris)
        }
        "ply" => {
            let s = std::fs::read_to_string(path).unwrap();
            let mut lines = s.lines();
            let (mut nv, mut nf, mut props) = (0usize, 0usize, 0usize);
            let mut in_vertex = false;
            for l in lines.by_ref() {
                let w: Vec<&str> = l.split_whitespace().collect();
                match w.as_slice() {
                    ["element", "vertex", n] => { nv = n.parse().unwrap(); in_vertex = true; }
                    ["element", _, n] => { nf = n.parse().unwrap(); in_vertex = false; }
                    ["property", ..] if in_vertex => props += 1,
                    ["end_header"] => break,
                    _ => {}
                }
            }
            let _ = props;
            let mut pos = Vec::with_capacity(nv);
            for _ in 0..nv {
                let w: Vec<f64> = lines.next().unwrap().split_whitespace().take(3).map(|t| t.parse().unwrap()).collect();
                pos.push([w[0], w[1], w[2]]);
            }
            let mut tris = Vec::new();
            for _ in 0..nf {
                let w: Vec<u32> = lines.next().unwrap().split_whitespace().map(|t| t.parse().unwrap()).collect();
                fan(&w[1..=w[0] as usize], &mut tris);
            }
            (pos, tris)
        }
        "stl" => {
            let b = std::fs::read(path).unwrap();
            let n = u32::from_le_bytes(b[80..84].try_into().unwrap()) as usize;
            let mut index: HashMap<[u64; 3], u32> = HashMap::new();
            let mut pos = Vec::new();
            let mut tris = Vec::new();
            for f in 0..n {
                let base = 84 + 50 * f + 12;
                let mut t = [0u32; 3];
                for (c, slot) in t.iter_mut().enumerate() {
                    let p: [f64; 3] = [0, 1, 2].map(|d| {
                        let o = base + 12 * c + 4 * d;
                        f32::from_le_bytes(b[o..o + 4].try_into().unwrap()) as f64
                    });
                    let key = p.map(|x| (x + 0.0).to_bits());
                    *slot = *index.entry(key).or_insert_with(|| {
                        pos.push(p);
                        (pos.len() - 1) as u32
                    });
                }
                tris.push(t);
            }
            (pos, tris)
        }
        _ => panic!("unknown format {ext}"),
    };
    tris.retain(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
    finish(pos, tris)
}

/// (name, file, closed manifold?) from MANIFEST.tsv.
pub fn manifest(dir: &Path) -> Vec<(String, PathBuf, bool)> {
    let s = std::fs::read_to_string(dir.join("MANIFEST.tsv")).unwrap();
    s.lines()
        .skip(1)
        .filter_map(|l| {
            let c: Vec<&str> = l.split('\t').collect();
            if c.len() < 8 {
                return None;
            }
            let notes = c[7];
            let closed = notes.contains("closed; manifold");
            Some((c[0].to_string(), dir.join(c[1]), closed))
        })
        .collect()
}
