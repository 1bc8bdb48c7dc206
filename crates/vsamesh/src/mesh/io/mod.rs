//! Mesh file formats: OBJ, OFF, PLY and STL readers; OBJ, OFF and PLY writers.
