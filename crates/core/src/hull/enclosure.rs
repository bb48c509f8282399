//! Whether a hull, moved by the deformation vertex by vertex, still encloses the deformed shape,
//! and the grid resolution that makes it do so.
//!
//! In undeformed space the hull lies about a cell diagonal h·√3 outside the shape (the offset is
//! δ = L·h·√3·(1 + margin), `docs/hull.md`). Deformed, that gap is stretched by the Jacobian: it is
//! at least σ_min(J)·h·√3, σ_min the smallest singular value. A deformed triangle is flat while the
//! true image of its undeformed triangle is curved, by the linearization error E
//! ([`super::linearization_error`]). Where E stays under a fraction ([`ENCLOSURE_FRACTION`]) of the
//! stretched gap, the flat triangle still lies outside the deformed shape; where it does not (a thin
//! part bent far across one triangle, like the creature's tail bent to its head), the shape can poke
//! out between vertices and the curved rays that start on the hull miss it.
//!
//! [`enclosure_ratio`] is the worst E over that allowance. E of a smooth map shrinks with the square
//! of the cell size and the gap with the cell size, so the ratio falls at least in proportion to h
//! (faster where a coarse hull's larger offset also puts it where the map bends more: a twisted
//! bar's ratio falls 9 times from 16 to 64 cells): [`resolution_for_ratio`] gives the resolution at
//! which it reaches 1 if it falls only as h.

use glam::{Mat3, Vec3};
use rayon::prelude::*;

use super::{HullMesh, linearization_error};
use crate::deform::Deform;

/// The share of the stretched gap between hull and shape that a flat deformed triangle may lose to
/// its linearization error.
pub const ENCLOSURE_FRACTION: f32 = 0.5;

/// The finest resolution [`resolution_for_ratio`] asks for: beyond it the hull is kept as it is
/// (the build work at 128 cells is about 64 times that at 32).
pub const MAX_AUTO_HULL_RESOLUTION: u32 = 128;

/// The barycentric points a triangle is measured at: its three edge midpoints (each edge is
/// measured from both of its triangles) and its centroid.
const MEASURED: [[f32; 3]; 3] = [[0.5, 0.5, 0.0], [0.0, 0.5, 0.5], [0.5, 0.0, 0.5]];

/// The largest ratio, over the hull's triangles, of the linearization error at the edge midpoints
/// and the centroid to [`ENCLOSURE_FRACTION`] of the stretched gap `σ_min(J)·h·√3` (J at the
/// centroid; σ_min bounded below by 1/‖J⁻¹‖_F). At most 1 where the deformed hull provably keeps
/// that share of its gap; 0 for an identity map.
///
/// `mesh.deformed` must hold `D` of the undeformed vertices ([`HullMesh::deform`]). Triangles where
/// the map folds (det J ≤ 0) are left out: there no hull encloses the image, and the tracers report
/// the fold instead.
pub fn enclosure_ratio(mesh: &HullMesh, deform: &(dyn Deform + Sync)) -> f32 {
    let gap = mesh.cell_size * 3f32.sqrt();
    (0..mesh.triangle_count())
        .into_par_iter()
        .map(|t| {
            let [a, b, c] = mesh.triangles[t].map(|i| i as usize);
            let (u, d) = (&mesh.undeformed, &mesh.deformed);
            let centre = deform.eval((u[a] + u[b] + u[c]) / 3.0);
            let Some(stretch) = smallest_stretch(&centre.jacobian) else {
                return 0.0;
            };
            let centroid_error = (centre.position - (d[a] + d[b] + d[c]) / 3.0).length();
            let error = MEASURED
                .iter()
                .map(|&w| linearization_error(mesh, deform, t, w))
                .fold(centroid_error, f32::max);
            let ratio = error / (ENCLOSURE_FRACTION * stretch * gap);
            // A map undefined here counts as the worst case.
            if ratio.is_nan() { f32::INFINITY } else { ratio }
        })
        .reduce(|| 0.0, f32::max)
}

/// A lower bound on the smallest singular value of `jacobian`, 1/‖J⁻¹‖_F; `None` where the map
/// folds or the Jacobian is not finite.
fn smallest_stretch(jacobian: &Mat3) -> Option<f32> {
    let det = jacobian.determinant();
    if det.is_nan() || det <= 0.0 || det.is_infinite() {
        return None;
    }
    let inverse = jacobian.inverse();
    let norm = [inverse.x_axis, inverse.y_axis, inverse.z_axis]
        .into_iter()
        .map(Vec3::length_squared)
        .sum::<f32>()
        .sqrt();
    (norm > 0.0 && norm.is_finite()).then(|| 1.0 / norm)
}

/// The grid resolution at which a hull built at `resolution` with [`enclosure_ratio`] `ratio`
/// reaches a ratio of at most 1: `resolution` doubled until `ratio` (which halves with each
/// doubling) is, at most [`MAX_AUTO_HULL_RESOLUTION`]; `resolution` itself when it already is (or is
/// finer than that bound).
pub fn resolution_for_ratio(resolution: u32, ratio: f32) -> u32 {
    let (mut chosen, mut left) = (resolution, ratio);
    while left > 1.0 && chosen * 2 <= MAX_AUTO_HULL_RESOLUTION {
        chosen *= 2;
        left *= 0.5;
    }
    chosen
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brush::{Brush, Shape};
    use crate::deform::{Deformer, DeformerStack, Twist};
    use crate::hull::{HullSettings, build_hull};
    use crate::ir::compile_brushes;
    use crate::validate::FieldPath;

    fn bar_hull(resolution: u32) -> HullMesh {
        let brushes = vec![Brush::new(Shape::Box {
            half_size: Vec3::new(2.0, 0.15, 0.15),
        })];
        let program = compile_brushes(&brushes, &FieldPath::root()).unwrap();
        build_hull(
            &program,
            &HullSettings {
                resolution,
                ..HullSettings::default()
            },
        )
        .unwrap()
    }

    fn twist(rate: f32) -> DeformerStack {
        let twist = Twist {
            id: Default::default(),
            origin: Vec3::ZERO,
            axis: Vec3::X,
            rate,
        };
        DeformerStack::new(&[Deformer::Twist(twist)], &[]).unwrap()
    }

    #[test]
    fn an_identity_map_keeps_the_whole_gap() {
        let mut hull = bar_hull(32);
        let identity = twist(0.0);
        hull.deform(&identity);
        assert_eq!(enclosure_ratio(&hull, &identity), 0.0);
        assert_eq!(resolution_for_ratio(32, 0.0), 32);
    }

    #[test]
    fn a_strong_twist_needs_a_finer_grid_and_the_ratio_falls_with_the_cell() {
        let stack = twist(6.0);
        let ratio = |resolution| {
            let mut hull = bar_hull(resolution);
            hull.deform(&stack);
            enclosure_ratio(&hull, &stack)
        };
        let (coarse, fine) = (ratio(16), ratio(64));
        assert!(
            coarse > 1.0,
            "a 6 rad/unit twist over 16 cells: ratio {coarse}"
        );
        // Four times finer: the ratio falls at least about four times (E ∝ h², the gap ∝ h;
        // here faster, since the coarse hull's larger offset also puts it farther from the axis).
        assert!(
            fine < coarse / 3.5,
            "ratio {coarse} at 16 cells, {fine} at 64"
        );
        let chosen = resolution_for_ratio(16, coarse);
        assert!(chosen > 16 && chosen <= MAX_AUTO_HULL_RESOLUTION);
        if chosen < MAX_AUTO_HULL_RESOLUTION {
            assert!(ratio(chosen) <= 1.2, "ratio {} at {chosen}", ratio(chosen));
        }
    }

    #[test]
    fn the_chosen_resolution_is_capped() {
        assert_eq!(resolution_for_ratio(32, 1e9), MAX_AUTO_HULL_RESOLUTION);
        assert_eq!(resolution_for_ratio(256, 1e9), 256);
        assert_eq!(resolution_for_ratio(32, 3.0), 128);
        assert_eq!(resolution_for_ratio(32, 1.5), 64);
    }
}
