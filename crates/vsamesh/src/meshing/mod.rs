//! Meshing (paper §4): anchors, chords, discrete constrained Delaunay triangulation, polygons.
