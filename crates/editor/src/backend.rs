//! `sinew render --backend`: the CPU reference or the GPU renderer (`sinew-gpu`), and `auto`,
//! which takes the GPU when an adapter exists and the method runs there.

use anyhow::{Context, Result};
use sinew_core::deform::SharedWeights;
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method, MethodRender};
use sinew_gpu::{GpuContext, GpuMethod, GpuRenderer};

/// Where a render runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// The GPU when an adapter exists and the method runs there, else the CPU.
    Auto,
    /// The GPU renderer; an error when there is no adapter or the method does not run there.
    Gpu,
    /// The CPU reference renderer.
    Cpu,
}

/// The GPU form of `method`, or why it has none.
pub fn gpu_method(method: Method) -> Result<GpuMethod, String> {
    match method {
        Method::Undeformed => Ok(GpuMethod::Undeformed),
        Method::Nlst(settings) => Ok(GpuMethod::Nlst(settings)),
        Method::Naive => Ok(GpuMethod::Naive { step_scale: 1.0 }),
        Method::SmallStep { step_scale } => Ok(GpuMethod::Naive { step_scale }),
        Method::Volume(settings) => Ok(GpuMethod::Volume(settings)),
        other => Err(format!(
            "method {} runs on the CPU only (the GPU renders undeformed, naive, small-step, nlst, nlst-plus and volume)",
            other.name()
        )),
    }
}

/// A render made on the GPU, as the CPU path reports it, and the adapter that made it.
pub struct GpuOutcome {
    /// The render with the CPU path's bookkeeping.
    pub result: MethodRender,
    /// The adapter's name.
    pub adapter: String,
}

/// Renders `scene` with `method` on the GPU when `backend` allows it; `Ok(None)` means the CPU
/// should render (with `auto`, after saying why on stderr).
pub fn try_gpu(
    backend: Backend,
    scene: &Scene,
    method: Method,
    curve: &CurveOptions,
    weights: &[SharedWeights],
) -> Result<Option<GpuOutcome>> {
    if backend == Backend::Cpu {
        return Ok(None);
    }
    let gpu = match gpu_method(method) {
        Ok(gpu) => gpu,
        Err(why) if backend == Backend::Auto => {
            eprintln!("rendering on the CPU: {why}");
            return Ok(None);
        }
        Err(why) => anyhow::bail!("--backend gpu: {why}"),
    };
    let context = match GpuContext::new() {
        Ok(context) => context,
        Err(e) if backend == Backend::Auto => {
            eprintln!("rendering on the CPU: {e}");
            return Ok(None);
        }
        Err(e) => return Err(e).context("--backend gpu"),
    };
    let adapter = context.adapter_name();
    eprintln!("rendering on the GPU: {adapter}");
    let renderer = GpuRenderer::new(&context).context("could not set up the GPU renderer")?;
    let frame = renderer
        .render(scene, gpu, curve, weights)
        .with_context(|| format!("could not render on the GPU ({adapter})"))?;
    Ok(Some(GpuOutcome {
        result: MethodRender {
            render: frame.render,
            method,
            deformer_evals_total: frame.deformer_evals_total,
            triangles_before_subdivision: frame.triangles_before_subdivision,
            triangles: frame.triangles,
            fold_over_pixels: 0,
            inverse_failures: 0,
            start_error: None,
        },
        adapter,
    }))
}
