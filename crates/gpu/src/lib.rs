//! GPU evaluation of sinew programs (wgpu/WGSL), matched to the CPU reference in `sinew-core`.
//!
//! A compiled [`sinew_core::ir::Program`] is uploaded as plain data ([`GpuProgram`]) and
//! interpreted by one WGSL kernel ([`GpuEvaluator`]) that mirrors `sinew_core::eval` op for op.
//! The WGSL opcode constants are generated from [`sinew_core::ir::Op::ALL`], so the opcode table
//! exists once, in Rust (see [`kernels::prelude`]).
//!
//! ```no_run
//! use sinew_gpu::{GpuContext, GpuEvaluator, GpuProgram};
//! # fn main() -> Result<(), sinew_gpu::GpuError> {
//! let program = sinew_core::scene::Scene::default_scene().compile().expect("valid scene");
//! let context = GpuContext::new()?;
//! let evaluator = GpuEvaluator::new(&context)?;
//! let gpu_program = GpuProgram::new(&context, &program)?;
//! let samples = evaluator.eval(&gpu_program, &[glam::Vec3::ZERO])?;
//! println!("d = {}, colour = {}", samples[0].0, samples[0].1);
//! # Ok(())
//! # }
//! ```
#![warn(missing_docs)]

mod compute;
mod context;
pub mod kernels;
mod program;
pub mod render;

pub use context::{GpuContext, GpuError};
pub use kernels::deform::{DeformKind, GpuDeformStack, GpuDeformer};
pub use kernels::eval::GpuEvaluator;
pub use program::{GpuInstr, GpuProgram, ProgramHeader};
pub use render::{GpuRender, GpuRenderer, RecordedFrame, runs_on_gpu};
/// The wgpu this crate is built on, for callers that name its types (backends, formats).
pub use wgpu;
