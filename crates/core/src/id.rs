//! Stable identities of authored things — brushes, deformers, joints: what a selection, an undo
//! step or a compiled constant range refers to, so that reordering, regrouping or undoing never
//! makes it point at another thing.
//!
//! Identities are runtime data, not authored: a scene file holds none, loading gives each thing
//! a fresh one, and equality of the things ignores them (two scenes with the same content are
//! equal whatever their identities; `partial_eq_ignoring_id` writes that equality). A clone
//! keeps its identities, so an undo snapshot still refers to the same things; a duplicate made
//! for the user takes fresh ones.

use std::num::NonZeroU64;
use std::sync::atomic::{AtomicU64, Ordering};

/// The next identity to hand out; identities of every kind are unique for the life of the
/// process.
static NEXT: AtomicU64 = AtomicU64::new(1);

fn next() -> NonZeroU64 {
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    NonZeroU64::new(n).expect("the identity counter starts at 1 and never wraps")
}

/// Defines an identity type: a fresh value from `fresh()` or `Default`, shown as `#n`.
macro_rules! identity {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(NonZeroU64);

        impl $name {
            /// An identity nothing else in this process has.
            pub fn fresh() -> Self {
                Self(next())
            }

            /// The identity as a number (for display and hashing).
            pub fn get(self) -> u64 {
                self.0.get()
            }
        }

        impl Default for $name {
            /// A fresh identity, so everything that is made or loaded gets its own.
            fn default() -> Self {
                Self::fresh()
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "#{}", self.0)
            }
        }
    };
}

identity!(
    /// Which brush a thing refers to (a [`Brush`](crate::brush::Brush)'s `id`).
    BrushId
);
identity!(
    /// Which deformer a thing refers to (the `id` of a [`Twist`](crate::deform::Twist),
    /// [`Bend`](crate::deform::Bend), [`Kelvinlet`](crate::deform::Kelvinlet),
    /// [`Ffd`](crate::deform::Ffd) or [`Skin`](crate::deform::Skin)).
    DeformerId
);
identity!(
    /// Which joint of a skeleton a thing refers to (a [`Joint`](crate::deform::Joint)'s `id`).
    JointId
);

/// Implements `PartialEq` for a struct with an `id` field by comparing every other field, which
/// must all be named: the destructuring is exhaustive, so a field added later cannot be left
/// out of equality by accident.
macro_rules! partial_eq_ignoring_id {
    ($ty:ident { $($field:ident),+ $(,)? }) => {
        impl PartialEq for $ty {
            fn eq(&self, other: &Self) -> bool {
                let Self { id: _, $($field),+ } = self;
                $(*$field == other.$field)&&+
            }
        }
    };
}
pub(crate) use partial_eq_ignoring_id;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identities_are_fresh_across_kinds() {
        let (a, b) = (BrushId::fresh(), DeformerId::fresh());
        let c = JointId::default();
        assert_ne!(a.get(), b.get());
        assert_ne!(b.get(), c.get());
        assert_eq!(format!("{a}"), format!("#{}", a.get()));
    }

    struct Pair {
        id: JointId,
        a: u32,
        b: f32,
    }
    partial_eq_ignoring_id!(Pair { a, b });

    #[test]
    fn equality_ignores_the_identity_only() {
        let p = Pair {
            id: JointId::fresh(),
            a: 1,
            b: 2.0,
        };
        let same = Pair {
            id: JointId::fresh(),
            a: 1,
            b: 2.0,
        };
        assert!(p == same && p.id != same.id);
        assert!(p != Pair { b: 3.0, ..same });
    }
}
