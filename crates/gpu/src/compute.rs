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
    let readback_error = |e: &dyn std::fmt::Display| GpuError::Readback(e.to_string());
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
    Ok(view.to_vec())
}
