//! Discrete constrained Delaunay triangulation by flooding (paper §4, "Triangulation").
//!
//! Every cut vertex gets the *colour* of its nearest anchor, as in a multi-source Dijkstra
//! with edge weight = edge length:
//! 1. **Boundary first.** The vertices of each chord's arc take the colour of the nearer of
//!    the chord's two anchors, measured along the arc. This forces the chord into the
//!    triangulation: the arc is split into the two anchors' cells, so the faces along it see
//!    both colours.
//! 2. **Interiors.** A Dijkstra flood from all boundary vertices (and interior anchors, added by
//!    the repairs) at their arc distances colours the region interiors. Interior vertices belong
//!    to one patch only and boundary vertices are never relaxed, so no cell leaks across a
//!    region boundary.
//! 3. **Extraction.** Each input face whose three corners have three distinct colours gives the
//!    output triangle over those anchors, in the face's orientation.
//!
//! The result is a discrete Voronoi diagram's dual; where it is not a valid triangulation of
//! the region the repairs take over ([`super::repair`]).
//!
//! Cost: O(B) for the boundary (B boundary vertices), O(V log V) for the flood (binary heap),
//! O(F) for the extraction, parallel over patches.

use super::anchors::Loops;
use super::chords::Arcs;
use super::surface::{next, prev, Surface, NONE};
use crate::geometry;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Colour (anchor id) and distance to it of every cut vertex.
#[derive(Debug, Clone)]
pub(crate) struct Coloring {
    /// Cut vertex → anchor id ([`NONE`] until coloured).
    pub color: Vec<u32>,
    /// Cut vertex → flooding distance to its anchor.
    pub dist: Vec<f64>,
    /// Cut vertex → whether the interior flood may recolour it (not on a region boundary and
    /// not an anchor).
    pub free: Vec<bool>,
}

impl Coloring {
    /// Colours the anchors and the chords' arcs (step 1); interior vertices stay free.
    pub fn boundary(surf: &Surface, loops: &Loops, arcs: &Arcs, anchor_id: &[u32]) -> Self {
        let nv = surf.num_vertices();
        let mut color = vec![NONE; nv];
        let mut dist = vec![f64::INFINITY; nv];
        let mut free = vec![true; nv];
        for (v, &a) in anchor_id.iter().enumerate() {
            if a != NONE {
                color[v] = a;
                dist[v] = 0.0;
                free[v] = false;
            }
        }
        let mut cum = Vec::new();
        for a in 0..arcs.count() {
            if !arcs.is_canonical(surf, loops, a) {
                continue;
            }
            let len = arcs.len[a] as usize;
            cum.clear();
            cum.push(0.0);
            let mut s = 0.0;
            for t in 0..len {
                let h = arcs.he(loops, a, t);
                s += geometry::distance(surf.pos[surf.from(h) as usize], surf.pos[surf.to(h) as usize]);
                cum.push(s);
            }
            let (u, w) = arcs.ends(surf, loops, a);
            let (cu, cw) = (anchor_id[u as usize], anchor_id[w as usize]);
            for t in 1..len {
                let v = arcs.vertex(surf, loops, a, t) as usize;
                let (du, dw) = (cum[t], s - cum[t]);
                free[v] = false;
                if du <= dw {
                    color[v] = cu;
                    dist[v] = du;
                } else {
                    color[v] = cw;
                    dist[v] = dw;
                }
            }
        }
        Self { color, dist, free }
    }

    /// Floods the free vertices of the given faces from every coloured vertex of those faces
    /// (step 2). Free vertices of these faces are reset first, so this also re-floods a single
    /// patch after anchors were added to it.
    pub fn flood(&mut self, surf: &Surface, faces: &[u32]) {
        let mut heap: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::new();
        for &f in faces {
            for i in 0..3 {
                let v = surf.cv[3 * f as usize + i] as usize;
                if self.free[v] {
                    self.color[v] = NONE;
                    self.dist[v] = f64::INFINITY;
                }
            }
        }
        for &f in faces {
            for i in 0..3 {
                let v = surf.cv[3 * f as usize + i];
                if !self.free[v as usize] {
                    // distances are ≥ 0, so their bit patterns order like the values
                    heap.push(Reverse((self.dist[v as usize].to_bits(), v)));
                }
            }
        }
        self.run(surf, &mut heap);
    }

    /// Dijkstra over the free vertices from the entries of `heap`.
    fn run(&mut self, surf: &Surface, heap: &mut BinaryHeap<Reverse<(u64, u32)>>) {
        while let Some(Reverse((bits, v))) = heap.pop() {
            let d = f64::from_bits(bits);
            if d > self.dist[v as usize] {
                continue;
            }
            let pv = surf.pos[v as usize];
            let cv = self.color[v as usize];
            for &c in surf.corners_of(v) {
                for w in [surf.cv[next(c) as usize], surf.cv[prev(c) as usize]] {
                    let wi = w as usize;
                    if !self.free[wi] {
                        continue;
                    }
                    let nd = d + geometry::distance(pv, surf.pos[wi]);
                    if nd < self.dist[wi] {
                        self.dist[wi] = nd;
                        self.color[wi] = cv;
                        heap.push(Reverse((nd.to_bits(), w)));
                    }
                }
            }
        }
    }

    /// Floods every free vertex from all coloured vertices (step 2 on the whole surface).
    pub fn flood_all(&mut self, surf: &Surface) {
        let mut heap: BinaryHeap<Reverse<(u64, u32)>> = (0..surf.num_vertices() as u32)
            .filter(|&v| !self.free[v as usize] && self.color[v as usize] != NONE)
            .map(|v| Reverse((self.dist[v as usize].to_bits(), v)))
            .collect();
        self.run(surf, &mut heap);
    }

    /// The output triangles of a patch (step 3): one per face with three distinct colours.
    pub fn extract(&self, surf: &Surface, faces: &[u32], out: &mut Vec<[u32; 3]>) {
        out.clear();
        for &f in faces {
            let c = [0, 1, 2].map(|i| self.color[surf.cv[3 * f as usize + i] as usize]);
            if c[0] != c[1] && c[1] != c[2] && c[0] != c[2] && !c.contains(&NONE) {
                out.push(c);
            }
        }
    }
}
