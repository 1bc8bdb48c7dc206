//! Combinatorial building blocks of [`MeshInfo`](super::MeshInfo) and
//! [`repair`](crate::mesh::repair) on top of the connectivity layer
//! ([`halfedge`](crate::mesh::halfedge)): exact position keys, boundary loops, orientation
//! parity.
//!
//! Everything here ignores *degenerate* faces (a repeated vertex index): they have no
//! well-defined edges or corners to reason about and are counted separately. All passes are
//! sorts, union-find or breadth-first search over flat arrays — O(F log F) at most, no
//! recursion.

use crate::geometry::Vec3;
use crate::mesh::halfedge::{is_degenerate, Connectivity, EdgeKind, Fans, HalfEdge};
use crate::union_find::UnionFind;

/// Exact-equality key of a position; `+ 0.0` maps `-0.0` to `0.0` so that both weld.
#[inline]
pub(crate) fn position_key(p: Vec3) -> [u64; 3] {
    p.map(|c| (c + 0.0).to_bits())
}

/// Number of boundary loops: boundary edges chained at each end to the other boundary edge of
/// the same fan (so two loops touching at a bow-tie vertex stay two loops); `fans` are the
/// [`FanEdges::Manifold`](crate::mesh::halfedge::FanEdges::Manifold) fans of the same faces. A
/// chain interrupted by a non-manifold edge counts as one loop.
pub(crate) fn boundary_loops(connectivity: &Connectivity, fans: &Fans) -> usize {
    // (fan of one end, boundary edge id)
    let mut ends: Vec<(u32, u32)> = Vec::new();
    let mut count = 0u32;
    for h in (0..connectivity.num_half_edges() as u32).map(HalfEdge) {
        if connectivity.kind(h) != EdgeKind::Boundary {
            continue;
        }
        ends.push((fans.fan[h.index()].0, count));
        ends.push((fans.fan[h.next().index()].0, count));
        count += 1;
    }
    ends.sort_unstable();
    let mut loops = UnionFind::new(count as usize);
    let mut merged = 0;
    // a fan is a path of faces with at most two free ends, so at most two entries per fan
    for run in ends.chunk_by(|a, b| a.0 == b.0) {
        if let &[(_, e0), (_, e1)] = run {
            if loops.union(e0, e1) {
                merged += 1;
            }
        }
    }
    count as usize - merged
}

/// Orientation parity of every non-degenerate face relative to the lowest face of its
/// component (breadth-first over manifold edges with an explicit queue).
#[derive(Debug, Clone)]
pub(crate) struct Orientation {
    /// `#F` component ids (numbered by lowest face; `u32::MAX` for degenerate faces).
    pub(crate) component: Vec<u32>,
    /// `#F` flags: the face must be flipped to agree with its component's first face.
    pub(crate) parity: Vec<bool>,
    /// Per component: `false` when some cycle of faces forces a face to be flipped and not
    /// flipped at once (a Möbius band); its parities are then meaningless.
    pub(crate) orientable: Vec<bool>,
}

impl Orientation {
    /// The parities of `tris` across the manifold edges of `connectivity` (built over `tris`).
    pub(crate) fn new(tris: &[[u32; 3]], connectivity: &Connectivity) -> Self {
        let nf = tris.len();
        let mut component = vec![u32::MAX; nf];
        let mut parity = vec![false; nf];
        let mut orientable = Vec::new();
        let mut queue = std::collections::VecDeque::new();
        for root in 0..nf {
            if component[root] != u32::MAX || is_degenerate(tris[root]) {
                continue;
            }
            let id = orientable.len() as u32;
            let mut ok = true;
            component[root] = id;
            queue.push_back(root);
            while let Some(f) = queue.pop_front() {
                for s in 0..3 {
                    let h = HalfEdge((3 * f + s) as u32);
                    let Some(m) = connectivity.opposite(h) else {
                        continue;
                    };
                    let g = m.face().index();
                    // the neighbour runs the edge the same way: one of the two is flipped
                    let inconsistent = connectivity.same_way(h);
                    let want = parity[f] ^ inconsistent;
                    if component[g] == u32::MAX {
                        component[g] = id;
                        parity[g] = want;
                        queue.push_back(g);
                    } else if parity[g] != want {
                        ok = false;
                    }
                }
            }
            orientable.push(ok);
        }
        Self {
            component,
            parity,
            orientable,
        }
    }

    /// Number of components of non-degenerate faces.
    pub(crate) fn num_components(&self) -> usize {
        self.orientable.len()
    }
}
