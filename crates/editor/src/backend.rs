//! `sinew render --backend`: the CPU reference or the GPU renderer (`sinew-gpu`), and `auto`,
//! which takes the GPU when a hardware adapter exists and the method runs there (a software
//! adapter such as lavapipe's llvmpipe is far slower than the CPU path, so `auto` skips it).
//!
//! [`open`] decides once per command (and says on stderr which adapter it uses, or why it falls
//! back to the CPU); [`render`] then draws each frame with the renderer it opened, so a frame
//! sequence builds the GPU pipelines once.

use anyhow::{Context, Result};
use sinew_core::deform::SharedWeights;
use sinew_core::live::TraceError;
use sinew_core::scene::Scene;
use sinew_core::trace::RenderControl;
use sinew_core::trace::antialias::{Antialiased, antialiased, samples_that_fit};
use sinew_core::trace::control::MAX_TRACE_WORK_PER_PIXEL;
use sinew_core::trace::method::{
    CurveOptions, Method, MethodRender, RenderError, render_scene_controlled,
};
use sinew_gpu::{GpuContext, GpuRenderer};
use std::sync::atomic::{AtomicU32, Ordering};

/// Where a render runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// The GPU when a hardware adapter exists and the method runs there, else the CPU.
    Auto,
    /// The GPU renderer; an error when there is no adapter or the method does not run there.
    Gpu,
    /// The CPU reference renderer.
    Cpu,
}

/// Opens the GPU when `backend` asks for it and `method` runs there: `Ok(None)` means render on
/// the CPU (with `auto`, after saying why on stderr).
pub fn open(backend: Backend, method: Method) -> Result<Option<GpuContext>> {
    if backend == Backend::Cpu {
        return Ok(None);
    }
    if let Err(why) = sinew_gpu::runs_on_gpu(method) {
        if backend == Backend::Auto {
            eprintln!("rendering on the CPU: {why}");
            return Ok(None);
        }
        anyhow::bail!("--backend gpu: {why}");
    }
    match GpuContext::new() {
        Ok(context) if backend == Backend::Auto && context.is_software() => {
            eprintln!(
                "rendering on the CPU: the only GPU adapter, {}, is a software rasterizer and slower \
                 than the CPU path (--backend gpu uses it anyway)",
                context.adapter_name()
            );
            Ok(None)
        }
        Ok(context) => {
            eprintln!("rendering on the GPU: {}", context.adapter_name());
            Ok(Some(context))
        }
        Err(e) if backend == Backend::Auto => {
            eprintln!("rendering on the CPU: {e}");
            Ok(None)
        }
        Err(e) => Err(e).context("--backend gpu"),
    }
}

/// Builds the GPU renderer on `context`.
pub fn renderer(context: &GpuContext) -> Result<GpuRenderer<'_>> {
    GpuRenderer::new(context).context("could not set up the GPU renderer")
}

/// Renders `scene` with `method` on `gpu` when given, else on the CPU, reporting rows to
/// `control` (the GPU reports none until the frame is done) and stopping when it is cancelled.
pub fn render(
    gpu: Option<&GpuRenderer<'_>>,
    scene: &Scene,
    method: Method,
    curve: &CurveOptions,
    weights: &[SharedWeights],
    control: &RenderControl<'_>,
) -> Result<MethodRender> {
    let Some(renderer) = gpu else {
        return Ok(render_scene_controlled(
            scene, method, curve, weights, control,
        )?);
    };
    if std::env::var_os(INJECT_DEVICE_LOSS).is_some() {
        renderer.context().device.destroy();
    }
    match renderer.render(scene, method, curve, weights) {
        Ok(frame) => {
            control.rows_finished(scene.render.height);
            Ok(frame.into_method_render(method))
        }
        Err(e) if e.is_device_fault() => {
            eprintln!(
                "the GPU failed ({}: {e}); rendering this frame on the CPU instead",
                renderer.adapter_name()
            );
            Ok(render_scene_controlled(
                scene, method, curve, weights, control,
            )?)
        }
        Err(e) => Err(e).with_context(|| format!("on the GPU ({})", renderer.adapter_name())),
    }
}

/// A still of `scene`: [`render`] at its size and, with `samples` above 1, antialiased from a
/// `samples × samples` supersampled render on the same backend
/// ([`sinew_core::trace::antialias`]); depth and counts stay those of the pixel centres.
///
/// The still and its samples share one tracing work budget, that of the still's own pixels
/// ([`MAX_TRACE_WORK_PER_PIXEL`] each), so antialiasing cannot make a still dearer than the
/// budget allows: samples that would pass it are skipped ([`Antialiased::skipped`]). Rows are
/// reported to `control`, and cancelling it cancels the still.
pub fn render_still(
    gpu: Option<&GpuRenderer<'_>>,
    scene: &Scene,
    method: Method,
    curve: &CurveOptions,
    weights: &[SharedWeights],
    samples: u32,
    control: &RenderControl<'_>,
) -> Result<Antialiased> {
    let reported = AtomicU32::new(0);
    let forward = |done: u32| {
        let before = reported.swap(done, Ordering::Relaxed);
        control.rows_finished(done.saturating_sub(before));
    };
    let pixels = u64::from(scene.render.width) * u64::from(scene.render.height);
    let mut still = RenderControl::new(&forward)
        .with_work_budget(pixels.saturating_mul(MAX_TRACE_WORK_PER_PIXEL));
    if let Some(token) = control.cancel_token() {
        still = still.cancelled_by(token);
    }
    antialiased(
        scene,
        samples,
        |s, mask| {
            // The CPU tracers trace only the pixels the samples are read for.
            still.trace_only(mask.cloned());
            render(gpu, s, method, curve, weights, &still)
        },
        |e| {
            matches!(
                e.downcast_ref::<TraceError>(),
                Some(TraceError::Render(RenderError::TraceWork { .. }))
            )
        },
    )
}

/// Rows a [`render_still`] of a `width × height` image reports in all: the image's and its
/// sample render's.
pub fn still_rows(width: u32, height: u32, samples: u32) -> u32 {
    let k = samples_that_fit(width, height, samples);
    let extra = if k > 1 { height * k } else { 0 };
    height + extra
}

/// Set (to anything) in the environment, the GPU device is destroyed before each frame: how a
/// test makes the device fault that [`render`] falls back to the CPU from.
pub const INJECT_DEVICE_LOSS: &str = "SINEW_TEST_LOSE_GPU_DEVICE";
