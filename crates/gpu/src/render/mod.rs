//! The GPU renderer: a deformed scene drawn by rasterizing its hull and tracing curved rays in a
//! compute pass, matched to `sinew_core::trace::method::render_scene` on the CPU.
//!
//! A frame runs in one command buffer:
//! 0. **Hull deformation** (`hull_deform`): the undeformed hull the CPU builds once per field
//!    ([`HullStages::undeformed_curved_cancellable`]: the offset surface) is uploaded when it
//!    changes, and its vertices are deformed on the GPU by the frame's deformer stack whenever
//!    the deformers change. Where the hull is subdivided for the view (off by default), the CPU
//!    deforms and subdivides it instead ([`HullStages::curved`]) and this pass does not run.
//! 1. **Hull pass** ([`hull_pass`]): the deformed hull is drawn [`HULL_LAYERS`]
//!    times for entries and as many for exits, depth-peeled, into an array texture holding per
//!    pixel the ray distance t of each crossing and the interpolated undeformed point.
//! 2. **Trace pass** (`nlst.wgsl`, `trace_curved`; `trace_undeformed` for plain sphere tracing):
//!    per pixel, the crossings are paired into intervals as
//!    `hull::intervals_from_hits` pairs them, and each interval is traced with Newton start
//!    refinement and the σ-parameterized Bogacki–Shampine/Euler integrator of `nlst_trace`
//!    (or the naive one), evaluating S and the edits by interpreting the same flat programs the
//!    CPU runs ([`PackedPrograms`]) and the deformers from the same plain data
//!    ([`DeformEncoding`]).
//!    Volume mode (`trace_volume`) integrates the density ρ(x̂)/det J along the same curved rays
//!    and writes its pixels itself.
//! 3. **Shading pass** (`shade`): the hit is shaded as on the CPU; colour, depth, counts and the
//!    termination reason come back per pixel.
//!
//! Pipelines do not depend on the scene: they are built once per [`GpuRenderer`], and a new
//! scene — a moved brush, a changed deformer — only fills buffers ([`GpuRenderer::pipelines_built`]
//! counts builds; a test checks it stays put).

mod blit;
mod frame;
mod hull_deform;
pub mod hull_pass;
mod programs;
mod resources;
#[cfg(test)]
mod tests;
mod volume;

pub(crate) use frame::KernelMethod;
pub use frame::{Frame, Hit, Pixel, method_prelude, termination_name, termination_prelude};
pub use hull_pass::{HULL_LAYERS, HullBuffers, HullPass, RasterParams};
pub use programs::PackedPrograms;

use crate::compute::{ComputeModule, storage_entry};
use crate::context::{GpuContext, GpuError};
use crate::kernels::deform::{DeformEncoding, GpuLayer};
use glam::Vec3;
use resources::FrameResources;
use sinew_core::deform::SharedWeights;
use sinew_core::image::Render;
use sinew_core::live::{CompiledScene, HullStages, TraceError, Tracer, Viewport};
use sinew_core::scene::Scene;
use sinew_core::trace::RenderControl;
use sinew_core::trace::method::{CurveOptions, Method, MethodRender, RenderError};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

/// The NLST kernel's entry point and bindings.
pub const NLST_WGSL: &str = include_str!("nlst.wgsl");

/// Invocations per workgroup along x and y; keep in sync with `@workgroup_size` in `nlst.wgsl`.
const TILE: u32 = 8;

/// The assembled NLST kernel: the opcode, deformer-kind and termination preludes, the
/// interpreter, the deformer stack, then `nlst.wgsl`.
pub fn nlst_source() -> String {
    let mut out = crate::kernels::prelude();
    for part in [
        crate::kernels::deform::prelude().as_str(),
        termination_prelude().as_str(),
        method_prelude().as_str(),
        crate::kernels::SDF_WGSL,
        crate::kernels::deform::DEFORM_LIB_WGSL,
        NLST_WGSL,
    ] {
        out.push('\n');
        out.push_str(part);
    }
    out
}

/// Whether the GPU renderer runs `method`; the error says why not and what to use instead.
pub fn runs_on_gpu(method: Method) -> Result<(), GpuError> {
    KernelMethod::new(method).map(|_| ())
}

/// A frame recorded into an encoder by [`GpuRenderer::record_view`], its pixels still on the
/// GPU.
#[derive(Debug, Clone, Copy)]
pub struct RecordedFrame {
    /// Traced width in pixels.
    pub width: u32,
    /// Traced height in pixels.
    pub height: u32,
    /// Hull triangles before subdivision (0 for the undeformed method).
    pub triangles_before_subdivision: u64,
    /// Hull triangles drawn.
    pub triangles: u64,
    /// Time to build or fetch the hull on the CPU (and upload it).
    pub hull_time: Duration,
}

/// A GPU frame and what it cost.
#[derive(Debug, Clone)]
pub struct GpuRender {
    /// Colour, depth, S evaluations, shading evaluations and terminations per pixel, as the CPU
    /// renderer fills them.
    pub render: Render,
    /// Deformer evaluations of the primary traces, summed over the pixels.
    pub deformer_evals_total: u64,
    /// Hull triangles before subdivision (0 for the undeformed method).
    pub triangles_before_subdivision: u64,
    /// Hull triangles drawn.
    pub triangles: u64,
    /// Time to build the hull on the CPU (and upload it).
    pub hull_time: Duration,
    /// Time to fill the buffers, record, run and read back the frame: everything but the hull.
    pub gpu_time: Duration,
    /// Of `gpu_time`, the CPU's part before submission: writing the kept buffers and recording
    /// the passes.
    pub record_time: Duration,
    /// Of `gpu_time`, copying the pixels back and mapping them, after the passes have finished.
    pub readback_time: Duration,
}

impl GpuRender {
    /// The frame as the CPU tracers report theirs, for `method`.
    pub fn into_method_render(self, method: Method) -> MethodRender {
        let fold_over_pixels = self.render.folded_pixels();
        MethodRender {
            render: self.render,
            method,
            deformer_evals_total: self.deformer_evals_total,
            triangles_before_subdivision: self.triangles_before_subdivision,
            triangles: self.triangles,
            fold_over_pixels,
            inverse_failures: 0,
            start_error: None,
        }
    }
}

/// The GPU side of the one tracer interface. A frame runs as one submission, so cancellation is
/// honoured before it is recorded and after it is read back (the stale frame is dropped), not in
/// the middle; rows are reported all at once. Implemented on a shared reference: the renderer
/// needs no exclusive access to draw, so many views can trace through one.
impl Tracer for &GpuRenderer<'_> {
    fn backend(&self) -> String {
        format!("gpu ({})", self.adapter_name())
    }

    fn trace(
        &mut self,
        scene: &CompiledScene,
        hulls: &mut HullStages,
        view: &Viewport,
        control: &RenderControl<'_>,
    ) -> Result<MethodRender, TraceError> {
        if control.cancelled() {
            return Err(TraceError::Cancelled);
        }
        let frame = self
            .render_view(scene, hulls, view)
            .map_err(|e| TraceError::Backend {
                backend: self.backend(),
                message: e.to_string(),
            })?;
        if control.cancelled() {
            return Err(TraceError::Cancelled);
        }
        control.rows_finished(frame.render.height);
        Ok(frame.into_method_render(view.method))
    }
}

/// Whether recording a frame waits for a hull that is not built yet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum HullWait {
    /// Build it on the calling thread.
    Wait,
    /// Build it on a background thread and record nothing until it is there.
    Background,
}

/// The GPU renderer: the hull raster pipelines, built at creation, and the trace and shading
/// passes of one NLST module, each built the first time a frame needs it and kept.
#[derive(Debug)]
pub struct GpuRenderer<'a> {
    context: &'a GpuContext,
    hull_pass: HullPass,
    hull_deform: hull_deform::HullDeform,
    nlst: ComputeModule,
    trace_curved: OnceLock<wgpu::ComputePipeline>,
    trace_undeformed: OnceLock<wgpu::ComputePipeline>,
    trace_volume: OnceLock<wgpu::ComputePipeline>,
    shade: OnceLock<wgpu::ComputePipeline>,
    resources: Mutex<FrameResources>,
    blit: blit::Blit,
}

impl<'a> GpuRenderer<'a> {
    /// Builds the hull pass and validates the NLST module on `context`; the compute pipelines
    /// follow on first use.
    pub fn new(context: &'a GpuContext) -> Result<Self, GpuError> {
        let hull_pass = HullPass::new(context)?;
        let layers = wgpu::BindGroupLayoutEntry {
            binding: 5,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Uint,
                view_dimension: wgpu::TextureViewDimension::D2Array,
                multisampled: false,
            },
            count: None,
        };
        let nlst = ComputeModule::new(
            context,
            "building the NLST passes",
            "sinew nlst",
            &nlst_source(),
            &[
                // The frame: storage, not uniform (see `frame` in nlst.wgsl).
                storage_entry(0, true),
                storage_entry(1, true),
                storage_entry(2, true),
                storage_entry(3, true),
                storage_entry(4, true),
                layers,
                storage_entry(6, false),
                storage_entry(7, false),
                storage_entry(8, true),
            ],
        )?;
        Ok(Self {
            context,
            hull_pass,
            hull_deform: hull_deform::HullDeform::new(context)?,
            nlst,
            trace_curved: OnceLock::new(),
            trace_undeformed: OnceLock::new(),
            trace_volume: OnceLock::new(),
            shade: OnceLock::new(),
            resources: Mutex::new(FrameResources::new()),
            blit: blit::Blit::new(context)?,
        })
    }

    /// Pipelines built so far on this renderer's context ([`GpuContext::pipelines_built`]): the
    /// two hull raster pipelines at creation, then the hull deformation pass, each trace pass
    /// and the shading pass once, the first time a frame uses it. A new scene, camera or parameter builds none.
    pub fn pipelines_built(&self) -> u32 {
        self.context.pipelines_built()
    }

    /// The compute passes `method` runs, in order, built now where not built yet.
    fn passes(&self, method: KernelMethod) -> Result<Vec<&wgpu::ComputePipeline>, GpuError> {
        let context = self.context;
        let get = |slot, entry| self.nlst.pipeline_in(context, slot, entry);
        Ok(match method {
            // Volume mode writes its pixels itself; the others trace, then shade.
            KernelMethod::Volume(_) => vec![get(&self.trace_volume, "trace_volume")?],
            KernelMethod::Undeformed => vec![
                get(&self.trace_undeformed, "trace_undeformed")?,
                get(&self.shade, "shade")?,
            ],
            _ => vec![
                get(&self.trace_curved, "trace_curved")?,
                get(&self.shade, "shade")?,
            ],
        })
    }

    /// The context this renderer draws on.
    pub fn context(&self) -> &'a GpuContext {
        self.context
    }

    /// The adapter's name.
    pub fn adapter_name(&self) -> String {
        self.context.adapter_name()
    }

    /// Renders `scene` with `method`: the one-shot form of [`GpuRenderer::render_view`], which
    /// compiles the scene and builds its hull stages with `curve` first, as the CPU does.
    /// `weights` holds one weight field per skin deformer; they must be grids (see
    /// [`DeformEncoding::with_weights`]).
    pub fn render(
        &self,
        scene: &Scene,
        method: Method,
        curve: &CurveOptions,
        weights: &[SharedWeights],
    ) -> Result<GpuRender, GpuError> {
        KernelMethod::new(method)?;
        let compiled = CompiledScene::new(scene, weights)?;
        let mut hulls = HullStages::new(curve.clone());
        self.render_view(&compiled, &mut hulls, &Viewport::of_scene(scene, method))
    }

    /// Draws `view` of `scene` on the GPU, taking the hull from `hulls` (built or deformed on the
    /// CPU only when its stage key changed) and reading the pixels back: [`GpuRenderer::record_view`]
    /// into an encoder of its own, submitted, then the pixels copied back to the CPU.
    pub fn render_view(
        &self,
        scene: &CompiledScene,
        hulls: &mut HullStages,
        view: &Viewport,
    ) -> Result<GpuRender, GpuError> {
        let started = Instant::now();
        let context = self.context;
        let mut encoder = context.device.create_command_encoder(&Default::default());
        let recorded = self.record_view(scene, hulls, view, &mut encoder)?;
        let record_time = started.elapsed().saturating_sub(recorded.hull_time);
        // The passes run in a submission of their own, so that the readback can be timed
        // apart from them.
        context.queue.submit([encoder.finish()]);
        context
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| match context.check_alive() {
                Err(lost) => lost,
                Ok(()) => GpuError::Readback(e.to_string()),
            })?;
        let readback_started = Instant::now();
        let mut encoder = context.device.create_command_encoder(&Default::default());
        let (w, h) = (recorded.width, recorded.height);
        let pixel_bytes = u64::from(w) * u64::from(h) * std::mem::size_of::<Pixel>() as u64;
        let data = {
            let mut resources = self.resources();
            let res = &mut *resources;
            context.checked("reading a frame back", || {
                res.readback
                    .reserve(context, pixel_bytes, &mut res.allocations);
                encoder.copy_buffer_to_buffer(
                    res.pixels.buffer(),
                    0,
                    res.readback.buffer(),
                    0,
                    pixel_bytes,
                );
                context.queue.submit([encoder.finish()]);
            })?;
            crate::compute::read_back(context, res.readback.buffer())?
        };
        let readback_time = readback_started.elapsed();
        let gpu_time = started.elapsed().saturating_sub(recorded.hull_time);
        let pixels: &[Pixel] = bytemuck::cast_slice(&data[..pixel_bytes as usize]);
        let mut render = Render::new(w, h);
        let mut deformer_evals_total = 0u64;
        for (k, px) in pixels.iter().enumerate() {
            render.color[k] = glam::Vec3::new(px.color[0], px.color[1], px.color[2]);
            render.depth[k] = if px.color[3] >= 0.0 {
                px.color[3]
            } else {
                f32::INFINITY
            };
            render.evals[k] = px.counts[0];
            render.shading_evals[k] = px.counts[1];
            (render.termination[k], render.fold[k]) = frame::split_termination(px.counts[2]);
            deformer_evals_total += u64::from(px.counts[3]);
        }
        Ok(GpuRender {
            render,
            deformer_evals_total,
            triangles_before_subdivision: recorded.triangles_before_subdivision,
            triangles: recorded.triangles,
            hull_time: recorded.hull_time,
            gpu_time,
            record_time,
            readback_time,
        })
    }

    /// Records the passes that draw `view` of `scene` into `encoder` (an application's, e.g.
    /// egui's in `egui_wgpu::CallbackTrait::prepare`), without submitting or reading back. The
    /// pixels stay on the GPU in the renderer's pixel buffer, for [`GpuRenderer::draw_recorded`]
    /// to paint, until the next frame is recorded. Buffers and textures are the renderer's own,
    /// kept across frames and grown only when a frame needs more
    /// ([`GpuRenderer::allocations`]).
    pub fn record_view(
        &self,
        scene: &CompiledScene,
        hulls: &mut HullStages,
        view: &Viewport,
        encoder: &mut wgpu::CommandEncoder,
    ) -> Result<RecordedFrame, GpuError> {
        let frame = self.record(scene, hulls, view, encoder, HullWait::Wait)?;
        Ok(frame.expect("a frame that waits for its hull is always recorded"))
    }

    /// [`GpuRenderer::record_view`] for a caller that must not wait (a paint callback on the UI
    /// thread): where the curved methods' undeformed hull is not built yet, it is built on a
    /// background thread ([`HullStages::curved_in_background`]) and this records nothing and
    /// returns `Ok(None)` at once; ask again next frame. The volume method still waits for its
    /// hull.
    pub fn record_view_when_ready(
        &self,
        scene: &CompiledScene,
        hulls: &mut HullStages,
        view: &Viewport,
        encoder: &mut wgpu::CommandEncoder,
    ) -> Result<Option<RecordedFrame>, GpuError> {
        self.record(scene, hulls, view, encoder, HullWait::Background)
    }

    fn record(
        &self,
        scene: &CompiledScene,
        hulls: &mut HullStages,
        view: &Viewport,
        encoder: &mut wgpu::CommandEncoder,
        wait: HullWait,
    ) -> Result<Option<RecordedFrame>, GpuError> {
        self.context.check_alive()?;
        let method = KernelMethod::new(view.method)?;
        let (deformers, weights, edits) = if method.uses_hull() {
            (
                scene.scene.deformers.as_slice(),
                scene.weights.as_slice(),
                scene.edits.clone(),
            )
        } else {
            (&[][..], &[][..], None)
        };
        let started = Instant::now();
        let programs = PackedPrograms::new(scene.program.clone(), edits)?;
        // The deformer encoding (skin weight grids included) is made once per deformer key.
        let deform_key = (method.uses_hull(), scene.keys.deformers);
        let encoding = {
            let mut res = self.resources();
            match &res.encoding {
                Some((key, encoding)) if *key == deform_key => Arc::clone(encoding),
                _ => {
                    let encoding = Arc::new(DeformEncoding::with_weights(deformers, weights)?);
                    res.encoding = Some((deform_key, Arc::clone(&encoding)));
                    encoding
                }
            }
        };
        // The hull to draw, and whether its vertices are still to be deformed here (always,
        // but where the CPU subdivided it for the view).
        let never = &|| false;
        let (hull, triangles_before, deform_here) = match method {
            KernelMethod::Undeformed => (None, 0, false),
            KernelMethod::Volume(settings) => {
                let hull = hulls
                    .undeformed_volume_cancellable(scene, &settings, never)
                    .map_err(RenderError::from)?;
                let count = hull.triangle_count() as u64;
                (Some(hull), count, true)
            }
            _ if !hulls.subdivides() => {
                let hull = match wait {
                    HullWait::Wait => hulls.undeformed_curved_cancellable(scene, never),
                    HullWait::Background => match hulls.undeformed_curved_in_background(scene) {
                        Ok(Some(hull)) => Ok(hull),
                        Ok(None) => return Ok(None),
                        Err(e) => Err(e),
                    },
                }
                .map_err(RenderError::from)?;
                let count = hull.triangle_count() as u64;
                (Some(hull), count, true)
            }
            _ => {
                let (hull, before) = match wait {
                    HullWait::Wait => hulls.curved(scene, view),
                    HullWait::Background => match hulls.curved_in_background(scene, view) {
                        Ok(Some(hull)) => Ok(hull),
                        Ok(None) => return Ok(None),
                        Err(e) => Err(e),
                    },
                }
                .map_err(RenderError::from)?;
                (Some(hull), before, false)
            }
        };
        let mut volume_data = match method {
            KernelMethod::Volume(settings) => {
                volume::encode_volume(&settings, &programs.base, &scene.scene.light)
            }
            _ => Vec::new(),
        };
        if volume_data.is_empty() {
            volume_data.push(0.0);
        }
        let (w, h) = view.traced_size();
        let context = self.context;
        let device = &context.device;
        let frame = Frame::new(
            view,
            &scene.scene.render,
            &scene.scene.light,
            &programs,
            method,
            encoding.layers.len() as u32,
            HULL_LAYERS,
        );
        let pixel_bytes = u64::from(w) * u64::from(h) * std::mem::size_of::<Pixel>() as u64;
        if pixel_bytes > device.limits().max_storage_buffer_binding_size {
            return Err(GpuError::DeviceLimit(format!(
                "a {w}×{h} frame needs {pixel_bytes} bytes of pixels, more than this device's \
                 max_storage_buffer_binding_size ({})",
                device.limits().max_storage_buffer_binding_size
            )));
        }
        let mut resources = self.resources();
        let res = &mut *resources;
        if let Some(hull) = &hull {
            res.hull_for(context, hull);
        }
        let hull_time = started.elapsed();

        let passes = self.passes(method)?;
        let deform_pipeline = if deform_here {
            Some(self.hull_deform.pipeline(context)?)
        } else {
            None
        };
        context.checked("recording a frame", || {
            let mut grown = res.layers_for(context, (w, h));
            let n = &mut res.allocations;
            if res.deform_written != Some(deform_key) {
                let mut deform_layers = encoding.layers.clone();
                if deform_layers.is_empty() {
                    deform_layers.push(GpuLayer { kind: 0, offset: 0 });
                }
                let mut deform_data = encoding.data.clone();
                if deform_data.is_empty() {
                    deform_data.push(0.0);
                }
                grown |= res
                    .deform_layers
                    .write(context, bytemuck::cast_slice(&deform_layers), n);
                grown |= res
                    .deform_data
                    .write(context, bytemuck::cast_slice(&deform_data), n);
                res.deform_written = Some(deform_key);
            }
            grown |= res.frame.write(context, bytemuck::bytes_of(&frame), n);
            grown |= res
                .instrs
                .write(context, bytemuck::cast_slice(&programs.instrs), n);
            grown |= res
                .consts
                .write(context, bytemuck::cast_slice(&programs.consts), n);
            grown |= res
                .volume
                .write(context, bytemuck::cast_slice(&volume_data), n);
            grown |= res.pixels.reserve(context, pixel_bytes, n);
            grown |= res.hits.reserve(context, pixel_bytes, n);
            grown |= res
                .blit_params
                .write(context, bytemuck::cast_slice(&[w, h, 0, 0]), n);
            if grown || res.bind_group.is_none() {
                res.bind_group = Some(self.bind_group(res));
                res.blit_bind_group = None;
            }
            let deform_with = scene.keys.deformers;
            if let (Some(hull), Some(pipeline)) = (&hull, deform_pipeline)
                && res.deformed_with != Some(deform_with)
            {
                let vertex_count = hull.undeformed.len() as u32;
                res.hull_deform_params.write(
                    context,
                    bytemuck::bytes_of(&hull_deform::HullDeformParams::new(
                        vertex_count,
                        encoding.layers.len() as u32,
                    )),
                    &mut res.allocations,
                );
                self.hull_deform.record(
                    context,
                    pipeline,
                    encoder,
                    &hull_deform::HullDeformBuffers {
                        params: res.hull_deform_params.buffer(),
                        layers: res.deform_layers.buffer(),
                        data: res.deform_data.buffer(),
                        vertices: res.hull_vertices.buffer(),
                    },
                    vertex_count,
                );
                res.deformed_with = Some(deform_with);
                res.hull_deformations += 1;
            }
            let size = frame::scene_size(&programs.base);
            let n = &mut res.allocations;
            for buffer in &mut res.raster_params {
                if buffer.reserve(context, std::mem::size_of::<RasterParams>() as u64, n) {
                    // The layers' bind groups name the old buffer.
                    if let Some(layers) = &mut res.layers {
                        layers.raster_bind_groups.clear();
                    }
                }
            }
            let layers = res
                .layers
                .as_mut()
                .expect("layers_for made the layer texture");
            // Without a hull (the undeformed method) the passes only clear the layers.
            self.hull_pass.record(
                context,
                encoder,
                hull.as_ref()
                    .and(res.hull.as_ref().map(|(_, buffers)| buffers)),
                layers,
                [res.raster_params[0].buffer(), res.raster_params[1].buffer()],
                &view.camera,
                (1e-4 * size, 2.0 * scene.scene.render.max_distance + size),
            );
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sinew nlst"),
                timestamp_writes: None,
            });
            pass.set_bind_group(0, res.bind_group.as_ref(), &[]);
            for pipeline in &passes {
                pass.set_pipeline(pipeline);
                pass.dispatch_workgroups(w.div_ceil(TILE), h.div_ceil(TILE), 1);
            }
        })?;
        res.recorded = Some((w, h));
        Ok(Some(RecordedFrame {
            width: w,
            height: h,
            triangles_before_subdivision: triangles_before,
            triangles: hull.as_ref().map_or(0, |h| h.triangle_count() as u64),
            hull_time,
        }))
    }

    /// Paints the colours of the frame last recorded ([`GpuRenderer::record_view`]) over the
    /// whole viewport of `pass`, a render pass onto a target of `format` (in an egui paint
    /// callback, egui's pass and its target format). The traced image is stretched to the
    /// viewport, nearest pixel; sRGB targets get linear colour, others colour encoded as the
    /// CPU encodes PNGs. The pass must belong to a submission after the recording's.
    pub fn draw_recorded(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        format: wgpu::TextureFormat,
    ) -> Result<(), GpuError> {
        let pipeline = self.blit.pipeline(self.context, format)?;
        let mut resources = self.resources();
        let res = &mut *resources;
        if res.recorded.is_none() {
            return Err(GpuError::Invalid(
                "draw_recorded: no frame has been recorded yet".into(),
            ));
        }
        let bind_group = res.blit_bind_group.get_or_insert_with(|| {
            self.context
                .device
                .create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("sinew blit"),
                    layout: self.blit.layout(),
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: res.blit_params.buffer().as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: res.pixels.buffer().as_entire_binding(),
                        },
                    ],
                })
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &*bind_group, &[]);
        pass.draw(0..3, 0..1);
        Ok(())
    }

    /// Buffers and textures this renderer has allocated for frames so far: a frame after a
    /// parameter change or a camera move at the same size allocates none (a new hull mesh
    /// uploads two).
    pub fn allocations(&self) -> u32 {
        self.resources().allocations
    }

    /// Hull deformation passes recorded so far: one after each upload of an undeformed hull
    /// and one after each change of the deformers; none for a camera move, and none where
    /// the hull is subdivided for the view (the CPU deforms it then).
    pub fn hull_deformations(&self) -> u32 {
        self.resources().hull_deformations
    }

    /// The vertices of the hull last drawn, read back from the GPU: each one's deformed
    /// position (as the hull deformation pass or the CPU left it) and its undeformed one. For
    /// tests and debugging; it waits for the GPU.
    pub fn hull_vertices(&self) -> Result<Vec<(Vec3, Vec3)>, GpuError> {
        let context = self.context;
        let mut resources = self.resources();
        let res = &mut *resources;
        let Some((hull, _)) = &res.hull else {
            return Ok(Vec::new());
        };
        let bytes = hull.undeformed.len() as u64 * 24;
        if bytes == 0 {
            return Ok(Vec::new());
        }
        res.readback.reserve(context, bytes, &mut res.allocations);
        let mut encoder = context
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("sinew hull vertices readback"),
            });
        encoder.copy_buffer_to_buffer(
            res.hull_vertices.buffer(),
            0,
            res.readback.buffer(),
            0,
            bytes,
        );
        context.queue.submit([encoder.finish()]);
        let raw = crate::compute::read_back(context, res.readback.buffer())?;
        let floats: &[f32] = bytemuck::cast_slice(&raw[..bytes as usize]);
        Ok(floats
            .chunks_exact(6)
            .map(|v| (Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5])))
            .collect())
    }

    fn resources(&self) -> std::sync::MutexGuard<'_, FrameResources> {
        self.resources.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn bind_group(&self, res: &FrameResources) -> wgpu::BindGroup {
        let layers = res
            .layers
            .as_ref()
            .expect("layers_for made the layer texture");
        let buffers = [
            &res.frame,
            &res.instrs,
            &res.consts,
            &res.deform_layers,
            &res.deform_data,
        ];
        let mut entries: Vec<wgpu::BindGroupEntry<'_>> = buffers
            .iter()
            .enumerate()
            .map(|(binding, buffer)| wgpu::BindGroupEntry {
                binding: binding as u32,
                resource: buffer.buffer().as_entire_binding(),
            })
            .collect();
        entries.push(wgpu::BindGroupEntry {
            binding: 5,
            resource: wgpu::BindingResource::TextureView(&layers.view),
        });
        for (binding, buffer) in [(6, &res.pixels), (7, &res.hits), (8, &res.volume)] {
            entries.push(wgpu::BindGroupEntry {
                binding,
                resource: buffer.buffer().as_entire_binding(),
            });
        }
        self.context
            .device
            .create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("sinew nlst"),
                layout: self.nlst.layout(),
                entries: &entries,
            })
    }
}
