//! The cubic sampling grid of the hull: field values at lattice vertices, one rayon task per slab.

use crate::eval::distances_batch;
use crate::ir::Program;
use glam::{UVec3, Vec3};
use rayon::prelude::*;

/// Values of a scalar field at the vertices of a cubic lattice.
pub(super) struct Grid {
    /// Position of vertex (0, 0, 0).
    pub origin: Vec3,
    /// Edge length of a cell.
    pub cell: f32,
    /// Number of vertices along x, y and z (each at least 2).
    pub dims: UVec3,
    /// Values, x fastest, then y, then z.
    pub values: Vec<f32>,
}

impl Grid {
    /// Samples `program` at every vertex of the lattice; slabs not yet started when `cancelled`
    /// says so are left at 0 (the caller then discards the grid).
    pub fn sample(
        program: &Program,
        origin: Vec3,
        cell: f32,
        dims: UVec3,
        cancelled: super::Cancelled<'_>,
    ) -> Self {
        let slab = (dims.x * dims.y) as usize;
        let mut values = vec![0.0; slab * dims.z as usize];
        values
            .par_chunks_mut(slab)
            .enumerate()
            .for_each(|(k, out)| {
                if cancelled() {
                    return;
                }
                let points: Vec<Vec3> = (0..dims.y)
                    .flat_map(|j| {
                        (0..dims.x)
                            .map(move |i| lattice_point(origin, cell, UVec3::new(i, j, k as u32)))
                    })
                    .collect();
                distances_batch(program, &points, out);
            });
        Self {
            origin,
            cell,
            dims,
            values,
        }
    }

    /// Linear index of vertex `v`.
    pub fn index(&self, v: UVec3) -> usize {
        (v.x + self.dims.x * (v.y + self.dims.y * v.z)) as usize
    }

    /// Position of vertex `v`. Every caller computes positions this way, so a vertex has one
    /// position wherever it is used.
    pub fn point(&self, v: UVec3) -> Vec3 {
        lattice_point(self.origin, self.cell, v)
    }

    /// Value at vertex `v`.
    pub fn value(&self, v: UVec3) -> f32 {
        self.values[self.index(v)]
    }

    /// Whether `v` lies on the outer layer of the lattice.
    pub fn is_border(&self, v: UVec3) -> bool {
        v.cmpeq(UVec3::ZERO).any() || v.cmpeq(self.dims - 1).any()
    }
}

/// Position of lattice vertex `v`: the one formula for vertex positions.
fn lattice_point(origin: Vec3, cell: f32, v: UVec3) -> Vec3 {
    origin + v.as_vec3() * cell
}
