//! CPU interpreter of a [`Program`]: distances, colours and gradients.
//!
//! The interpreter runs `N` points in lock step (lanes), so one source serves single points
//! (`N = 1`), the four samples of a gradient (`N = 4`) and batches. Gradients are central
//! differences on a tetrahedron of four samples (the four lanes of one run), documented at
//! [`Evaluator::gradient`].

use crate::brush::{
    box_distance, capsule_distance, cone_distance, cylinder_distance, ellipsoid_distance,
    rounded_box_distance, sphere_distance, torus_distance,
};
use crate::ir::{Op, Program};
use crate::trace::control::RenderControl;
use glam::{Mat3, Vec3};

/// Work an evaluator runs between charges to its [`RenderControl`]: about 2 ms, so the atomic
/// the render's rows share is touched rarely and a render stops within that of its budget.
const CHARGE_EVERY: u64 = 1 << 20;

/// Reusable stacks for evaluating one program on `N` points at a time.
pub struct Evaluator<'a, const N: usize> {
    program: &'a Program,
    points: Vec<[Vec3; N]>,
    scales: Vec<[f32; N]>,
    dists: Vec<[f32; N]>,
    colors: Vec<[Vec3; N]>,
    /// Number of lane-evaluations run so far (a run of `N` lanes counts `N`).
    pub evaluations: u64,
    /// Work run so far in the units of [`crate::hull::point_cost`]: instructions run times
    /// lanes, a brush skipped as far not counted, noise octaves counted as they run, plus the
    /// fixed charge a run of a metered evaluator ([`Evaluator::metered`]).
    pub work: u64,
    input: ([f32; N], [Vec3; N]),
    meter: Option<Meter<'a>>,
}

/// The render a metered evaluator charges its work to.
struct Meter<'a> {
    control: &'a RenderControl<'a>,
    /// Work charged for each run on top of the instructions (the tracer's step around it).
    per_run: u64,
    /// Of [`Evaluator::work`], what has been charged.
    charged: u64,
    /// Whether the render has passed its budget: every run then answers distance 0.
    exhausted: bool,
}

/// The four tetrahedron directions of the gradient stencil.
const TETRAHEDRON: [Vec3; 4] = [
    Vec3::new(1.0, -1.0, -1.0),
    Vec3::new(-1.0, -1.0, 1.0),
    Vec3::new(-1.0, 1.0, -1.0),
    Vec3::new(1.0, 1.0, 1.0),
];

impl Program {
    /// An evaluator of this program on `N` lanes.
    pub fn evaluator<const N: usize>(&self) -> Evaluator<'_, N> {
        Evaluator {
            program: self,
            points: vec![[Vec3::ZERO; N]; self.point_depth.max(1)],
            scales: vec![[1.0; N]; self.point_depth.max(1)],
            dists: vec![[0.0; N]; self.value_depth.max(1)],
            colors: vec![[Vec3::ZERO; N]; self.value_depth.max(1)],
            evaluations: 0,
            work: 0,
            input: ([f32::INFINITY; N], [Vec3::ZERO; N]),
            meter: None,
        }
    }

    /// Distance at one point (allocates an evaluator: for loops, keep one with [`Program::evaluator`]).
    pub fn distance(&self, p: Vec3) -> f32 {
        self.evaluator::<1>().distance(p)
    }

    /// Distance and colour at one point (allocates an evaluator).
    pub fn distance_color(&self, p: Vec3) -> (f32, Vec3) {
        self.evaluator::<1>().distance_color(p)
    }
}

impl<'a, const N: usize> Evaluator<'a, N> {
    /// The same evaluator charging its work, and `per_run` more for each run (the tracer's
    /// step around it), to `control` as it goes. Once the render has passed its budget every
    /// run answers distance 0, so whatever marches the field stops at its next step; the
    /// tracer then drops the image and reports the budget ([`RenderControl::over_budget`]).
    pub(crate) fn metered<'b>(
        self,
        control: &'b RenderControl<'b>,
        per_run: u64,
    ) -> Evaluator<'b, N>
    where
        'a: 'b,
    {
        Evaluator {
            meter: Some(Meter {
                control,
                per_run,
                charged: self.work,
                exhausted: false,
            }),
            ..self
        }
    }

    /// Charges the work not charged yet; a tracer calls it when its row ends.
    pub(crate) fn charge_rest(&mut self) {
        if let Some(meter) = &mut self.meter {
            let rest = self.work - meter.charged;
            meter.charged = self.work;
            meter.exhausted |= !meter.control.charge(rest);
        }
    }
}

impl<const N: usize> Evaluator<'_, N> {
    /// Sets the value and colour [`Op::Input`] pushes (per lane) in the following runs.
    pub fn set_input(&mut self, distances: [f32; N], colors: [Vec3; N]) {
        self.input = (distances, colors);
    }

    /// Distances and (when `COLOR`) colours at `N` points.
    pub fn run<const COLOR: bool>(&mut self, input: [Vec3; N]) -> ([f32; N], [Vec3; N]) {
        let program = self.program;
        let consts = program.consts.as_slice();
        let mut p = input;
        let mut scale = [1.0f32; N];
        let mut pd = 0usize;
        let mut vd = 0usize;
        self.evaluations += N as u64;

        let instrs = program.instrs.as_slice();
        // Every instruction, less those a skip jumps over (subtracted there).
        self.work += (instrs.len() * N) as u64;
        if let Some(meter) = &mut self.meter {
            self.work += meter.per_run;
            if self.work - meter.charged >= CHARGE_EVERY {
                let new = self.work - meter.charged;
                meter.charged = self.work;
                meter.exhausted |= !meter.control.charge(new);
            }
            if meter.exhausted {
                return ([0.0; N], [Vec3::ZERO; N]);
            }
        }
        let mut pc = 0;
        while pc < instrs.len() {
            let ins = instrs[pc];
            pc += 1;
            let k = &consts[ins.offset as usize..];
            let color = || Vec3::new(k[0], k[1], k[2]);
            macro_rules! push_primitive {
                ($f:expr) => {{
                    let f = $f;
                    let out = &mut self.dists[vd];
                    for l in 0..N {
                        out[l] = f(p[l]) * scale[l];
                    }
                    if COLOR {
                        self.colors[vd] = [color(); N];
                    }
                    vd += 1;
                }};
            }
            macro_rules! binary {
                ($f:expr) => {{
                    vd -= 1;
                    let f = $f;
                    let (lower, upper) = self.dists.split_at_mut(vd);
                    let (a, b) = (&mut lower[vd - 1], &upper[0]);
                    let (ca, cb) = if COLOR {
                        let (cl, cu) = self.colors.split_at_mut(vd);
                        (Some(&mut cl[vd - 1]), Some(&cu[0]))
                    } else {
                        (None, None)
                    };
                    // `f` returns the distance and the weight of `a`'s colour.
                    let mut wa = [0.0f32; N];
                    for l in 0..N {
                        let (d, w) = f(a[l], b[l]);
                        a[l] = d;
                        wa[l] = w;
                    }
                    if let (Some(ca), Some(cb)) = (ca, cb) {
                        for l in 0..N {
                            ca[l] = cb[l].lerp(ca[l], wa[l]);
                        }
                    }
                }};
            }
            match ins.op {
                Op::PushTransform => {
                    let m = Mat3::from_cols_slice(&k[0..9]);
                    let t = Vec3::new(k[9], k[10], k[11]);
                    let s = k[12];
                    self.points[pd] = p;
                    self.scales[pd] = scale;
                    pd += 1;
                    for l in 0..N {
                        p[l] = m * (p[l] - t);
                        scale[l] *= s;
                    }
                }
                Op::PopPoint => {
                    pd -= 1;
                    p = self.points[pd];
                    scale = self.scales[pd];
                }
                Op::RepeatBegin => {
                    let period = Vec3::new(k[0], k[1], k[2]);
                    let count = Vec3::new(k[3], k[4], k[5]);
                    let gap = k[6];
                    let all_center = Vec3::new(k[7], k[8], k[9]);
                    let all_half = Vec3::new(k[10], k[11], k[12]);
                    self.points[pd] = p;
                    self.scales[pd] = scale;
                    pd += 1;
                    let out = &mut self.dists[vd];
                    for l in 0..N {
                        let cell = (p[l] / period).round().clamp(-count, count);
                        let q = p[l] - period * cell;
                        let mut bound = f32::INFINITY;
                        for axis in 0..3 {
                            let half = period[axis] * 0.5;
                            if cell[axis] < count[axis] {
                                bound = bound.min(half - q[axis]);
                            }
                            if cell[axis] > -count[axis] {
                                bound = bound.min(q[axis] + half);
                            }
                        }
                        // Every copy lies in the box of all copies, so the distance to that box
                        // bounds the distance to the other copies too.
                        let to_all = box_distance(p[l] - all_center, all_half).max(0.0);
                        out[l] = (bound + gap).max(to_all) * scale[l];
                        p[l] = q;
                    }
                    vd += 1;
                }
                Op::RepeatEnd => {
                    pd -= 1;
                    p = self.points[pd];
                    scale = self.scales[pd];
                    vd -= 1;
                    let d = self.dists[vd];
                    let bound = &mut self.dists[vd - 1];
                    for l in 0..N {
                        bound[l] = d[l].min(bound[l]);
                    }
                    if COLOR {
                        self.colors[vd - 1] = self.colors[vd];
                    }
                }
                Op::Sphere => push_primitive!(|q: Vec3| sphere_distance(q, k[3])),
                Op::Box => push_primitive!(|q: Vec3| box_distance(q, Vec3::new(k[3], k[4], k[5]))),
                Op::RoundedBox => push_primitive!(|q: Vec3| rounded_box_distance(
                    q,
                    Vec3::new(k[3], k[4], k[5]),
                    k[6]
                )),
                Op::Capsule => push_primitive!(|q: Vec3| capsule_distance(
                    q,
                    Vec3::new(k[3], k[4], k[5]),
                    Vec3::new(k[6], k[7], k[8]),
                    k[9]
                )),
                Op::Cylinder => push_primitive!(|q: Vec3| cylinder_distance(q, k[3], k[4])),
                Op::Cone => push_primitive!(|q: Vec3| cone_distance(q, k[3], k[4], k[5])),
                Op::Torus => push_primitive!(|q: Vec3| torus_distance(q, k[3], k[4])),
                Op::Ellipsoid => {
                    push_primitive!(|q: Vec3| ellipsoid_distance(q, Vec3::new(k[3], k[4], k[5])))
                }
                Op::Plane => push_primitive!(|q: Vec3| q.y),
                Op::Union => binary!(|a: f32, b: f32| if a <= b { (a, 1.0) } else { (b, 0.0) }),
                Op::Intersect => binary!(|a: f32, b: f32| if a >= b { (a, 1.0) } else { (b, 0.0) }),
                Op::Subtract => {
                    binary!(|a: f32, b: f32| if a >= -b { (a, 1.0) } else { (-b, 0.0) })
                }
                Op::SmoothUnion => {
                    let kk = k[0];
                    binary!(|a: f32, b: f32| {
                        let h = (0.5 + 0.5 * (b - a) / kk).clamp(0.0, 1.0);
                        (b + (a - b) * h - kk * h * (1.0 - h), h)
                    })
                }
                Op::SmoothIntersect => {
                    let kk = k[0];
                    binary!(|a: f32, b: f32| {
                        let h = (0.5 - 0.5 * (b - a) / kk).clamp(0.0, 1.0);
                        (b + (a - b) * h + kk * h * (1.0 - h), h)
                    })
                }
                Op::SmoothSubtract => {
                    let kk = k[0];
                    binary!(|a: f32, b: f32| {
                        let nb = -b;
                        let h = (0.5 - 0.5 * (nb - a) / kk).clamp(0.0, 1.0);
                        (nb + (a - nb) * h + kk * h * (1.0 - h), h)
                    })
                }
                Op::Displace => {
                    let octaves = k[0] as usize;
                    self.work += crate::hull::OCTAVE_COST * (octaves * N) as u64;
                    let out = &mut self.dists[vd - 1];
                    for o in 0..octaves {
                        let c = &k[1 + 14 * o..];
                        let amplitude = c[0];
                        let frequency = c[1];
                        let rotation = Mat3::from_cols_slice(&c[2..11]);
                        let phase = Vec3::new(c[11], c[12], c[13]);
                        for l in 0..N {
                            let q = rotation * p[l] * frequency + phase;
                            out[l] += amplitude * q.x.sin() * q.y.sin() * q.z.sin();
                        }
                    }
                }
                Op::SkipIfFar => {
                    let center = Vec3::new(k[0], k[1], k[2]);
                    let half = Vec3::new(k[3], k[4], k[5]);
                    let (slope, kk, subtract) = (k[6], k[7], k[8] != 0.0);
                    let acc = &self.dists[vd - 1];
                    let far = (0..N).all(|l| {
                        let d = box_distance(p[l] - center, half);
                        let needed = if subtract { kk - acc[l] } else { acc[l] + kk };
                        d > 0.0 && slope * d >= needed
                    });
                    if far {
                        let to = k[9] as usize;
                        self.work -= (to.saturating_sub(pc) * N) as u64;
                        pc = to;
                    }
                }
                Op::Input => {
                    self.dists[vd] = self.input.0;
                    if COLOR {
                        self.colors[vd] = self.input.1;
                    }
                    vd += 1;
                }
                Op::Shell => {
                    let out = &mut self.dists[vd - 1];
                    for d in out.iter_mut() {
                        *d = d.abs() - k[0];
                    }
                }
            }
        }
        debug_assert_eq!(vd, 1, "a program leaves exactly one value");
        (self.dists[0], self.colors[0])
    }

    /// Distances at `N` points.
    #[inline]
    pub fn distances(&mut self, points: [Vec3; N]) -> [f32; N] {
        self.run::<false>(points).0
    }
}

impl Evaluator<'_, 1> {
    /// Distance at `p`.
    #[inline]
    pub fn distance(&mut self, p: Vec3) -> f32 {
        self.run::<false>([p]).0[0]
    }

    /// Distance and colour at `p`.
    #[inline]
    pub fn distance_color(&mut self, p: Vec3) -> (f32, Vec3) {
        let (d, c) = self.run::<true>([p]);
        (d[0], c[0])
    }
}

impl Evaluator<'_, 4> {
    /// Gradient of the field at `p` by central differences on a tetrahedron of step `h`.
    ///
    /// `Σᵢ eᵢ S(p + h eᵢ) / (4h)` over the four corners `eᵢ` of a tetrahedron inscribed in the
    /// cube [−1, 1]³ equals ∇S(p) up to O(h²); one run of four lanes evaluates all four samples.
    pub fn gradient(&mut self, p: Vec3, h: f32) -> Vec3 {
        let d = self.distances(TETRAHEDRON.map(|e| p + e * h));
        (0..4).fold(Vec3::ZERO, |g, i| g + TETRAHEDRON[i] * d[i]) / (4.0 * h)
    }
}

/// Batch evaluation of any number of points, `LANES` at a time.
///
/// Points are evaluated in Morton (Z-curve) order over their bounding box, so the lanes of one run
/// lie near each other and a far brush is skipped for all of them at once ([`Op::SkipIfFar`] needs
/// every lane far); results are written back in the caller's order.
pub fn distances_batch(program: &Program, points: &[Vec3], out: &mut [f32]) {
    const LANES: usize = 64;
    let (lo, hi) = points
        .iter()
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), p| {
            (a.min(*p), b.max(*p))
        });
    let extent = (hi - lo).max(Vec3::splat(1e-20));
    let mut order: Vec<(u32, u32)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            (
                morton(((*p - lo) / extent).clamp(Vec3::ZERO, Vec3::ONE)),
                i as u32,
            )
        })
        .collect();
    order.sort_unstable();
    let mut eval = program.evaluator::<LANES>();
    let mut chunks = order.chunks_exact(LANES);
    for chunk in &mut chunks {
        let arr: [Vec3; LANES] = std::array::from_fn(|i| points[chunk[i].1 as usize]);
        for (d, (_, i)) in eval.distances(arr).iter().zip(chunk) {
            out[*i as usize] = *d;
        }
    }
    let mut single = program.evaluator::<1>();
    for (_, i) in chunks.remainder() {
        out[*i as usize] = single.distance(points[*i as usize]);
    }
}

/// The 30-bit Morton code of a point in the unit cube (10 bits per axis, interleaved).
fn morton(p: Vec3) -> u32 {
    fn spread(v: f32) -> u32 {
        let mut x = (v * 1023.0) as u32 & 0x3ff;
        x = (x | (x << 16)) & 0x030000ff;
        x = (x | (x << 8)) & 0x0300f00f;
        x = (x | (x << 4)) & 0x030c30c3;
        (x | (x << 2)) & 0x09249249
    }
    spread(p.x) | (spread(p.y) << 1) | (spread(p.z) << 2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    #[test]
    fn work_counts_the_instructions_run_and_not_those_a_far_brush_skips() {
        use crate::brush::{Brush, Shape};
        let sphere = |x: f32| {
            let mut brush = Brush::new(Shape::Sphere { radius: 1.0 });
            brush.transform.translation = Vec3::new(x, 0.0, 0.0);
            brush
        };
        let compile = |brushes: &[Brush]| {
            crate::ir::compile_brushes(brushes, &crate::validate::FieldPath::root()).unwrap()
        };
        // Twenty spheres in one place: none is ever far, every instruction runs.
        let stacked = compile(&vec![sphere(0.0); 20]);
        let mut e = stacked.evaluator::<1>();
        e.distance(Vec3::new(0.5, 0.0, 0.0));
        assert_eq!(e.work, crate::hull::point_cost(&stacked));
        // Twenty in a row 10 apart: beside the first, the other nineteen are far and cost their
        // skip test only.
        let row = compile(&(0..20).map(|i| sphere(10.0 * i as f32)).collect::<Vec<_>>());
        let full = crate::hull::point_cost(&row);
        let mut e = row.evaluator::<1>();
        e.distance(Vec3::new(-1.5, 0.0, 0.0));
        assert!(e.work < full / 2, "{} of {full}", e.work);
        // Four lanes run the program once for all four points: four times the work.
        let mut e4 = stacked.evaluator::<4>();
        e4.distances([Vec3::new(0.5, 0.0, 0.0); 4]);
        assert_eq!(e4.work, 4 * crate::hull::point_cost(&stacked));
    }

    #[test]
    fn batch_in_morton_order_returns_values_in_the_callers_order() {
        let program = Scene::default_scene().compile().unwrap();
        let points: Vec<Vec3> = (0..1000)
            .map(|i| {
                let f = i as f32;
                Vec3::new(
                    (f * 0.731).sin() * 3.0,
                    (f * 0.377).cos() + 1.0,
                    (f * 0.193).sin(),
                )
            })
            .collect();
        let mut out = vec![0.0; points.len()];
        distances_batch(&program, &points, &mut out);
        let mut single = program.evaluator::<1>();
        for (p, d) in points.iter().zip(&out) {
            let want = single.distance(*p);
            // Lanes may skip a far brush together where a single point would not: identical up
            // to rounding of the smooth joins.
            assert!(
                (d - want).abs() <= 1e-5 * (1.0 + want.abs()),
                "at {p}: {d} vs {want}"
            );
        }
    }
}
