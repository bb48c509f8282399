//! Progress and cancellation of a render in flight.
//!
//! A [`RenderControl`] travels with every CPU tracer: each image row reports itself done through
//! it, and each row first asks it whether the render was cancelled, so a cancelled render stops
//! within a row's time. A [`CancelToken`] is the handle another thread holds to cancel.
//!
//! It also meters the render's work: each tracer allows itself [`MAX_TRACE_WORK_PER_PIXEL`] for
//! every pixel it traces ([`RenderControl::meter_pixels`]) and charges each pixel's work as it
//! finishes it ([`RenderControl::charge`]); a render that passes its allowance stops as a cancelled
//! one does, and the caller reports [`RenderControl::over_budget`] as an error (see
//! `docs/limits.md`).
//!
//! And it may say which pixels are wanted at all ([`PixelMask`]): the sample render of an
//! antialiased still traces only the samples of the pixels that use them.

use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

/// Most tracing work a render may do for each pixel it traces, in the units of
/// [`crate::hull::point_cost`] (one interpreter instruction at one point): 20 M a pixel, 5.1 G
/// for a 16 × 16 image, about 8 s of tracing on the two cores of the reference machine (the
/// dearest 16 × 16 scene measured, [`calibration_scene`], charged
/// 4.9 G units and took 7.7 s), which with the hull, mesh and weight budgets keeps a 16 × 16
/// render of any valid scene within about 10 s. The allowance is for the image as a whole, so a
/// few slow pixels (grazing rays that take every iteration) cost nothing while the rest are
/// cheap.
pub const MAX_TRACE_WORK_PER_PIXEL: u64 = 20_000_000;

/// The scene [`MAX_TRACE_WORK_PER_PIXEL`] is calibrated against, as RON, at `size × size`
/// pixels: 1024 overlapping spheres (the most a scene may hold), each displaced by six octaves of
/// noise, traced with the most iterations allowed and a tiny hit threshold. An evaluation runs
/// about 60 k instructions and a ray a few hundred of them: 4.9 G units at 16 × 16 (7.7 s in a
/// release build), within that image's budget of 5.1 G, while at 2 × 2 its costliest rays pass
/// their 80 M. The tests that check the budget render it.
pub fn calibration_scene(size: u32) -> String {
    let brushes: Vec<String> = (0..1024u32)
        .map(|i| {
            let f = |k: u32| (((i * k) % 97) as f32 / 97.0 - 0.5) * 0.2;
            format!(
                "Brush(shape: Sphere(radius: 1.0), transform: Transform(translation: ({:?}, \
                 {:?}, {:?})), displace: Some(Displace(amplitude: 0.3, frequency: 200.0, \
                 octaves: 6)))",
                f(7),
                f(13),
                f(29)
            )
        })
        .collect();
    format!(
        "Scene(version: 1, render: RenderSettings(width: {size}, height: {size}, \
         max_iterations: 100000, hit_threshold: 0.001), brushes: [{}])",
        brushes.join(", ")
    )
}

/// Work charged for each evaluation of the field on top of the interpreter's own count: the
/// step, bound and interval bookkeeping around it, in the same units.
pub(crate) const STEP_OVERHEAD: u64 = 8;

/// The pixels of a render that are wanted, in cells of `per_cell × per_cell` pixels: a render
/// of `cells_wide · per_cell` pixels a row traces pixel (i, j) when its cell
/// (i / per_cell, j / per_cell) is wanted, and leaves the others as misses with no work. The
/// sample render of an antialiased still uses it: its cells are the still's pixels.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PixelMask {
    cells_wide: u32,
    per_cell: u32,
    wanted: Vec<bool>,
}

impl PixelMask {
    /// The mask whose cell (x, y) is wanted when `wanted[y · cells_wide + x]`.
    pub fn new(cells_wide: u32, per_cell: u32, wanted: Vec<bool>) -> Self {
        Self {
            cells_wide,
            per_cell: per_cell.max(1),
            wanted,
        }
    }

    /// Whether pixel (i, j) of the render is traced.
    pub fn traces(&self, i: u32, j: u32) -> bool {
        self.wants(i / self.per_cell, j / self.per_cell)
    }

    /// Whether cell (x, y) is wanted.
    pub fn wants(&self, x: u32, y: u32) -> bool {
        self.wanted
            .get(y as usize * self.cells_wide as usize + x as usize)
            .copied()
            .unwrap_or(false)
    }

    /// How many cells are wanted.
    pub fn wanted_cells(&self) -> usize {
        self.wanted.iter().filter(|&&w| w).count()
    }
}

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
    /// Work charged so far.
    work: AtomicU64,
    /// Work allowed: grown by [`RenderControl::meter_pixels`] unless `fixed`.
    budget: AtomicU64,
    /// Whether the budget was set once for the whole render ([`RenderControl::with_work_budget`]).
    fixed: bool,
    /// The pixels the next render traces; `None`: all ([`RenderControl::trace_only`]).
    mask: Mutex<Option<Arc<PixelMask>>>,
}

impl std::fmt::Debug for RenderControl<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RenderControl")
            .field("cancelled", &self.cancelled())
            .field("rows", &self.rows_done())
            .field("work", &self.work_done())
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
            work: AtomicU64::new(0),
            budget: AtomicU64::new(0),
            fixed: false,
            mask: Mutex::new(None),
        }
    }

    /// Makes the tracers that render with this control from now on trace only the pixels of
    /// `mask` (all of them with `None`). The CPU's plain, curved and volume tracers follow it;
    /// the others (and the GPU) trace every pixel, which is never wrong, only dearer.
    pub fn trace_only(&self, mask: Option<Arc<PixelMask>>) {
        *self.mask.lock().unwrap_or_else(|e| e.into_inner()) = mask;
    }

    /// The pixels a tracer starting now traces ([`RenderControl::trace_only`]).
    pub(crate) fn pixel_mask(&self) -> Option<Arc<PixelMask>> {
        self.mask.lock().unwrap_or_else(|e| e.into_inner()).clone()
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

    /// The same control with a budget of `work` for the whole render, in place of
    /// [`MAX_TRACE_WORK_PER_PIXEL`] for each pixel traced (tests that refuse a render just past
    /// what it needs).
    pub fn with_work_budget(mut self, work: u64) -> Self {
        self.budget = AtomicU64::new(work);
        self.fixed = true;
        self
    }

    /// The token that cancels this control, if any: a caller that makes a control of its own
    /// for part of a render passes it on.
    pub fn cancel_token(&self) -> Option<&CancelToken> {
        self.cancel.as_ref()
    }

    /// Whether the render should stop now: it was cancelled or has passed its work budget.
    pub fn cancelled(&self) -> bool {
        self.cancel.as_ref().is_some_and(CancelToken::is_cancelled) || self.over_budget()
    }

    /// Whether the render has done more work than its budget allows.
    pub fn over_budget(&self) -> bool {
        self.work_done() > self.work_budget()
    }

    /// Work charged so far, in the units of [`crate::hull::point_cost`].
    pub fn work_done(&self) -> u64 {
        self.work.load(Ordering::Relaxed)
    }

    /// Work allowed so far: [`MAX_TRACE_WORK_PER_PIXEL`] for each pixel traced, or the budget
    /// set by [`RenderControl::with_work_budget`].
    pub fn work_budget(&self) -> u64 {
        self.budget.load(Ordering::Relaxed)
    }

    /// Allows the work of `pixels` more traced pixels; each tracer calls it once for its image.
    pub(crate) fn meter_pixels(&self, pixels: u64) {
        if !self.fixed {
            let allowance = pixels.saturating_mul(MAX_TRACE_WORK_PER_PIXEL);
            // Saturating: an image can never make the budget wrap to a small number.
            let _ = self
                .budget
                .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |b| {
                    Some(b.saturating_add(allowance))
                });
        }
    }

    /// Charges `work` and says whether the render is still within its budget (the tracer stops
    /// its row when not).
    pub(crate) fn charge(&self, work: u64) -> bool {
        let done = self
            .work
            .fetch_add(work, Ordering::Relaxed)
            .saturating_add(work);
        done <= self.work_budget()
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

/// A deformation that counts its evaluations, so a tracer can charge what shading and Newton
/// inverses spent on it; one lives in each row's task (it is not `Sync`).
pub(crate) struct CountedDeform<'a> {
    inner: &'a dyn crate::deform::Deform,
    evals: std::cell::Cell<u64>,
}

impl<'a> CountedDeform<'a> {
    /// Counts the evaluations of `inner`, from none.
    pub(crate) fn new(inner: &'a dyn crate::deform::Deform) -> Self {
        Self {
            inner,
            evals: std::cell::Cell::new(0),
        }
    }

    /// The work of the evaluations counted so far.
    pub(crate) fn work(&self) -> u64 {
        self.evals.get().saturating_mul(self.inner.eval_cost())
    }

    fn count(&self) {
        self.evals.set(self.evals.get() + 1);
    }
}

impl crate::deform::Deform for CountedDeform<'_> {
    fn forward(&self, p: glam::Vec3) -> glam::Vec3 {
        self.count();
        self.inner.forward(p)
    }

    fn eval(&self, p: glam::Vec3) -> crate::deform::Evaluation {
        self.count();
        self.inner.eval(p)
    }

    fn support(&self) -> crate::deform::Support {
        self.inner.support()
    }

    fn fold_layer(&self, p: glam::Vec3) -> usize {
        self.count();
        self.inner.fold_layer(p)
    }

    fn eval_cost(&self) -> u64 {
        self.inner.eval_cost()
    }
}
