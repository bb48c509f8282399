//! The hull deformation pass: the undeformed hull, uploaded once per undeformed field, is
//! deformed on the GPU by the frame's deformer stack (the buffers the trace passes read), so a
//! deformer edit or a pose uploads a few hundred bytes of parameters instead of a deformed mesh
//! the CPU computed. The CPU's [`HullMesh::deform`](sinew_core::hull::HullMesh::deform) stays
//! the reference (a parity test compares the two) and serves where the hull is subdivided for
//! the view, which needs the deformed mesh on the CPU.

use crate::compute::{ComputeModule, storage_entry, uniform_entry};
use crate::context::{GpuContext, GpuError};
use bytemuck::{Pod, Zeroable};
use std::sync::OnceLock;

/// Invocations per workgroup; keep in sync with `@workgroup_size` in `hull_deform.wgsl`.
const WORKGROUP_SIZE: u32 = 64;

/// The pass's uniform. Keep in sync with `struct HullDeformParams` in `hull_deform.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub(crate) struct HullDeformParams {
    /// Vertices to deform.
    pub(crate) vertex_count: u32,
    /// Layers of the deformer stack.
    pub(crate) layer_count: u32,
    pad: [u32; 2],
}

impl HullDeformParams {
    pub(crate) fn new(vertex_count: u32, layer_count: u32) -> Self {
        Self {
            vertex_count,
            layer_count,
            pad: [0; 2],
        }
    }
}

/// The assembled shader: the deformer-kind prelude, the deformer library, the pass.
pub fn source() -> String {
    let mut out = crate::kernels::deform::prelude();
    for part in [
        crate::kernels::deform::DEFORM_LIB_WGSL,
        include_str!("hull_deform.wgsl"),
    ] {
        out.push('\n');
        out.push_str(part);
    }
    out
}

/// The hull deformation pipeline (built on first use) and its layout.
#[derive(Debug)]
pub(crate) struct HullDeform {
    module: ComputeModule,
    pipeline: OnceLock<wgpu::ComputePipeline>,
}

/// The buffers one hull deformation reads and writes.
pub(crate) struct HullDeformBuffers<'b> {
    /// A [`HullDeformParams`] uniform.
    pub(crate) params: &'b wgpu::Buffer,
    /// The stack's layer headers.
    pub(crate) layers: &'b wgpu::Buffer,
    /// The stack's parameters.
    pub(crate) data: &'b wgpu::Buffer,
    /// The raster pass's vertex buffer (deformed, then undeformed position per vertex).
    pub(crate) vertices: &'b wgpu::Buffer,
}

impl HullDeform {
    /// Validates the shader and builds its layout.
    pub(crate) fn new(context: &GpuContext) -> Result<Self, GpuError> {
        let module = ComputeModule::new(
            context,
            "building the hull deformation pass",
            "sinew hull deformation",
            &source(),
            &[
                uniform_entry(0),
                storage_entry(1, true),
                storage_entry(2, true),
                storage_entry(3, false),
            ],
        )?;
        Ok(Self {
            module,
            pipeline: OnceLock::new(),
        })
    }

    /// The pipeline, built now if this is its first use.
    pub(crate) fn pipeline(
        &self,
        context: &GpuContext,
    ) -> Result<&wgpu::ComputePipeline, GpuError> {
        self.module
            .pipeline_in(context, &self.pipeline, "deform_hull")
    }

    /// Records the pass that deforms `vertex_count` vertices of `buffers.vertices` into
    /// `encoder` with `pipeline` (from [`HullDeform::pipeline`]); the raster pass recorded
    /// after it draws the deformed hull.
    pub(crate) fn record(
        &self,
        context: &GpuContext,
        pipeline: &wgpu::ComputePipeline,
        encoder: &mut wgpu::CommandEncoder,
        buffers: &HullDeformBuffers<'_>,
        vertex_count: u32,
    ) {
        let entries: Vec<wgpu::BindGroupEntry<'_>> = [
            buffers.params,
            buffers.layers,
            buffers.data,
            buffers.vertices,
        ]
        .into_iter()
        .enumerate()
        .map(|(binding, buffer)| wgpu::BindGroupEntry {
            binding: binding as u32,
            resource: buffer.as_entire_binding(),
        })
        .collect();
        let bind_group = context
            .device
            .create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("sinew hull deformation"),
                layout: self.module.layout(),
                entries: &entries,
            });
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("sinew hull deformation"),
            timestamp_writes: None,
        });
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups(vertex_count.div_ceil(WORKGROUP_SIZE), 1, 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_params_match_the_wgsl_struct_size() {
        // Four u32 in WGSL: 16 bytes.
        assert_eq!(std::mem::size_of::<HullDeformParams>(), 16);
        let module = naga::front::wgsl::parse_str(&source()).expect("the shader parses");
        let ty = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some("HullDeformParams"))
            .expect("the shader declares HullDeformParams")
            .1;
        assert_eq!(ty.inner.size(module.to_ctx()), 16);
    }
}
