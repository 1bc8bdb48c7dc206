//! `vsamesh render`: draws a mesh to a PNG with a small software rasterizer — z-buffer,
//! flat shading, the partition palette of the PLY writer and the viewer, region boundaries
//! and polygon edges as depth-tested lines, 2×2 supersampling.
//!
//! A rasterizer in the binary rather than the viewer's page in a headless browser: it needs no
//! browser, no GPU and no display, so batch jobs and CI can make pictures anywhere the CLI
//! runs; its output is the same bytes for the same input on every machine (no driver or
//! browser version in the loop); and it draws the 871K-face dragon in about a second.

use crate::args::{RenderArgs, ViewDir};
use crate::CliError;
use std::path::Path;
use vsamesh::geometry::{self, Vec3};
use vsamesh::mesh::io::{proxy_color, read_mesh};
use vsamesh::mesh::topology::{Topology, NO_FACE};

/// Supersampling factor per axis.
const SS: usize = 2;
/// Background (white: the pictures go on light pages).
const BACKGROUND: [u8; 3] = [255, 255, 255];
/// Faces without a region.
const GREY: [u8; 3] = [200, 200, 200];

/// Parses `WxH`.
fn parse_size(s: &str) -> Result<(usize, usize), CliError> {
    let bad = || CliError::Usage(format!("--size {s:?}: expected WxH, each 16 ..= 8192"));
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (usize, usize) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

/// Reads a labels file: one integer per line (`-1` = none), `n` of them.
fn read_labels(path: &Path, n: usize) -> Result<Vec<Option<u32>>, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
    let mut out = Vec::with_capacity(n);
    for (i, line) in text.lines().enumerate() {
        let s = line.split('#').next().unwrap_or("").trim();
        if s.is_empty() {
            continue;
        }
        let v: i64 = s.parse().map_err(|_| {
            CliError::Input(format!(
                "{}:{}: not an integer: {s:?}",
                path.display(),
                i + 1
            ))
        })?;
        out.push(u32::try_from(v).ok().filter(|&v| v != u32::MAX));
    }
    if out.len() != n {
        return Err(CliError::Input(format!(
            "{}: {} labels for {n} triangles",
            path.display(),
            out.len()
        )));
    }
    Ok(out)
}

/// The camera: looking along `-back` with `up`, fitted to a bounding sphere.
struct Camera {
    eye: Vec3,
    right: Vec3,
    up: Vec3,
    back: Vec3,
    focal: f64,
    /// Screen position of the view axis (pixels).
    principal: [f64; 2],
}

impl Camera {
    /// A camera at `view` from the points' bounding sphere, zoomed so that their picture fills
    /// 92 % of the frame's tighter side, centered.
    fn new(
        view: ViewDir,
        points: &[Vec3],
        center: Vec3,
        radius: f64,
        width: usize,
        height: usize,
    ) -> Self {
        let (back, up): (Vec3, Vec3) = match view {
            ViewDir::Iso => ([1.0, 0.75, 1.3], [0.0, 1.0, 0.0]),
            ViewDir::IsoBack => ([-1.0, 0.75, -1.3], [0.0, 1.0, 0.0]),
            ViewDir::Front => ([0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
            ViewDir::Back => ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
            ViewDir::Left => ([-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            ViewDir::Right => ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            ViewDir::Top => ([0.0, 1.0, 0.0], [0.0, 0.0, -1.0]),
            ViewDir::Bottom => ([0.0, -1.0, 0.0], [0.0, 0.0, 1.0]),
        };
        let back = geometry::normalize(back).unwrap_or([0.0, 0.0, 1.0]);
        let right = geometry::normalize(geometry::cross(up, back)).unwrap_or([1.0, 0.0, 0.0]);
        let up = geometry::cross(back, right);
        // 30° vertical field of view at first; then the focal length and the principal point
        // are fitted to the points as seen from there
        let half = (15f64).to_radians();
        let dist = radius.max(1e-300) / half.sin() * 1.04;
        let mut cam = Self {
            eye: geometry::add(center, geometry::scale(back, dist)),
            right,
            up,
            back,
            focal: 1.0,
            principal: [0.0; 2],
        };
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for &p in points {
            let [x, y, _] = cam.project(p);
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
        let (w, h) = (width as f64, height as f64);
        let (ex, ey) = ((x1 - x0).max(1e-300), (y1 - y0).max(1e-300));
        let focal = (0.92 * w / ex).min(0.92 * h / ey);
        cam.focal = focal;
        cam.principal = [
            0.5 * w - focal * 0.5 * (x0 + x1),
            0.5 * h - focal * 0.5 * (y0 + y1),
        ];
        cam
    }

    /// Screen x, y (pixels, y down) and the view depth (> 0 in front).
    fn project(&self, p: Vec3) -> [f64; 3] {
        let d = geometry::sub(p, self.eye);
        let z = -geometry::dot(d, self.back);
        let x = geometry::dot(d, self.right);
        let y = geometry::dot(d, self.up);
        let z = z.max(1e-12);
        [
            self.principal[0] + self.focal * x / z,
            self.principal[1] - self.focal * y / z,
            z,
        ]
    }
}

/// A picture being drawn: colour and inverse-depth buffers at the supersampled size.
struct Canvas {
    w: usize,
    h: usize,
    color: Vec<[u8; 3]>,
    /// 1 / view depth (0 = nothing drawn): larger is nearer, and it is affine in screen space.
    inv_z: Vec<f64>,
}

impl Canvas {
    fn new(w: usize, h: usize) -> Self {
        Self {
            w,
            h,
            color: vec![BACKGROUND; w * h],
            inv_z: vec![0.0; w * h],
        }
    }

    /// Fills a triangle given in screen coordinates (x, y, depth).
    fn triangle(&mut self, p: [[f64; 3]; 3], color: [u8; 3]) {
        let area =
            (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
        if area.abs() < 1e-12 {
            return;
        }
        let xs = [p[0][0], p[1][0], p[2][0]];
        let ys = [p[0][1], p[1][1], p[2][1]];
        let x0 = xs
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(0.0) as usize;
        let x1 = (xs.iter().copied().fold(f64::NEG_INFINITY, f64::max).ceil() as i64)
            .min(self.w as i64 - 1);
        let y0 = ys
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(0.0) as usize;
        let y1 = (ys.iter().copied().fold(f64::NEG_INFINITY, f64::max).ceil() as i64)
            .min(self.h as i64 - 1);
        if x1 < 0 || y1 < 0 {
            return;
        }
        let iz = [1.0 / p[0][2], 1.0 / p[1][2], 1.0 / p[2][2]];
        for y in y0..=y1 as usize {
            let py = y as f64 + 0.5;
            for x in x0..=x1 as usize {
                let px = x as f64 + 0.5;
                let e = |a: usize, b: usize| {
                    ((p[b][0] - p[a][0]) * (py - p[a][1]) - (px - p[a][0]) * (p[b][1] - p[a][1]))
                        / area
                };
                let (w0, w1, w2) = (e(1, 2), e(2, 0), e(0, 1));
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let z = w0 * iz[0] + w1 * iz[1] + w2 * iz[2];
                let i = y * self.w + x;
                if z > self.inv_z[i] {
                    self.inv_z[i] = z;
                    self.color[i] = color;
                }
            }
        }
    }

    /// Draws a depth-tested line of `thickness` pixels; it shows where it is not behind the
    /// surface by more than a small fraction of the depth.
    fn line(&mut self, a: [f64; 3], b: [f64; 3], thickness: usize, color: [u8; 3]) {
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let steps = (len.ceil() as usize).max(1);
        let (ia, ib) = (1.0 / a[2], 1.0 / b[2]);
        let r = thickness as i64 / 2;
        let lo = -r;
        let hi = thickness as i64 - 1 - r;
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            let x = (a[0] + t * (b[0] - a[0])).floor() as i64;
            let y = (a[1] + t * (b[1] - a[1])).floor() as i64;
            let z = ia + t * (ib - ia);
            for dy in lo..=hi {
                for dx in lo..=hi {
                    let (px, py) = (x + dx, y + dy);
                    if px < 0 || py < 0 || px >= self.w as i64 || py >= self.h as i64 {
                        continue;
                    }
                    let i = py as usize * self.w + px as usize;
                    // the line wins over the surface it lies on (depth within 0.2 %)
                    if z * 1.002 >= self.inv_z[i] {
                        self.color[i] = color;
                    }
                }
            }
        }
    }

    /// Box-filters down by `SS` into RGB bytes.
    fn downsample(&self) -> Vec<u8> {
        let (w, h) = (self.w / SS, self.h / SS);
        let mut out = Vec::with_capacity(3 * w * h);
        for y in 0..h {
            for x in 0..w {
                let mut sum = [0u32; 3];
                for dy in 0..SS {
                    for dx in 0..SS {
                        let c = self.color[(SS * y + dy) * self.w + SS * x + dx];
                        for k in 0..3 {
                            sum[k] += u32::from(c[k]);
                        }
                    }
                }
                let n = (SS * SS) as u32;
                out.extend(sum.map(|s| ((s + n / 2) / n) as u8));
            }
        }
        out
    }
}

/// Runs `render`.
pub fn run(a: &RenderArgs, quiet: bool) -> Result<(), CliError> {
    let (width, height) = parse_size(&a.size)?;
    let is_png = a
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        return Err(CliError::Usage(format!(
            "{}: render writes .png pictures",
            a.output.display()
        )));
    }
    let loaded = read_mesh(&a.mesh).map_err(|e| CliError::Input(e.to_string()))?;
    let mesh = &loaded.mesh;
    let nt = mesh.num_faces();
    if nt == 0 {
        return Err(CliError::Input(format!(
            "{}: no faces to draw",
            a.mesh.display()
        )));
    }
    // region of each triangle: labels file, PLY proxies, or the file's polygon
    let polygons = loaded
        .source_face
        .iter()
        .enumerate()
        .any(|(t, &f)| f as usize != t);
    let region: Vec<Option<u32>> = match (&a.labels, loaded.triangle_proxies()) {
        (Some(path), _) => read_labels(path, nt)?,
        (None, Some(p)) => p.into_iter().map(Some).collect(),
        (None, None) if polygons => loaded.source_face.iter().map(|&f| Some(f)).collect(),
        (None, None) => vec![None; nt],
    };
    let (lo, hi) = mesh.bounding_box();
    let center = geometry::scale(geometry::add(lo, hi), 0.5);
    let radius = 0.5 * geometry::distance(lo, hi);
    let cam = Camera::new(
        a.view,
        mesh.positions(),
        center,
        radius,
        SS * width,
        SS * height,
    );
    let mut canvas = Canvas::new(SS * width, SS * height);
    let screen: Vec<[f64; 3]> = mesh.positions().iter().map(|&p| cam.project(p)).collect();

    // faces
    for (t, tri) in mesh.triangles().iter().enumerate() {
        let [p0, p1, p2] = mesh.corners(t);
        let Some(n) = geometry::normalize(geometry::triangle_area_vector(p0, p1, p2)) else {
            continue;
        };
        let c = geometry::scale(geometry::add(geometry::add(p0, p1), p2), 1.0 / 3.0);
        let to_eye = geometry::normalize(geometry::sub(cam.eye, c)).unwrap_or(cam.back);
        let shade = 0.3 + 0.7 * geometry::dot(n, to_eye).abs();
        let base = region[t].map_or(GREY, proxy_color);
        let color = base.map(|b| (f64::from(b) * shade).round().clamp(0.0, 255.0) as u8);
        canvas.triangle(tri.map(|v| screen[v as usize]), color);
    }

    // edges: wireframe (thin, light), polygon sides (thin, dark), region boundaries (thick)
    let topo = Topology::new(mesh);
    for (t, tri) in mesh.triangles().iter().enumerate() {
        for i in 0..3 {
            let g = topo.neighbors[t][i];
            // each interior edge once
            if g != NO_FACE && (g as usize) < t {
                continue;
            }
            let boundary = g == NO_FACE || region[g as usize] != region[t];
            let polygon_side =
                g == NO_FACE || loaded.source_face[g as usize] != loaded.source_face[t];
            let (thickness, color) = if boundary && !a.no_boundaries {
                (3, [20, 20, 20])
            } else if polygons && polygon_side {
                (2, [60, 60, 60])
            } else if a.wireframe {
                (1, [90, 90, 90])
            } else {
                continue;
            };
            let (u, v) = (tri[i] as usize, tri[(i + 1) % 3] as usize);
            canvas.line(screen[u], screen[v], thickness, color);
        }
    }

    let rgb = canvas.downsample();
    write_png(&a.output, width, height, &rgb)?;
    if !quiet {
        eprintln!(
            "{} triangles -> {} ({width}x{height})",
            nt,
            a.output.display()
        );
    }
    Ok(())
}

fn write_png(path: &Path, width: usize, height: usize, rgb: &[u8]) -> Result<(), CliError> {
    let err = |e: String| CliError::Output(format!("{}: {e}", path.display()));
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, width as u32, height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::High);
        let mut w = enc.write_header().map_err(|e| err(e.to_string()))?;
        w.write_image_data(rgb).map_err(|e| err(e.to_string()))?;
    }
    crate::report::write_bytes_atomic(path, &bytes).map_err(|e| err(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_reject_out_of_range() {
        assert!(matches!(parse_size("640x480"), Ok((640, 480))));
        assert!(matches!(parse_size("32X16"), Ok((32, 16))));
        for bad in ["640", "0x10", "10x10", "9000x100", "ax b", ""] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn a_triangle_covers_its_inside_and_the_nearer_one_wins() {
        let mut c = Canvas::new(20, 20);
        c.triangle(
            [[0.0, 0.0, 2.0], [20.0, 0.0, 2.0], [0.0, 20.0, 2.0]],
            [1, 2, 3],
        );
        c.triangle(
            [[0.0, 0.0, 1.0], [10.0, 0.0, 1.0], [0.0, 10.0, 1.0]],
            [9, 9, 9],
        );
        c.triangle(
            [[0.0, 0.0, 5.0], [20.0, 0.0, 5.0], [0.0, 20.0, 5.0]],
            [7, 7, 7],
        );
        assert_eq!(c.color[2 * 20 + 2], [9, 9, 9]);
        assert_eq!(c.color[12 * 20 + 2], [1, 2, 3]);
        assert_eq!(c.color[19 * 20 + 19], BACKGROUND);
    }
}
