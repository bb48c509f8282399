//! The bounding hull of a shape: a closed, outward-oriented triangle mesh of the offset surface
//! {S = δ} that provably encloses the surface {S = 0}, moved by the deformation vertex by vertex,
//! and a BVH that gives every entry into and exit from it along a ray.
//!
//! Non-linear sphere tracing starts each curved ray where the camera ray enters the deformed hull
//! and stops it where the ray leaves ([`HullBvh::intervals`]); the undeformed start point is the
//! barycentric interpolation of the hit triangle's undeformed vertices
//! ([`HullHit::undeformed_point`]). Why the hull encloses the shape is argued in `docs/hull.md`.
//!
//! ```
//! use sinew_core::brush::{Brush, Shape};
//! use sinew_core::hull::{HullBvh, HullSettings, build_hull};
//! use sinew_core::{ir::compile_brushes, validate::FieldPath};
//! use glam::Vec3;
//!
//! let brushes = vec![Brush::new(Shape::Sphere { radius: 1.0 })];
//! let program = compile_brushes(&brushes, &FieldPath::root()).unwrap();
//! let hull = build_hull(&program, &HullSettings::default()).unwrap();
//! let bvh = HullBvh::build(&hull);
//! let (mut hits, mut intervals) = (Vec::new(), Vec::new());
//! bvh.intervals(Vec3::new(0.0, 0.0, -5.0), Vec3::Z, f32::INFINITY, &mut hits, &mut intervals);
//! // One interval, entering a little before the sphere (at t = 4) and leaving a little after t = 6.
//! assert_eq!(intervals.len(), 1);
//! assert!(intervals[0].start < 4.0 && intervals[0].end > 6.0);
//! ```

mod budget;
mod build;
mod bvh;
mod enclosure;
mod grid;
mod ray;
mod subdivide;
mod tetra;

#[cfg(test)]
pub(crate) mod tests;

pub(crate) use budget::OCTAVE_COST;
pub(crate) use budget::count as budget_count;
pub use budget::{MAX_BUILD_WORK, MAX_HULL_TRIANGLES, MAX_SUBDIVIDED_TRIANGLES, point_cost};
pub use build::{
    Cancelled, HullError, HullSettings, MAX_GRID_VERTICES, MAX_HULL_RESOLUTION, build_hull,
    build_hull_cancellable, extract_isosurface, extract_isosurface_cancellable,
};
pub use bvh::{BvhNode, HullBvh};
pub use enclosure::{
    ENCLOSURE_FRACTION, MAX_AUTO_HULL_RESOLUTION, enclosure_ratio, resolution_for_ratio,
};
pub use ray::{HullHit, HullInterval, intervals_from_hits};
pub use subdivide::{SubdivisionCriterion, SubdivisionReport, linearization_error, subdivide};

use crate::deform::Deform;
use glam::Vec3;

/// A closed triangle mesh enclosing a shape, in undeformed and deformed space.
///
/// Plain data for the GPU to upload. Triangles wind counter-clockwise seen from outside, so
/// `(v1 − v0) × (v2 − v0)` points out of the enclosed solid; every edge is shared by exactly two
/// triangles, which use it in opposite directions.
#[derive(Debug, Clone, PartialEq)]
pub struct HullMesh {
    /// Vertex positions in undeformed space (where the field S is authored).
    pub undeformed: Vec<Vec3>,
    /// The same vertices moved by the deformation `D`; equal to `undeformed` until
    /// [`HullMesh::deform`] runs.
    pub deformed: Vec<Vec3>,
    /// Vertex indices of each triangle, outward winding.
    pub triangles: Vec<[u32; 3]>,
    /// The offset δ of the extracted surface {S = δ}, in world units.
    pub offset: f32,
    /// Edge length h of the cubic sampling grid, in world units.
    pub cell_size: f32,
}

impl HullMesh {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.undeformed.len()
    }

    /// Whether the mesh has no triangles (a shape with no inside at all).
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// Moves every vertex with `deformation`: `deformed[i] = D(undeformed[i])`.
    ///
    /// Only vertices move, so triangles are straight in deformed space: the deformed hull
    /// encloses the deformed shape only as far as `D` is close to linear across each triangle.
    pub fn deform<D: Deform + ?Sized>(&mut self, deformation: &D) {
        self.deformed.clear();
        self.deformed
            .extend(self.undeformed.iter().map(|&p| deformation.forward(p)));
    }

    /// Undoes [`HullMesh::deform`]: the deformed vertices become the undeformed ones again.
    pub fn reset_deformation(&mut self) {
        self.deformed.clone_from(&self.undeformed);
    }

    /// Signed volume enclosed by the deformed triangles (positive for outward winding).
    pub fn deformed_volume(&self) -> f32 {
        let sum: f64 = self
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.deformed[i as usize].as_dvec3());
                a.dot(b.cross(c))
            })
            .sum();
        (sum / 6.0) as f32
    }
}
