//! One interface over the CPU and GPU tracers.

use super::compiled::CompiledScene;
use super::hulls::HullStages;
use super::viewport::Viewport;
use crate::trace::RenderControl;
use crate::trace::method::{MethodRender, RenderError, trace_on_cpu};

/// Why a trace returned no image.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// A stage could not be built (a hull or mesh).
    #[error(transparent)]
    Render(#[from] RenderError),
    /// The caller cancelled the render through its [`RenderControl`]; no image is returned.
    #[error("the render was cancelled")]
    Cancelled,
    /// The backend cannot run the request or failed while running it.
    #[error("{backend}: {message}")]
    Backend {
        /// Which backend, e.g. "gpu (llvmpipe, Vulkan)".
        backend: String,
        /// What went wrong, and what to do instead where there is an alternative.
        message: String,
    },
}

/// A renderer that draws a [`Viewport`] of a [`CompiledScene`], with hulls from [`HullStages`].
///
/// Every backend returns the same [`MethodRender`] for the same inputs (parity tests hold the GPU
/// to the CPU), reports finished rows and honours cancellation through `control`.
pub trait Tracer {
    /// A short name of the backend, e.g. `cpu` or the GPU adapter's name.
    fn backend(&self) -> String;

    /// Draws `view` of `scene`.
    fn trace(
        &mut self,
        scene: &CompiledScene,
        hulls: &mut HullStages,
        view: &Viewport,
        control: &RenderControl<'_>,
    ) -> Result<MethodRender, TraceError>;
}

/// The CPU reference tracer: every method, on all cores (rayon), cancelled between rows.
///
/// `mesh` and `ground-truth` check for cancellation only before and after their frame.
#[derive(Debug, Clone, Copy, Default)]
pub struct CpuTracer;

impl Tracer for CpuTracer {
    fn backend(&self) -> String {
        "cpu".to_owned()
    }

    fn trace(
        &mut self,
        scene: &CompiledScene,
        hulls: &mut HullStages,
        view: &Viewport,
        control: &RenderControl<'_>,
    ) -> Result<MethodRender, TraceError> {
        trace_on_cpu(scene, hulls, view, control)
    }
}
