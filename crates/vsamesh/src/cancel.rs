//! Cooperative cancellation of long computations.
//!
//! A [`Cancel`] token is shared between a computation and whoever may stop it (a signal
//! handler, a user interface, the Python binding's Ctrl-C watcher). The computation polls it
//! between its steps — a Lloyd iteration, a seeding level, an insertion of the error-target
//! search — and, once it is set, stops at the next step boundary with its state left valid
//! (the last completed step) and reports [`crate::ApproxError::Cancelled`]. Polling is one
//! relaxed atomic load, so checking often costs nothing measurable.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A cancellation flag; clones share it. The default token is never set unless someone calls
/// [`Cancel::cancel`] on it or on a clone.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// A new token, not cancelled.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks every computation polling this token (or a clone) to stop.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether [`Cancel::cancel`] was called (and not [`Cancel::reset`] since).
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// Clears the flag, so the token can serve the next computation.
    pub fn reset(&self) {
        self.0.store(false, Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    use super::Cancel;

    #[test]
    fn clones_share_the_flag() {
        let a = Cancel::new();
        let b = a.clone();
        assert!(!b.is_cancelled());
        a.cancel();
        assert!(b.is_cancelled());
        b.reset();
        assert!(!a.is_cancelled());
    }
}
