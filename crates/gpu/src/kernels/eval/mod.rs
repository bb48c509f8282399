//! The interpreter kernel: distance and colour of a [`GpuProgram`] at many points.
//!
//! `eval.wgsl` mirrors `sinew_core::eval` op for op, one invocation per point, with fixed-size
//! private stacks of [`MAX_STACK_DEPTH`](sinew_core::ir::MAX_STACK_DEPTH) entries and a program
//! counter so that `SkipIfFar` can jump.
//!
//! [`Op::Input`](sinew_core::ir::Op::Input) pushes a per-point value from an input buffer
//! ([`GpuEvaluator::eval_with_input`]); without one it pushes `(+∞, black)`, which is what the CPU
//! evaluator pushes before `set_input` is called.

#[cfg(test)]
mod tests;

use crate::compute::{
    buffer_with, compute_pipelines, dispatch_and_read, storage_entry, uniform_entry,
};
use crate::context::{GpuContext, GpuError};
use crate::program::GpuProgram;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// The kernel's entry point and bindings; the interpreter itself is [`super::SDF_WGSL`].
pub const EVAL_WGSL: &str = include_str!("eval.wgsl");

/// Invocations per workgroup; keep in sync with `@workgroup_size` in `eval.wgsl`.
const WORKGROUP_SIZE: u32 = 64;

/// The assembled kernel source: the opcode prelude, the interpreter (`sdf.wgsl`), `eval.wgsl`.
pub fn source() -> String {
    super::assemble(&[super::SDF_WGSL, EVAL_WGSL])
}

/// Per-dispatch parameters. Keep in sync with `struct EvalParams` in `eval.wgsl` (checked by a
/// layout test).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct EvalParams {
    /// Number of points.
    pub point_count: u32,
    /// 1 when the input buffer holds the values `Input` pushes, 0 for `(+∞, black)`.
    pub has_input: u32,
    /// Padding to 16 bytes.
    pub pad0: u32,
    /// Padding to 16 bytes.
    pub pad1: u32,
}

/// The compute pipeline of the interpreter; one serves every program.
#[derive(Debug)]
pub struct GpuEvaluator<'a> {
    context: &'a GpuContext,
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
}

impl<'a> GpuEvaluator<'a> {
    /// Builds the kernel on `context`'s device.
    pub fn new(context: &'a GpuContext) -> Result<Self, GpuError> {
        let (layout, [pipeline]) = compute_pipelines(
            context,
            "building the eval kernel",
            "sinew eval",
            &source(),
            &[
                uniform_entry(0),
                storage_entry(1, true),
                storage_entry(2, true),
                uniform_entry(3),
                storage_entry(4, true),
                storage_entry(5, true),
                storage_entry(6, false),
            ],
            ["main"],
        )?;
        Ok(Self {
            context,
            layout,
            pipeline,
        })
    }

    /// Distance and colour of `program` at each of `points`, with `Input` pushing `(+∞, black)`.
    pub fn eval(
        &self,
        program: &GpuProgram,
        points: &[Vec3],
    ) -> Result<Vec<(f32, Vec3)>, GpuError> {
        self.run(program, points, None)
    }

    /// Distance and colour of `program` at each of `points`, with `Input` pushing `inputs[i]` at
    /// point `i` (as `Evaluator::set_input` does on the CPU). `inputs` must be as long as `points`.
    pub fn eval_with_input(
        &self,
        program: &GpuProgram,
        points: &[Vec3],
        inputs: &[(f32, Vec3)],
    ) -> Result<Vec<(f32, Vec3)>, GpuError> {
        if inputs.len() != points.len() {
            return Err(GpuError::Invalid(format!(
                "{} inputs for {} points",
                inputs.len(),
                points.len()
            )));
        }
        self.run(program, points, Some(inputs))
    }

    fn run(
        &self,
        program: &GpuProgram,
        points: &[Vec3],
        inputs: Option<&[(f32, Vec3)]>,
    ) -> Result<Vec<(f32, Vec3)>, GpuError> {
        if points.is_empty() {
            return Ok(Vec::new());
        }
        let context = self.context;
        let device = &context.device;
        let limits = device.limits();
        let groups = (points.len() as u64).div_ceil(WORKGROUP_SIZE as u64);
        let bytes = points.len() as u64 * 16;
        if groups > limits.max_compute_workgroups_per_dimension as u64
            || bytes > limits.max_storage_buffer_binding_size
        {
            return Err(GpuError::Invalid(format!(
                "{} points do not fit one dispatch on this device; split them",
                points.len()
            )));
        }
        let params = EvalParams {
            point_count: points.len() as u32,
            has_input: inputs.is_some() as u32,
            pad0: 0,
            pad1: 0,
        };
        let point_data: Vec<[f32; 4]> = points.iter().map(|p| [p.x, p.y, p.z, 0.0]).collect();
        let input_data: Vec<[f32; 4]> = match inputs {
            Some(inputs) => inputs.iter().map(|(d, c)| [*d, c.x, c.y, c.z]).collect(),
            // Never read; a binding may not be empty.
            None => vec![[0.0; 4]],
        };

        let storage = wgpu::BufferUsages::STORAGE;
        let params_buffer = buffer_with(
            context,
            "sinew eval params",
            bytemuck::bytes_of(&params),
            wgpu::BufferUsages::UNIFORM,
        );
        let point_buffer = buffer_with(
            context,
            "sinew eval points",
            bytemuck::cast_slice(&point_data),
            storage,
        );
        let input_buffer = buffer_with(
            context,
            "sinew eval inputs",
            bytemuck::cast_slice(&input_data),
            storage,
        );
        let bytes_back = dispatch_and_read(
            context,
            "running the eval kernel",
            &self.pipeline,
            &self.layout,
            &[
                &program.header,
                &program.instr_buffer,
                &program.const_buffer,
                &params_buffer,
                &point_buffer,
                &input_buffer,
            ],
            bytes,
            groups as u32,
        )?;
        let values: &[[f32; 4]] = bytemuck::cast_slice(&bytes_back);
        Ok(values
            .iter()
            .map(|v| (v[0], Vec3::new(v[1], v[2], v[3])))
            .collect())
    }
}
