//! Bounded biharmonic weights on a regular grid (described in the [`rig`](crate::rig) docs).

use faer::Side;
use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, MatMut};
use glam::{DQuat, DVec3, Vec3};

use crate::deform::{GridWeights, GridWeightsError, MAX_NODE_INFLUENCES, Skin};
use crate::eval::distances_batch;
use crate::hull::budget_count as count;
use crate::hull::{Cancelled, MAX_BUILD_WORK, point_cost};
use crate::ir::Program;
use crate::validate::{FieldPath, Validate, ValidationError};

/// Settings of [`bounded_biharmonic_weights`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BbwSettings {
    /// Grid cells along the longest axis of the shape's bounds (24 to 48 is typical).
    pub resolution: u32,
    /// Most active-set iterations per bone before giving up on exact convergence (reported in
    /// [`BbwReport::converged`]).
    pub max_iterations: u32,
    /// A leaf joint's bone continues its parent's bone by this fraction of the parent's length.
    pub leaf_length: f32,
    /// Enforce `0 ≤ w ≤ 1`. Off gives plain (unbounded) biharmonic weights, for comparison.
    pub enforce_bounds: bool,
    /// Most solve work, in [`factorization_work`]'s units ([`MAX_SOLVE_WORK`] by default).
    pub max_solve_work: u64,
}

impl Default for BbwSettings {
    fn default() -> Self {
        Self {
            resolution: 32,
            max_iterations: 64,
            leaf_length: 0.5,
            enforce_bounds: true,
            max_solve_work: MAX_SOLVE_WORK,
        }
    }
}

/// Why weights could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BbwError {
    /// The skeleton holds a value that is not allowed.
    #[error(transparent)]
    Invalid(#[from] ValidationError),
    /// The skeleton has no joints.
    #[error("the skeleton has no joints")]
    NoJoints,
    /// The resolution is too small.
    #[error("the resolution must be at least 2 cells, found {0}")]
    BadResolution(u32),
    /// The shape's bounds are infinite or empty.
    #[error("the shape's bounds must be finite and non-empty, found {min} to {max}")]
    BadBounds {
        /// Smallest corner.
        min: Vec3,
        /// Largest corner.
        max: Vec3,
    },
    /// No grid node lies inside the shape.
    #[error("no grid node lies inside the shape")]
    EmptyShape,
    /// A bone has no grid node inside the shape near it.
    #[error("joint {joint} ({name:?}) has no grid node inside the shape near its bone")]
    NoHandle {
        /// Index of the joint.
        joint: usize,
        /// Its name.
        name: String,
    },
    /// A connected part of the shape touches no bone, so its weights are undetermined.
    #[error("a part of the shape ({nodes} grid nodes, near {at}) touches no bone")]
    UnriggedRegion {
        /// Active nodes in that part.
        nodes: usize,
        /// One of its nodes.
        at: Vec3,
    },
    /// The sparse solver failed.
    #[error("the solve for joint {joint} failed: {message}")]
    Solver {
        /// Index of the joint.
        joint: usize,
        /// What faer said.
        message: String,
    },
    /// The weight grid could not be built.
    #[error(transparent)]
    Grid(#[from] GridWeightsError),
    /// The caller cancelled the computation ([`solve_bbw_cancellable`]).
    #[error("the weight computation was cancelled")]
    Cancelled,
    /// Sampling the weight grid would take more than [`MAX_BUILD_WORK`] point evaluations ×
    /// instructions (checked before the grid is allocated).
    #[error(
        "the weight grid's {} points × {cost} instructions a point is {} evaluations, more than \
         the build budget of {} (about 6 s); lower the skin's weights.resolution (now \
         {resolution}) or use fewer brushes",
        count(*.points), count(.points.saturating_mul(*.cost)), count(MAX_BUILD_WORK)
    )]
    GridTooLarge {
        /// Grid nodes the computation would sample.
        points: u64,
        /// Cost of one point ([`point_cost`]).
        cost: u64,
        /// The grid resolution asked for.
        resolution: u32,
    },
    /// Solving would take more than [`BbwSettings::max_solve_work`] (checked before the first
    /// solve, from the active nodes and joints, and before every factorization, from the work
    /// done).
    #[error(
        "solving the weights of {joints} joints over {} grid nodes needs more than {} units \
         of work, more than the weight budget of {} (about 7 s); lower the skin's \
         weights.resolution (now {resolution}) or use fewer joints",
        count(*.active_nodes as u64), count(*.work), count(*.limit)
    )]
    SolveTooLarge {
        /// Joints of the skin.
        joints: usize,
        /// Active grid nodes.
        active_nodes: usize,
        /// The work estimated or reached ([`factorization_work`]'s units).
        work: u64,
        /// The budget it passed ([`BbwSettings::max_solve_work`]).
        limit: u64,
        /// The grid resolution asked for.
        resolution: u32,
    },
    /// The computation's memory would pass [`MAX_SOLVE_BYTES`] (estimated before the first
    /// solve from the active nodes, [`solve_bytes`]).
    #[error(
        "solving the weights over {} grid nodes would take about {} MB at once, more than the \
         weight memory budget of {} MB; lower the skin's weights.resolution (now {resolution})",
        count(*.active_nodes as u64), .bytes >> 20, MAX_SOLVE_BYTES >> 20
    )]
    SolveMemoryTooLarge {
        /// Active grid nodes.
        active_nodes: usize,
        /// The estimated peak ([`solve_bytes`]).
        bytes: u64,
        /// The grid resolution asked for.
        resolution: u32,
    },
}

/// Most memory one weight computation may hold at once, estimated by [`solve_bytes`] before the
/// first solve: 300 MB, so a 16 × 16 render with weights stays within the 320 MB budget
/// (`docs/limits.md`).
pub const MAX_SOLVE_BYTES: u64 = 300 << 20;

/// Estimated peak memory of a weight computation over `active_nodes` unknowns: 245 bytes ×
/// `active_nodes^(4/3)`, the growth of a nested-dissection Cholesky factor on a 3D grid, fitted
/// to the peaks measured for the arm (126 MB at 19 458 nodes, 343 MB at 40 769).
pub fn solve_bytes(active_nodes: usize) -> u64 {
    (245.0 * (active_nodes as f64).powf(4.0 / 3.0)) as u64
}

/// Most work one weight computation's solves may do, in the units of [`factorization_work`]
/// summed over its sparse Cholesky factorizations (one per active-set iteration of each bone).
/// Measured here at about 6·10⁻¹⁰ s a unit, so this is about 6.6 s: with the grid before it
/// (about 3 s for the arm at resolution 128) a refused computation stops within 10 s. See
/// `docs/limits.md`.
pub const MAX_SOLVE_WORK: u64 = 11_000_000_000;

/// Work of one sparse Cholesky factorization of `unknowns` nodes: `unknowns²`, as nested
/// dissection of a 3D grid costs. The time per unit held at 6.0 to 6.3·10⁻¹⁰ s for the arm
/// from 19 000 to 41 000 active nodes (`docs/limits.md`); smaller systems take less time per
/// unit, so the budget errs on the side of refusing.
pub fn factorization_work(unknowns: usize) -> u64 {
    (unknowns as u64).saturating_mul(unknowns as u64)
}

/// Tracks the solve work of one weight computation against its budget.
struct SolveMeter {
    joints: usize,
    active_nodes: usize,
    resolution: u32,
    limit: u64,
    work: u64,
}

impl SolveMeter {
    /// A meter for `joints` joints over `active_nodes` nodes; refuses at once when one
    /// factorization of every bone's system (the least the solve can do) is over `limit`.
    fn new(
        joints: usize,
        active_nodes: usize,
        resolution: u32,
        limit: u64,
    ) -> Result<Self, BbwError> {
        let meter = Self {
            joints,
            active_nodes,
            resolution,
            limit,
            work: 0,
        };
        let bones = if joints > 1 { joints as u64 } else { 0 };
        meter.check(bones.saturating_mul(factorization_work(active_nodes)))?;
        let bytes = solve_bytes(active_nodes);
        if bones > 0 && bytes > MAX_SOLVE_BYTES {
            return Err(BbwError::SolveMemoryTooLarge {
                active_nodes,
                bytes,
                resolution,
            });
        }
        Ok(meter)
    }

    /// Counts a factorization of `unknowns`, refusing it when it would pass the budget.
    fn factorization(&mut self, unknowns: usize) -> Result<(), BbwError> {
        let work = self.work.saturating_add(factorization_work(unknowns));
        self.check(work)?;
        self.work = work;
        Ok(())
    }

    fn check(&self, work: u64) -> Result<(), BbwError> {
        if work > self.limit {
            return Err(BbwError::SolveTooLarge {
                joints: self.joints,
                active_nodes: self.active_nodes,
                work,
                limit: self.limit,
                resolution: self.resolution,
            });
        }
        Ok(())
    }
}

/// Figures of one weight computation.
#[derive(Debug, Clone, PartialEq)]
pub struct BbwReport {
    /// Grid nodes per axis.
    pub nodes: [u32; 3],
    /// Edge length of a (cubic) cell.
    pub cell: f32,
    /// Nodes inside the shape or its shell, where weights are solved.
    pub active_nodes: usize,
    /// Handle nodes per joint.
    pub handle_nodes: Vec<usize>,
    /// Active-set iterations (Cholesky solves) per joint.
    pub iterations: Vec<u32>,
    /// Per joint, whether the active-set method converged within the iteration cap.
    pub converged: Vec<bool>,
    /// Active nodes where more than [`MAX_NODE_INFLUENCES`] joints had a weight, so the grid
    /// kept only their four largest.
    pub pruned_nodes: usize,
    /// The largest weight sum an active node lost to that pruning (before renormalising).
    pub max_pruned_weight: f32,
    /// The solves' work in [`factorization_work`]'s units, summed over every factorization.
    pub solve_work: u64,
}

/// Weights with the figures and node data of their computation.
#[derive(Debug, Clone)]
pub struct BbwSolution {
    /// The weight field.
    pub weights: GridWeights,
    /// Figures of the computation.
    pub report: BbwReport,
    // Node data for the tests' checks.
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) grid: Grid,
    /// Normalised weights of the active nodes, `values[active * joints + joint]`, as solved:
    /// before the grid prunes each node to its four largest.
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) values: Vec<f64>,
    /// Per active node, the joint it is a handle of.
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) handle: Vec<Option<u32>>,
}

/// The grid and its active nodes.
#[derive(Debug, Clone)]
pub(crate) struct Grid {
    pub(crate) min: Vec3,
    pub(crate) cell: f32,
    pub(crate) n: [usize; 3],
    /// Grid index of each active node.
    pub(crate) active: Vec<usize>,
    /// Active index of each grid node, `u32::MAX` where inactive.
    pub(crate) index: Vec<u32>,
    /// Active neighbours (6-connected) of each active node, CSR.
    pub(crate) nbr_ptr: Vec<usize>,
    pub(crate) nbr: Vec<u32>,
}

impl Grid {
    pub(crate) fn coords(&self, g: usize) -> [usize; 3] {
        [
            g % self.n[0],
            (g / self.n[0]) % self.n[1],
            g / (self.n[0] * self.n[1]),
        ]
    }

    pub(crate) fn position(&self, g: usize) -> Vec3 {
        let [i, j, k] = self.coords(g);
        self.min + self.cell * Vec3::new(i as f32, j as f32, k as f32)
    }

    pub(crate) fn neighbours(&self, a: usize) -> &[u32] {
        &self.nbr[self.nbr_ptr[a]..self.nbr_ptr[a + 1]]
    }

    /// Grid indices of the (up to 6) grid neighbours of grid node `g`.
    fn grid_neighbours(&self, g: usize, out: &mut Vec<usize>) {
        out.clear();
        let c = self.coords(g);
        let stride = [1, self.n[0], self.n[0] * self.n[1]];
        for a in 0..3 {
            if c[a] > 0 {
                out.push(g - stride[a]);
            }
            if c[a] + 1 < self.n[a] {
                out.push(g + stride[a]);
            }
        }
    }
}

/// Bounded biharmonic weights of `skin`'s joints over `program`'s shape (see the
/// [module docs](crate::rig)). `progress` is called with the fraction done, from 0 to 1.
pub fn bounded_biharmonic_weights(
    program: &Program,
    skin: &Skin,
    settings: &BbwSettings,
    progress: &mut dyn FnMut(f32),
) -> Result<GridWeights, BbwError> {
    solve_bbw(program, skin, settings, progress).map(|s| s.weights)
}

/// [`bounded_biharmonic_weights`] with the figures of the computation.
pub fn solve_bbw(
    program: &Program,
    skin: &Skin,
    settings: &BbwSettings,
    progress: &mut dyn FnMut(f32),
) -> Result<BbwSolution, BbwError> {
    solve_bbw_cancellable(program, skin, settings, progress, &|| false)
}

/// Share of the progress the grid, handles and Laplacian take before the bones' solves.
const SETUP_SHARE: f32 = 0.05;
/// Share of the progress the bones' active-set solves take (the rest is the final grid).
const SOLVE_SHARE: f32 = 0.9;

/// [`solve_bbw`] that stops with [`BbwError::Cancelled`] once `cancelled` returns true: it is
/// asked after the grid is built and before every active-set iteration (one sparse Cholesky
/// solve), so a cancel takes effect within one solve's time. `progress` is called after every
/// iteration: bone `j` of `n` at iteration `i` reports `(j + i / max_iterations) / n` of the
/// solve's share, and its end `(j + 1) / n`, so the fraction never decreases.
pub fn solve_bbw_cancellable(
    program: &Program,
    skin: &Skin,
    settings: &BbwSettings,
    progress: &mut dyn FnMut(f32),
    cancelled: Cancelled<'_>,
) -> Result<BbwSolution, BbwError> {
    skin.validate(&FieldPath::root())?;
    let joints = skin.joints.len();
    if joints == 0 {
        return Err(BbwError::NoJoints);
    }
    if settings.resolution < 2 {
        return Err(BbwError::BadResolution(settings.resolution));
    }
    let bounds = program.bounds;
    if !bounds.is_finite() || bounds.is_empty() {
        return Err(BbwError::BadBounds {
            min: bounds.min,
            max: bounds.max,
        });
    }
    progress(0.0);
    let grid = build_grid(program, settings)?;
    if cancelled() {
        return Err(BbwError::Cancelled);
    }
    let m = grid.active.len();
    let mut meter = SolveMeter::new(joints, m, settings.resolution, settings.max_solve_work)?;
    let bones = bone_segments(skin, settings.leaf_length);
    let handle = assign_handles(&grid, &bones);
    let mut handle_nodes = vec![0usize; joints];
    for h in handle.iter().flatten() {
        handle_nodes[*h as usize] += 1;
    }
    if let Some(joint) = handle_nodes.iter().position(|&c| c == 0) {
        return Err(BbwError::NoHandle {
            joint,
            name: skin.joints[joint].name.clone(),
        });
    }
    check_components(&grid, &handle)?;
    progress(SETUP_SHARE);

    let q = biharmonic(&grid);
    let mut values = vec![0.0f64; m * joints];
    let mut iterations = vec![0u32; joints];
    let mut converged = vec![true; joints];
    if joints == 1 {
        values.iter_mut().for_each(|v| *v = 1.0);
    } else {
        let max_iterations = settings.max_iterations.max(1) as f32;
        for j in 0..joints {
            let done = |bones: f32| SETUP_SHARE + SOLVE_SHARE * bones / joints as f32;
            let mut step = |its: u32| {
                progress(done(j as f32 + (its as f32 / max_iterations).min(1.0)));
                !cancelled()
            };
            let (w, its, ok) = solve_bone(&q, &handle, j as u32, settings, &mut meter, &mut step)?;
            for (a, v) in w.into_iter().enumerate() {
                values[a * joints + j] = v;
            }
            iterations[j] = its;
            converged[j] = ok;
            progress(done((j + 1) as f32));
        }
    }
    // Partition of unity. With the bounds enforced the sums are already close to one (the
    // constraints break the exact sum of unconstrained biharmonic functions only slightly).
    for row in values.chunks_mut(joints) {
        if settings.enforce_bounds {
            // Undo rounding below the solver's tolerance (≤ 1e-9) only.
            row.iter_mut().for_each(|w| *w = w.clamp(0.0, 1.0));
        }
        let sum: f64 = row.iter().sum();
        if sum.abs() > 1e-12 {
            row.iter_mut().for_each(|w| *w /= sum);
        } else {
            row.iter_mut().for_each(|w| *w = 1.0 / joints as f64);
        }
    }
    let (pruned_nodes, max_pruned_weight) = pruning(&values, joints);
    let weights = grid_weights(&grid, &values, joints)?;
    progress(1.0);
    Ok(BbwSolution {
        weights,
        report: BbwReport {
            nodes: grid.n.map(|n| n as u32),
            cell: grid.cell,
            active_nodes: m,
            handle_nodes,
            iterations,
            converged,
            pruned_nodes,
            max_pruned_weight,
            solve_work: meter.work,
        },
        grid,
        values,
        handle,
    })
}

/// How many rows of `values` hold more than [`MAX_NODE_INFLUENCES`] positive weights, and the
/// largest sum of the weights beyond each row's four largest.
fn pruning(values: &[f64], joints: usize) -> (usize, f32) {
    let (mut nodes, mut most) = (0, 0.0f64);
    let mut row_sorted = Vec::with_capacity(joints);
    for row in values.chunks(joints) {
        row_sorted.clear();
        row_sorted.extend(row.iter().copied().filter(|&w| w > 0.0));
        if row_sorted.len() > MAX_NODE_INFLUENCES {
            nodes += 1;
            row_sorted.sort_by(|a, b| b.total_cmp(a));
            most = most.max(row_sorted[MAX_NODE_INFLUENCES..].iter().sum());
        }
    }
    (nodes, most as f32)
}

fn build_grid(program: &Program, settings: &BbwSettings) -> Result<Grid, BbwError> {
    let bounds = program.bounds;
    let size = bounds.size();
    let cell = size.max_element() / settings.resolution as f32;
    let min = bounds.min - Vec3::splat(2.0 * cell);
    let n = [0, 1, 2].map(|a| ((size[a] / cell).ceil() as usize + 5).max(2));
    let total = n[0] * n[1] * n[2];
    let cost = point_cost(program);
    if (total as u64).saturating_mul(cost) > MAX_BUILD_WORK {
        return Err(BbwError::GridTooLarge {
            points: total as u64,
            cost,
            resolution: settings.resolution,
        });
    }
    let mut grid = Grid {
        min,
        cell,
        n,
        active: Vec::new(),
        index: vec![u32::MAX; total],
        nbr_ptr: vec![0],
        nbr: Vec::new(),
    };
    let points: Vec<Vec3> = (0..total).map(|g| grid.position(g)).collect();
    let mut dist = vec![0.0f32; total];
    distances_batch(program, &points, &mut dist);
    let margin = cell * 3f32.sqrt() * program.lipschitz.max(1.0);
    for (g, d) in dist.iter().enumerate() {
        if *d < margin {
            grid.index[g] = grid.active.len() as u32;
            grid.active.push(g);
        }
    }
    if grid.active.is_empty() {
        return Err(BbwError::EmptyShape);
    }
    let mut around = Vec::with_capacity(6);
    for a in 0..grid.active.len() {
        grid.grid_neighbours(grid.active[a], &mut around);
        for &g in &around {
            if grid.index[g] != u32::MAX {
                grid.nbr.push(grid.index[g]);
            }
        }
        grid.nbr_ptr.push(grid.nbr.len());
    }
    Ok(grid)
}

/// World rest-space segments of each joint's bone.
fn bone_segments(skin: &Skin, leaf_length: f32) -> Vec<Vec<(Vec3, Vec3)>> {
    let mut world: Vec<(DQuat, DVec3)> = Vec::with_capacity(skin.joints.len());
    for joint in &skin.joints {
        let rotation = joint.rest.rotation.as_dquat().normalize();
        let translation = joint.rest.translation.as_dvec3();
        world.push(match joint.parent {
            Some(p) => {
                let (pr, pt) = world[p as usize];
                (pr * rotation, pr * translation + pt)
            }
            None => (rotation, translation),
        });
    }
    let pos: Vec<Vec3> = world.iter().map(|(_, t)| t.as_vec3()).collect();
    let mut segments = vec![Vec::new(); skin.joints.len()];
    for (j, joint) in skin.joints.iter().enumerate() {
        if let Some(p) = joint.parent {
            segments[p as usize].push((pos[p as usize], pos[j]));
        }
    }
    for (j, joint) in skin.joints.iter().enumerate() {
        if segments[j].is_empty() {
            let end = match joint.parent {
                Some(p) => pos[j] + (pos[j] - pos[p as usize]) * leaf_length,
                None => pos[j],
            };
            segments[j].push((pos[j], end));
        }
    }
    segments
}

fn segment_distance(p: Vec3, (a, b): (Vec3, Vec3)) -> f32 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).length()
}

/// Each active node's bone, where the nearest bone is within half a cell diagonal.
fn assign_handles(grid: &Grid, bones: &[Vec<(Vec3, Vec3)>]) -> Vec<Option<u32>> {
    let reach = 0.5 * grid.cell * 3f32.sqrt() * (1.0 + 1e-4);
    grid.active
        .iter()
        .map(|&g| {
            let p = grid.position(g);
            let mut best: Option<(u32, f32)> = None;
            for (j, segs) in bones.iter().enumerate() {
                let d = segs
                    .iter()
                    .map(|&s| segment_distance(p, s))
                    .fold(f32::INFINITY, f32::min);
                if d <= reach && best.is_none_or(|(_, bd)| d < bd) {
                    best = Some((j as u32, d));
                }
            }
            best.map(|(j, _)| j)
        })
        .collect()
}

/// Every connected part of the active set must hold a handle (else `Q` on the free nodes is
/// singular: a constant there costs no energy).
fn check_components(grid: &Grid, handle: &[Option<u32>]) -> Result<(), BbwError> {
    let m = grid.active.len();
    let mut seen = vec![false; m];
    let mut stack = Vec::new();
    for start in 0..m {
        if seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let (mut count, mut rigged) = (0usize, false);
        while let Some(a) = stack.pop() {
            count += 1;
            rigged |= handle[a].is_some();
            for &b in grid.neighbours(a) {
                if !seen[b as usize] {
                    seen[b as usize] = true;
                    stack.push(b as usize);
                }
            }
        }
        if !rigged {
            return Err(BbwError::UnriggedRegion {
                nodes: count,
                at: grid.position(grid.active[start]),
            });
        }
    }
    Ok(())
}

/// `Q = LᵀL` over the active nodes as CSR rows with sorted columns.
pub(crate) struct Sparse {
    pub(crate) ptr: Vec<usize>,
    pub(crate) col: Vec<u32>,
    pub(crate) val: Vec<f64>,
}

impl Sparse {
    fn row(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        (self.ptr[i]..self.ptr[i + 1]).map(|e| (self.col[e] as usize, self.val[e]))
    }
}

fn biharmonic(grid: &Grid) -> Sparse {
    let m = grid.active.len();
    // L = D − A; L is symmetric, so (LᵀL)ᵢₖ = Σₘ Lᵢₘ Lₘₖ.
    let l_row = |i: usize| {
        let nb = grid.neighbours(i);
        std::iter::once((i, nb.len() as f64)).chain(nb.iter().map(|&k| (k as usize, -1.0)))
    };
    let mut q = Sparse {
        ptr: vec![0],
        col: Vec::new(),
        val: Vec::new(),
    };
    let mut row: Vec<(usize, f64)> = Vec::new();
    for i in 0..m {
        row.clear();
        for (mid, a) in l_row(i) {
            for (k, b) in l_row(mid) {
                row.push((k, a * b));
            }
        }
        row.sort_unstable_by_key(|e| e.0);
        let mut last = usize::MAX;
        for &(k, v) in &row {
            if k == last {
                *q.val.last_mut().expect("a previous entry") += v;
            } else {
                q.col.push(k as u32);
                q.val.push(v);
                last = k;
            }
        }
        q.ptr.push(q.col.len());
    }
    q
}

#[derive(Clone, Copy, PartialEq)]
enum State {
    Handle,
    Free,
    Lower,
    Upper,
}

/// One bone's weights on the active nodes, the iterations used and whether they converged.
/// `step` is called with the iterations done before each iteration; when it returns false the
/// solve stops with [`BbwError::Cancelled`].
fn solve_bone(
    q: &Sparse,
    handle: &[Option<u32>],
    joint: u32,
    settings: &BbwSettings,
    meter: &mut SolveMeter,
    step: &mut dyn FnMut(u32) -> bool,
) -> Result<(Vec<f64>, u32, bool), BbwError> {
    let failed = |e: &dyn std::fmt::Debug| BbwError::Solver {
        joint: joint as usize,
        message: format!("{e:?}"),
    };
    const TOL: f64 = 1e-9;
    let m = handle.len();
    let mut w: Vec<f64> = handle
        .iter()
        .map(|h| if *h == Some(joint) { 1.0 } else { 0.0 })
        .collect();
    let mut state: Vec<State> = handle
        .iter()
        .map(|h| {
            if h.is_some() {
                State::Handle
            } else {
                State::Free
            }
        })
        .collect();
    let mut slot = vec![usize::MAX; m];
    let mut iterations = 0;
    loop {
        if !step(iterations) {
            return Err(BbwError::Cancelled);
        }
        iterations += 1;
        // Solve Q_UU x_U = −Q_UK w_K on the unknowns U (free nodes off their bounds).
        let unknowns: Vec<usize> = (0..m).filter(|&i| state[i] == State::Free).collect();
        for (s, &i) in unknowns.iter().enumerate() {
            slot[i] = s;
        }
        if !unknowns.is_empty() {
            let mut triplets = Vec::with_capacity(unknowns.len() * 13);
            let mut rhs = Mat::<f64>::zeros(unknowns.len(), 1);
            for (r, &i) in unknowns.iter().enumerate() {
                let mut b = 0.0;
                for (k, v) in q.row(i) {
                    if state[k] == State::Free {
                        if slot[k] >= r {
                            triplets.push(Triplet::new(slot[k], r, v));
                        }
                    } else {
                        b -= v * w[k];
                    }
                }
                rhs[(r, 0)] = b;
            }
            let n = unknowns.len();
            meter.factorization(n)?;
            let matrix = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &triplets)
                .map_err(|e| failed(&e))?;
            let llt = matrix.sp_cholesky(Side::Lower).map_err(|e| failed(&e))?;
            let rhs_mut: MatMut<'_, f64> = rhs.as_mut();
            llt.solve_in_place(rhs_mut);
            for (r, &i) in unknowns.iter().enumerate() {
                w[i] = rhs[(r, 0)];
            }
        }
        for &i in &unknowns {
            slot[i] = usize::MAX;
        }
        if !settings.enforce_bounds {
            return Ok((w, iterations, true));
        }
        // Move violators onto their bounds; release bound nodes with the wrong multiplier sign.
        let mut changed = false;
        for i in 0..m {
            match state[i] {
                State::Handle => {}
                State::Free => {
                    if w[i] < -TOL {
                        state[i] = State::Lower;
                        w[i] = 0.0;
                        changed = true;
                    } else if w[i] > 1.0 + TOL {
                        state[i] = State::Upper;
                        w[i] = 1.0;
                        changed = true;
                    }
                }
                State::Lower | State::Upper => {
                    // The multiplier is the energy gradient (Q w)ᵢ: at the lower bound it must
                    // be ≥ 0, at the upper ≤ 0, or moving inwards would lower the energy.
                    let g: f64 = q.row(i).map(|(k, v)| v * w[k]).sum();
                    let wrong = if state[i] == State::Lower {
                        g < -TOL
                    } else {
                        g > TOL
                    };
                    if wrong {
                        state[i] = State::Free;
                        changed = true;
                    }
                }
            }
        }
        if !changed {
            return Ok((w, iterations, true));
        }
        if iterations >= settings.max_iterations {
            return Ok((w, iterations, false));
        }
    }
}

/// Jacobi sweeps that smooth the weights of the nodes outside the active set.
const EXTERIOR_SWEEPS: usize = 24;

/// The grid weights, inactive nodes taking the weights of the nearest active node (by a
/// breadth-first fill over the grid), then smoothed. [`GridWeights::new`] then prunes every node
/// to its four largest weights and renormalises: that pruned grid is the one weight field every
/// consumer skins with.
fn grid_weights(grid: &Grid, values: &[f64], joints: usize) -> Result<GridWeights, BbwError> {
    let total = grid.index.len();
    let mut source = vec![u32::MAX; total];
    let mut queue = std::collections::VecDeque::new();
    for (a, &g) in grid.active.iter().enumerate() {
        source[g] = a as u32;
        queue.push_back(g);
    }
    let mut around = Vec::with_capacity(6);
    while let Some(g) = queue.pop_front() {
        grid.grid_neighbours(g, &mut around);
        for &h in &around {
            if source[h] == u32::MAX {
                source[h] = source[g];
                queue.push_back(h);
            }
        }
    }
    let mut out: Vec<f64> = Vec::with_capacity(total * joints);
    for &a in &source {
        let a = a as usize;
        out.extend_from_slice(&values[a * joints..(a + 1) * joints]);
    }
    // Smooth the copied weights outside the active set by Jacobi sweeps of the 6-neighbour mean
    // (active nodes fixed): a harmonic-like extension without the copy's steps, so the skin's
    // Jacobian stays tame in the space around the shape that curved rays cross. Means of
    // partitions of unity in [0, 1] stay so.
    let inactive: Vec<usize> = (0..total).filter(|&g| grid.index[g] == u32::MAX).collect();
    let mut next = out.clone();
    for _ in 0..EXTERIOR_SWEEPS {
        for &g in &inactive {
            grid.grid_neighbours(g, &mut around);
            let k = 1.0 / around.len() as f64;
            for j in 0..joints {
                next[g * joints + j] = around.iter().map(|&h| out[h * joints + j]).sum::<f64>() * k;
            }
        }
        std::mem::swap(&mut out, &mut next);
    }
    let out: Vec<f32> = out.into_iter().map(|v| v as f32).collect();
    let max = grid.min
        + grid.cell
            * Vec3::new(
                (grid.n[0] - 1) as f32,
                (grid.n[1] - 1) as f32,
                (grid.n[2] - 1) as f32,
            );
    Ok(GridWeights::new(
        grid.min,
        max,
        grid.n.map(|n| n as u32),
        joints,
        out,
    )?)
}
