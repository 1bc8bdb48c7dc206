//! The variable-degree element graph the flood walks: beyond the (up to) three edge neighbours
//! of a triangle ([`crate::mesh::topology::Topology::neighbors`], the packed fast path), each
//! element may have *extra* neighbours — proximity links between nearby faces of different
//! components, or the k-nearest-neighbour graph of a point cloud — stored once as a compressed
//! sparse row list ([`Neighbours`]).
//!
//! A plain mesh has no extra neighbours: its list is empty, every walk of the engine takes the
//! same steps as over the triples alone, and its results are bit for bit those of the
//! triangle-only engine.

use crate::geometry::Vec3;
use thiserror::Error;

/// Marker for "no neighbour" in face-neighbour triples (such as
/// [`Topology::neighbors`](crate::mesh::topology::Topology::neighbors)).
pub const NO_FACE: u32 = u32::MAX;

/// Why a neighbour list cannot be built.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum GraphError {
    /// A neighbour id is not an element.
    #[error("neighbour {id} of element {element} is out of range: there are {count} elements")]
    OutOfRange {
        /// The element whose list holds the id.
        element: usize,
        /// The offending id.
        id: u64,
        /// Number of elements.
        count: usize,
    },
    /// More elements than the engine's 30-bit element ids can address.
    #[error("{0} elements: at most 2^30 - 2 are supported")]
    TooManyElements(usize),
}

/// Largest number of elements (ids are 30-bit in the flood records, one value is reserved).
pub const MAX_ELEMENTS: usize = (1 << 30) - 2;

/// Extra neighbours of every element, as a symmetric compressed sparse row list: the
/// neighbours of element `e` are `ids[offsets[e]..offsets[e + 1]]`, sorted increasing, without
/// `e` itself or repeats, and `f` is a neighbour of `e` exactly when `e` is one of `f`. An empty
/// list (`offsets` empty) means no element has extra neighbours.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Neighbours {
    offsets: Vec<u32>,
    ids: Vec<u32>,
}

impl Neighbours {
    /// No extra neighbours.
    pub fn none() -> Self {
        Self::default()
    }

    /// The symmetric closure of the undirected pairs `(a, b)` over `n` elements: both `b ∈
    /// N(a)` and `a ∈ N(b)`; self pairs and repeats are dropped. Fails on an id `>= n`.
    pub fn from_pairs(
        n: usize,
        pairs: impl IntoIterator<Item = (u32, u32)>,
    ) -> Result<Self, GraphError> {
        if n > MAX_ELEMENTS {
            return Err(GraphError::TooManyElements(n));
        }
        let mut directed: Vec<u64> = Vec::new();
        for (a, b) in pairs {
            for (x, y) in [(a, b), (b, a)] {
                if x as usize >= n {
                    return Err(GraphError::OutOfRange {
                        element: y as usize,
                        id: u64::from(x),
                        count: n,
                    });
                }
            }
            if a != b {
                directed.push(u64::from(a) << 32 | u64::from(b));
                directed.push(u64::from(b) << 32 | u64::from(a));
            }
        }
        directed.sort_unstable();
        directed.dedup();
        if directed.is_empty() {
            return Ok(Self::none());
        }
        let mut offsets = vec![0u32; n + 1];
        for &d in &directed {
            offsets[(d >> 32) as usize + 1] += 1;
        }
        for e in 0..n {
            offsets[e + 1] += offsets[e];
        }
        let ids = directed.iter().map(|&d| d as u32).collect();
        Ok(Self { offsets, ids })
    }

    /// The symmetric closure of per-element lists (`lists[e]` are neighbours of `e`, e.g. its
    /// k nearest neighbours): see [`Neighbours::from_pairs`].
    pub fn from_lists(lists: &[Vec<u32>]) -> Result<Self, GraphError> {
        let n = lists.len();
        Self::from_pairs(
            n,
            lists
                .iter()
                .enumerate()
                .flat_map(|(e, l)| l.iter().map(move |&g| (e as u32, g))),
        )
    }

    /// Whether no element has an extra neighbour.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// The extra neighbours of element `e` (empty when there are none).
    #[inline]
    pub fn of(&self, e: usize) -> &[u32] {
        match (self.offsets.get(e), self.offsets.get(e + 1)) {
            (Some(&a), Some(&b)) => &self.ids[a as usize..b as usize],
            _ => &[],
        }
    }

    /// Number of undirected extra edges.
    pub fn num_edges(&self) -> usize {
        self.ids.len() / 2
    }

    /// Number of elements the list covers (0 when empty).
    pub fn num_elements(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// The undirected pairs `(a, b)`, `a < b`, in increasing order.
    pub fn pairs(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        (0..self.num_elements()).flat_map(move |e| {
            self.of(e)
                .iter()
                .filter(move |&&g| (g as usize) > e)
                .map(move |&g| (e as u32, g))
        })
    }

    /// The same graph with element `e` renamed `new_id[e]` (a permutation), lists sorted again.
    pub(crate) fn renumbered(&self, new_id: &[u32]) -> Self {
        if self.is_empty() {
            return Self::none();
        }
        let n = new_id.len();
        let mut old_of = vec![0u32; n];
        for (old, &new) in new_id.iter().enumerate() {
            old_of[new as usize] = old as u32;
        }
        let mut offsets = Vec::with_capacity(n + 1);
        let mut ids = Vec::with_capacity(self.ids.len());
        offsets.push(0u32);
        for &old in &old_of {
            let start = ids.len();
            ids.extend(self.of(old as usize).iter().map(|&g| new_id[g as usize]));
            ids[start..].sort_unstable();
            offsets.push(ids.len() as u32);
        }
        Self { offsets, ids }
    }

    /// The same graph without the pairs that are already edge neighbours in `neighbors`, so
    /// that no walk visits a neighbour twice.
    pub fn without_edges_of(&self, neighbors: &[[u32; 3]]) -> Self {
        if self.is_empty() {
            return Self::none();
        }
        let pairs: Vec<(u32, u32)> = self
            .pairs()
            .filter(|&(a, b)| !neighbors[a as usize].contains(&b))
            .collect();
        // the ids were valid before: filtering keeps them so
        Self::from_pairs(neighbors.len(), pairs).unwrap_or_default()
    }
}

/// Elements for [`crate::Approximator::from_elements`]: what the engine needs of an input
/// that is not a [`crate::TriMesh`], such as the points of a point cloud.
///
/// Each element has three corners into `positions`. A triangle's are its vertices; a point
/// element's three are the same point (`[i, i, i]`), and then every quantity the metrics
/// integrate over the triangle reduces exactly to a point mass at `positions[i]`: L² moments
/// `a·p` and `a·p pᵀ`, L² error `a·d²`. Area and normal are given, not derived from the
/// corners: the L²,¹ metric uses `area · normal`, and a point's area is its share of the
/// surface (e.g. from the local sampling density).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Elements {
    /// Positions the corners index.
    pub positions: Vec<Vec3>,
    /// Three corner ids per element (`[i, i, i]` for a point element).
    pub corners: Vec<[u32; 3]>,
    /// A normal per element: finite and non-zero (normalised by the engine).
    pub normal: Vec<Vec3>,
    /// An area weight per element: finite, ≥ 0.
    pub area: Vec<f64>,
    /// The neighbour graph the regions grow over (empty for no neighbours: then every
    /// element is its own component).
    pub neighbours: Neighbours,
}

impl Elements {
    /// Elements from their parts (see the fields).
    pub fn new(
        positions: Vec<Vec3>,
        corners: Vec<[u32; 3]>,
        normal: Vec<Vec3>,
        area: Vec<f64>,
        neighbours: Neighbours,
    ) -> Self {
        Self {
            positions,
            corners,
            normal,
            area,
            neighbours,
        }
    }

    /// One point element per position (corners `[i, i, i]`), with its normal and area weight.
    pub fn points(
        positions: Vec<Vec3>,
        normal: Vec<Vec3>,
        area: Vec<f64>,
        neighbours: Neighbours,
    ) -> Self {
        let corners = (0..positions.len() as u32).map(|i| [i, i, i]).collect();
        Self::new(positions, corners, normal, area, neighbours)
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.corners.len()
    }

    /// Whether there are no elements.
    pub fn is_empty(&self) -> bool {
        self.corners.is_empty()
    }

    /// The first problem found, as a message naming the element.
    pub(crate) fn validate(&self) -> Result<(), String> {
        let n = self.corners.len();
        if n == 0 {
            return Err("no elements".into());
        }
        if n > MAX_ELEMENTS {
            return Err(GraphError::TooManyElements(n).to_string());
        }
        if self.normal.len() != n || self.area.len() != n {
            return Err(format!(
                "{n} elements but {} normals and {} areas",
                self.normal.len(),
                self.area.len()
            ));
        }
        let m = self.neighbours.num_elements();
        if m != 0 && m != n {
            return Err(format!("{n} elements but a neighbour list of {m}"));
        }
        let np = self.positions.len();
        for (e, c) in self.corners.iter().enumerate() {
            if let Some(&v) = c.iter().find(|&&v| v as usize >= np) {
                return Err(format!(
                    "corner {v} of element {e} is out of range: there are {np} positions"
                ));
            }
        }
        if let Some(v) = self
            .positions
            .iter()
            .position(|p| !p.iter().all(|x| x.is_finite()))
        {
            return Err(format!(
                "position {v} is not finite: {:?}",
                self.positions[v]
            ));
        }
        if let Some(e) = self
            .normal
            .iter()
            .position(|p| !p.iter().all(|x| x.is_finite()) || crate::geometry::norm2(*p) == 0.0)
        {
            return Err(format!(
                "the normal of element {e} is {:?}: normals must be finite and non-zero",
                self.normal[e]
            ));
        }
        if let Some(e) = self.area.iter().position(|a| !(a.is_finite() && *a >= 0.0)) {
            return Err(format!(
                "the area of element {e} is {}: areas must be finite and >= 0",
                self.area[e]
            ));
        }
        Ok(())
    }
}

/// Connected components of the graph of edge neighbours (`neighbors`, [`NO_FACE`] for none)
/// and extra neighbours, numbered in order of their lowest element (so with no extra
/// neighbours they are those of [`crate::mesh::topology::components`]).
pub fn components(neighbors: &[[u32; 3]], extra: &Neighbours) -> (Vec<u32>, usize) {
    let n = neighbors.len();
    let mut component = vec![u32::MAX; n];
    let mut stack = Vec::new();
    let mut count = 0u32;
    for e in 0..n {
        if component[e] != u32::MAX {
            continue;
        }
        component[e] = count;
        stack.push(e as u32);
        while let Some(g) = stack.pop() {
            let g = g as usize;
            for &h in neighbors[g].iter().chain(extra.of(g)) {
                if h != NO_FACE && component[h as usize] == u32::MAX {
                    component[h as usize] = count;
                    stack.push(h);
                }
            }
        }
        count += 1;
    }
    (component, count as usize)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn pairs_become_a_symmetric_sorted_list() {
        let g = Neighbours::from_pairs(5, [(3, 1), (1, 3), (0, 4), (2, 2), (4, 1)]).unwrap();
        assert_eq!(g.of(0), &[4]);
        assert_eq!(g.of(1), &[3, 4]);
        assert_eq!(g.of(2), &[] as &[u32]);
        assert_eq!(g.of(4), &[0, 1]);
        assert_eq!(g.num_edges(), 3);
        assert_eq!(g.pairs().collect::<Vec<_>>(), vec![(0, 4), (1, 3), (1, 4)]);
        assert_eq!(
            Neighbours::from_lists(&[vec![1], vec![], vec![0, 1]]).unwrap(),
            Neighbours::from_pairs(3, [(0, 1), (2, 0), (2, 1)]).unwrap()
        );
        assert!(matches!(
            Neighbours::from_pairs(2, [(0, 2)]),
            Err(GraphError::OutOfRange { id: 2, .. })
        ));
        assert!(Neighbours::from_pairs(3, [(1, 1)]).unwrap().is_empty());
    }

    #[test]
    fn renumbering_and_components() {
        let g = Neighbours::from_pairs(4, [(0, 3)]).unwrap();
        // new_id: 0→2, 1→0, 2→3, 3→1
        let r = g.renumbered(&[2, 0, 3, 1]);
        assert_eq!(r.of(2), &[1]);
        assert_eq!(r.of(1), &[2]);
        let none = [[NO_FACE; 3]; 4];
        let (c, n) = components(&none, &g);
        assert_eq!((c, n), (vec![0, 1, 2, 0], 3));
        let tri = [
            [1, NO_FACE, NO_FACE],
            [0, NO_FACE, NO_FACE],
            [NO_FACE; 3],
            [NO_FACE; 3],
        ];
        let dup = Neighbours::from_pairs(4, [(0, 1), (2, 3)]).unwrap();
        assert_eq!(
            dup.without_edges_of(&tri).pairs().collect::<Vec<_>>(),
            [(2, 3)]
        );
    }
}
