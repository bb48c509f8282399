//! WGSL kernels, one folder each, and the prelude they share.
//!
//! Every kernel source is assembled as [`prelude`] followed by the libraries it uses (the
//! interpreter [`SDF_WGSL`], the deformer stack [`deform::DEFORM_LIB_WGSL`]) and the kernel's own
//! `.wgsl` file with its bindings and entry point. The prelude is generated from [`Op::ALL`] and [`MAX_STACK_DEPTH`], so the WGSL never restates the
//! opcode table.

pub mod deform;
pub mod eval;
#[cfg(test)]
pub(crate) mod testing;

use sinew_core::ir::{MAX_STACK_DEPTH, Op};
use std::fmt::Write as _;

/// The WGSL constants every interpreting kernel starts with: `const OP_<NAME>: u32 = <n>u;` for
/// each entry of [`Op::ALL`], and `const MAX_STACK: u32` = [`MAX_STACK_DEPTH`].
pub fn prelude() -> String {
    let mut out = String::from("// Generated from sinew_core::ir::Op::ALL; do not edit.\n");
    for (name, op) in Op::ALL {
        let _ = writeln!(out, "const OP_{name}: u32 = {}u;", op as u32);
    }
    let _ = writeln!(out, "const MAX_STACK: u32 = {MAX_STACK_DEPTH}u;");
    out
}

/// The program interpreter (`eval_program`), shared by every kernel that evaluates S.
pub const SDF_WGSL: &str = include_str!("sdf.wgsl");

/// A kernel's full source: the [`prelude`], then each of `parts` in order.
pub fn assemble(parts: &[&str]) -> String {
    let mut out = prelude();
    for part in parts {
        out.push('\n');
        out.push_str(part);
    }
    out
}

/// Parses and validates WGSL with naga, as wgpu will when it builds the module; the error text
/// names the line.
pub fn validate_wgsl(source: &str) -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| e.emit_to_string(source))?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    .map_err(|e| e.emit_to_string(source))?;
    Ok(module)
}
