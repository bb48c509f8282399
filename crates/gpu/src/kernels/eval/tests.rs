//! Checks that need no GPU: the assembled kernel validates, names every opcode, and declares the
//! structs the Rust side uploads. Parity with the CPU runs on a device in `tests/eval_parity.rs`.

use super::{EvalParams, source};
use crate::kernels::SDF_WGSL;
use crate::kernels::testing::{RustLayout, assert_layouts_match, has_identifier};
use crate::kernels::{prelude, validate_wgsl};
use crate::program::{GpuInstr, ProgramHeader};
use sinew_core::ir::{MAX_STACK_DEPTH, Op};
use std::mem::{offset_of, size_of};

#[test]
fn assembled_kernel_parses_and_validates() {
    if let Err(error) = validate_wgsl(&source()) {
        panic!("eval kernel fails naga validation:\n{error}");
    }
}

#[test]
fn prelude_defines_every_opcode_and_the_stack_size() {
    let prelude = prelude();
    for (name, op) in Op::ALL {
        let line = format!("const OP_{name}: u32 = {}u;", op as u32);
        assert!(prelude.contains(&line), "prelude lacks `{line}`");
    }
    assert!(prelude.contains(&format!("const MAX_STACK: u32 = {MAX_STACK_DEPTH}u;")));
}

#[test]
fn kernel_body_interprets_every_opcode() {
    let missing: Vec<String> = Op::ALL
        .iter()
        .map(|(name, _)| format!("OP_{name}"))
        .filter(|op| !has_identifier(SDF_WGSL, op))
        .collect();
    assert!(missing.is_empty(), "sdf.wgsl never names {missing:?}");
    assert!(!has_identifier(SDF_WGSL, "OP_BOXES") && has_identifier("a OP_BOX;", "OP_BOX"));
}

#[test]
fn rust_structs_match_the_wgsl_layout() {
    let module = validate_wgsl(&source()).expect("kernel validates");
    let cases: Vec<RustLayout> = vec![
        (
            "Instr",
            size_of::<GpuInstr>(),
            vec![
                ("op", offset_of!(GpuInstr, op)),
                ("offset", offset_of!(GpuInstr, offset)),
            ],
        ),
        (
            "ProgramHeader",
            size_of::<ProgramHeader>(),
            vec![
                ("instr_count", offset_of!(ProgramHeader, instr_count)),
                ("const_count", offset_of!(ProgramHeader, const_count)),
                ("point_depth", offset_of!(ProgramHeader, point_depth)),
                ("value_depth", offset_of!(ProgramHeader, value_depth)),
            ],
        ),
        (
            "EvalParams",
            size_of::<EvalParams>(),
            vec![
                ("point_count", offset_of!(EvalParams, point_count)),
                ("has_input", offset_of!(EvalParams, has_input)),
                ("pad0", offset_of!(EvalParams, pad0)),
                ("pad1", offset_of!(EvalParams, pad1)),
            ],
        ),
    ];
    assert_layouts_match(&module, cases);
}
