//! The flat program that brushes compile to: plain data that the CPU interpreter
//! ([`crate::eval`]) and the GPU kernels both evaluate.
//!
//! A program is a list of [`Instr`] (topology) over a list of `f32` constants (parameters), so a
//! gizmo drag changes only `consts`. It runs on two stacks: a point stack (each entry a point and
//! the accumulated uniform scale) and a value stack (each entry a distance in world units and a
//! colour). The opcode table [`Op::ALL`] is the one source the WGSL prelude is generated from.

mod compile;

pub use compile::{
    BrushSpan, CompileError, compile_brushes, compile_brushes_with_spans, compile_edits,
    compile_edits_with_spans,
};

use crate::bounds::Aabb;

/// Deepest point or value stack a program may use; the GPU kernels size their stacks by it.
pub const MAX_STACK_DEPTH: usize = 32;

/// One operation of the flat program.
///
/// Each reads its constants from `consts[offset..]`; the number it reads is [`Op::const_count`].
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Op {
    /// Saves the point, then maps it into a brush frame: `p ← M (p − t)`, `scale ← scale · s`.
    /// Constants: `M` (3×3, column-major, rotationᵀ / s), `t` (3), `s` (1).
    PushTransform = 0,
    /// Restores the point saved by the matching push.
    PopPoint = 1,
    /// Saves the point, folds it into the nearest repetition cell, and pushes a lower bound on the
    /// distance to the copies in other cells: the larger of (distance to the cell faces that have
    /// a neighbour + the gap between the shape and its cell faces) and the distance to the box
    /// holding all copies. Constants: period (3), count per side (3), gap (1), centre (3) and
    /// half size (3) of the box of all copies.
    RepeatBegin = 2,
    /// Restores the point and replaces the top two values (bound, d) by `min(d, bound)`.
    RepeatEnd = 3,
    /// Pushes a sphere. Constants: colour (3), radius.
    Sphere = 4,
    /// Pushes a box. Constants: colour (3), half size (3).
    Box = 5,
    /// Pushes a rounded box. Constants: colour (3), half size (3), radius.
    RoundedBox = 6,
    /// Pushes a capsule. Constants: colour (3), a (3), b (3), radius.
    Capsule = 7,
    /// Pushes a cylinder. Constants: colour (3), radius, half height.
    Cylinder = 8,
    /// Pushes a capped cone. Constants: colour (3), bottom radius, top radius, half height.
    Cone = 9,
    /// Pushes a torus. Constants: colour (3), major radius, minor radius.
    Torus = 10,
    /// Pushes an ellipsoid bound. Constants: colour (3), radii (3).
    Ellipsoid = 11,
    /// Pushes the half-space y ≤ 0. Constants: colour (3).
    Plane = 12,
    /// Pops b, a; pushes min(a, b). No constants.
    Union = 13,
    /// Pops b, a; pushes max(a, b). No constants.
    Intersect = 14,
    /// Pops b, a; pushes max(a, −b). No constants.
    Subtract = 15,
    /// Pops b, a; pushes the quadratic smooth min. Constants: k.
    SmoothUnion = 16,
    /// Pops b, a; pushes the quadratic smooth max. Constants: k.
    SmoothIntersect = 17,
    /// Pops b, a; pushes the quadratic smooth max(a, −b). Constants: k.
    SmoothSubtract = 18,
    /// Adds bounded noise at the current point to the top value. Constants: octave count, then
    /// per octave amplitude, frequency, rotation (9, column-major), phase (3).
    Displace = 19,
    /// Replaces the top value d by |d| − thickness. Constants: thickness.
    Shell = 20,
    /// Placed before a brush joined by union or subtraction: when the brush provably cannot
    /// change the top value `a` — the point lies outside a box outside which the brush's field
    /// is at least `slope × distance`, and that is ≥ `a + k` (union) or ≥ `k − a` (subtraction)
    /// — jumps past the brush and its join, leaving `a` as the join would. Constants: box centre
    /// (3), box half size (3), slope (world units per frame unit), k, mode (0 union,
    /// 1 subtraction), the instruction index to jump to.
    SkipIfFar = 21,
    /// Pushes the value and colour the caller set as input (edits joined onto a deformed
    /// shape). No constants.
    Input = 22,
}

impl Op {
    /// Every opcode with its name, in numeric order: the source of the WGSL `OP_*` constants.
    pub const ALL: [(&'static str, Op); 23] = [
        ("PUSH_TRANSFORM", Op::PushTransform),
        ("POP_POINT", Op::PopPoint),
        ("REPEAT_BEGIN", Op::RepeatBegin),
        ("REPEAT_END", Op::RepeatEnd),
        ("SPHERE", Op::Sphere),
        ("BOX", Op::Box),
        ("ROUNDED_BOX", Op::RoundedBox),
        ("CAPSULE", Op::Capsule),
        ("CYLINDER", Op::Cylinder),
        ("CONE", Op::Cone),
        ("TORUS", Op::Torus),
        ("ELLIPSOID", Op::Ellipsoid),
        ("PLANE", Op::Plane),
        ("UNION", Op::Union),
        ("INTERSECT", Op::Intersect),
        ("SUBTRACT", Op::Subtract),
        ("SMOOTH_UNION", Op::SmoothUnion),
        ("SMOOTH_INTERSECT", Op::SmoothIntersect),
        ("SMOOTH_SUBTRACT", Op::SmoothSubtract),
        ("DISPLACE", Op::Displace),
        ("SHELL", Op::Shell),
        ("SKIP_IF_FAR", Op::SkipIfFar),
        ("INPUT", Op::Input),
    ];

    /// How many constants the op reads; for [`Op::Displace`], `octaves` says how many octaves.
    pub fn const_count(self, octaves: usize) -> usize {
        match self {
            Op::PushTransform => 13,
            Op::PopPoint | Op::RepeatEnd => 0,
            Op::RepeatBegin => 13,
            Op::Sphere => 4,
            Op::Box => 6,
            Op::RoundedBox => 7,
            Op::Capsule => 10,
            Op::Cylinder => 5,
            Op::Cone => 6,
            Op::Torus => 5,
            Op::Ellipsoid => 6,
            Op::Plane => 3,
            Op::Union | Op::Intersect | Op::Subtract => 0,
            Op::SmoothUnion | Op::SmoothIntersect | Op::SmoothSubtract => 1,
            Op::Displace => 1 + 14 * octaves,
            Op::Shell => 1,
            Op::SkipIfFar => 10,
            Op::Input => 0,
        }
    }
}

/// One instruction: an opcode and where its constants start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Instr {
    /// What to do.
    pub op: Op,
    /// Index of the first constant in [`Program::consts`].
    pub offset: u32,
}

/// A compiled SDF: instructions, constants and what the compiler proved about the field.
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    /// The instructions, in evaluation order.
    pub instrs: Vec<Instr>,
    /// The constants the instructions read.
    pub consts: Vec<f32>,
    /// A Lipschitz bound L of the field: |S(a) − S(b)| ≤ L·|a − b|. Tracers divide steps by it.
    pub lipschitz: f32,
    /// World-space box outside which the field is positive (may be infinite, e.g. with a plane).
    pub bounds: Aabb,
    /// Deepest point stack the program reaches.
    pub point_depth: usize,
    /// Deepest value stack the program reaches.
    pub value_depth: usize,
}

impl Program {
    /// The same topology with other constants (a gizmo drag): the constants must have the same
    /// length, and the caller vouches that the Lipschitz bound and bounds still hold.
    pub fn with_consts(&self, consts: Vec<f32>) -> Option<Self> {
        (consts.len() == self.consts.len()).then(|| Self {
            consts,
            ..self.clone()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opcode_table_is_in_numeric_order_and_complete() {
        for (i, (_, op)) in Op::ALL.iter().enumerate() {
            assert_eq!(*op as u32, i as u32, "{op:?} out of order");
        }
    }
}
