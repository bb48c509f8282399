//! Checks that need no GPU: the assembled kernel validates, names every opcode, and declares the
//! structs the Rust side uploads. Parity with the CPU runs on a device in `tests/eval_parity.rs`.

use super::{EVAL_WGSL, EvalParams, source};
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

/// Whether `word` occurs in `text` as a whole identifier.
fn has_identifier(text: &str, word: &str) -> bool {
    let is_ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
    text.match_indices(word).any(|(at, _)| {
        let before = text[..at].chars().next_back();
        let after = text[at + word.len()..].chars().next();
        !before.is_some_and(is_ident) && !after.is_some_and(is_ident)
    })
}

#[test]
fn kernel_body_interprets_every_opcode() {
    let missing: Vec<String> = Op::ALL
        .iter()
        .map(|(name, _)| format!("OP_{name}"))
        .filter(|op| !has_identifier(EVAL_WGSL, op))
        .collect();
    assert!(missing.is_empty(), "eval.wgsl never names {missing:?}");
    assert!(!has_identifier(EVAL_WGSL, "OP_BOXES") && has_identifier("a OP_BOX;", "OP_BOX"));
}

/// Size and member offsets of the WGSL struct `name`, by naga's layouter.
fn wgsl_layout(module: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    let mut layouter = naga::proc::Layouter::default();
    layouter
        .update(module.to_ctx())
        .expect("naga lays out the module");
    let (handle, ty) = module
        .types
        .iter()
        .find(|(_, ty)| ty.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("eval.wgsl declares no struct {name}"));
    let naga::TypeInner::Struct { members, .. } = &ty.inner else {
        panic!("{name} is not a struct");
    };
    let members = members
        .iter()
        .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
        .collect();
    (layouter[handle].size, members)
}

/// A Rust struct's WGSL name, size and member offsets.
type RustLayout = (&'static str, usize, Vec<(&'static str, usize)>);

#[test]
fn rust_structs_match_the_wgsl_layout() {
    let module = validate_wgsl(&source()).expect("kernel validates");
    let cases: [RustLayout; 3] = [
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
    for (name, rust_size, rust_members) in cases {
        let (wgsl_size, wgsl_members) = wgsl_layout(&module, name);
        assert_eq!(wgsl_size as usize, rust_size, "size of {name}");
        let rust_members: Vec<(String, u32)> = rust_members
            .into_iter()
            .map(|(n, o)| (n.to_string(), o as u32))
            .collect();
        assert_eq!(wgsl_members, rust_members, "members of {name}");
    }
}
