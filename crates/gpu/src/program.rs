//! A [`Program`] uploaded to the GPU as plain data.
//!
//! Instructions and constants live in separate storage buffers, so a change of constants only (a
//! gizmo drag) is one buffer write ([`GpuProgram::update_consts`]); only a change of topology
//! needs a new [`GpuProgram`]. The kernels themselves never depend on the program.

use crate::context::{GpuContext, GpuError};
use bytemuck::{Pod, Zeroable};
use sinew_core::ir::{Instr, MAX_STACK_DEPTH, Program};
use wgpu::util::DeviceExt;

/// One instruction as the kernels read it. Keep in sync with `struct Instr` in the `.wgsl` files
/// (checked by a layout test).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct GpuInstr {
    /// The opcode, `Op as u32` (the WGSL `OP_*` constants).
    pub op: u32,
    /// Index of the instruction's first constant.
    pub offset: u32,
}

impl From<Instr> for GpuInstr {
    fn from(instr: Instr) -> Self {
        Self {
            op: instr.op as u32,
            offset: instr.offset,
        }
    }
}

/// Counts of a program, as a uniform. Keep in sync with `struct ProgramHeader` in the `.wgsl`
/// files (checked by a layout test).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct ProgramHeader {
    /// Number of instructions.
    pub instr_count: u32,
    /// Number of constants.
    pub const_count: u32,
    /// Deepest point stack the program reaches (at most `MAX_STACK_DEPTH`).
    pub point_depth: u32,
    /// Deepest value stack the program reaches (at most `MAX_STACK_DEPTH`).
    pub value_depth: u32,
}

/// A program's instructions, constants and counts in GPU buffers.
#[derive(Debug)]
pub struct GpuProgram {
    instrs: Vec<Instr>,
    const_count: usize,
    pub(crate) header: wgpu::Buffer,
    pub(crate) instr_buffer: wgpu::Buffer,
    pub(crate) const_buffer: wgpu::Buffer,
}

impl GpuProgram {
    /// Uploads `program`.
    ///
    /// Fails when its stacks are deeper than the kernels' fixed `MAX_STACK_DEPTH` (the compiler
    /// never emits such a program).
    pub fn new(context: &GpuContext, program: &Program) -> Result<Self, GpuError> {
        let depth = program.point_depth.max(program.value_depth);
        if depth > MAX_STACK_DEPTH {
            return Err(GpuError::Invalid(format!(
                "the program's stacks reach depth {depth}; the GPU kernels hold {MAX_STACK_DEPTH}"
            )));
        }
        let header = ProgramHeader {
            instr_count: program.instrs.len() as u32,
            const_count: program.consts.len() as u32,
            point_depth: program.point_depth as u32,
            value_depth: program.value_depth as u32,
        };
        // Bindings may not be empty: pad with one unused element.
        let mut instrs: Vec<GpuInstr> = program.instrs.iter().map(|&i| i.into()).collect();
        if instrs.is_empty() {
            instrs.push(GpuInstr::zeroed());
        }
        let mut consts = program.consts.clone();
        if consts.is_empty() {
            consts.push(0.0);
        }
        let device = &context.device;
        let header_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("sinew program header"),
            contents: bytemuck::bytes_of(&header),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let instr_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("sinew program instructions"),
            contents: bytemuck::cast_slice(&instrs),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let const_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("sinew program constants"),
            contents: bytemuck::cast_slice(&consts),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        });
        Ok(Self {
            instrs: program.instrs.clone(),
            const_count: program.consts.len(),
            header: header_buffer,
            instr_buffer,
            const_buffer,
        })
    }

    /// Whether `program` has the same instructions as the uploaded one, so that
    /// [`GpuProgram::update_consts`] suffices to switch to it.
    pub fn same_topology(&self, program: &Program) -> bool {
        self.instrs == program.instrs && self.const_count == program.consts.len()
    }

    /// Replaces the constants (same topology, e.g. a gizmo drag): one buffer write, nothing
    /// rebuilt. Fails when the number of constants differs.
    pub fn update_consts(&self, context: &GpuContext, consts: &[f32]) -> Result<(), GpuError> {
        if consts.len() != self.const_count {
            return Err(GpuError::Invalid(format!(
                "{} constants given, the program has {}: a new topology needs a new GpuProgram",
                consts.len(),
                self.const_count
            )));
        }
        if !consts.is_empty() {
            context
                .queue
                .write_buffer(&self.const_buffer, 0, bytemuck::cast_slice(consts));
        }
        Ok(())
    }

    /// Number of instructions.
    pub fn instr_count(&self) -> usize {
        self.instrs.len()
    }
}
