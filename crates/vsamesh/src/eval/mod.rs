//! Evaluation: Hausdorff and surface distances between meshes, distortion of labelled meshes.
