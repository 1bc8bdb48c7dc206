//! Anchor vertices (paper §4, "Anchor Vertices"): region boundary loops, the vertices where
//! three or more regions meet, enough extra anchors on every loop for a valid polygon, and the
//! anchors' positions.
//!
//! Algorithm:
//! 1. **Loops.** Every boundary half-edge of a patch (across it: another patch, or the cut —
//!    the mesh boundary) starts exactly one loop; the next half-edge is found by turning around
//!    its target vertex inside the patch. Outer and inner loops (regions with holes) alike.
//! 2. **Junctions.** A cut vertex is an anchor when three or more region boundary edges meet
//!    there — three or more regions, the mesh boundary counting as a region side. A region that
//!    touches the same vertex twice (a pinch) makes four edges meet, so it is an anchor too.
//! 3. **Loop fix-up.** A loop with fewer than three anchor occurrences gets more: the longest
//!    anchor-to-anchor stretch (the whole loop when it has none, starting at its first vertex)
//!    is split at the vertex nearest its arc-length midpoint, until there are three.
//! 4. **Placement.** An anchor moves to the average of the projections of its vertex onto the
//!    planes of its incident proxies (distinct labels of the faces around it). Safeguard: the
//!    displacement is clamped to [`SHIFT_LIMIT`] times the length of the shortest chord at the
//!    anchor, so that nearly parallel planes far from the vertex, or a plane that fits its region
//!    badly at the vertex, can never carry an anchor past its neighbours (which would fold the
//!    triangles around it). The average of projections itself never moves a vertex farther than
//!    its farthest plane, so this bound is the only one needed.
//!
//! Cost: linear in the number of boundary half-edges (loops, fix-up) and anchors (placement).

use super::surface::{next, Surface, NONE};
use super::MeshingError;
use crate::geometry::Plane;
use crate::geometry::{self, Vec3};

/// Largest anchor displacement, as a fraction of the shortest chord incident to the anchor.
pub const SHIFT_LIMIT: f64 = 0.25;

/// The boundary loops of all patches, as runs of boundary half-edges.
#[derive(Debug, Clone, Default)]
pub(crate) struct Loops {
    /// Boundary half-edges, loop after loop, in walking order.
    pub he: Vec<u32>,
    /// `#loops + 1` offsets into `he`.
    pub off: Vec<u32>,
    /// Loop → patch.
    pub patch: Vec<u32>,
    /// Patch → loops, CSR offsets (`#patches + 1`): loops are numbered patch by patch.
    pub patch_off: Vec<u32>,
}

impl Loops {
    /// Number of loops.
    pub fn len(&self) -> usize {
        self.patch.len()
    }

    /// Half-edges of loop `l`.
    pub fn of(&self, l: usize) -> &[u32] {
        &self.he[self.off[l] as usize..self.off[l + 1] as usize]
    }
}

/// Walks the boundary loops of every patch (step 1).
pub(crate) fn boundary_loops(surf: &Surface) -> Result<Loops, MeshingError> {
    let mut loops = Loops {
        off: vec![0],
        patch_off: vec![0],
        ..Default::default()
    };
    let mut visited = vec![false; surf.cv.len()];
    for p in 0..surf.num_patches() {
        for &f in surf.faces_of(p) {
            for i in 0..3 {
                let start = 3 * f + i;
                if visited[start as usize] || !surf.is_boundary(start) {
                    continue;
                }
                let mut h = start;
                loop {
                    visited[h as usize] = true;
                    loops.he.push(h);
                    h = next_boundary(surf, h)?;
                    if h == start {
                        break;
                    }
                    if visited[h as usize] {
                        return Err(MeshingError::Internal {
                            stage: "boundary loops",
                            detail: format!("half-edge {h} reached twice in patch {p}"),
                        });
                    }
                }
                loops.off.push(loops.he.len() as u32);
                loops.patch.push(p as u32);
            }
        }
        loops.patch_off.push(loops.patch.len() as u32);
    }
    Ok(loops)
}

/// The boundary half-edge of the same patch that follows `h`: turn around `h`'s target inside
/// the patch until a boundary half-edge leaves it.
fn next_boundary(surf: &Surface, h: u32) -> Result<u32, MeshingError> {
    let target = surf.to(h);
    let guard = surf.corners_of(target).len() + 1;
    let mut g = next(h);
    for _ in 0..guard {
        if surf.is_boundary(g) {
            return Ok(g);
        }
        g = next(surf.opp[g as usize]);
    }
    Err(MeshingError::Internal {
        stage: "boundary loops",
        detail: format!("no boundary half-edge leaves vertex {target}"),
    })
}

/// Marks the junction anchors (step 2): cut vertices where three or more boundary edges meet.
pub(crate) fn junctions(surf: &Surface, loops: &Loops) -> Vec<bool> {
    let mut degree = vec![0u8; surf.num_vertices()];
    for &h in &loops.he {
        let o = surf.opp[h as usize];
        // each undirected boundary edge once: border edges have one half-edge, others two
        if o == NONE || h < o {
            for v in [surf.from(h), surf.to(h)] {
                degree[v as usize] = degree[v as usize].saturating_add(1);
            }
        }
    }
    degree.iter().map(|&d| d >= 3).collect()
}

/// Cumulative arc lengths along loop `l`: `#edges + 1` entries starting at 0.
pub(crate) fn arc_lengths(surf: &Surface, loops: &Loops, l: usize, out: &mut Vec<f64>) {
    out.clear();
    let mut s = 0.0;
    out.push(s);
    for &h in loops.of(l) {
        s += geometry::distance(
            surf.pos[surf.from(h) as usize],
            surf.pos[surf.to(h) as usize],
        );
        out.push(s);
    }
}

/// The loop position strictly inside the stretch of `len` edges starting at position `start`
/// whose arc length is nearest the stretch's midpoint, or `None` when `len < 2`. `cum` are the
/// loop's cumulative lengths ([`arc_lengths`]).
pub(crate) fn midpoint(cum: &[f64], start: usize, len: usize) -> Option<usize> {
    if len < 2 {
        return None;
    }
    let n = cum.len() - 1;
    let total = cum[n];
    // arc length from `start` to position start + t (wrapping)
    let along = |t: usize| {
        let j = start + t;
        if j <= n {
            cum[j] - cum[start]
        } else {
            total - cum[start] + cum[j - n]
        }
    };
    let half = along(len) / 2.0;
    let mut best = 1;
    let mut best_gap = f64::INFINITY;
    for t in 1..len {
        let gap = (along(t) - half).abs();
        if gap < best_gap {
            best_gap = gap;
            best = t;
        }
    }
    Some((start + best) % n)
}

/// Gives every loop at least three anchor occurrences (step 3). Returns the number of anchors
/// added.
pub(crate) fn ensure_loop_anchors(surf: &Surface, loops: &Loops, is_anchor: &mut [bool]) -> usize {
    let mut added = 0;
    let mut cum = Vec::new();
    let mut at = Vec::new();
    for l in 0..loops.len() {
        let hes = loops.of(l);
        let n = hes.len();
        let count = |is_anchor: &[bool]| {
            hes.iter()
                .filter(|&&h| is_anchor[surf.from(h) as usize])
                .count()
        };
        if count(is_anchor) >= 3 || n < 3 {
            continue;
        }
        arc_lengths(surf, loops, l, &mut cum);
        if count(is_anchor) == 0 {
            is_anchor[surf.from(hes[0]) as usize] = true;
            added += 1;
        }
        while count(is_anchor) < 3 {
            at.clear();
            at.extend((0..n).filter(|&i| is_anchor[surf.from(hes[i]) as usize]));
            // longest stretch between consecutive anchor occurrences
            let mut best = (0, 0, -1.0);
            for (j, &a) in at.iter().enumerate() {
                let b = at[(j + 1) % at.len()];
                let len = if b > a { b - a } else { b + n - a };
                let length = if b > a {
                    cum[b] - cum[a]
                } else {
                    cum[n] - cum[a] + cum[b]
                };
                if length > best.2 {
                    best = (a, len, length);
                }
            }
            match midpoint(&cum, best.0, best.1) {
                Some(m) => {
                    is_anchor[surf.from(hes[m]) as usize] = true;
                    added += 1;
                }
                None => break,
            }
        }
    }
    added
}

/// Average of the projections of `p` onto the planes of `labels`, moved at most `limit` from
/// `p`. Returns the point and its distance to `p`.
pub(crate) fn project(p: Vec3, labels: &[u32], planes: &[Plane], limit: f64) -> (Vec3, f64) {
    if labels.is_empty() {
        return (p, 0.0);
    }
    let mut sum = [0.0; 3];
    for &l in labels {
        let pr = &planes[l as usize];
        let d = geometry::dot(geometry::sub(p, pr.point), pr.normal);
        sum = geometry::add(sum, geometry::sub(p, geometry::scale(pr.normal, d)));
    }
    let q = geometry::scale(sum, 1.0 / labels.len() as f64);
    let shift = geometry::distance(p, q);
    if shift > limit {
        let t = if limit > 0.0 { limit / shift } else { 0.0 };
        let clamped = geometry::add(p, geometry::scale(geometry::sub(q, p), t));
        (clamped, geometry::distance(p, clamped))
    } else {
        (q, shift)
    }
}
