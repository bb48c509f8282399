//! The linearization baseline: polygonise the undeformed surface, move the vertices with `D`, and
//! ray-cast the triangles.
//!
//! This is what a mesh pipeline does with an SDF scene: the surface {S = 0} is extracted by
//! marching tetrahedra at a chosen resolution ([`extract_isosurface`] at offset 0), each vertex is
//! moved by the deformation, and the first triangle each camera ray meets (through the hull
//! module's BVH) is the hit. Triangles stay straight in deformed space, so the error is that of
//! the polygonisation (about a cell) plus the deformation's curvature across each triangle.
//! Shading: interpolated area-weighted vertex normals of the deformed mesh, albedo from the
//! field's colour at the barycentric-interpolated undeformed point, no shadows or ambient
//! occlusion (like the ground truth).

use super::shade::{ShadeScale, background};
use crate::deform::Deform;
use crate::hull::{HullBvh, HullError, HullMesh, extract_isosurface};
use crate::image::{Render, Termination};
use crate::trace::RenderJob;
use glam::Vec3;
use rayon::prelude::*;

/// Size of the mesh a [`render_mesh`] traced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeshStats {
    /// Triangles of the extracted surface.
    pub triangles: usize,
    /// Vertices of the extracted surface.
    pub vertices: usize,
}

/// The deformed surface mesh of `job.program` at `resolution` cells along the longest side of its
/// bounds: [`extract_isosurface`] at offset 0 with every vertex moved by `deform`.
pub fn deformed_surface_mesh(
    job: &RenderJob<'_>,
    deform: &(dyn Deform + Sync),
    resolution: u32,
) -> Result<HullMesh, HullError> {
    let mut mesh = extract_isosurface(job.program, resolution, 0.0)?;
    mesh.deformed = mesh
        .undeformed
        .par_iter()
        .map(|&p| deform.forward(p))
        .collect();
    Ok(mesh)
}

/// Area-weighted unit vertex normals of the deformed triangles (outward).
fn vertex_normals(mesh: &HullMesh) -> Vec<Vec3> {
    let mut normals = vec![Vec3::ZERO; mesh.deformed.len()];
    for tri in &mesh.triangles {
        let [a, b, c] = tri.map(|i| mesh.deformed[i as usize]);
        let n = (b - a).cross(c - a);
        for &i in tri {
            normals[i as usize] += n;
        }
    }
    normals.iter().map(|n| n.normalize_or_zero()).collect()
}

/// Renders `job` by ray-casting the deformed surface mesh at `resolution` (see the
/// [module documentation](self)).
///
/// Per pixel: depth is the ray parameter of the first triangle crossing within `max_distance`;
/// `evals` is 0 (visibility costs no field evaluations) and `shading_evals` is 1 (the colour
/// lookup). Errors are those of [`extract_isosurface`] (an unbounded shape, a bad resolution).
pub fn render_mesh(
    job: &RenderJob<'_>,
    deform: &(dyn Deform + Sync),
    resolution: u32,
) -> Result<(Render, MeshStats), HullError> {
    let mesh = deformed_surface_mesh(job, deform, resolution)?;
    let stats = MeshStats {
        triangles: mesh.triangle_count(),
        vertices: mesh.vertex_count(),
    };
    let bvh = HullBvh::build(&mesh);
    let normals = vertex_normals(&mesh);
    let (w, h) = (job.settings.width, job.settings.height);
    let rays = job.camera.rays(w, h);
    let program = job.program;
    let light = job.light.clone();
    let scale = ShadeScale {
        size: if program.bounds.is_finite() {
            program.bounds.size().length()
        } else {
            10.0
        },
        lipschitz: program.lipschitz,
    };
    let origin = rays.origin();
    let mut out = Render::new(w, h);
    out.color
        .par_chunks_mut(w as usize)
        .zip(out.depth.par_chunks_mut(w as usize))
        .zip(out.shading_evals.par_chunks_mut(w as usize))
        .zip(out.termination.par_chunks_mut(w as usize))
        .enumerate()
        .for_each(|(j, (((color, depth), shading), term))| {
            let mut e1 = program.evaluator::<1>();
            let mut hits = Vec::new();
            for i in 0..w as usize {
                let dir = rays.direction(i as u32, j as u32);
                color[i] = background(&light, dir);
                bvh.intersect_all(origin, dir, job.settings.max_distance, &mut hits);
                let Some(hit) = hits.first() else {
                    continue;
                };
                term[i] = Termination::Hit;
                depth[i] = hit.t;
                let tri = mesh.triangles[hit.triangle as usize];
                let [a, b, c] = tri.map(|k| mesh.deformed[k as usize]);
                let geometric = (b - a).cross(c - a).normalize_or(-dir);
                let n = (0..3)
                    .fold(Vec3::ZERO, |n, k| {
                        n + normals[tri[k] as usize] * hit.barycentric[k]
                    })
                    .normalize_or(geometric);
                let x_hat = hit.undeformed_point(&mesh);
                let albedo = e1.distance_color(x_hat).1;
                let p = origin + dir * hit.t;
                let (col, e) = crate::trace::nlst::shade_deformed(
                    &mut e1, deform, &light, &scale, x_hat, p, n, albedo, dir,
                );
                color[i] = col;
                shading[i] = e + 1;
            }
        });
    Ok((out, stats))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brush::{Brush, Shape};
    use crate::camera::Camera;
    use crate::deform::Twist;
    use crate::ir::{Program, compile_brushes};
    use crate::scene::{Light, RenderSettings};
    use crate::validate::FieldPath;

    fn sphere() -> Program {
        compile_brushes(
            &[Brush::new(Shape::Sphere { radius: 1.0 })],
            &FieldPath::root(),
        )
        .expect("a sphere compiles")
    }

    fn job(program: &Program) -> RenderJob<'_> {
        RenderJob {
            program,
            camera: Camera {
                eye: Vec3::new(0.5, 0.8, -4.0),
                target: Vec3::ZERO,
                up: Vec3::Y,
                fov_y: 40.0,
            },
            light: Light::default(),
            settings: RenderSettings {
                width: 48,
                height: 48,
                ..RenderSettings::default()
            },
        }
    }

    #[test]
    fn undeformed_sphere_mesh_is_within_a_cell_of_the_sphere() {
        let program = sphere();
        let job = job(&program);
        let identity = Twist::default();
        let (render, stats) = render_mesh(&job, &identity, 64).unwrap();
        let cell = program.bounds.size().max_element() / 64.0;
        let rays = job.camera.rays(48, 48);
        let o = rays.origin();
        let mut checked = 0;
        for k in 0..(48 * 48) as usize {
            let dir = rays.direction(k as u32 % 48, k as u32 / 48);
            let b = o.dot(dir);
            let disc = b * b - (o.length_squared() - 1.0);
            if disc < 0.0 {
                continue;
            }
            let t = -b - disc.sqrt();
            let cos = -(o + dir * t).dot(dir);
            if cos > 0.3 {
                assert_eq!(render.termination[k], Termination::Hit, "pixel {k}");
                let got = render.depth[k];
                assert!((got - t).abs() < cell, "pixel {k}: depth {got} vs {t}");
                assert!(render.color[k].is_finite());
                checked += 1;
            }
        }
        assert!(checked > 300, "only {checked} pixels checked");
        assert!(stats.triangles > 0 && stats.vertices > 0);
    }

    #[test]
    fn triangle_count_grows_with_resolution() {
        let program = sphere();
        let job = job(&program);
        let identity = Twist::default();
        let counts: Vec<usize> = [8, 16, 32]
            .iter()
            .map(|&r| {
                deformed_surface_mesh(&job, &identity, r)
                    .unwrap()
                    .triangle_count()
            })
            .collect();
        assert!(counts[0] < counts[1] && counts[1] < counts[2], "{counts:?}");
    }

    #[test]
    fn vertices_move_with_the_deformation() {
        let program = sphere();
        let job = job(&program);
        let twist = Twist {
            rate: 0.8,
            ..Twist::default()
        };
        let mesh = deformed_surface_mesh(&job, &twist, 16).unwrap();
        for (x, y) in mesh.undeformed.iter().zip(&mesh.deformed) {
            assert!((twist.forward(*x) - *y).length() < 1e-6);
        }
        let (render, _) = render_mesh(&job, &twist, 16).unwrap();
        assert!(render.termination.contains(&Termination::Hit));
    }
}
