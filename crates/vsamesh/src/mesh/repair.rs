//! Load-time repair.
