//! Adaptive, crack-free subdivision of a deformed hull where the deformation is far from linear.
//!
//! The hull is moved by `D` vertex by vertex, so each deformed triangle is flat while the true
//! image of the undeformed triangle is curved. A camera ray that hits the deformed triangle at `p`
//! starts its curved ray at `D̃⁻¹(p)`, the barycentric interpolation of the undeformed vertices;
//! the linearization error `E(p) = |D(D̃⁻¹(p)) − p|` says how far that start point is from the
//! one the flat triangle stands for. [`subdivide`] halves edges until `E`, measured at edge
//! midpoints and triangle centroids, is below a threshold given in pixels, so the error is
//! invisible at the render's resolution.
//!
//! Splits are decided per edge in a global edge map, so the two triangles beside an edge always
//! agree and share its one new midpoint vertex: the result has no T-junctions and stays
//! watertight.

use std::collections::HashMap;

use glam::Vec3;
use rayon::prelude::*;

use super::HullMesh;
use super::budget::MAX_SUBDIVIDED_TRIANGLES;
use crate::camera::Camera;
use crate::deform::Deform;

/// When to split a hull triangle: the largest linearization error allowed, in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubdivisionCriterion {
    /// Largest error allowed, in pixels at the render's resolution.
    pub max_error_px: f32,
    /// Most rounds of splitting; each round at most halves every edge once.
    pub max_level: u32,
    /// Camera position: the error is measured against the footprint of a pixel at the point's
    /// distance from it.
    pub eye: Vec3,
    /// Radians per pixel ([`crate::camera::CameraRays::pixel_angle`]).
    pub pixel_angle: f32,
}

impl SubdivisionCriterion {
    /// The criterion for rendering through `camera` at `width` × `height` pixels.
    pub fn for_camera(
        camera: &Camera,
        width: u32,
        height: u32,
        max_error_px: f32,
        max_level: u32,
    ) -> Self {
        Self {
            max_error_px,
            max_level,
            eye: camera.eye,
            pixel_angle: camera.rays(width, height).pixel_angle(),
        }
    }

    /// World length of one pixel at the point `p`: `pixel_angle · |p − eye|`.
    pub fn pixel_size(&self, p: Vec3) -> f32 {
        self.pixel_angle * (p - self.eye).length()
    }

    /// The largest error allowed at `p`, in world units: `max_error_px · pixel_size(p)`.
    pub fn threshold(&self, p: Vec3) -> f32 {
        self.max_error_px * self.pixel_size(p)
    }

    /// `error` (world units) at `p` in pixels; infinite where a pixel has no size (at the eye).
    fn in_pixels(&self, error: f32, p: Vec3) -> f32 {
        let size = self.pixel_size(p);
        if size > 0.0 {
            error / size
        } else if error > 0.0 {
            f32::INFINITY
        } else {
            0.0
        }
    }
}

/// What [`subdivide`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubdivisionReport {
    /// Triangles of the input mesh.
    pub triangles_before: usize,
    /// Triangles of the subdivided mesh.
    pub triangles_after: usize,
    /// Rounds of splitting that split something (at most the criterion's `max_level`).
    pub levels_used: u32,
    /// Whether splitting stopped at `max_level` with errors still above the threshold.
    pub max_level_reached: bool,
    /// Triangles the round of splitting that was not made would have given, when it would
    /// have passed [`MAX_SUBDIVIDED_TRIANGLES`], or the input's count when the input already
    /// did (then nothing was measured and the errors are NaN); `None` when subdivision stayed
    /// within the budget.
    pub over_budget: Option<usize>,
    /// Largest linearization error of the input mesh (world units), at edge midpoints and
    /// centroids.
    pub max_error_before: f32,
    /// The same in pixels at the point where it was measured.
    pub max_error_px_before: f32,
    /// Largest linearization error of the subdivided mesh (world units), at edge midpoints and
    /// centroids.
    pub max_error_after: f32,
    /// The same in pixels; at most the criterion's `max_error_px` unless `max_level_reached`.
    pub max_error_px_after: f32,
}

/// The linearization error `E = |D(x̂) − p|` at the point of `triangle` with weights
/// `barycentric` (summing to 1): `x̂` and `p` interpolate the undeformed and the deformed
/// vertices.
///
/// `mesh.deformed` must hold `D` of the undeformed vertices ([`HullMesh::deform`]).
pub fn linearization_error<D: Deform + ?Sized>(
    mesh: &HullMesh,
    deform: &D,
    triangle: usize,
    barycentric: [f32; 3],
) -> f32 {
    let tri = mesh.triangles[triangle];
    let (mut undeformed, mut deformed) = (Vec3::ZERO, Vec3::ZERO);
    for k in 0..3 {
        undeformed += mesh.undeformed[tri[k] as usize] * barycentric[k];
        deformed += mesh.deformed[tri[k] as usize] * barycentric[k];
    }
    (deform.forward(undeformed) - deformed).length()
}

/// Moves the hull's vertices with `deform` and splits its triangles where the linearization error
/// exceeds `criterion`, returning the new mesh and what was done.
///
/// Each round measures `E` at every unique edge's midpoint, `|D((x̂a + x̂b)/2) − (D(x̂a) +
/// D(x̂b))/2|`, and at every triangle's centroid, `|D(mean x̂) − mean D(x̂)|`, against
/// [`SubdivisionCriterion::threshold`] at the deformed point. An edge over the threshold is
/// marked, and a centroid over it marks all three edges of its triangle. Every triangle then
/// splits by its marked edges (one → 2 triangles, two → 3, three → 4, keeping the winding) with
/// one new vertex per marked edge, undeformed at the midpoint and deformed to `D` of it. Rounds
/// stop when nothing is marked, after `max_level`, or before a round that would make more than
/// [`MAX_SUBDIVIDED_TRIANGLES`]; an input over it is returned unsplit (both reported in
/// [`SubdivisionReport::over_budget`]).
///
/// The output's `deformed` positions are always `D(undeformed)`, whatever the input's were.
pub fn subdivide(
    mesh: &HullMesh,
    deform: &(dyn Deform + Sync),
    criterion: &SubdivisionCriterion,
) -> (HullMesh, SubdivisionReport) {
    let mut mesh = mesh.clone();
    mesh.deformed = mesh
        .undeformed
        .par_iter()
        .map(|&p| deform.forward(p))
        .collect();
    let triangles_before = mesh.triangle_count();

    let mut level = 0;
    if triangles_before > MAX_SUBDIVIDED_TRIANGLES {
        // Not even measured: measuring alone takes about 150 bytes a triangle.
        let report = SubdivisionReport {
            triangles_before,
            triangles_after: triangles_before,
            levels_used: 0,
            max_level_reached: false,
            over_budget: Some(triangles_before),
            max_error_before: f32::NAN,
            max_error_px_before: f32::NAN,
            max_error_after: f32::NAN,
            max_error_px_after: f32::NAN,
        };
        return (mesh, report);
    }
    let mut measured = measure(&mesh, deform, criterion);
    let before = (measured.max_error, measured.max_error_px);
    let mut max_level_reached = false;
    let mut over_budget = None;
    while measured.any_marked() {
        if level >= criterion.max_level {
            max_level_reached = true;
            break;
        }
        let after = triangles_after_split(&measured);
        if after > MAX_SUBDIVIDED_TRIANGLES {
            over_budget = Some(after);
            break;
        }
        split(&mut mesh, &measured);
        level += 1;
        measured = measure(&mesh, deform, criterion);
    }

    let report = SubdivisionReport {
        triangles_before,
        triangles_after: mesh.triangle_count(),
        levels_used: level,
        max_level_reached,
        over_budget,
        max_error_before: before.0,
        max_error_px_before: before.1,
        max_error_after: measured.max_error,
        max_error_px_after: measured.max_error_px,
    };
    (mesh, report)
}

/// The unique edges of a mesh, with the errors measured on them.
struct Measurement {
    /// Vertex pairs `(a, b)` with `a < b`.
    edges: Vec<(u32, u32)>,
    /// Index into `edges` of each triangle's edges `v0v1`, `v1v2`, `v2v0`.
    triangle_edges: Vec<[u32; 3]>,
    /// `D` of each edge's undeformed midpoint (the deformed position of a new vertex there).
    midpoints: Vec<Vec3>,
    /// Whether each edge is to be split.
    marked: Vec<bool>,
    /// Largest error of all edge midpoints and centroids, in world units.
    max_error: f32,
    /// Largest error in pixels.
    max_error_px: f32,
}

impl Measurement {
    fn any_marked(&self) -> bool {
        self.marked.iter().any(|&m| m)
    }
}

/// Error in world units and in pixels, and whether it is over the threshold, between the true
/// image `exact` and the flat triangle's point `linear`.
fn error_at(exact: Vec3, linear: Vec3, criterion: &SubdivisionCriterion) -> (f32, f32, bool) {
    let error = (exact - linear).length();
    // NaN errors (a deformation undefined there) count as over the threshold.
    let over = error.is_nan() || error > criterion.threshold(linear);
    (error, criterion.in_pixels(error, linear), over)
}

fn measure(
    mesh: &HullMesh,
    deform: &(dyn Deform + Sync),
    criterion: &SubdivisionCriterion,
) -> Measurement {
    let mut index: HashMap<(u32, u32), u32> = HashMap::with_capacity(mesh.triangles.len() * 2);
    let mut edges = Vec::with_capacity(mesh.triangles.len() * 3 / 2);
    let triangle_edges: Vec<[u32; 3]> = mesh
        .triangles
        .iter()
        .map(|t| {
            [0, 1, 2].map(|k| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let key = (a.min(b), a.max(b));
                *index.entry(key).or_insert_with(|| {
                    edges.push(key);
                    (edges.len() - 1) as u32
                })
            })
        })
        .collect();

    let (u, d) = (&mesh.undeformed, &mesh.deformed);
    let per_edge: Vec<(Vec3, f32, f32, bool)> = edges
        .par_iter()
        .map(|&(a, b)| {
            let (a, b) = (a as usize, b as usize);
            let exact = deform.forward((u[a] + u[b]) * 0.5);
            let (error, px, over) = error_at(exact, (d[a] + d[b]) * 0.5, criterion);
            (exact, error, px, over)
        })
        .collect();
    let per_triangle: Vec<(f32, f32, bool)> = mesh
        .triangles
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| i as usize);
            let exact = deform.forward((u[a] + u[b] + u[c]) / 3.0);
            error_at(exact, (d[a] + d[b] + d[c]) / 3.0, criterion)
        })
        .collect();

    let mut marked: Vec<bool> = per_edge.iter().map(|e| e.3).collect();
    let (mut max_error, mut max_error_px) = (0.0f32, 0.0f32);
    for &(_, error, px, _) in &per_edge {
        max_error = max_error.max(error);
        max_error_px = max_error_px.max(px);
    }
    for (&(error, px, over), tri) in per_triangle.iter().zip(&triangle_edges) {
        max_error = max_error.max(error);
        max_error_px = max_error_px.max(px);
        if over {
            for &e in tri {
                marked[e as usize] = true;
            }
        }
    }
    Measurement {
        edges,
        triangle_edges,
        midpoints: per_edge.iter().map(|e| e.0).collect(),
        marked,
        max_error,
        max_error_px,
    }
}

/// How many triangles [`split`] would make: each triangle becomes one more than its marked
/// edges.
fn triangles_after_split(measured: &Measurement) -> usize {
    measured
        .triangle_edges
        .iter()
        .map(|t| 1 + t.iter().filter(|&&e| measured.marked[e as usize]).count())
        .sum()
}

/// Splits every triangle of `mesh` along the edges `measured` marks.
fn split(mesh: &mut HullMesh, measured: &Measurement) {
    // One new vertex per marked edge, shared by both triangles beside it.
    let mut new_vertex = vec![u32::MAX; measured.edges.len()];
    for (e, &(a, b)) in measured.edges.iter().enumerate() {
        if measured.marked[e] {
            new_vertex[e] = mesh.undeformed.len() as u32;
            let (a, b) = (a as usize, b as usize);
            mesh.undeformed
                .push((mesh.undeformed[a] + mesh.undeformed[b]) * 0.5);
            mesh.deformed.push(measured.midpoints[e]);
        }
    }

    let mut triangles = Vec::with_capacity(mesh.triangles.len() * 2);
    for (t, tri_edges) in mesh.triangles.iter().zip(&measured.triangle_edges) {
        // m[k] is the midpoint of edge v[k]v[k+1], if split.
        let m = tri_edges.map(|e| new_vertex[e as usize]);
        let split_count = m.iter().filter(|&&v| v != u32::MAX).count();
        match split_count {
            0 => triangles.push(*t),
            1 => {
                // Rotate so the split edge is v0v1.
                let k = (0..3).find(|&k| m[k] != u32::MAX).unwrap_or(0);
                let [v0, v1, v2] = rotate(*t, k);
                let m0 = m[k];
                triangles.push([v0, m0, v2]);
                triangles.push([m0, v1, v2]);
            }
            2 => {
                // Rotate so the unsplit edge is v2v0: the split ones are v0v1 and v1v2.
                let k = (0..3).find(|&k| m[k] == u32::MAX).unwrap_or(0);
                let r = (k + 1) % 3;
                let [v0, v1, v2] = rotate(*t, r);
                let (m0, m1) = (m[r], m[(r + 1) % 3]);
                triangles.push([m0, v1, m1]);
                // The quad v0 m0 m1 v2 splits along its shorter deformed diagonal.
                let d = &mesh.deformed;
                let p = |i: u32| d[i as usize];
                if p(v0).distance_squared(p(m1)) <= p(m0).distance_squared(p(v2)) {
                    triangles.push([v0, m0, m1]);
                    triangles.push([v0, m1, v2]);
                } else {
                    triangles.push([v0, m0, v2]);
                    triangles.push([m0, m1, v2]);
                }
            }
            _ => {
                let [v0, v1, v2] = *t;
                let [m0, m1, m2] = m;
                triangles.push([v0, m0, m2]);
                triangles.push([m0, v1, m1]);
                triangles.push([m2, m1, v2]);
                triangles.push([m0, m1, m2]);
            }
        }
    }
    mesh.triangles = triangles;
}

/// The triangle's vertices starting from vertex `k`, in the same winding.
fn rotate(t: [u32; 3], k: usize) -> [u32; 3] {
    [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
}

#[cfg(test)]
mod tests;
