//! The surface to export: the isosurface of the shape moved by a deformation, with normals from
//! the field's gradient carried through the deformation, and the field's colours.

use glam::{Mat3, Vec3};
use rayon::prelude::*;

use super::export::ExportError;
use crate::deform::Deform;
use crate::ir::Program;
use crate::trace::RenderJob;
use crate::trace::mesh::deformed_surface_mesh;

/// Gradient step, as a fraction of the polygonisation's cell.
const GRADIENT_STEP: f32 = 0.1;

/// A triangle mesh with per-vertex attributes, ready to pack.
#[derive(Debug, Clone)]
pub(super) struct SurfaceMesh {
    /// Vertex positions after the deformation.
    pub positions: Vec<Vec3>,
    /// Unit normals, outward.
    pub normals: Vec<Vec3>,
    /// Linear RGB in [0, 1], the field's colour at the undeformed point.
    pub colors: Vec<Vec3>,
    /// Vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Vertices whose normal fell back to the area-weighted triangle normal (the field's gradient
    /// vanished, or the deformation folds there).
    pub normal_fallbacks: usize,
}

/// The isosurface {S = 0} of `job.program` at `resolution` cells along its longest side, moved by
/// `deform` ([`deformed_surface_mesh`]), with at most `max_vertices` vertices.
///
/// Normals are `J⁻ᵀ ∇S` at each vertex's undeformed point (the exact normal of the deformed
/// level set, `∇S` by central differences on a tetrahedron of a tenth of a cell), normalized;
/// where `∇S` vanishes or `det J ≤ 0` the vertex takes the area-weighted normal of its deformed
/// triangles instead.
pub(super) fn surface_mesh(
    job: &RenderJob<'_>,
    deform: &(dyn Deform + Sync),
    resolution: u32,
    max_vertices: usize,
) -> Result<SurfaceMesh, ExportError> {
    let mesh = deformed_surface_mesh(job, deform, resolution)?;
    if mesh.vertex_count() > max_vertices {
        return Err(ExportError::TooManyVertices {
            vertices: mesh.vertex_count(),
            limit: max_vertices,
        });
    }
    if mesh.is_empty() {
        return Err(ExportError::EmptySurface { resolution });
    }
    let program: &Program = job.program;
    let h = GRADIENT_STEP * mesh.cell_size;
    let normals: Vec<Option<Vec3>> = mesh
        .undeformed
        .par_iter()
        .map_init(
            || program.evaluator::<4>(),
            |e, &p| {
                let gradient = e.gradient(p, h);
                let jacobian = deform.eval(p).jacobian;
                deformed_normal(gradient, &jacobian)
            },
        )
        .collect();
    let colors: Vec<Vec3> = mesh
        .undeformed
        .par_iter()
        .map_init(
            || program.evaluator::<1>(),
            |e, &p| e.distance_color(p).1.clamp(Vec3::ZERO, Vec3::ONE),
        )
        .collect();
    let area = area_weighted_normals(&mesh.deformed, &mesh.triangles);
    let mut normal_fallbacks = 0;
    let normals = normals
        .into_iter()
        .zip(area)
        .map(|(n, a)| {
            n.unwrap_or_else(|| {
                normal_fallbacks += 1;
                a
            })
        })
        .collect();
    Ok(SurfaceMesh {
        positions: mesh.deformed,
        normals,
        colors,
        triangles: mesh.triangles,
        normal_fallbacks,
    })
}

/// `J⁻ᵀ g`, normalized: the normal of a level set of `S ∘ D⁻¹`; `None` when it does not exist.
fn deformed_normal(gradient: Vec3, jacobian: &Mat3) -> Option<Vec3> {
    let det = jacobian.determinant();
    if !(det.is_finite() && det > 0.0) {
        return None;
    }
    // J⁻ᵀ = cof(J) / det J; the positive factor 1/det drops out in the normalization.
    let cofactor = Mat3::from_cols(
        jacobian.y_axis.cross(jacobian.z_axis),
        jacobian.z_axis.cross(jacobian.x_axis),
        jacobian.x_axis.cross(jacobian.y_axis),
    );
    let n = cofactor * gradient;
    let length = n.length();
    (length.is_finite() && length > 1e-20).then(|| n / length)
}

/// Area-weighted unit vertex normals of a triangle mesh (`+Y` for a vertex with none).
fn area_weighted_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    let mut normals = vec![Vec3::ZERO; positions.len()];
    for tri in triangles {
        let [a, b, c] = tri.map(|i| positions[i as usize]);
        let n = (b - a).cross(c - a);
        for &i in tri {
            normals[i as usize] += n;
        }
    }
    normals
        .into_iter()
        .map(|n| n.try_normalize().unwrap_or(Vec3::Y))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_normal_follows_the_inverse_transpose() {
        // A shear x' = x + y: the plane y = 0 (normal +Y) stays y' = 0, while the plane x = 0
        // (normal +X) becomes x' = y', whose normal is (1, −1, 0)/√2.
        let shear = Mat3::from_cols(Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Z);
        let y = deformed_normal(Vec3::Y, &shear).unwrap();
        assert!((y - Vec3::Y).length() < 1e-6, "{y}");
        let x = deformed_normal(Vec3::X, &shear).unwrap();
        let want = Vec3::new(1.0, -1.0, 0.0).normalize();
        assert!((x - want).length() < 1e-6, "{x}");
        assert!(
            deformed_normal(Vec3::X, &Mat3::from_diagonal(Vec3::new(1.0, 1.0, -1.0))).is_none()
        );
        assert!(deformed_normal(Vec3::ZERO, &Mat3::IDENTITY).is_none());
    }
}
