//! The buffers and textures a [`super::GpuRenderer`] keeps from frame to frame: each is written
//! in place and reallocated only when a frame needs more than it holds, so a parameter change
//! or a camera move allocates nothing (a test counts allocations).

use super::hull_pass::{HULL_LAYERS, HullBuffers, LAYER_FORMAT};
use crate::context::GpuContext;
use crate::kernels::deform::DeformEncoding;
use sinew_core::hull::HullMesh;
use std::sync::Arc;

/// A buffer written in place each frame, grown to the next power of two when too small.
#[derive(Debug)]
pub(crate) struct GrowBuffer {
    label: &'static str,
    usage: wgpu::BufferUsages,
    buffer: Option<wgpu::Buffer>,
}

impl GrowBuffer {
    pub(crate) fn new(label: &'static str, usage: wgpu::BufferUsages) -> Self {
        Self {
            label,
            usage,
            buffer: None,
        }
    }

    /// Makes the buffer hold at least `size` bytes; true when it was (re)allocated, which
    /// `allocations` counts.
    pub(crate) fn reserve(
        &mut self,
        context: &GpuContext,
        size: u64,
        allocations: &mut u32,
    ) -> bool {
        let size = size.max(16);
        if self.buffer.as_ref().is_some_and(|b| b.size() >= size) {
            return false;
        }
        *allocations += 1;
        self.buffer = Some(context.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(self.label),
            size: size.next_power_of_two(),
            usage: self.usage,
            mapped_at_creation: false,
        }));
        true
    }

    /// Writes `bytes` at the start (growing first where needed); true when it was reallocated.
    pub(crate) fn write(
        &mut self,
        context: &GpuContext,
        bytes: &[u8],
        allocations: &mut u32,
    ) -> bool {
        let grown = self.reserve(context, bytes.len() as u64, allocations);
        if !bytes.is_empty() {
            context.queue.write_buffer(self.buffer(), 0, bytes);
        }
        grown
    }

    /// The buffer; [`GrowBuffer::reserve`] or [`GrowBuffer::write`] must have run.
    pub(crate) fn buffer(&self) -> &wgpu::Buffer {
        self.buffer
            .as_ref()
            .expect("a frame buffer is reserved before it is bound")
    }
}

/// The hull layer texture of one frame size, with what the hull pass draws it through: a view
/// of each layer, the depth buffer, and each layer's raster bind group (made on first use).
#[derive(Debug)]
pub(crate) struct LayerTexture {
    pub(crate) size: (u32, u32),
    pub(crate) view: wgpu::TextureView,
    /// One 2D view per layer (entry k at 2k, exit k at 2k + 1).
    pub(crate) layer_views: Vec<wgpu::TextureView>,
    /// The hull pass's depth buffer.
    pub(crate) depth: wgpu::TextureView,
    /// The hull pass's bind group per layer, over the kept raster uniforms; made by the first
    /// frame of this size.
    pub(crate) raster_bind_groups: Vec<wgpu::BindGroup>,
}

impl LayerTexture {
    fn new(context: &GpuContext, (width, height): (u32, u32)) -> Self {
        let texture = context.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("sinew hull layers"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 2 * HULL_LAYERS,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: LAYER_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let layer_views = (0..2 * HULL_LAYERS)
            .map(|layer| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some("sinew hull layer"),
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: layer,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        let depth = context
            .device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("sinew hull depth"),
                size: wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Depth32Float,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            })
            .create_view(&Default::default());
        Self {
            size: (width, height),
            view,
            layer_views,
            depth,
            raster_bind_groups: Vec::new(),
        }
    }
}

/// Everything a frame binds, kept across frames.
#[derive(Debug)]
pub(crate) struct FrameResources {
    pub(crate) frame: GrowBuffer,
    pub(crate) instrs: GrowBuffer,
    pub(crate) consts: GrowBuffer,
    pub(crate) deform_layers: GrowBuffer,
    pub(crate) deform_data: GrowBuffer,
    pub(crate) volume: GrowBuffer,
    pub(crate) pixels: GrowBuffer,
    pub(crate) hits: GrowBuffer,
    pub(crate) readback: GrowBuffer,
    /// The frame size the blit reads (a uniform).
    pub(crate) blit_params: GrowBuffer,
    pub(crate) layers: Option<LayerTexture>,
    /// The bind group over the buffers above; dropped whenever one of them is reallocated.
    pub(crate) bind_group: Option<wgpu::BindGroup>,
    /// The blit's bind group over `blit_params` and `pixels`; dropped with `bind_group`.
    pub(crate) blit_bind_group: Option<wgpu::BindGroup>,
    pub(crate) hull_vertices: GrowBuffer,
    pub(crate) hull_indices: GrowBuffer,
    /// The last hull uploaded into `hull_vertices` and `hull_indices`, kept while the hull
    /// stages hand out the same mesh.
    pub(crate) hull: Option<(Arc<HullMesh>, HullBuffers)>,
    /// The uniform of the hull deformation pass.
    pub(crate) hull_deform_params: GrowBuffer,
    /// The hull pass's uniforms: the first layer of each kind, and the peeling layers.
    pub(crate) raster_params: [GrowBuffer; 2],
    /// The deformer key (`StageKeys::deformers`) the uploaded hull's vertices were last
    /// deformed with on the GPU; `None` after an upload, which writes the CPU's positions.
    pub(crate) deformed_with: Option<u64>,
    /// Hull deformation passes recorded so far.
    pub(crate) hull_deformations: u32,
    /// The deformer encoding last made, under its key (whether the method deforms, and
    /// `StageKeys::deformers`): made again only when the key changes.
    pub(crate) encoding: Option<((bool, u64), Arc<DeformEncoding>)>,
    /// The key of the encoding `deform_layers` and `deform_data` hold.
    pub(crate) deform_written: Option<(bool, u64)>,
    /// Buffers and textures allocated so far.
    pub(crate) allocations: u32,
    /// The size of the last frame recorded, whose pixels `pixels` holds.
    pub(crate) recorded: Option<(u32, u32)>,
}

impl FrameResources {
    pub(crate) fn new() -> Self {
        let storage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
        Self {
            frame: GrowBuffer::new("sinew frame", storage),
            instrs: GrowBuffer::new("sinew programs", storage),
            consts: GrowBuffer::new("sinew constants", storage),
            deform_layers: GrowBuffer::new("sinew deform layers", storage),
            deform_data: GrowBuffer::new("sinew deform parameters", storage),
            volume: GrowBuffer::new("sinew volume", storage),
            pixels: GrowBuffer::new(
                "sinew pixels",
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            ),
            hits: GrowBuffer::new("sinew hits", wgpu::BufferUsages::STORAGE),
            readback: GrowBuffer::new(
                "sinew pixels readback",
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            ),
            blit_params: GrowBuffer::new(
                "sinew blit params",
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            ),
            // Storage: the hull deformation pass writes the deformed positions; copy source:
            // `GpuRenderer::hull_vertices` reads them back.
            hull_vertices: GrowBuffer::new(
                "sinew hull vertices",
                wgpu::BufferUsages::VERTEX
                    | wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
            ),
            hull_deform_params: GrowBuffer::new(
                "sinew hull deformation params",
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            ),
            raster_params: [
                GrowBuffer::new(
                    "sinew raster params",
                    wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                ),
                GrowBuffer::new(
                    "sinew raster params (peeling)",
                    wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                ),
            ],
            hull_indices: GrowBuffer::new(
                "sinew hull triangles",
                wgpu::BufferUsages::INDEX | wgpu::BufferUsages::COPY_DST,
            ),
            layers: None,
            bind_group: None,
            blit_bind_group: None,
            hull: None,
            deformed_with: None,
            hull_deformations: 0,
            encoding: None,
            deform_written: None,
            allocations: 0,
            recorded: None,
        }
    }

    /// The layer texture for a `size` frame, reallocated when the size changes; true when it
    /// was.
    pub(crate) fn layers_for(&mut self, context: &GpuContext, size: (u32, u32)) -> bool {
        if self.layers.as_ref().is_some_and(|l| l.size == size) {
            return false;
        }
        // The layer array and the depth buffer.
        self.allocations += 2;
        self.layers = Some(LayerTexture::new(context, size));
        true
    }

    /// Uploads `hull` into the kept hull buffers unless it is the mesh uploaded last.
    pub(crate) fn hull_for(&mut self, context: &GpuContext, hull: &Arc<HullMesh>) {
        if self
            .hull
            .as_ref()
            .is_some_and(|(last, _)| Arc::ptr_eq(last, hull))
        {
            return;
        }
        self.deformed_with = None;
        let (vertices, indices) = HullBuffers::contents(hull);
        let n = &mut self.allocations;
        self.hull_vertices
            .write(context, bytemuck::cast_slice(&vertices), n);
        self.hull_indices
            .write(context, bytemuck::cast_slice(&indices), n);
        let buffers = HullBuffers::from_buffers(
            self.hull_vertices.buffer().clone(),
            self.hull_indices.buffer().clone(),
            hull.triangles.len(),
        );
        self.hull = Some((Arc::clone(hull), buffers));
    }
}
