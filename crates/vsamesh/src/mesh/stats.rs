//! Mesh statistics for `vsamesh info`.
