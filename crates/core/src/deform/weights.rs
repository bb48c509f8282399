//! Skinning weight fields: per-joint weights and their gradients at any point.
//!
//! Weights are derived data (computed from the skeleton and the shape, never saved in the scene),
//! so they live in runtime objects behind [`WeightField`]; [`GridWeights`] samples a grid
//! trilinearly.
//!
//! **One weight model.** A grid keeps at most [`MAX_NODE_INFLUENCES`] (four) joints per node: its
//! constructor prunes every node to its four largest weights and renormalises them. The CPU skin
//! samples exactly those values, the GPU uploads them ([`GridWeights::top4`] only packs them) and
//! the skinned glTF export writes what the field gives at each vertex, so the three consumers
//! agree by construction (`docs/rigging.md`).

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

    /// The grid this field samples, when it is one: the GPU uploads its (at most four) weights per
    /// node ([`GridWeights::top4`]) and samples them trilinearly, as the grid does on the CPU.
    /// `None` for fields given as functions.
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

/// Most joints with a non-zero weight a [`GridWeights`] node keeps: the four that GPU skinning
/// samples per node and glTF holds per influence set.
pub const MAX_NODE_INFLUENCES: usize = 4;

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
/// Every node holds at most [`MAX_NODE_INFLUENCES`] non-zero weights (the constructors prune the
/// rest), so this one field is what the CPU, the GPU and the glTF export all skin with. Between
/// nodes a point mixes its eight corners, so it may be influenced by more than four joints.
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
    /// Each node's weights must sum to one within 10⁻³. A node with more than
    /// [`MAX_NODE_INFLUENCES`] non-zero weights keeps its four largest (ties to the lower joint
    /// index); every node is then rescaled to sum to one.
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
    /// bit (for weights read back from the cache, which were pruned and rescaled when first
    /// built). A node with more than four weights is still pruned and rescaled.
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
            let pruned = prune_row(row);
            if rescale || pruned {
                let kept: f32 = row.iter().sum();
                row.iter_mut().for_each(|w| *w /= kept);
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

    /// Each node's (at most four) non-zero weights with their joints, in node order (x fastest, see
    /// [`dims`](Self::dims)): the form the GPU uploads. The weights are the grid's own values, bit
    /// for bit (the constructor already pruned and renormalised them), so sampling these four
    /// per node trilinearly is sampling this grid. Unused slots are joint 0 with weight 0; the
    /// used slots come in decreasing weight, ties broken by the lower joint index.
    pub fn top4(&self) -> Vec<([u32; 4], [f32; 4])> {
        self.values
            .chunks(self.joints)
            .map(|row| {
                let mut joints = [0u32; 4];
                let mut weights = [0.0f32; 4];
                for (slot, j) in largest(row).into_iter().enumerate() {
                    joints[slot] = j as u32;
                    weights[slot] = row[j];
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

/// The joints of `row`'s (at most [`MAX_NODE_INFLUENCES`]) largest positive weights, in decreasing
/// weight, ties broken by the lower joint index.
fn largest(row: &[f32]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..row.len()).filter(|&j| row[j] > 0.0).collect();
    order.sort_by(|&a, &b| row[b].total_cmp(&row[a]).then(a.cmp(&b)));
    order.truncate(MAX_NODE_INFLUENCES);
    order
}

/// Zeroes every weight of `row` but its [`MAX_NODE_INFLUENCES`] largest positive ones (see
/// [`largest`]); returns whether it changed anything. A row with at most four positive weights
/// and none negative is left as it is.
fn prune_row(row: &mut [f32]) -> bool {
    let keep = largest(row);
    let mut changed = false;
    for (j, w) in row.iter_mut().enumerate() {
        if *w != 0.0 && !keep.contains(&j) {
            *w = 0.0;
            changed = true;
        }
    }
    changed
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
    fn grids_keep_the_four_largest_weights_per_node_renormalized() {
        // Six joints with distinct weights at every node: 0.3, 0.25, 0.2, 0.15, 0.06, 0.04.
        let base = [0.04f32, 0.3, 0.06, 0.25, 0.2, 0.15];
        let grid = GridWeights::from_fn(Vec3::ZERO, Vec3::ONE, [2, 3, 2], 6, |_, w| {
            w.copy_from_slice(&base)
        })
        .unwrap();
        let kept = 0.3 + 0.25 + 0.2 + 0.15;
        let want = [0.0, 0.3 / kept, 0.0, 0.25 / kept, 0.2 / kept, 0.15 / kept];
        for row in grid.values().chunks(6) {
            for (w, x) in row.iter().zip(want) {
                assert!((w - x).abs() < 1e-6, "{row:?}");
            }
        }
        let top = grid.top4();
        assert_eq!(top.len(), 12);
        let (joints, weights) = top[5];
        assert_eq!(joints, [1, 3, 4, 5]);
        // The packed form is the grid's own values, bit for bit.
        for (slot, &j) in joints.iter().enumerate() {
            assert_eq!(
                weights[slot].to_bits(),
                grid.values()[5 * 6 + j as usize].to_bits()
            );
        }
        // Sampled, the grid is a partition of unity without the two smallest joints.
        let w = collect(&grid, Vec3::new(0.3, 0.7, 0.2));
        let sum: f32 = w.iter().map(|w| w.weight).sum();
        assert!((sum - 1.0).abs() < 1e-6);
        assert!(w.iter().all(|w| [1, 3, 4, 5].contains(&w.joint)));
        // Rebuilt from its values (as the cache does), a pruned grid is kept bit for bit.
        let again = GridWeights::new_exact(
            grid.min(),
            grid.cell_size(),
            grid.dims(),
            6,
            grid.values().to_vec(),
        )
        .unwrap();
        assert_eq!(again, grid);
    }

    /// The GPU's sampling: every corner contributes its packed joints, trilinearly.
    fn sample_packed(grid: &GridWeights, p: Vec3) -> Vec<JointWeight> {
        let top = grid.top4();
        let (corners, frac, slope) = grid.locate(p);
        let mut joints: Vec<u32> = Vec::new();
        for &n in &corners {
            let (js, ws) = top[n];
            for s in 0..4 {
                if ws[s] > 0.0 && !joints.contains(&js[s]) {
                    joints.push(js[s]);
                }
            }
        }
        joints.sort_unstable();
        joints
            .into_iter()
            .map(|joint| {
                let c = corners.map(|n| {
                    let (js, ws) = top[n];
                    (0..4)
                        .find(|&s| js[s] == joint && ws[s] > 0.0)
                        .map_or(0.0, |s| ws[s])
                });
                let (weight, d) = trilinear(c, frac);
                JointWeight {
                    joint,
                    weight,
                    gradient: Vec3::new(d[0] * slope[0], d[1] * slope[1], d[2] * slope[2]),
                }
            })
            .collect()
    }

    #[test]
    fn the_packed_four_per_node_sample_like_the_grid() {
        // Six overlapping joints whose order changes across the grid, so the nodes keep different
        // four-joint sets and a point between them mixes more than four joints.
        let grid = GridWeights::from_fn(Vec3::splat(-1.0), Vec3::ONE, [5, 6, 4], 6, |p, w| {
            for (j, wj) in w.iter_mut().enumerate() {
                let centre = -1.0 + 0.4 * j as f32;
                *wj = (-(p.x + 0.3 * p.y - centre).powi(2) * 3.0).exp() + 0.01;
            }
            let sum: f32 = w.iter().sum();
            w.iter_mut().for_each(|x| *x /= sum);
        })
        .unwrap();
        for row in grid.values().chunks(6) {
            assert!(row.iter().filter(|&&w| w > 0.0).count() <= MAX_NODE_INFLUENCES);
        }
        let mut rng = Rng::new(5);
        let mut most = 0;
        for _ in 0..300 {
            let p = rng.cube(1.2);
            let mut full = collect(&grid, p);
            full.sort_by_key(|w| w.joint);
            let packed = sample_packed(&grid, p);
            most = most.max(packed.len());
            assert_eq!(full.len(), packed.len(), "at {p}");
            for (a, b) in full.iter().zip(&packed) {
                assert_eq!(a.joint, b.joint);
                assert_eq!(a.weight.to_bits(), b.weight.to_bits());
                assert_eq!(a.gradient, b.gradient);
            }
            let sum: f32 = full.iter().map(|w| w.weight).sum();
            assert!((sum - 1.0).abs() < 1e-5, "{sum}");
        }
        assert!(
            most > MAX_NODE_INFLUENCES,
            "no point mixes more than four joints"
        );
        // Unused slots are joint 0 with weight 0.
        let few = GridWeights::from_fn(Vec3::ZERO, Vec3::ONE, [2, 2, 2], 3, |p, w| {
            w.copy_from_slice(&[p.x, 0.0, 1.0 - p.x]);
        })
        .unwrap();
        assert_eq!(few.top4()[1], ([0, 0, 0, 0], [1.0, 0.0, 0.0, 0.0]));
        assert_eq!(few.top4()[0], ([2, 0, 0, 0], [1.0, 0.0, 0.0, 0.0]));
        assert_eq!(few.dims(), [2, 2, 2]);
        assert!((grid.max() - Vec3::ONE).length() < 1e-6);
    }
}
