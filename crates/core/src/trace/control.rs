//! Progress and cancellation of a render in flight.
//!
//! A [`RenderControl`] travels with every CPU tracer: each image row reports itself done through
//! it, and each row first asks it whether the render was cancelled, so a cancelled render stops
//! within a row's time. A [`CancelToken`] is the handle another thread holds to cancel.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

/// A flag another thread sets to stop a render; cheap to clone, all clones share one flag.
#[derive(Debug, Clone, Default)]
pub struct CancelToken(Arc<AtomicBool>);

impl CancelToken {
    /// A token not cancelled yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks every render holding this token to stop.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether [`CancelToken::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// What a tracer reports to and learns from its caller while it runs.
pub struct RenderControl<'a> {
    on_rows: &'a (dyn Fn(u32) + Sync),
    cancel: Option<CancelToken>,
    rows: AtomicU32,
}

impl std::fmt::Debug for RenderControl<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RenderControl")
            .field("cancelled", &self.cancelled())
            .field("rows", &self.rows_done())
            .finish_non_exhaustive()
    }
}

impl<'a> RenderControl<'a> {
    /// Calls `on_rows` with the number of rows finished after each row; never cancelled.
    pub fn new(on_rows: &'a (dyn Fn(u32) + Sync)) -> Self {
        Self {
            on_rows,
            cancel: None,
            rows: AtomicU32::new(0),
        }
    }

    /// Reports nothing and is never cancelled.
    pub fn silent() -> RenderControl<'static> {
        RenderControl::new(&|_| {})
    }

    /// The same control, stopped when `token` is cancelled.
    pub fn cancelled_by(mut self, token: &CancelToken) -> Self {
        self.cancel = Some(token.clone());
        self
    }

    /// Whether the render should stop now.
    pub fn cancelled(&self) -> bool {
        self.cancel.as_ref().is_some_and(CancelToken::is_cancelled)
    }

    /// Rows finished so far.
    pub fn rows_done(&self) -> u32 {
        self.rows.load(Ordering::Relaxed)
    }

    /// Records one finished row and reports the count.
    pub(crate) fn row_done(&self) {
        self.rows_finished(1);
    }

    /// Records `rows` rows finished at once (a backend that finishes a frame in one piece, such
    /// as the GPU) and reports the count.
    pub fn rows_finished(&self, rows: u32) {
        let done = self.rows.fetch_add(rows, Ordering::Relaxed) + rows;
        (self.on_rows)(done);
    }
}
