//! The undeformed program S and the deformed-space edits packed into one instruction buffer and
//! one constant buffer, so the NLST kernel interprets both with the same `eval_program`.
//!
//! S takes instructions `[0, n_S)` and constants `[0, c_S)`; the edits follow. Every instruction
//! offset of the edits is shifted by `c_S`, and the absolute jump target of each of their
//! `SkipIfFar` instructions (its constant 9) by `n_S`.

use crate::context::GpuError;
use crate::program::GpuInstr;
use sinew_core::ir::{MAX_STACK_DEPTH, Op, Program};
use std::ops::Range;

/// Index, among a `SkipIfFar`'s constants, of its absolute jump target (see `sdf.wgsl`).
const SKIP_TARGET: usize = 9;

/// S and the optional edits as the kernel reads them.
#[derive(Debug, Clone, PartialEq)]
pub struct PackedPrograms {
    /// The undeformed program.
    pub base: Program,
    /// The deformed-space edits, if the scene has any.
    pub edits: Option<Program>,
    /// Both programs' instructions, S first.
    pub instrs: Vec<GpuInstr>,
    /// Both programs' constants, S first.
    pub consts: Vec<f32>,
    /// S's instructions in `instrs`.
    pub base_range: Range<u32>,
    /// The edits' instructions in `instrs` (empty without edits).
    pub edits_range: Range<u32>,
}

impl PackedPrograms {
    /// Packs `base` and `edits`; fails when a program's stacks are deeper than the kernels hold.
    pub fn new(base: Program, edits: Option<Program>) -> Result<Self, GpuError> {
        for program in std::iter::once(&base).chain(edits.as_ref()) {
            let depth = program.point_depth.max(program.value_depth);
            if depth > MAX_STACK_DEPTH {
                return Err(GpuError::Invalid(format!(
                    "the program's stacks reach depth {depth}; the GPU kernels hold {MAX_STACK_DEPTH}"
                )));
            }
        }
        let mut instrs: Vec<GpuInstr> = base.instrs.iter().map(|&i| i.into()).collect();
        let mut consts = base.consts.clone();
        let base_end = instrs.len() as u32;
        if let Some(edits) = &edits {
            let instr_shift = base_end;
            let const_shift = consts.len() as u32;
            let mut edit_consts = edits.consts.clone();
            for instr in &edits.instrs {
                if instr.op == Op::SkipIfFar {
                    let at = instr.offset as usize + SKIP_TARGET;
                    edit_consts[at] += instr_shift as f32;
                }
                instrs.push(GpuInstr {
                    op: instr.op as u32,
                    offset: instr.offset + const_shift,
                });
            }
            consts.extend(edit_consts);
        }
        let end = instrs.len() as u32;
        // Bindings may not be empty.
        if instrs.is_empty() {
            instrs.push(GpuInstr { op: 0, offset: 0 });
        }
        if consts.is_empty() {
            consts.push(0.0);
        }
        Ok(Self {
            base,
            edits,
            instrs,
            consts,
            base_range: 0..base_end,
            edits_range: base_end..end,
        })
    }
}
