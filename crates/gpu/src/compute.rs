//! The one way every kernel here runs: bind its buffers, dispatch once, read the results back.

use crate::context::{GpuContext, GpuError};
use wgpu::util::DeviceExt;

/// A buffer holding `contents` for binding with `usage` (uniform or storage).
pub(crate) fn buffer_with(
    context: &GpuContext,
    label: &str,
    contents: &[u8],
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    context
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents,
            usage,
        })
}

/// Binds `inputs` at bindings 0, 1, … and a fresh `result_bytes`-long storage buffer at the next
/// binding, dispatches `groups` workgroups of `pipeline`, and returns the result buffer's bytes.
/// `what` names the step in errors.
pub(crate) fn dispatch_and_read(
    context: &GpuContext,
    what: &'static str,
    pipeline: &wgpu::ComputePipeline,
    layout: &wgpu::BindGroupLayout,
    inputs: &[&wgpu::Buffer],
    result_bytes: u64,
    groups: u32,
) -> Result<Vec<u8>, GpuError> {
    let device = &context.device;
    let readback = context.checked(what, || {
        let result = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sinew results"),
            size: result_bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sinew readback"),
            size: result_bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let entries: Vec<wgpu::BindGroupEntry<'_>> = inputs
            .iter()
            .copied()
            .chain([&result])
            .enumerate()
            .map(|(binding, buffer)| wgpu::BindGroupEntry {
                binding: binding as u32,
                resource: buffer.as_entire_binding(),
            })
            .collect();
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(what),
            layout,
            entries: &entries,
        });
        let mut encoder =
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(what) });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(what),
                timestamp_writes: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.dispatch_workgroups(groups, 1, 1);
        }
        encoder.copy_buffer_to_buffer(&result, 0, &readback, 0, result_bytes);
        context.queue.submit([encoder.finish()]);
        readback
    })?;
    read_back(context, &readback)
}

/// Waits for the GPU and returns the bytes of `readback` (a `MAP_READ` buffer a submitted copy
/// fills).
pub(crate) fn read_back(
    context: &GpuContext,
    readback: &wgpu::Buffer,
) -> Result<Vec<u8>, GpuError> {
    let device = &context.device;
    let (sender, receiver) = std::sync::mpsc::channel();
    readback.map_async(wgpu::MapMode::Read, .., move |result| {
        let _ = sender.send(result);
    });
    // A lost device is the likelier cause of a failed wait or map: say so when it is.
    let readback_error = |e: &dyn std::fmt::Display| match context.check_alive() {
        Err(lost) => lost,
        Ok(()) => GpuError::Readback(e.to_string()),
    };
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| readback_error(&e))?;
    receiver
        .recv()
        .map_err(|e| readback_error(&e))?
        .map_err(|e| readback_error(&e))?;
    let view = readback
        .get_mapped_range(..)
        .map_err(|e| readback_error(&e))?;
    let bytes = view.to_vec();
    drop(view);
    // Kept buffers are mapped again next frame.
    readback.unmap();
    Ok(bytes)
}

/// A compute-stage buffer binding of type `ty` at `binding`.
pub(crate) fn buffer_entry(
    binding: u32,
    ty: wgpu::BufferBindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A uniform buffer binding at `binding`.
pub(crate) fn uniform_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    buffer_entry(binding, wgpu::BufferBindingType::Uniform)
}

/// A storage buffer binding at `binding`.
pub(crate) fn storage_entry(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    buffer_entry(binding, wgpu::BufferBindingType::Storage { read_only })
}

/// A WGSL module with one bind group layout, whose compute pipelines are built per entry point
/// when first asked for: on a software adapter each pipeline compiles for many seconds, so a
/// renderer pays only for the passes its frames use.
#[derive(Debug)]
pub(crate) struct ComputeModule {
    what: &'static str,
    module: wgpu::ShaderModule,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
}

impl ComputeModule {
    /// Parses and validates `source` and builds the layout of `entries`, inside an error scope
    /// (`what` names the step in errors).
    pub(crate) fn new(
        context: &GpuContext,
        what: &'static str,
        label: &str,
        source: &str,
        entries: &[wgpu::BindGroupLayoutEntry],
    ) -> Result<Self, GpuError> {
        let device = &context.device;
        context.checked(what, || {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(label),
                entries,
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            Self {
                what,
                module,
                layout,
                pipeline_layout,
            }
        })
    }

    /// The bind group layout every pipeline of the module uses.
    pub(crate) fn layout(&self) -> &wgpu::BindGroupLayout {
        &self.layout
    }

    /// Builds the compute pipeline of `entry_point` (counted on the context).
    pub(crate) fn pipeline(
        &self,
        context: &GpuContext,
        entry_point: &str,
    ) -> Result<wgpu::ComputePipeline, GpuError> {
        context.checked(self.what, || {
            context.pipeline_created(context.device.create_compute_pipeline(
                &wgpu::ComputePipelineDescriptor {
                    label: Some(entry_point),
                    layout: Some(&self.pipeline_layout),
                    module: &self.module,
                    entry_point: Some(entry_point),
                    compilation_options: Default::default(),
                    cache: None,
                },
            ))
        })
    }

    /// The pipeline in `slot`, built from `entry_point` on first use.
    pub(crate) fn pipeline_in<'s>(
        &self,
        context: &GpuContext,
        slot: &'s std::sync::OnceLock<wgpu::ComputePipeline>,
        entry_point: &str,
    ) -> Result<&'s wgpu::ComputePipeline, GpuError> {
        if let Some(pipeline) = slot.get() {
            return Ok(pipeline);
        }
        let pipeline = self.pipeline(context, entry_point)?;
        // Two threads may race to build it; the loser's copy is dropped (and was counted).
        Ok(slot.get_or_init(|| pipeline))
    }
}

/// Builds the WGSL module `source`, one bind group layout of `entries` and a compute pipeline per
/// entry point of `entry_points` at once, inside an error scope (`what` names the step in errors).
pub(crate) fn compute_pipelines<const N: usize>(
    context: &GpuContext,
    what: &'static str,
    label: &str,
    source: &str,
    entries: &[wgpu::BindGroupLayoutEntry],
    entry_points: [&str; N],
) -> Result<(wgpu::BindGroupLayout, [wgpu::ComputePipeline; N]), GpuError> {
    let module = ComputeModule::new(context, what, label, source, entries)?;
    let mut pipelines = Vec::with_capacity(N);
    for entry_point in entry_points {
        pipelines.push(module.pipeline(context, entry_point)?);
    }
    let pipelines: [wgpu::ComputePipeline; N] = pipelines
        .try_into()
        .unwrap_or_else(|_| unreachable!("one pipeline per entry point"));
    Ok((module.layout, pipelines))
}
