//! Undeformed hull builds on a thread of their own, so that a caller which must not wait — a
//! paint callback on the UI thread, a drag whose kept hull stopped enclosing the shape — asks
//! for a hull, gets `None` at once, and draws with it a later frame.
//!
//! A [`HullJob`] owns copies of what the build reads (the authored scene and its program), so
//! the caller may change its own scene meanwhile. Dropping or replacing a job cancels it: the
//! build checks the flag as often as [`build_hull_cancellable`](crate::hull::build_hull_cancellable)
//! does and stops soon after.

use crate::hull::{HullError, HullMesh, HullSettings};
use crate::ir::Program;
use crate::scene::Scene;
use crate::trace::method::undeformed_curved_hull;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// What the build thread and its owner share.
#[derive(Debug, Default)]
struct Shared {
    cancel: AtomicBool,
    result: Mutex<Option<Result<HullMesh, HullError>>>,
}

/// One undeformed curved hull being built on another thread, for the field whose stage key is
/// [`HullJob::key`].
#[derive(Debug)]
pub(super) struct HullJob {
    key: u64,
    /// The scene the hull is built for and its program (what [`super::HullStages`] records the
    /// hull was built from).
    pub(super) source: Arc<(Scene, Program)>,
    shared: Arc<Shared>,
}

impl HullJob {
    /// Starts building the undeformed curved hull of `program` (compiled from `scene`) with
    /// `settings` on a new thread. Where no thread can be started, builds it here.
    pub(super) fn start(
        key: u64,
        scene: &Scene,
        program: &Program,
        settings: HullSettings,
    ) -> Self {
        let shared = Arc::new(Shared::default());
        let job = Self {
            key,
            source: Arc::new((scene.clone(), program.clone())),
            shared: Arc::clone(&shared),
        };
        let source = Arc::clone(&job.source);
        // Cloning the closure clones two `Arc`s: the fallback below needs its own copy, since
        // a refused spawn drops the one it was given.
        let build = move || {
            let cancelled = || shared.cancel.load(Ordering::Relaxed);
            let (scene, program) = &*source;
            let result = undeformed_curved_hull(scene, program, &settings, &cancelled);
            *shared.result.lock().unwrap_or_else(|e| e.into_inner()) = Some(result);
        };
        let spawned = std::thread::Builder::new()
            .name("sinew hull".into())
            .spawn(build.clone());
        if spawned.is_err() {
            build();
        }
        job
    }

    /// The stage key of the field this job builds for.
    pub(super) fn key(&self) -> u64 {
        self.key
    }

    /// The finished build's result, once; `None` while it runs (never blocks).
    pub(super) fn take(&self) -> Option<Result<HullMesh, HullError>> {
        self.shared
            .result
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
    }
}

impl Drop for HullJob {
    /// A job nobody will read is cancelled.
    fn drop(&mut self) {
        self.shared.cancel.store(true, Ordering::Relaxed);
    }
}
