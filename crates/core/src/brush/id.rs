//! Stable brush identities: what a selection, an undo step or a compiled constant range refers
//! to, so that reordering, regrouping or undoing never makes it point at another brush.

use std::num::NonZeroU64;
use std::sync::atomic::{AtomicU64, Ordering};

/// The next identity to hand out; identities are unique for the life of the process.
static NEXT: AtomicU64 = AtomicU64::new(1);

/// Which brush a thing refers to, unique within a process.
///
/// Identities are runtime data, not authored: a scene file holds none, loading gives each brush
/// a fresh one, and [`Brush`](super::Brush)'s equality ignores them (two scenes with the same
/// content are equal whatever their identities). A clone keeps its identity, so an undo
/// snapshot still refers to the same brushes; a duplicate made for the user takes fresh ones
/// ([`Brush::with_fresh_ids`](super::Brush::with_fresh_ids)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BrushId(NonZeroU64);

impl BrushId {
    /// An identity no other brush in this process has.
    pub fn fresh() -> Self {
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        Self(NonZeroU64::new(n).expect("the identity counter starts at 1 and never wraps"))
    }

    /// The identity as a number (for display and hashing).
    pub fn get(self) -> u64 {
        self.0.get()
    }
}

impl Default for BrushId {
    /// A fresh identity, so every brush that is made or loaded gets its own.
    fn default() -> Self {
        Self::fresh()
    }
}

impl std::fmt::Display for BrushId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "#{}", self.0)
    }
}
