//! Skinning weight fields: per-joint weights and their gradients at any point.
//!
//! Weights are derived data (computed from the skeleton and the shape, never saved in the scene),
//! so they live in runtime objects behind [`WeightField`]; [`GridWeights`] samples a grid
//! trilinearly.

use glam::Vec3;

/// One joint's weight at a point and the weight's gradient there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointWeight {
    /// Index of the joint in the skin's joint list.
    pub joint: u32,
    /// The weight `w_j(x̂)`.
    pub weight: f32,
    /// The gradient `∇w_j(x̂)`.
    pub gradient: Vec3,
}

/// A field of skinning weights over undeformed space.
///
/// Weights should sum to one at every point (a partition of unity), so that the rest pose is the
/// identity; their gradients then sum to zero.
pub trait WeightField {
    /// How many joints the weights refer to.
    fn joint_count(&self) -> usize;

    /// Calls `sink` once for every joint whose weight or gradient may be non-zero at `p`.
    fn weights(&self, p: Vec3, sink: &mut dyn FnMut(JointWeight));

    /// The grid this field samples, when it is one: the GPU uploads its four largest weights per
    /// node and samples them as [`Top4Weights`] does. `None` for fields given as functions.
    fn grid(&self) -> Option<&GridWeights> {
        None
    }
}

impl<W: WeightField + ?Sized> WeightField for &W {
    fn joint_count(&self) -> usize {
        (**self).joint_count()
    }
    fn weights(&self, p: Vec3, sink: &mut dyn FnMut(JointWeight)) {
        (**self).weights(p, sink)
    }
    fn grid(&self) -> Option<&GridWeights> {
        (**self).grid()
    }
}

impl<W: WeightField + ?Sized> WeightField for std::sync::Arc<W> {
    fn joint_count(&self) -> usize {
        (**self).joint_count()
    }
    fn weights(&self, p: Vec3, sink: &mut dyn FnMut(JointWeight)) {
        (**self).weights(p, sink)
    }
    fn grid(&self) -> Option<&GridWeights> {
        (**self).grid()
    }
}

/// Why a weight grid could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridWeightsError {
    /// The box is empty or not finite.
    #[error("the grid box must be finite with max > min in every axis, found {min} to {max}")]
    BadBox {
        /// Smallest corner given.
        min: Vec3,
        /// Largest corner given.
        max: Vec3,
    },
    /// An axis has fewer than two nodes.
    #[error("the grid needs at least 2 nodes per axis, found {0:?}")]
    TooFewNodes([u32; 3]),
    /// The value list does not hold one weight per node and joint.
    #[error("expected {expected} weights (nodes × joints), found {found}")]
    WrongCount {
        /// Nodes times joints.
        expected: usize,
        /// Values given.
        found: usize,
    },
    /// A node's weights are not finite or do not sum to one.
    #[error("the weights at node {node} must be finite and sum to 1, found sum {sum}")]
    NotPartitionOfUnity {
        /// Index of the node.
        node: usize,
        /// The sum found.
        sum: f32,
    },
}

/// Weights given at the nodes of a regular grid, interpolated trilinearly.
///
/// Outside the grid box a point takes the weights of the nearest point of the box (the gradient
/// across the clamped axes is zero). The weights are continuous; their gradients jump across
/// cell faces, as trilinear interpolation's do.
#[derive(Debug, Clone, PartialEq)]
pub struct GridWeights {
    min: Vec3,
    cell: Vec3,
    nodes: [usize; 3],
    joints: usize,
    /// `values[node * joints + joint]`, nodes x fastest.
    values: Vec<f32>,
}

impl GridWeights {
    /// A grid over the box `min`..`max` with `nodes` nodes per axis, holding `joint_count` weights
    /// per node (node index x fastest, then y, then z; joint fastest of all).
    ///
    /// Each node's weights must sum to one within 10⁻³; they are rescaled to sum to one exactly.
    pub fn new(
        min: Vec3,
        max: Vec3,
        nodes: [u32; 3],
        joint_count: usize,
        values: Vec<f32>,
    ) -> Result<Self, GridWeightsError> {
        Self::checked(min, max, nodes, joint_count, values, true)
    }

    /// [`new`](Self::new) from the cell size, without the rescaling: the values are kept bit for
    /// bit (for weights read back from the cache, which were rescaled when first built).
    pub(crate) fn new_exact(
        min: Vec3,
        cell: Vec3,
        nodes: [u32; 3],
        joint_count: usize,
        values: Vec<f32>,
    ) -> Result<Self, GridWeightsError> {
        let last = nodes.map(|n| n.saturating_sub(1) as f32);
        let max = min + cell * Vec3::from_array(last);
        let mut grid = Self::checked(min, max, nodes, joint_count, values, false)?;
        grid.cell = cell;
        Ok(grid)
    }

    fn checked(
        min: Vec3,
        max: Vec3,
        nodes: [u32; 3],
        joint_count: usize,
        mut values: Vec<f32>,
        rescale: bool,
    ) -> Result<Self, GridWeightsError> {
        if !(min.is_finite() && max.is_finite() && max.cmpgt(min).all()) {
            return Err(GridWeightsError::BadBox { min, max });
        }
        if nodes.iter().any(|&n| n < 2) {
            return Err(GridWeightsError::TooFewNodes(nodes));
        }
        let n = nodes.map(|n| n as usize);
        let expected = n[0] * n[1] * n[2] * joint_count;
        if values.len() != expected || joint_count == 0 {
            return Err(GridWeightsError::WrongCount {
                expected,
                found: values.len(),
            });
        }
        for (node, row) in values.chunks_mut(joint_count).enumerate() {
            let sum: f32 = row.iter().sum();
            if !sum.is_finite() || (sum - 1.0).abs() > 1e-3 {
                return Err(GridWeightsError::NotPartitionOfUnity { node, sum });
            }
            if rescale {
                row.iter_mut().for_each(|w| *w /= sum);
            }
        }
        let cell = (max - min) / Vec3::new(n[0] as f32 - 1.0, n[1] as f32 - 1.0, n[2] as f32 - 1.0);
        Ok(Self {
            min,
            cell,
            nodes: n,
            joints: joint_count,
            values,
        })
    }

    /// A grid whose node weights come from `f(node_position, weights_out)`.
    pub fn from_fn(
        min: Vec3,
        max: Vec3,
        nodes: [u32; 3],
        joint_count: usize,
        mut f: impl FnMut(Vec3, &mut [f32]),
    ) -> Result<Self, GridWeightsError> {
        let n = nodes.map(|n| n.max(2) as usize);
        let step = (max - min) / Vec3::new(n[0] as f32 - 1.0, n[1] as f32 - 1.0, n[2] as f32 - 1.0);
        let mut values = vec![0.0; n[0] * n[1] * n[2] * joint_count];
        let mut chunks = values.chunks_mut(joint_count.max(1));
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    let p = min + step * Vec3::new(i as f32, j as f32, k as f32);
                    if let Some(row) = chunks.next() {
                        f(p, row);
                    }
                }
            }
        }
        Self::new(min, max, nodes, joint_count, values)
    }

    /// Smallest corner of the grid box.
    pub fn min(&self) -> Vec3 {
        self.min
    }

    /// Edge lengths of one grid cell.
    pub fn cell_size(&self) -> Vec3 {
        self.cell
    }

    /// Largest corner of the grid box (the last node).
    pub fn max(&self) -> Vec3 {
        let last = self.nodes.map(|n| (n - 1) as f32);
        self.min + self.cell * Vec3::from_array(last)
    }

    /// Nodes per axis. Node `(i, j, k)` has index `i + nx·(j + ny·k)` (x fastest) and lies at
    /// `min + cell_size · (i, j, k)`.
    pub fn dims(&self) -> [u32; 3] {
        self.nodes.map(|n| n as u32)
    }

    /// How many joints each node holds a weight for.
    pub fn joint_count(&self) -> usize {
        self.joints
    }

    /// All weights, `values[node * joint_count + joint]`, nodes in [`dims`](Self::dims) order.
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// Each node's four largest weights with their joints, renormalized to sum to one, in node
    /// order (x fastest, see [`dims`](Self::dims)): the form the GPU samples. Slots beyond the
    /// joint count (or holding zero weight) are joint 0 with weight 0; the used slots come in
    /// decreasing weight, ties broken by the lower joint index.
    pub fn top4(&self) -> Vec<([u32; 4], [f32; 4])> {
        self.values
            .chunks(self.joints)
            .map(|row| {
                let mut order: Vec<u32> = (0..row.len() as u32).collect();
                order.sort_by(|&a, &b| row[b as usize].total_cmp(&row[a as usize]).then(a.cmp(&b)));
                let mut joints = [0u32; 4];
                let mut weights = [0.0f32; 4];
                for (slot, &j) in order.iter().take(4).enumerate() {
                    if row[j as usize] > 0.0 {
                        joints[slot] = j;
                        weights[slot] = row[j as usize];
                    }
                }
                let sum: f32 = weights.iter().sum();
                if sum > 0.0 {
                    weights.iter_mut().for_each(|w| *w /= sum);
                }
                (joints, weights)
            })
            .collect()
    }

    /// Trilinear coordinates of `p`: the eight corner node indices (corner `c` has offsets
    /// `(c & 1, c >> 1 & 1, c >> 2 & 1)`), the fractions and d(fraction)/dp per axis.
    fn locate(&self, p: Vec3) -> ([usize; 8], [f32; 3], [f32; 3]) {
        let g = (p - self.min) / self.cell;
        let mut base = [0usize; 3];
        let mut frac = [0.0f32; 3];
        // d(frac)/d(p) per axis: 1 / cell inside the box, 0 where the point is clamped.
        let mut slope = [0.0f32; 3];
        for a in 0..3 {
            let last = (self.nodes[a] - 1) as f32;
            let clamped = g[a].clamp(0.0, last);
            let i = (clamped.floor() as usize).min(self.nodes[a] - 2);
            base[a] = i;
            frac[a] = clamped - i as f32;
            slope[a] = if g[a] >= 0.0 && g[a] <= last {
                1.0 / self.cell[a]
            } else {
                0.0
            };
        }
        let [nx, ny, _] = self.nodes;
        let corners = std::array::from_fn(|c| {
            (base[0] + (c & 1)) + nx * ((base[1] + (c >> 1 & 1)) + ny * (base[2] + (c >> 2 & 1)))
        });
        (corners, frac, slope)
    }
}

/// Trilinear interpolation of eight corner values (corner order of `GridWeights::locate`) and
/// its gradient in grid units.
fn trilinear(c: [f32; 8], [fx, fy, fz]: [f32; 3]) -> (f32, [f32; 3]) {
    // Interpolate along x, then y, then z, keeping the partial derivatives.
    let x00 = c[0] + (c[1] - c[0]) * fx;
    let x10 = c[2] + (c[3] - c[2]) * fx;
    let x01 = c[4] + (c[5] - c[4]) * fx;
    let x11 = c[6] + (c[7] - c[6]) * fx;
    let y0 = x00 + (x10 - x00) * fy;
    let y1 = x01 + (x11 - x01) * fy;
    let weight = y0 + (y1 - y0) * fz;
    let dx0 = (c[1] - c[0]) + ((c[3] - c[2]) - (c[1] - c[0])) * fy;
    let dx1 = (c[5] - c[4]) + ((c[7] - c[6]) - (c[5] - c[4])) * fy;
    let dx = dx0 + (dx1 - dx0) * fz;
    let dy = (x10 - x00) + ((x11 - x01) - (x10 - x00)) * fz;
    let dz = y1 - y0;
    (weight, [dx, dy, dz])
}

impl WeightField for GridWeights {
    fn joint_count(&self) -> usize {
        self.joints
    }

    fn grid(&self) -> Option<&GridWeights> {
        Some(self)
    }

    fn weights(&self, p: Vec3, sink: &mut dyn FnMut(JointWeight)) {
        let (corners, frac, slope) = self.locate(p);
        for joint in 0..self.joints {
            let c = corners.map(|n| self.values[n * self.joints + joint]);
            if c.iter().all(|&w| w == 0.0) {
                continue;
            }
            let (weight, d) = trilinear(c, frac);
            sink(JointWeight {
                joint: joint as u32,
                weight,
                gradient: Vec3::new(d[0] * slope[0], d[1] * slope[1], d[2] * slope[2]),
            });
        }
    }
}

/// A [`GridWeights`] reduced to each node's four largest weights ([`GridWeights::top4`]) and
/// sampled the way the GPU samples it: every corner contributes its four joints, trilinearly.
///
/// It is the CPU reference for the GPU's weights; where a node has more than four joints with
/// non-zero weight it differs from the full grid by the dropped weights.
#[derive(Debug, Clone, PartialEq)]
pub struct Top4Weights {
    grid: GridWeights,
    top: Vec<([u32; 4], [f32; 4])>,
}

impl Top4Weights {
    /// The top-four form of `grid` (which it keeps for the geometry).
    pub fn new(grid: GridWeights) -> Self {
        let top = grid.top4();
        Self { grid, top }
    }

    /// Per node, its four joints and weights, in node order (x fastest).
    pub fn nodes(&self) -> &[([u32; 4], [f32; 4])] {
        &self.top
    }

    /// The full grid it was made from.
    pub fn grid(&self) -> &GridWeights {
        &self.grid
    }
}

impl WeightField for Top4Weights {
    fn joint_count(&self) -> usize {
        self.grid.joints
    }

    fn grid(&self) -> Option<&GridWeights> {
        Some(&self.grid)
    }

    fn weights(&self, p: Vec3, sink: &mut dyn FnMut(JointWeight)) {
        let (corners, frac, slope) = self.grid.locate(p);
        // At most 32 distinct joints among the corners.
        let mut joints: Vec<u32> = Vec::with_capacity(32);
        for &n in &corners {
            let (js, ws) = self.top[n];
            for s in 0..4 {
                if ws[s] > 0.0 && !joints.contains(&js[s]) {
                    joints.push(js[s]);
                }
            }
        }
        for joint in joints {
            let c = corners.map(|n| {
                let (js, ws) = self.top[n];
                (0..4)
                    .find(|&s| js[s] == joint && ws[s] > 0.0)
                    .map_or(0.0, |s| ws[s])
            });
            let (weight, d) = trilinear(c, frac);
            sink(JointWeight {
                joint,
                weight,
                gradient: Vec3::new(d[0] * slope[0], d[1] * slope[1], d[2] * slope[2]),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deform::testing::Rng;

    fn collect(field: &impl WeightField, p: Vec3) -> Vec<JointWeight> {
        let mut out = Vec::new();
        field.weights(p, &mut |w| out.push(w));
        out
    }

    #[test]
    fn reproduces_linear_weights_and_their_gradients() {
        // A linear ramp between two joints is reproduced exactly by trilinear interpolation.
        let ramp = |p: Vec3| ((p.x + 2.0 * p.y - p.z) * 0.1 + 0.5).clamp(0.0, 1.0);
        let grid =
            GridWeights::from_fn(Vec3::splat(-1.0), Vec3::splat(1.0), [5, 6, 4], 2, |p, w| {
                w[0] = ramp(p);
                w[1] = 1.0 - ramp(p);
            })
            .unwrap();
        let mut rng = Rng::new(21);
        for _ in 0..500 {
            let p = rng.cube(1.0);
            let w = collect(&grid, p);
            assert_eq!(w.len(), 2);
            assert!((w[0].weight - ramp(p)).abs() < 1e-5, "{:?} at {p}", w[0]);
            assert!(
                (w[0].gradient - Vec3::new(0.1, 0.2, -0.1)).length() < 1e-4,
                "{:?}",
                w[0].gradient
            );
            assert!((w[0].weight + w[1].weight - 1.0).abs() < 1e-6);
            assert!((w[0].gradient + w[1].gradient).length() < 1e-5);
        }
    }

    #[test]
    fn clamps_outside_the_box() {
        let grid = GridWeights::from_fn(Vec3::ZERO, Vec3::ONE, [2, 2, 2], 2, |p, w| {
            w[0] = p.x;
            w[1] = 1.0 - p.x;
        })
        .unwrap();
        let w = collect(&grid, Vec3::new(3.0, 0.5, 0.5));
        assert_eq!(w[0].weight, 1.0);
        assert_eq!(w[0].gradient, Vec3::ZERO);
    }

    #[test]
    fn rejects_bad_grids() {
        let bad = GridWeights::new(Vec3::ZERO, Vec3::ONE, [2, 2, 2], 1, vec![0.5; 8]);
        assert!(matches!(
            bad,
            Err(GridWeightsError::NotPartitionOfUnity { node: 0, .. })
        ));
        let short = GridWeights::new(Vec3::ZERO, Vec3::ONE, [2, 2, 2], 1, vec![1.0; 7]);
        assert!(matches!(
            short,
            Err(GridWeightsError::WrongCount {
                expected: 8,
                found: 7
            })
        ));
        let flat = GridWeights::new(
            Vec3::ZERO,
            Vec3::new(1.0, 0.0, 1.0),
            [2, 2, 2],
            1,
            vec![1.0; 8],
        );
        assert!(matches!(flat, Err(GridWeightsError::BadBox { .. })));
    }

    #[test]
    fn top4_keeps_the_largest_four_renormalized() {
        // Six joints with distinct weights at every node: 0.3, 0.25, 0.2, 0.15, 0.06, 0.04.
        let base = [0.04f32, 0.3, 0.06, 0.25, 0.2, 0.15];
        let grid = GridWeights::from_fn(Vec3::ZERO, Vec3::ONE, [2, 3, 2], 6, |_, w| {
            w.copy_from_slice(&base)
        })
        .unwrap();
        let top = grid.top4();
        assert_eq!(top.len(), 12);
        let (joints, weights) = top[5];
        assert_eq!(joints, [1, 3, 4, 5]);
        let kept = 0.3 + 0.25 + 0.2 + 0.15;
        for (w, want) in weights.iter().zip([0.3, 0.25, 0.2, 0.15]) {
            assert!((w - want / kept).abs() < 1e-6, "{weights:?}");
        }
        // Sampled, the top-four field is a partition of unity without the two smallest joints.
        let field = Top4Weights::new(grid);
        let w = collect(&field, Vec3::new(0.3, 0.7, 0.2));
        let sum: f32 = w.iter().map(|w| w.weight).sum();
        assert!((sum - 1.0).abs() < 1e-6);
        assert!(w.iter().all(|w| [1, 3, 4, 5].contains(&w.joint)));
    }

    #[test]
    fn top4_of_few_joints_samples_like_the_full_grid() {
        let ramp = |p: Vec3| (0.3 + 0.4 * p.x * p.y).clamp(0.0, 1.0);
        let grid = GridWeights::from_fn(Vec3::splat(-1.0), Vec3::ONE, [4, 5, 3], 3, |p, w| {
            w[0] = ramp(p);
            w[1] = 0.0;
            w[2] = 1.0 - ramp(p);
        })
        .unwrap();
        // Unused slots are joint 0 with weight 0.
        assert_eq!(grid.top4()[0].0[2..], [0, 0]);
        assert_eq!(grid.top4()[0].1[2..], [0.0, 0.0]);
        let top = Top4Weights::new(grid.clone());
        let mut rng = Rng::new(5);
        for _ in 0..200 {
            let p = rng.cube(1.2);
            let mut full = collect(&grid, p);
            let mut four = collect(&top, p);
            full.sort_by_key(|w| w.joint);
            four.sort_by_key(|w| w.joint);
            assert_eq!(full.len(), four.len());
            for (a, b) in full.iter().zip(&four) {
                assert_eq!(a.joint, b.joint);
                assert!((a.weight - b.weight).abs() < 1e-6);
                assert!((a.gradient - b.gradient).length() < 1e-5);
            }
        }
        assert_eq!(grid.dims(), [4, 5, 3]);
        assert!((grid.max() - Vec3::ONE).length() < 1e-6);
    }
}
