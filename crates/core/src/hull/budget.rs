//! The work and memory budget of building a hull or a surface mesh.
//!
//! A 16 × 16 render of any valid scene should finish in about 10 s and 320 MB on the reference
//! machine (2 shared cores); what grows with the scene is the hull or mesh, not the pixels. Three
//! bounds hold it there, each checked before the memory it guards is taken:
//!
//! * the sampling work, estimated before the grid is allocated: grid points × the program's
//!   cost per point ([`point_cost`]) at most [`MAX_BUILD_WORK`];
//! * the triangles of an extracted hull or mesh, at most [`MAX_HULL_TRIANGLES`]: extraction
//!   stops with an error as soon as it passes the cap;
//! * the triangles of a hull subdivided for a view, at most [`MAX_SUBDIVIDED_TRIANGLES`]: a
//!   hull over it is not subdivided, and a round of splitting that would pass it is not made.
//!
//! A BVH is only built over meshes under these caps, so its size follows: at most
//! `2 · triangles / 4 + 1` nodes of 32 bytes plus 40 bytes a triangle.
//! Why these numbers: `docs/limits.md`.

use crate::ir::{Op, Program};

/// Most grid-point evaluations × instructions one hull or mesh build may sample: about 6 s of
/// the interpreter on the reference machine (2.1 ns a point and instruction, measured on 1000
/// unioned spheres at `--mesh-res 128`), leaving the rest of the 10 s budget to extraction and
/// the BVH.
pub const MAX_BUILD_WORK: u64 = 3_000_000_000;

/// Most triangles of one extracted hull or surface mesh (2²¹): a sphere at the largest
/// resolution, 256, makes 1.9 M. With its vertices, the deformed copy and the BVH a triangle
/// takes about 150 bytes, so a hull at the cap stays within the 320 MB budget.
pub const MAX_HULL_TRIANGLES: usize = 1 << 21;

/// Most triangles of a hull subdivided for a view, before or after a round of splitting (2¹⁹):
/// measuring a round's errors takes about 150 bytes a triangle on top of the hull stages, so
/// this keeps subdivision within the same budget.
pub const MAX_SUBDIVIDED_TRIANGLES: usize = 1 << 19;

/// Interpreter cost of one noise octave of [`Op::Displace`], in plain instructions: a
/// rotation, a phase and a few sines per octave.
pub(crate) const OCTAVE_COST: u64 = 8;

/// Cost of evaluating `program` at one point, in instructions as the interpreter runs them:
/// every instruction once (a repetition folds the point into one cell, so a repeated brush
/// costs what the brush costs; a group is its instructions), a noise displacement
/// 8 more per octave. Skips over far brushes are not counted, so this is an upper
/// bound.
pub fn point_cost(program: &Program) -> u64 {
    program
        .instrs
        .iter()
        .map(|instr| match instr.op {
            Op::Displace => {
                let octaves = program
                    .consts
                    .get(instr.offset as usize)
                    .map_or(0.0, |&n| n.max(0.0));
                1 + OCTAVE_COST * octaves as u64
            }
            _ => 1,
        })
        .sum::<u64>()
        .max(1)
}

/// `n` for an error message: as is below ten thousand, else in thousands (`40.8 k`), from a
/// million in millions (`16.7 M`) or, from a billion, in billions (`11.2 G`).
pub(crate) fn count(n: u64) -> String {
    if n < 10_000 {
        n.to_string()
    } else if n < 1_000_000 {
        format!("{:.1} k", n as f64 / 1e3)
    } else if n < 1_000_000_000 {
        format!("{:.1} M", n as f64 / 1e6)
    } else {
        format!("{:.1} G", n as f64 / 1e9)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brush::{Brush, Displace, Repeat, Shape};
    use crate::hull::{HullError, HullSettings, build_hull, extract_isosurface};
    use crate::ir::compile_brushes;
    use crate::validate::FieldPath;
    use glam::{UVec3, Vec3};

    fn compile(brushes: &[Brush]) -> Program {
        compile_brushes(brushes, &FieldPath::root()).expect("test brushes compile")
    }

    fn sphere_at(x: f32) -> Brush {
        let mut brush = Brush::new(Shape::Sphere { radius: 0.5 });
        brush.transform.translation = Vec3::splat(x);
        brush
    }

    #[test]
    fn a_repeat_costs_what_one_copy_costs_and_octaves_add_cost() {
        let one = point_cost(&compile(&[Brush::new(Shape::Sphere { radius: 1.0 })]));
        let mut repeated = Brush::new(Shape::Sphere { radius: 1.0 });
        repeated.repeat = Some(Repeat {
            period: Vec3::splat(2.5),
            count: UVec3::splat(64),
        });
        // The fold and its end, whatever the count.
        assert_eq!(point_cost(&compile(&[repeated])), one + 2);
        let mut noisy = Brush::new(Shape::Sphere { radius: 1.0 });
        noisy.displace = Some(Displace {
            amplitude: 0.05,
            frequency: 2.0,
            octaves: 4,
            seed: 1,
        });
        assert_eq!(point_cost(&compile(&[noisy])), one + 1 + 4 * OCTAVE_COST);
        let many: Vec<Brush> = (0..10).map(|i| sphere_at(i as f32)).collect();
        assert!(point_cost(&compile(&many)) >= 10 * one);
    }

    #[test]
    fn a_build_over_the_work_budget_is_refused_before_sampling() {
        // 300 brushes along a diagonal (cubic bounds) at the largest resolution: about 1500
        // instructions at 17 M points.
        let many: Vec<Brush> = (0..300).map(|i| sphere_at(i as f32 * 0.01)).collect();
        let program = compile(&many);
        let settings = HullSettings {
            resolution: 256,
            ..HullSettings::default()
        };
        let cost = point_cost(&program);
        let Err(err) = build_hull(&program, &settings) else {
            panic!("a build of {cost} instructions a point was not refused");
        };
        assert!(
            matches!(
                err,
                HullError::WorkTooLarge {
                    resolution: 256,
                    ..
                }
            ),
            "{err:?}"
        );
        let message = err.to_string();
        assert!(
            message.contains("render.hull_resolution") && message.contains("now 256"),
            "{message}"
        );
        // The same scene at the default resolution is within the budget.
        assert!(build_hull(&program, &HullSettings::default()).is_ok());
    }

    #[test]
    fn extraction_stops_past_the_triangle_cap() {
        let program = compile(&[Brush::new(Shape::Sphere { radius: 1.0 })]);
        let full = extract_isosurface(&program, 24, 0.0).expect("a small sphere mesh");
        let grid = super::super::grid::Grid::sample(
            &program,
            Vec3::splat(-1.5),
            0.1,
            UVec3::splat(31),
            &|| false,
        );
        let mut nudged = grid;
        for v in &mut nudged.values {
            *v = if *v >= 0.0 { v.max(1e-6) } else { v.min(-1e-6) };
        }
        let (_, triangles) = super::super::tetra::extract(&nudged, usize::MAX).expect("no cap");
        assert!(triangles.len() > 1000 && full.triangle_count() > 1000);
        assert!(super::super::tetra::extract(&nudged, 1000).is_none());
        assert!(super::super::tetra::extract(&nudged, triangles.len()).is_some());
    }

    #[test]
    fn counts_read_in_millions() {
        assert_eq!(count(41), "41");
        assert_eq!(count(40_769), "40.8 k");
        assert_eq!(count(16_777_216), "16.8 M");
        assert_eq!(count(3_000_000_000), "3.0 G");
        assert_eq!(count(11_236_000_000), "11.2 G");
    }
}
