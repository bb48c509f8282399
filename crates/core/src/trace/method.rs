//! Every way `sinew render` can draw a scene, behind one entry point, so the CLI, the tests and
//! the evaluation compare like with like.
//!
//! `Undeformed` sphere-traces S and ignores the deformers (the cost floor). The curved-ray
//! methods (`Naive`, `SmallStep`, `Nlst`, `NlstPlus`) start from the deformed hull — subdivided
//! where its linearization error shows — and follow each ray through undeformed space. `Mesh`
//! ray-casts the deformed isosurface mesh; `GroundTruth` is the slow independent reference.

use super::ground_truth::{
    GroundTruthSettings, ground_truth_depth, ground_truth_twist_depth, newton_inverse,
};
use super::mesh::render_mesh;
use super::nlst::{CurveMethod, NlstSettings, render_curved};
use super::volume::{VolumeSettings, render_volume};
use super::{RenderControl, RenderJob, render};
use crate::brush::CsgOp;
use crate::camera::Camera;
use crate::deform::{Deformer, DeformerStack, SharedWeights, StackError};
use crate::hull::{
    Cancelled, HullError, HullSettings, SubdivisionCriterion, build_hull_cancellable,
    extract_isosurface_cancellable, subdivide,
};
use crate::image::Render;
use crate::ir::CompileError;
use crate::live::{CompiledScene, CpuTracer, HullStages, TraceError, Tracer, Viewport};
use crate::scene::RenderSettings;
use crate::scene::Scene;

/// A rendering method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Plain sphere tracing of the undeformed field (deformers and edits ignored).
    Undeformed,
    /// One Euler step per evaluation of S (the paper's failing baseline).
    Naive,
    /// `Naive` with each step scaled by `step_scale` (< 1: smaller, safer, costlier).
    SmallStep {
        /// Fraction of the safe step taken.
        step_scale: f32,
    },
    /// The deformed isosurface mesh at `resolution` cells along the longest axis, ray-cast.
    Mesh {
        /// Grid cells along the longest axis of the bounds.
        resolution: u32,
    },
    /// Non-linear sphere tracing with the given integrator settings.
    Nlst(NlstSettings),
    /// The slow reference: closed form for a single twist, dense marching with Newton inversion
    /// otherwise.
    GroundTruth,
    /// Volume mode: the density derived from S, divided by det J, integrated (emission and
    /// absorption) along the same curved rays.
    Volume(VolumeSettings),
}

impl Method {
    /// The name `sinew render --method` uses.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Undeformed => "undeformed",
            Method::Naive => "naive",
            Method::SmallStep { .. } => "small-step",
            Method::Mesh { .. } => "mesh",
            Method::Nlst(s) if s.newton_start && s.drift_correction => "nlst-plus",
            Method::Nlst(_) => "nlst",
            Method::GroundTruth => "ground-truth",
            Method::Volume(_) => "volume",
        }
    }
}

/// Settings shared by the curved-ray methods.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveOptions {
    /// Hull resolution and offset margin.
    pub hull: HullSettings,
    /// Subdivide hull triangles whose linearization error exceeds this many pixels (0: never).
    /// Off by default: with the Newton start refinement, subdividing changed no error on any
    /// benchmark scene (measured in `docs/nlst.md`), and off, a camera move rebuilds no hull.
    pub subdivision_px: f32,
    /// Most subdivision levels (each splits a triangle into up to four); at most
    /// [`MAX_SUBDIVISION_LEVELS`], which subdividing clamps to.
    pub subdivision_levels: u32,
    /// Whether the curved methods choose the hull's resolution from the deformed shape: `hull`'s
    /// resolution is then where they start, and a deformation that bends a thin part too far
    /// across one hull triangle doubles it until the deformed hull keeps its gap to the shape
    /// ([`crate::hull::enclosure_ratio`], up to [`crate::hull::MAX_AUTO_HULL_RESOLUTION`]). On by
    /// default; off where a resolution is asked for (`render.hull_resolution`, `--hull-res`).
    /// Volume mode keeps `hull`'s resolution.
    pub auto_hull_resolution: bool,
}

/// Most hull subdivision levels: each level can multiply a triangle by four, so this bounds the
/// hull for a view at 4⁶ = 4096 times the deformed hull's triangles where every triangle shows
/// its error.
pub const MAX_SUBDIVISION_LEVELS: u32 = 6;

impl Default for CurveOptions {
    fn default() -> Self {
        Self {
            hull: HullSettings::default(),
            subdivision_px: 0.0,
            subdivision_levels: 4,
            auto_hull_resolution: true,
        }
    }
}

impl CurveOptions {
    /// Whether hull triangles are subdivided for the view at all.
    pub fn subdivides(&self) -> bool {
        self.subdivision_px > 0.0 && self.subdivision_levels > 0
    }

    /// The default options with the scene's own hull resolution, when it sets one
    /// (`render.hull_resolution`, which turns the automatic choice off).
    pub fn for_scene(scene: &Scene) -> Self {
        let mut options = Self::default();
        if let Some(resolution) = scene.render.hull_resolution {
            options = options.with_hull_resolution(resolution);
        }
        options
    }

    /// These options with the hull built at exactly `resolution` cells (no automatic choice).
    pub fn with_hull_resolution(mut self, resolution: u32) -> Self {
        self.hull.resolution = resolution;
        self.auto_hull_resolution = false;
        self
    }
}

/// A render and what it cost beyond [`Render`]'s per-pixel counts.
#[derive(Debug, Clone)]
pub struct MethodRender {
    /// The image, depth, S evaluations and terminations.
    pub render: Render,
    /// The method that made it.
    pub method: Method,
    /// Evaluations of D and J by the primary traces.
    pub deformer_evals_total: u64,
    /// Hull triangles before subdivision (curved methods) or mesh triangles (`Mesh`).
    pub triangles_before_subdivision: u64,
    /// Hull triangles the rays started from (curved methods) or mesh triangles (`Mesh`).
    pub triangles: u64,
    /// Pixels whose traced path met a fold of the deformation (det J ≤ 0): fold-over failures
    /// and hits on folded space alike ([`Render::fold`]; curved methods).
    pub fold_over_pixels: u64,
    /// Pixels where the reference could not invert D (ground truth only).
    pub inverse_failures: u64,
    /// Per pixel linearization error E(p) of the start point in pixels (curved methods only).
    pub start_error: Option<Vec<f32>>,
}

/// Why a scene could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The brushes did not compile.
    #[error(transparent)]
    Compile(#[from] CompileError),
    /// The deformer stack could not be built (bad values, or a skin without weights).
    #[error(transparent)]
    Stack(#[from] StackError),
    /// The hull or mesh could not be built.
    #[error(transparent)]
    Hull(#[from] HullError),
    /// Tracing passed its work budget (see [`crate::trace::control::MAX_TRACE_WORK_PER_PIXEL`])
    /// and was stopped.
    #[error(
        "tracing passed its work budget of {} (for {pixels} pixels) and was stopped: rays are \
         taking too many steps through too costly a field. Lower `render.max_iterations` \
         (now {max_iterations}), raise `render.hit_threshold` (now {hit_threshold}), or use \
         fewer brushes or deformers (limits: docs/limits.md)",
        crate::hull::budget_count(*budget)
    )]
    TraceWork {
        /// The work allowed, in the units of [`crate::hull::point_cost`].
        budget: u64,
        /// Pixels the render traces.
        pixels: u64,
        /// The scene's `render.max_iterations`.
        max_iterations: u32,
        /// The scene's `render.hit_threshold`.
        hit_threshold: f32,
    },
}

/// Renders `scene` with `method`; `weights` holds one weight field per skin deformer, in order.
///
/// The one-shot form of the live path: it compiles the scene ([`CompiledScene`]), builds its hull
/// stages ([`HullStages`]) and traces the scene's own view with the [`CpuTracer`].
pub fn render_scene(
    scene: &Scene,
    method: Method,
    curve: &CurveOptions,
    weights: &[SharedWeights],
    progress: &(dyn Fn(u32) + Sync),
) -> Result<MethodRender, RenderError> {
    match render_scene_controlled(scene, method, curve, weights, &RenderControl::new(progress)) {
        Ok(render) => Ok(render),
        Err(TraceError::Render(e)) => Err(e),
        Err(other) => unreachable!("an uncancelled CPU render fails only to build: {other}"),
    }
}

/// [`render_scene`] reporting to (and cancelled by) `control`: a cancelled render returns
/// [`TraceError::Cancelled`], never a partial image.
pub fn render_scene_controlled(
    scene: &Scene,
    method: Method,
    curve: &CurveOptions,
    weights: &[SharedWeights],
    control: &RenderControl<'_>,
) -> Result<MethodRender, TraceError> {
    let compiled = CompiledScene::new(scene, weights)?;
    let mut hulls = HullStages::new(curve.clone());
    let view = Viewport::of_scene(scene, method);
    CpuTracer.trace(&compiled, &mut hulls, &view, control)
}

/// Traces `view` of `scene` with `view.method` on the CPU, taking hulls from `hulls` and
/// reporting to `control`; the body of [`CpuTracer`]. A cancelled render returns
/// [`TraceError::Cancelled`], never a partial image.
pub(crate) fn trace_on_cpu(
    scene: &CompiledScene,
    hulls: &mut HullStages,
    view: &Viewport,
    control: &RenderControl<'_>,
) -> Result<MethodRender, TraceError> {
    let traced = trace_within_budget(scene, hulls, view, control);
    if control.over_budget() {
        let (width, height) = view.traced_size();
        let settings = &scene.scene.render;
        return Err(RenderError::TraceWork {
            budget: control.work_budget(),
            pixels: u64::from(width) * u64::from(height),
            max_iterations: settings.max_iterations,
            hit_threshold: settings.hit_threshold,
        }
        .into());
    }
    traced
}

/// The body of [`trace_on_cpu`]: a render that passes its work budget stops as a cancelled one
/// does, and [`trace_on_cpu`] names why.
fn trace_within_budget(
    scene: &CompiledScene,
    hulls: &mut HullStages,
    view: &Viewport,
    control: &RenderControl<'_>,
) -> Result<MethodRender, TraceError> {
    let method = view.method;
    let (width, height) = view.traced_size();
    let job = RenderJob {
        program: &scene.program,
        camera: view.camera,
        light: scene.scene.light.clone(),
        settings: RenderSettings {
            width,
            height,
            ..scene.scene.render.clone()
        },
    };
    let stack = &scene.stack;
    let mut out = MethodRender {
        render: Render::new(0, 0),
        method,
        deformer_evals_total: 0,
        triangles_before_subdivision: 0,
        triangles: 0,
        fold_over_pixels: 0,
        inverse_failures: 0,
        start_error: None,
    };
    if control.cancelled() {
        return Err(TraceError::Cancelled);
    }
    match method {
        Method::Undeformed => out.render = render(&job, control),
        Method::Naive | Method::SmallStep { .. } | Method::Nlst(_) => {
            let curve_method = match method {
                // The same Newton-refined start point as nlst, so the comparison isolates how
                // each follows the curve.
                Method::Naive => CurveMethod::Naive {
                    step_scale: 1.0,
                    newton_start: true,
                },
                Method::SmallStep { step_scale } => CurveMethod::Naive {
                    step_scale,
                    newton_start: true,
                },
                Method::Nlst(settings) => CurveMethod::Nlst(settings),
                _ => unreachable!("matched above"),
            };
            let (hull, before) = hulls
                .curved_cancellable(scene, view, &|| control.cancelled())
                .map_err(hull_error)?;
            out.triangles_before_subdivision = before;
            let (render, stats) = render_curved(
                &job,
                scene.edits.as_ref(),
                stack,
                &hull,
                curve_method,
                control,
            );
            out.render = render;
            out.triangles = u64::from(stats.hull_triangles);
            out.deformer_evals_total = stats.deformer_evals_total;
            out.fold_over_pixels = u64::from(stats.fold_over_pixels);
            out.start_error = Some(stats.start_error);
        }
        Method::Volume(settings) => {
            let hull = hulls
                .volume_cancellable(scene, &settings, &|| control.cancelled())
                .map_err(hull_error)?;
            out.triangles = hull.triangle_count() as u64;
            out.triangles_before_subdivision = out.triangles;
            out.render = render_volume(&job, stack, &hull, &settings, control);
        }
        Method::Mesh { resolution } => {
            let (render, stats) =
                render_mesh(&job, stack, resolution).map_err(RenderError::from)?;
            out.render = render;
            out.triangles = stats.triangles as u64;
            out.triangles_before_subdivision = out.triangles;
        }
        Method::GroundTruth => {
            let settings = GroundTruthSettings::default();
            let truth = match scene.scene.deformers.as_slice() {
                [Deformer::Twist(twist)] => ground_truth_twist_depth(&job, twist, &settings),
                _ => ground_truth_depth(&job, stack, &newton_inverse(stack), &settings),
            };
            out.render = truth.render;
            out.inverse_failures = truth.inverse_failures;
        }
    }
    if control.cancelled() {
        return Err(TraceError::Cancelled);
    }
    Ok(out)
}

/// A hull error as a trace error: a cancelled build cancels the frame.
pub(crate) fn hull_error(error: HullError) -> TraceError {
    match error {
        HullError::Cancelled => TraceError::Cancelled,
        other => RenderError::from(other).into(),
    }
}

/// The undeformed hull of the curved-ray methods: the offset hull of `program`, grown by the
/// deformed-space edits' blend reach. [`HullStages::curved`] deforms it and subdivides it for the
/// view; the CPU and GPU tracers both draw that hull.
/// `cancelled` is asked while the grid is sampled ([`crate::hull::build_hull_cancellable`]).
pub fn undeformed_curved_hull(
    scene: &Scene,
    program: &crate::ir::Program,
    settings: &HullSettings,
    cancelled: Cancelled<'_>,
) -> Result<crate::hull::HullMesh, HullError> {
    let hull = build_hull_cancellable(program, settings, cancelled)?;
    let reach = edit_blend_reach(scene);
    if reach > 0.0 {
        // Outside a hull at offset δ + reach, S > 1.25·k for every smoothly unioned edit, so no
        // blend of an edit with the shape reaches past it: there the edits alone give the
        // surface (see `nlst::render_curved`).
        return extract_isosurface_cancellable(
            program,
            settings.resolution,
            hull.offset + reach,
            cancelled,
        );
    }
    Ok(hull)
}

/// `hull` (deformed by `stack`) subdivided where its linearization error exceeds
/// `curve.subdivision_px` pixels of a `size` image seen by `camera`; a copy when subdivision is
/// off. [`HullError::SubdivisionTooLarge`] when it would pass
/// [`crate::hull::MAX_SUBDIVIDED_TRIANGLES`].
pub fn subdivide_for_view(
    hull: &crate::hull::HullMesh,
    stack: &DeformerStack,
    camera: &Camera,
    size: (u32, u32),
    curve: &CurveOptions,
) -> Result<crate::hull::HullMesh, HullError> {
    if !curve.subdivides() {
        return Ok(hull.clone());
    }
    let levels = curve.subdivision_levels.min(MAX_SUBDIVISION_LEVELS);
    let criterion =
        SubdivisionCriterion::for_camera(camera, size.0, size.1, curve.subdivision_px, levels);
    let (mesh, report) = subdivide(hull, stack, &criterion);
    match report.over_budget {
        Some(triangles) => Err(HullError::SubdivisionTooLarge {
            triangles: triangles as u64,
            levels,
        }),
        None => Ok(mesh),
    }
}

/// The undeformed hull of volume mode: the hull of `program`, grown where needed so it holds the
/// density's whole support `S < edge/2` ([`VolumeSettings::fits_hull`]). [`HullStages::volume`]
/// deforms it (no subdivision).
pub fn undeformed_volume_hull(
    program: &crate::ir::Program,
    curve: &CurveOptions,
    settings: &VolumeSettings,
    cancelled: Cancelled<'_>,
) -> Result<crate::hull::HullMesh, HullError> {
    let hull = build_hull_cancellable(program, &curve.hull, cancelled)?;
    if !settings.fits_hull(&hull) {
        return extract_isosurface_cancellable(
            program,
            curve.hull.resolution,
            hull.offset.max(0.5 * settings.edge) * 1.05,
            cancelled,
        );
    }
    Ok(hull)
}

/// How far beyond the shape's surface a smooth union with a deformed-space edit can move the
/// combined surface: a quadratic smooth min of the shape's value a and an edit's b is zero with
/// b > 0 only where a < 1.25·k (it is at least min(a, b) − k/4 and equals b once a − b ≥ k).
/// Subtractions and intersections never add surface outside the shape.
fn edit_blend_reach(scene: &Scene) -> f32 {
    scene
        .deformed_brushes
        .iter()
        .filter(|b| b.op == CsgOp::Union)
        .map(|b| 1.25 * b.blend)
        .fold(0.0, f32::max)
}
