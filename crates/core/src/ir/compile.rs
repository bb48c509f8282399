//! Compiles a list of brushes into a [`Program`], proving its bounds and Lipschitz bound on the way.

use super::{Instr, MAX_STACK_DEPTH, Op, Program};
use crate::bounds::Aabb;
use crate::brush::{Brush, BrushId, CsgOp, Shape};
use crate::noise;
use crate::validate::{FieldPath, ValidationError};
use glam::Vec3;
use std::ops::Range;

/// Why a brush list could not compile.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompileError {
    /// A value that passes field checks but breaks a rule of the whole (overlapping repeats,
    /// too deep a nesting).
    #[error(transparent)]
    Invalid(#[from] ValidationError),
}

/// What the compiler knows about a compiled node.
struct NodeInfo {
    /// Bounds in the parent's frame.
    bounds: Aabb,
    /// Lipschitz bound of the node's world-unit distance as a function of the world point.
    lipschitz: f32,
    /// Box (parent frame) outside which the field is at least `slope` times the world distance
    /// to the box: the fact [`Op::SkipIfFar`] relies on.
    cull: Aabb,
    /// See `cull`; in (0, 1].
    slope: f32,
}

/// Where one brush's constants sit in a compiled program: its transform, shape, modifiers and
/// join (a group's span holds its children's). What an edit of that brush can change.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BrushSpan {
    /// The brush.
    pub id: BrushId,
    /// Its constants, as indices into [`Program::consts`].
    pub consts: Range<usize>,
}

struct Compiler {
    spans: Vec<BrushSpan>,
    instrs: Vec<Instr>,
    consts: Vec<f32>,
    point_depth: usize,
    value_depth: usize,
    max_point_depth: usize,
    max_value_depth: usize,
}

/// Compiles `brushes` (joined in order) into a flat program. `path` names the list for errors.
pub fn compile_brushes(brushes: &[Brush], path: &FieldPath) -> Result<Program, CompileError> {
    compile(brushes, path, false).map(|(program, _)| program)
}

/// [`compile_brushes`], with where each brush's constants went (in emission order; a group's
/// span comes after its children's).
pub fn compile_brushes_with_spans(
    brushes: &[Brush],
    path: &FieldPath,
) -> Result<(Program, Vec<BrushSpan>), CompileError> {
    compile(brushes, path, false)
}

/// Compiles `brushes` as edits joined, in order, onto an input value the caller provides at run
/// time ([`Op::Input`]; see `Evaluator::set_input`). Used for brushes that live in deformed
/// space, joined with the deformed shape. The program's Lipschitz bound and bounds cover the
/// edits only.
pub fn compile_edits(brushes: &[Brush], path: &FieldPath) -> Result<Program, CompileError> {
    compile(brushes, path, true).map(|(program, _)| program)
}

/// [`compile_edits`], with where each edit's constants went.
pub fn compile_edits_with_spans(
    brushes: &[Brush],
    path: &FieldPath,
) -> Result<(Program, Vec<BrushSpan>), CompileError> {
    compile(brushes, path, true)
}

fn compile(
    brushes: &[Brush],
    path: &FieldPath,
    input: bool,
) -> Result<(Program, Vec<BrushSpan>), CompileError> {
    let mut c = Compiler {
        spans: Vec::new(),
        instrs: Vec::new(),
        consts: Vec::new(),
        point_depth: 0,
        value_depth: 0,
        max_point_depth: 0,
        max_value_depth: 0,
    };
    let start = if input {
        c.emit(Op::Input, &[]);
        c.push_values(path, 1)?;
        // The input's own field is the caller's business: it adds nothing to the edits'
        // Lipschitz bound or bounds, and is never culled.
        Some(NodeInfo {
            bounds: Aabb::empty(),
            lipschitz: 0.0,
            cull: Aabb::everything(),
            slope: 1.0,
        })
    } else {
        None
    };
    let info = c.list(brushes, 1.0, path, start)?;
    debug_assert_eq!(c.value_depth, 1);
    let program = Program {
        instrs: c.instrs,
        consts: c.consts,
        lipschitz: info.lipschitz,
        bounds: info.bounds,
        point_depth: c.max_point_depth,
        value_depth: c.max_value_depth,
    };
    Ok((program, c.spans))
}

impl Compiler {
    fn emit(&mut self, op: Op, consts: &[f32]) {
        self.instrs.push(Instr {
            op,
            offset: self.consts.len() as u32,
        });
        self.consts.extend_from_slice(consts);
    }

    fn push_points(&mut self, path: &FieldPath, delta: isize) -> Result<(), ValidationError> {
        self.point_depth = self.point_depth.saturating_add_signed(delta);
        self.max_point_depth = self.max_point_depth.max(self.point_depth);
        if self.point_depth > MAX_STACK_DEPTH {
            return Err(path.error(format!(
                "groups and repeats nest too deeply (the limit is {MAX_STACK_DEPTH} levels)"
            )));
        }
        Ok(())
    }

    fn push_values(&mut self, path: &FieldPath, delta: isize) -> Result<(), ValidationError> {
        self.value_depth = self.value_depth.saturating_add_signed(delta);
        self.max_value_depth = self.max_value_depth.max(self.value_depth);
        if self.value_depth > MAX_STACK_DEPTH {
            return Err(path.error(format!(
                "groups nest too deeply (the value stack limit is {MAX_STACK_DEPTH})"
            )));
        }
        Ok(())
    }

    /// Emits a list joined in order; `scale` is the accumulated scale of the list's frame.
    fn list(
        &mut self,
        brushes: &[Brush],
        scale: f32,
        path: &FieldPath,
        start: Option<NodeInfo>,
    ) -> Result<NodeInfo, ValidationError> {
        let mut acc = start;
        for (i, brush) in brushes.iter().enumerate() {
            let item_path = path.index(i);
            let first_const = self.consts.len();
            let skip = (acc.is_some() && brush.op != CsgOp::Intersect).then(|| {
                let at = self.instrs.len();
                self.emit(Op::SkipIfFar, &[0.0; 10]);
                at
            });
            let node = self.brush(brush, scale, &item_path)?;
            acc = Some(match acc {
                None => node,
                Some(a) => {
                    let k = brush.blend;
                    let op = match (brush.op, k > 0.0) {
                        (CsgOp::Union, false) => Op::Union,
                        (CsgOp::Union, true) => Op::SmoothUnion,
                        (CsgOp::Intersect, false) => Op::Intersect,
                        (CsgOp::Intersect, true) => Op::SmoothIntersect,
                        (CsgOp::Subtract, false) => Op::Subtract,
                        (CsgOp::Subtract, true) => Op::SmoothSubtract,
                    };
                    if k > 0.0 {
                        self.emit(op, &[k]);
                    } else {
                        self.emit(op, &[]);
                    }
                    self.push_values(&item_path, -1)?;
                    if let Some(at) = skip {
                        let offset = self.instrs[at].offset as usize;
                        let (c, h) = (node.cull.center(), node.cull.size() * 0.5);
                        let mode = if brush.op == CsgOp::Union { 0.0 } else { 1.0 };
                        let params = [
                            c.x,
                            c.y,
                            c.z,
                            h.x,
                            h.y,
                            h.z,
                            // World distance = frame distance × the frame's scale.
                            node.slope * scale,
                            k,
                            mode,
                            self.instrs.len() as f32,
                        ];
                        self.consts[offset..offset + 10].copy_from_slice(&params);
                    }
                    // A quadratic smooth min or max moves the surface by at most k/4 (at a = b);
                    // k is in world units, the bounds in the list's frame.
                    let grow = k / (4.0 * scale);
                    let bounds = match brush.op {
                        CsgOp::Union => a.bounds.union(&node.bounds),
                        CsgOp::Intersect => a.bounds.intersection(&node.bounds),
                        CsgOp::Subtract => a.bounds,
                    };
                    // The blend weights of the smooth ops lie in [0, 1] and sum to 1, so the
                    // blend is as Lipschitz as the rougher operand.
                    NodeInfo {
                        bounds: if bounds.is_empty() {
                            bounds
                        } else {
                            bounds.expand(grow)
                        },
                        lipschitz: a.lipschitz.max(node.lipschitz),
                        // min(a, b) ≥ min(slopes)·distance to the union of the boxes; a smooth
                        // min is at most k/4 lower, hence the growth by k / (4 · slope).
                        // Subtraction and intersection are at least `a`.
                        cull: match brush.op {
                            CsgOp::Union => a
                                .cull
                                .union(&node.cull)
                                .expand(k / (4.0 * scale * a.slope.min(node.slope))),
                            CsgOp::Intersect | CsgOp::Subtract => a.cull,
                        },
                        slope: match brush.op {
                            CsgOp::Union => a.slope.min(node.slope),
                            CsgOp::Intersect | CsgOp::Subtract => a.slope,
                        },
                    }
                }
            });
            self.spans.push(BrushSpan {
                id: brush.id,
                consts: first_const..self.consts.len(),
            });
        }
        acc.ok_or_else(|| path.error("needs at least one brush"))
    }

    /// Emits one brush; pushes exactly one value.
    fn brush(
        &mut self,
        brush: &Brush,
        parent_scale: f32,
        path: &FieldPath,
    ) -> Result<NodeInfo, ValidationError> {
        let t = &brush.transform;
        let rotation = t.rotation_matrix();
        let local_from_parent = rotation.transpose() * (1.0 / t.scale);
        let mut consts = local_from_parent.to_cols_array().to_vec();
        consts.extend_from_slice(&t.translation.to_array());
        consts.push(t.scale);
        self.emit(Op::PushTransform, &consts);
        self.push_points(path, 1)?;
        let scale = parent_scale * t.scale;

        // The shape's own bounds are needed before its repeat can be emitted, so compile the
        // repeat prologue after learning them: emit into a scratch compiler when repeating.
        let content_bounds_and_l = |c: &mut Compiler| -> Result<NodeInfo, ValidationError> {
            c.shape(&brush.shape, brush.color, scale, &path.field("shape"))
        };

        let mut info = if let Some(repeat) = &brush.repeat {
            let repeat_path = path.field("repeat");
            let begin = self.instrs.len();
            self.emit(Op::RepeatBegin, &[0.0; 13]);
            self.push_points(&repeat_path, 1)?;
            self.push_values(&repeat_path, 1)?;
            let inner = content_bounds_and_l(self)?;
            let count = repeat.count.as_vec3();
            // The gap between the shape and its cell faces, along each repeated axis.
            let half = repeat.period * 0.5;
            let mut gap = f32::INFINITY;
            for axis in 0..3 {
                if repeat.count[axis] == 0 {
                    continue;
                }
                let lo = inner.bounds.min[axis] + half[axis];
                let hi = half[axis] - inner.bounds.max[axis];
                gap = gap.min(lo).min(hi);
            }
            if gap.is_nan() || gap < 0.0 {
                return Err(repeat_path.field("period").error(format!(
                    "copies would overlap: the shape spans {:.3} to {:.3} but the period is {}; \
                     make the period larger than the shape",
                    inner.bounds.min, inner.bounds.max, repeat.period
                )));
            }
            let offset = self.instrs[begin].offset as usize;
            let reach = repeat.period * count;
            let all = Aabb::new(inner.bounds.min - reach, inner.bounds.max + reach);
            let (center, half_all) = (all.center(), all.size() * 0.5);
            let params = [
                repeat.period.x,
                repeat.period.y,
                repeat.period.z,
                count.x,
                count.y,
                count.z,
                if gap.is_finite() { gap } else { f32::MAX },
                center.x,
                center.y,
                center.z,
                half_all.x,
                half_all.y,
                half_all.z,
            ];
            self.consts[offset..offset + 13].copy_from_slice(&params);
            self.emit(Op::RepeatEnd, &[]);
            self.push_points(&repeat_path, -1)?;
            self.push_values(&repeat_path, -1)?;
            NodeInfo {
                bounds: all,
                // The bound value is 1-Lipschitz in world units.
                lipschitz: inner.lipschitz.max(1.0),
                // Outside the box of all copies, both the copy's field and the bound value are
                // at least `slope` times the distance to that box.
                cull: Aabb::new(inner.cull.min - reach, inner.cull.max + reach),
                slope: inner.slope,
            }
        } else {
            content_bounds_and_l(self)?
        };

        if let Some(d) = &brush.displace {
            let octaves = noise::octaves(d.amplitude, d.frequency, d.octaves, d.seed);
            let mut consts = vec![octaves.len() as f32];
            let mut l = 0.0;
            for o in &octaves {
                consts.push(o.amplitude);
                consts.push(o.frequency);
                consts.extend_from_slice(&o.rotation.to_cols_array());
                consts.extend_from_slice(&o.phase.to_array());
                l += o.lipschitz();
            }
            self.emit(Op::Displace, &consts);
            // Noise is sampled in the brush frame, whose unit is `scale` world units.
            info.lipschitz += l / scale;
            info.bounds = info.bounds.expand(d.amplitude / scale);
            // The box grown by m contains every point within m of the box, so the field
            // (lowered by at most the amplitude) stays above slope × distance to the grown box.
            info.cull = info.cull.expand(d.amplitude / (scale * info.slope));
        }
        if let Some(thickness) = brush.shell {
            self.emit(Op::Shell, &[thickness]);
            info.bounds = info.bounds.expand(thickness / scale);
            info.cull = info.cull.expand(thickness / (scale * info.slope));
        }
        self.emit(Op::PopPoint, &[]);
        self.push_points(path, -1)?;
        Ok(NodeInfo {
            bounds: info.bounds.transformed(rotation, t.scale, t.translation),
            lipschitz: info.lipschitz,
            // The world box holds the rotated frame box, so distances to it are no larger.
            cull: info.cull.transformed(rotation, t.scale, t.translation),
            slope: info.slope,
        })
    }

    /// Emits a shape in its brush frame; bounds are returned in that frame.
    fn shape(
        &mut self,
        shape: &Shape,
        color: Vec3,
        scale: f32,
        path: &FieldPath,
    ) -> Result<NodeInfo, ValidationError> {
        let c = color.to_array();
        let with = |params: &[f32]| -> Vec<f32> { c.iter().chain(params).copied().collect() };
        let (op, consts) = match *shape {
            Shape::Sphere { radius } => (Op::Sphere, with(&[radius])),
            Shape::Box { half_size } => (Op::Box, with(&half_size.to_array())),
            Shape::RoundedBox { half_size, radius } => (
                Op::RoundedBox,
                with(&[half_size.x, half_size.y, half_size.z, radius]),
            ),
            Shape::Capsule { a, b, radius } => {
                (Op::Capsule, with(&[a.x, a.y, a.z, b.x, b.y, b.z, radius]))
            }
            Shape::Cylinder {
                radius,
                half_height,
            } => (Op::Cylinder, with(&[radius, half_height])),
            Shape::Cone {
                radius_bottom,
                radius_top,
                half_height,
            } => (Op::Cone, with(&[radius_bottom, radius_top, half_height])),
            Shape::Torus {
                major_radius,
                minor_radius,
            } => (Op::Torus, with(&[major_radius, minor_radius])),
            Shape::Ellipsoid { radii } => (Op::Ellipsoid, with(&radii.to_array())),
            Shape::Plane => (Op::Plane, with(&[])),
            Shape::Group { ref brushes } => {
                return self.list(brushes, scale, &path.field("brushes"), None);
            }
        };
        self.emit(op, &consts);
        self.push_values(path, 1)?;
        let bounds = shape.local_bounds().unwrap_or_else(Aabb::everything);
        let (cull, slope) = match *shape {
            // (|p/r| − 1)·r_min ≥ (|p| − r_max)·r_min/r_max: a slope of r_min/r_max to the ball
            // of radius r_max, hence to the cube that holds it.
            Shape::Ellipsoid { radii } => (
                Aabb::around(Vec3::ZERO, Vec3::splat(radii.max_element())),
                radii.min_element() / radii.max_element(),
            ),
            // Exact distances exceed the distance to any box holding the shape.
            _ => (bounds, 1.0),
        };
        Ok(NodeInfo {
            bounds,
            lipschitz: 1.0,
            cull,
            slope,
        })
    }
}
