//! The hull pass: draws the deformed hull into a layer texture, entries and exits peeled
//! [`HULL_LAYERS`] deep (see `raster.wgsl`).

use super::resources::LayerTexture;
use crate::compute::buffer_with;
use crate::context::{GpuContext, GpuError};
use bytemuck::{Pod, Zeroable};
use glam::{Vec3, Vec4};
use sinew_core::camera::Camera;
use sinew_core::hull::HullMesh;

/// Entry/exit crossings kept per pixel: the first `HULL_LAYERS` entries and exits, so the first
/// `HULL_LAYERS` intervals of every ray are traced (the CPU traces all of them).
pub const HULL_LAYERS: u32 = 3;

/// The format of the layer texture: t and the undeformed point per crossing, as the bits of four
/// f32 (`bitcast` on both sides). An integer format because every backend can render to it:
/// GL (and so wgpu's fallback where there is no Vulkan, Metal or DX12) cannot render to float
/// formats, and the bits keep full f32 precision where a 16-bit float would not.
pub const LAYER_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;

/// The bits a layer is cleared to: t = −1, "no crossing".
const NO_CROSSING: f64 = (-1.0f32).to_bits() as f64;

/// The raster pass's uniform. Keep in sync with `struct RasterParams` in `raster.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct RasterParams {
    /// Row x of the clip transform of deformed points.
    pub clip_x: [f32; 4],
    /// Row y.
    pub clip_y: [f32; 4],
    /// Row z.
    pub clip_z: [f32; 4],
    /// Row w.
    pub clip_w: [f32; 4],
    /// xyz: the eye; w: 1 / far.
    pub eye: [f32; 4],
    /// x: 1 when the layer peels the previous one of its kind.
    pub peel: [u32; 4],
}

impl RasterParams {
    /// The clip transform of `camera` at `width`×`height`: x and y scaled so that pixel centres
    /// lie where `Camera::rays` aims, w the distance along the view axis, z from `near` to `far`.
    pub fn new(camera: &Camera, width: u32, height: u32, near: f32, far: f32, peel: bool) -> Self {
        let [forward, right, up] = camera.frame();
        let tan_half = camera.tan_half_fov();
        let aspect = width as f32 / height as f32;
        let row = |axis: Vec3, scale: f32| -> [f32; 4] {
            let a = axis * scale;
            Vec4::new(a.x, a.y, a.z, -a.dot(camera.eye)).to_array()
        };
        let depth_scale = far / (far - near);
        let w = row(forward, 1.0);
        let z = [
            w[0] * depth_scale,
            w[1] * depth_scale,
            w[2] * depth_scale,
            (w[3] - near) * depth_scale,
        ];
        Self {
            clip_x: row(right, 1.0 / (tan_half * aspect)),
            clip_y: row(up, 1.0 / tan_half),
            clip_z: z,
            clip_w: w,
            eye: [camera.eye.x, camera.eye.y, camera.eye.z, 1.0 / far],
            peel: [u32::from(peel), 0, 0, 0],
        }
    }
}

/// The two raster pipelines (entries: back faces culled; exits: front faces culled) and their
/// bind group layout.
#[derive(Debug)]
pub struct HullPass {
    layout: wgpu::BindGroupLayout,
    entries: wgpu::RenderPipeline,
    exits: wgpu::RenderPipeline,
    /// A 1×1 layer bound where there is no previous layer to peel.
    empty: wgpu::TextureView,
}

/// The hull uploaded for drawing.
#[derive(Debug)]
pub struct HullBuffers {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

impl HullBuffers {
    /// Uploads `hull`'s deformed and undeformed vertex positions (interleaved) and triangles.
    pub fn new(context: &GpuContext, hull: &HullMesh) -> Self {
        let (vertices, indices) = Self::contents(hull);
        Self {
            vertices: buffer_with(
                context,
                "sinew hull vertices",
                bytemuck::cast_slice(&vertices),
                wgpu::BufferUsages::VERTEX,
            ),
            indices: buffer_with(
                context,
                "sinew hull triangles",
                bytemuck::cast_slice(&indices),
                wgpu::BufferUsages::INDEX,
            ),
            index_count: hull.triangles.len() as u32 * 3,
        }
    }

    /// The vertex data (deformed and undeformed positions, interleaved) and the indices of
    /// `hull`, each padded to one element when empty.
    pub(crate) fn contents(hull: &HullMesh) -> (Vec<f32>, Vec<u32>) {
        let mut vertices: Vec<f32> = Vec::with_capacity(hull.deformed.len() * 6);
        for (d, u) in hull.deformed.iter().zip(&hull.undeformed) {
            vertices.extend_from_slice(&[d.x, d.y, d.z, u.x, u.y, u.z]);
        }
        let mut indices: Vec<u32> = hull.triangles.iter().flatten().copied().collect();
        if vertices.is_empty() {
            vertices.resize(6, 0.0);
        }
        if indices.is_empty() {
            indices.resize(3, 0);
        }
        (vertices, indices)
    }

    /// Buffers already filled with [`HullBuffers::contents`] of a hull of `triangles`
    /// triangles (a renderer's kept buffers).
    pub(crate) fn from_buffers(
        vertices: wgpu::Buffer,
        indices: wgpu::Buffer,
        triangles: usize,
    ) -> Self {
        Self {
            vertices,
            indices,
            index_count: triangles as u32 * 3,
        }
    }
}

/// The assembled raster shader.
pub fn source() -> String {
    include_str!("raster.wgsl").to_owned()
}

fn texture_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Uint,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

impl HullPass {
    /// Builds both pipelines.
    pub fn new(context: &GpuContext) -> Result<Self, GpuError> {
        let device = &context.device;
        let source = source();
        context.checked("building the hull pass", || {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("sinew hull raster"),
                source: wgpu::ShaderSource::Wgsl(source.as_str().into()),
            });
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("sinew hull raster"),
                entries: &[
                    wgpu::BindGroupLayoutEntry {
                        binding: 0,
                        visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                        ty: wgpu::BindingType::Buffer {
                            ty: wgpu::BufferBindingType::Uniform,
                            has_dynamic_offset: false,
                            min_binding_size: None,
                        },
                        count: None,
                    },
                    texture_entry(1, wgpu::ShaderStages::FRAGMENT),
                ],
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("sinew hull raster"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
            let pipeline = |cull: wgpu::Face, label: &str| {
                device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some(label),
                    layout: Some(&pipeline_layout),
                    vertex: wgpu::VertexState {
                        module: &module,
                        entry_point: Some("vs_main"),
                        compilation_options: Default::default(),
                        buffers: &[Some(wgpu::VertexBufferLayout {
                            array_stride: 24,
                            step_mode: wgpu::VertexStepMode::Vertex,
                            attributes: &attributes,
                        })],
                    },
                    primitive: wgpu::PrimitiveState {
                        topology: wgpu::PrimitiveTopology::TriangleList,
                        front_face: wgpu::FrontFace::Ccw,
                        cull_mode: Some(cull),
                        ..Default::default()
                    },
                    depth_stencil: Some(wgpu::DepthStencilState {
                        format: wgpu::TextureFormat::Depth32Float,
                        depth_write_enabled: Some(true),
                        depth_compare: Some(wgpu::CompareFunction::Less),
                        stencil: Default::default(),
                        bias: Default::default(),
                    }),
                    multisample: Default::default(),
                    fragment: Some(wgpu::FragmentState {
                        module: &module,
                        entry_point: Some("fs_main"),
                        compilation_options: Default::default(),
                        targets: &[Some(wgpu::ColorTargetState {
                            format: LAYER_FORMAT,
                            blend: None,
                            write_mask: wgpu::ColorWrites::ALL,
                        })],
                    }),
                    multiview_mask: None,
                    cache: None,
                })
            };
            let entries =
                context.pipeline_created(pipeline(wgpu::Face::Back, "sinew hull entries"));
            let exits = context.pipeline_created(pipeline(wgpu::Face::Front, "sinew hull exits"));
            let empty = device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some("sinew no previous layer"),
                    size: wgpu::Extent3d {
                        width: 1,
                        height: 1,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: LAYER_FORMAT,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                })
                .create_view(&Default::default());
            Self {
                layout,
                entries,
                exits,
                empty,
            }
        })
    }

    /// Records the `2 · HULL_LAYERS` draws of `hull` into `layers` (an array texture of that many
    /// layers: entry k at layer 2k, exit k at 2k + 1, with its per-layer views and depth
    /// buffer), seen by `camera`; without a hull every layer is only cleared to "no crossing".
    /// `params` are the kept uniforms of the first and the peeling layers, written here; the
    /// layers' bind groups are made once per layer texture and kept in it.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn record(
        &self,
        context: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        hull: Option<&HullBuffers>,
        layers: &mut LayerTexture,
        params: [&wgpu::Buffer; 2],
        camera: &Camera,
        (near, far): (f32, f32),
    ) {
        let (width, height) = layers.size;
        for (buffer, peel) in params.iter().zip([false, true]) {
            context.queue.write_buffer(
                buffer,
                0,
                bytemuck::bytes_of(&RasterParams::new(camera, width, height, near, far, peel)),
            );
        }
        if layers.raster_bind_groups.is_empty() {
            layers.raster_bind_groups = (0..2 * HULL_LAYERS as usize)
                .map(|layer| {
                    let previous = layer.checked_sub(2).map(|p| &layers.layer_views[p]);
                    context
                        .device
                        .create_bind_group(&wgpu::BindGroupDescriptor {
                            label: Some("sinew hull raster"),
                            layout: &self.layout,
                            entries: &[
                                wgpu::BindGroupEntry {
                                    binding: 0,
                                    resource: params[usize::from(previous.is_some())]
                                        .as_entire_binding(),
                                },
                                wgpu::BindGroupEntry {
                                    binding: 1,
                                    resource: wgpu::BindingResource::TextureView(
                                        previous.unwrap_or(&self.empty),
                                    ),
                                },
                            ],
                        })
                })
                .collect();
        }
        for layer in 0..2 * HULL_LAYERS as usize {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("sinew hull layer"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &layers.layer_views[layer],
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: NO_CROSSING,
                            g: 0.0,
                            b: 0.0,
                            a: 0.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &layers.depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            let Some(hull) = hull.filter(|h| h.index_count > 0) else {
                continue;
            };
            pass.set_pipeline(if layer % 2 == 0 {
                &self.entries
            } else {
                &self.exits
            });
            pass.set_bind_group(0, &layers.raster_bind_groups[layer], &[]);
            pass.set_vertex_buffer(0, hull.vertices.slice(..));
            pass.set_index_buffer(hull.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..hull.index_count, 0, 0..1);
        }
    }
}
