//! Paints a recorded frame into a caller's render pass (an egui paint callback's, a window's
//! surface): one pipeline per target format, built on first use and kept.

use crate::context::{GpuContext, GpuError};
use std::collections::HashMap;
use std::sync::Mutex;

/// The blit shader.
const BLIT_WGSL: &str = include_str!("blit.wgsl");

/// The blit's module, layout and per-format pipelines.
#[derive(Debug)]
pub(crate) struct Blit {
    module: wgpu::ShaderModule,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    pipelines: Mutex<HashMap<wgpu::TextureFormat, wgpu::RenderPipeline>>,
}

impl Blit {
    /// The module and layouts; no pipeline yet.
    pub(crate) fn new(context: &GpuContext) -> Result<Self, GpuError> {
        let device = &context.device;
        context.checked("building the blit", || {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("sinew blit"),
                source: wgpu::ShaderSource::Wgsl(BLIT_WGSL.into()),
            });
            let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
                binding,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            };
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("sinew blit"),
                entries: &[
                    entry(0, wgpu::BufferBindingType::Uniform),
                    entry(1, wgpu::BufferBindingType::Storage { read_only: true }),
                ],
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("sinew blit"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            Self {
                module,
                layout,
                pipeline_layout,
                pipelines: Mutex::new(HashMap::new()),
            }
        })
    }

    /// The bind group layout: the frame size (uniform) and the pixels (storage).
    pub(crate) fn layout(&self) -> &wgpu::BindGroupLayout {
        &self.layout
    }

    /// The pipeline that paints into `format`, built now if this is its first use.
    pub(crate) fn pipeline(
        &self,
        context: &GpuContext,
        format: wgpu::TextureFormat,
    ) -> Result<wgpu::RenderPipeline, GpuError> {
        let mut pipelines = self.pipelines.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(pipeline) = pipelines.get(&format) {
            return Ok(pipeline.clone());
        }
        let constants = [("encode_srgb", if format.is_srgb() { 0.0 } else { 1.0 })];
        let options = wgpu::PipelineCompilationOptions {
            constants: &constants,
            ..Default::default()
        };
        let pipeline = context.checked("building the blit pipeline", || {
            context.pipeline_created(context.device.create_render_pipeline(
                &wgpu::RenderPipelineDescriptor {
                    label: Some("sinew blit"),
                    layout: Some(&self.pipeline_layout),
                    vertex: wgpu::VertexState {
                        module: &self.module,
                        entry_point: Some("vs_blit"),
                        compilation_options: Default::default(),
                        buffers: &[],
                    },
                    primitive: wgpu::PrimitiveState::default(),
                    depth_stencil: None,
                    multisample: Default::default(),
                    fragment: Some(wgpu::FragmentState {
                        module: &self.module,
                        entry_point: Some("fs_blit"),
                        compilation_options: options,
                        targets: &[Some(wgpu::ColorTargetState {
                            format,
                            blend: None,
                            write_mask: wgpu::ColorWrites::ALL,
                        })],
                    }),
                    multiview_mask: None,
                    cache: None,
                },
            ))
        })?;
        pipelines.insert(format, pipeline.clone());
        Ok(pipeline)
    }
}
