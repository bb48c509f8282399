//! A bounding volume hierarchy over the deformed hull triangles, split at the median centroid
//! along the longest axis, and the queries that collect every crossing along a ray.

use super::HullMesh;
use super::ray::{HullHit, HullInterval, ShearedRay, intervals_from_hits};
use crate::bounds::Aabb;
use glam::Vec3;

/// Most triangles in a leaf.
const LEAF_SIZE: usize = 4;
/// Traversal stack size; a median split halves the triangles per level, so 64 levels are never
/// reached.
const STACK_SIZE: usize = 64;

/// One node of a [`HullBvh`], laid out flat for upload.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BvhNode {
    /// Smallest corner of the node's box.
    pub min: Vec3,
    /// Largest corner of the node's box.
    pub max: Vec3,
    /// For a leaf, the first of its triangles in [`HullBvh::triangle_order`]; for an inner node,
    /// the index of its second child (the first child is the next node).
    pub first: u32,
    /// Number of triangles of a leaf; 0 for an inner node.
    pub count: u32,
}

/// A BVH over the deformed triangles of a [`HullMesh`], holding its own copy of their vertices.
///
/// Rebuild it after [`HullMesh::deform`] (vertices only move, so a refit would do; a rebuild is
/// simpler and takes milliseconds at hull sizes).
#[derive(Debug, Clone)]
pub struct HullBvh {
    nodes: Vec<BvhNode>,
    /// Mesh triangle index of each BVH slot.
    order: Vec<u32>,
    /// Deformed vertices of each BVH slot's triangle.
    corners: Vec<[Vec3; 3]>,
}

impl HullBvh {
    /// Builds the hierarchy over `mesh.deformed`.
    pub fn build(mesh: &HullMesh) -> Self {
        let triangle = |i: u32| mesh.triangles[i as usize].map(|v| mesh.deformed[v as usize]);
        let mut items: Vec<(Vec3, u32)> = (0..mesh.triangles.len() as u32)
            .map(|i| {
                let [a, b, c] = triangle(i);
                ((a + b + c) / 3.0, i)
            })
            .collect();
        let mut bvh = Self {
            nodes: Vec::with_capacity(2 * items.len() / LEAF_SIZE + 1),
            order: Vec::with_capacity(items.len()),
            corners: Vec::with_capacity(items.len()),
        };
        if !items.is_empty() {
            bvh.split(&mut items, &triangle);
        }
        bvh
    }

    /// Appends the subtree over `items` (depth first) and returns its node index.
    fn split(&mut self, items: &mut [(Vec3, u32)], triangle: &impl Fn(u32) -> [Vec3; 3]) -> u32 {
        let index = self.nodes.len() as u32;
        let bounds = items.iter().fold(Aabb::empty(), |b, &(_, i)| {
            triangle(i)
                .iter()
                .fold(b, |b, &p| b.union(&Aabb::new(p, p)))
        });
        self.nodes.push(BvhNode {
            min: bounds.min,
            max: bounds.max,
            first: 0,
            count: 0,
        });
        if items.len() <= LEAF_SIZE {
            self.nodes[index as usize].first = self.order.len() as u32;
            self.nodes[index as usize].count = items.len() as u32;
            for &(_, i) in items.iter() {
                self.order.push(i);
                self.corners.push(triangle(i));
            }
            return index;
        }
        let centroids = items
            .iter()
            .fold(Aabb::empty(), |b, &(c, _)| b.union(&Aabb::new(c, c)));
        let size = centroids.size();
        let axis = if size.x >= size.y && size.x >= size.z {
            0
        } else if size.y >= size.z {
            1
        } else {
            2
        };
        let mid = items.len() / 2;
        items.select_nth_unstable_by(mid, |a, b| a.0[axis].total_cmp(&b.0[axis]));
        let (left, right) = items.split_at_mut(mid);
        self.split(left, triangle);
        let second = self.split(right, triangle);
        self.nodes[index as usize].first = second;
        index
    }

    /// The nodes, root first.
    pub fn nodes(&self) -> &[BvhNode] {
        &self.nodes
    }

    /// Mesh triangle index of each leaf slot ([`BvhNode::first`] indexes this).
    pub fn triangle_order(&self) -> &[u32] {
        &self.order
    }

    /// Every crossing of the ray `origin + t · dir`, 0 ≤ t ≤ `t_max`, sorted by t, written into
    /// `hits` (cleared first).
    ///
    /// `dir` need not be unit length (t is then in units of `|dir|`) but must be nonzero and
    /// finite; for a zero or non-finite `dir`, `hits` stays empty. The triangle test is
    /// watertight: a ray through a shared edge or vertex crosses the hull once there.
    pub fn intersect_all(&self, origin: Vec3, dir: Vec3, t_max: f32, hits: &mut Vec<HullHit>) {
        hits.clear();
        if self.nodes.is_empty() || !dir.is_finite() || dir == Vec3::ZERO {
            return;
        }
        let ray = ShearedRay::new(origin, dir);
        let inv = dir.recip();
        let mut stack = [0u32; STACK_SIZE];
        let mut depth = 1;
        while depth > 0 {
            depth -= 1;
            let index = stack[depth];
            let node = &self.nodes[index as usize];
            if !slab_test(node, origin, dir, inv, t_max) {
                continue;
            }
            if node.count > 0 {
                let first = node.first as usize;
                for slot in first..first + node.count as usize {
                    if let Some((t, barycentric, entering)) =
                        ray.intersect(self.corners[slot], t_max)
                    {
                        hits.push(HullHit {
                            t,
                            triangle: self.order[slot],
                            barycentric,
                            entering,
                        });
                    }
                }
            } else {
                stack[depth] = index + 1;
                stack[depth + 1] = node.first;
                depth += 2;
            }
        }
        hits.sort_by(|a, b| a.t.total_cmp(&b.t));
    }

    /// The stretches of the ray inside the hull, clipped to [0, `t_max`], written into `out`;
    /// `hits` is scratch space (it ends up holding every crossing of the whole ray).
    ///
    /// The whole ray is intersected, whatever `t_max`, so a ray that starts inside is recognised
    /// by its first crossing being an exit: its first interval then has no entry (see
    /// [`HullInterval::entry`]). Pairing rules: [`intervals_from_hits`].
    pub fn intervals(
        &self,
        origin: Vec3,
        dir: Vec3,
        t_max: f32,
        hits: &mut Vec<HullHit>,
        out: &mut Vec<HullInterval>,
    ) {
        self.intersect_all(origin, dir, f32::INFINITY, hits);
        intervals_from_hits(hits, t_max, out);
    }

    /// Whether `point` lies inside the hull: the first crossing of a ray from it is an exit.
    pub fn contains(&self, point: Vec3, hits: &mut Vec<HullHit>) -> bool {
        // An arbitrary direction, unlikely to run along grid-aligned hull edges.
        let dir = Vec3::new(0.371_390_7, 0.557_086, 0.742_781_4);
        self.intersect_all(point, dir, f32::INFINITY, hits);
        hits.first().is_some_and(|h| !h.entering)
    }
}

/// Whether the ray meets the node's box within [0, `t_max`], conservatively: the far distance is
/// grown by a few ulps (Pharr, Jakob and Humphreys, PBRT 3, §3.9.2) so a hit on a box face is not
/// lost to rounding.
fn slab_test(node: &BvhNode, origin: Vec3, dir: Vec3, inv: Vec3, t_max: f32) -> bool {
    const GROW: f32 = 1.0 + 6.0 * f32::EPSILON;
    let (mut near, mut far) = (0.0f32, t_max);
    for axis in 0..3 {
        if dir[axis] == 0.0 {
            if origin[axis] < node.min[axis] || origin[axis] > node.max[axis] {
                return false;
            }
            continue;
        }
        let a = (node.min[axis] - origin[axis]) * inv[axis];
        let b = (node.max[axis] - origin[axis]) * inv[axis];
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        near = near.max(lo);
        far = far.min(hi * GROW);
        if near > far {
            return false;
        }
    }
    true
}
