//! The per-frame uniform of the NLST pass and the per-pixel record it writes, in the layouts the
//! WGSL declares (`struct Frame`, `struct Pixel` in `nlst.wgsl`; checked by a layout test).
//!
//! Every number the kernel needs is derived here from the same scene data the CPU renderer reads
//! (`Camera::rays`, `RenderSettings`, `Light`, the programs' bounds and Lipschitz bounds), with the
//! same formulas, so both sides start from the same f32 values.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use sinew_core::image::Termination;
use sinew_core::ir::Program;
use sinew_core::live::Viewport;
use sinew_core::scene::{Light, RenderSettings};
use sinew_core::trace::method::Method;
use sinew_core::trace::nlst::NlstSettings;
use sinew_core::trace::refine;
use sinew_core::trace::volume::VolumeSettings;

use super::programs::PackedPrograms;
use crate::GpuError;

/// What the NLST pass traces: the kernel's form of a [`Method`] that runs on the GPU.
///
/// There is one method enum for both backends ([`Method`]); this is only its GPU encoding, and its
/// `METHOD_*` tags in WGSL are generated from [`KernelMethod::NAMES`] ([`method_prelude`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum KernelMethod {
    /// Non-linear sphere tracing from the hull (`nlst`, or `nlst-plus` with drift correction).
    Nlst(NlstSettings),
    /// One Euler step per evaluation of S, scaled by `step_scale` (`naive` at 1, `small-step`).
    Naive {
        /// Fraction of the safe step taken.
        step_scale: f32,
    },
    /// Plain sphere tracing of S from its bounds (deformers and edits ignored).
    Undeformed,
    /// Volume mode: the density ρ(x̂)/det J integrated along the curved rays.
    Volume(VolumeSettings),
}

impl KernelMethod {
    /// The WGSL names of the tags, in tag order.
    pub(crate) const NAMES: [&'static str; 4] = ["NLST", "NAIVE", "UNDEFORMED", "VOLUME"];

    /// The kernel form of `method`, or [`GpuError::CpuOnly`] for the methods only the CPU runs
    /// (`mesh`, `ground-truth`).
    pub(crate) fn new(method: Method) -> Result<Self, GpuError> {
        match method {
            Method::Undeformed => Ok(Self::Undeformed),
            Method::Nlst(settings) => Ok(Self::Nlst(settings)),
            Method::Naive => Ok(Self::Naive { step_scale: 1.0 }),
            Method::SmallStep { step_scale } => Ok(Self::Naive { step_scale }),
            Method::Volume(settings) => Ok(Self::Volume(settings)),
            Method::Mesh { .. } | Method::GroundTruth => Err(GpuError::CpuOnly(method.name())),
        }
    }

    /// The name of its `METHOD_*` constant.
    fn name(self) -> &'static str {
        match self {
            Self::Nlst(_) => "NLST",
            Self::Naive { .. } => "NAIVE",
            Self::Undeformed => "UNDEFORMED",
            Self::Volume(_) => "VOLUME",
        }
    }

    /// The `METHOD_*` tag the kernel switches on: the index of its name in [`Self::NAMES`].
    fn tag(self) -> u32 {
        let name = self.name();
        Self::NAMES
            .iter()
            .position(|n| *n == name)
            .expect("every kernel method is named") as u32
    }

    /// Whether the method starts from the hull (and so needs the raster pass).
    pub(crate) fn uses_hull(self) -> bool {
        !matches!(self, Self::Undeformed)
    }
}

/// The WGSL constants `METHOD_*`, generated from the kernel method table (one constant per GPU
/// method, numbered in table order), and the hit refinement's constants.
pub fn method_prelude() -> String {
    let mut out = String::from("// Generated from KernelMethod::NAMES; do not edit.\n");
    for (index, name) in KernelMethod::NAMES.iter().enumerate() {
        out.push_str(&format!("const METHOD_{name}: u32 = {index}u;\n"));
    }
    // The hit refinement's constants (`sinew_core::trace::refine`).
    out.push_str(&format!(
        "const REFINE_TOLERANCE: f32 = {:?};\nconst SECANT_REACH: f32 = {:?};\nconst MAX_REFINE_STEPS: u32 = {}u;\n",
        refine::REFINE_TOLERANCE,
        refine::SECANT_REACH,
        refine::MAX_REFINE_STEPS
    ));
    out
}

/// The NLST pass's uniform. Keep in sync with `struct Frame` in `nlst.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Frame {
    /// xyz: the eye.
    pub eye: [f32; 4],
    /// xyz: unit forward; w: tan(fov_y / 2).
    pub forward: [f32; 4],
    /// xyz: unit right; w: aspect.
    pub right: [f32; 4],
    /// xyz: unit up; w: the pixel angle.
    pub up: [f32; 4],
    /// Width, height, iteration budget, hull layers per kind.
    pub size: [u32; 4],
    /// Lipschitz bound of S, hit distance per unit t, max distance, scene size.
    pub trace: [f32; 4],
    /// RK tolerance, scaled Euler threshold, naive step scale, shading Lipschitz bound.
    pub integrator: [f32; 4],
    /// Most RK sub-steps, Newton start, drift correction, method tag.
    pub flags: [u32; 4],
    /// Instruction ranges of S and of the edits.
    pub programs: [u32; 4],
    /// Deformer layers, ambient occlusion, unused, unused.
    pub deform: [u32; 4],
    /// Lipschitz bound of the edits, the gap tracer's Lipschitz bound, unused, unused.
    pub edits: [f32; 4],
    /// Smallest corner of the edits' bounds.
    pub edit_min: [f32; 4],
    /// Largest corner of the edits' bounds.
    pub edit_max: [f32; 4],
    /// Smallest corner of S's bounds.
    pub bounds_min: [f32; 4],
    /// Largest corner of S's bounds.
    pub bounds_max: [f32; 4],
    /// xyz: direction to the light; w: intensity.
    pub light_dir: [f32; 4],
    /// xyz: light colour; w: shadow hardness.
    pub light_color: [f32; 4],
    /// xyz: sky colour.
    pub sky: [f32; 4],
    /// xyz: background at the horizon.
    pub horizon: [f32; 4],
    /// xyz: background at the zenith.
    pub zenith: [f32; 4],
}

/// One pixel as the NLST pass writes it. Keep in sync with `struct Pixel` in `nlst.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Pixel {
    /// rgb: linear colour; w: depth (negative where nothing was hit).
    pub color: [f32; 4],
    /// Primary S evaluations, shading S evaluations, termination index, deformer evaluations.
    pub counts: [u32; 4],
}

fn v4(v: Vec3, w: f32) -> [f32; 4] {
    [v.x, v.y, v.z, w]
}

/// The scene-size constant shading scales with, as the CPU renderers choose it.
pub(crate) fn scene_size(program: &Program) -> f32 {
    if program.bounds.is_finite() {
        program.bounds.size().length()
    } else {
        10.0
    }
}

impl Frame {
    /// The uniform for rendering `view` of a scene (compiled into `programs`, lit by `light`,
    /// traced within `settings`' limits at the view's traced size) with `method`, `deformers`
    /// layers and `hull_layers` hull layers per kind.
    pub(crate) fn new(
        view: &Viewport,
        settings: &RenderSettings,
        light: &Light,
        programs: &PackedPrograms,
        method: KernelMethod,
        deformers: u32,
        hull_layers: u32,
    ) -> Self {
        let (w, h) = view.traced_size();
        let camera = &view.camera;
        let rays = camera.rays(w, h);
        let [forward, right, up] = camera.frame();
        let tan_half = camera.tan_half_fov();
        let base = &programs.base;
        let size = scene_size(base);
        let edits = programs.edits.as_ref();
        let nlst = match method {
            KernelMethod::Nlst(s) => s,
            _ => NlstSettings::default(),
        };
        let step_scale = match method {
            KernelMethod::Naive { step_scale } => step_scale,
            _ => 1.0,
        };
        let (shade_lipschitz, gap_lipschitz) = match method {
            KernelMethod::Undeformed => (base.lipschitz, 1.0),
            _ => (
                base.lipschitz.max(edits.map_or(0.0, |p| p.lipschitz)),
                edits.map_or(1.0, |p| p.lipschitz.max(1e-6)),
            ),
        };
        let (edit_min, edit_max) = match edits {
            Some(p) => (p.bounds.min, p.bounds.max),
            None => (Vec3::ONE, Vec3::ZERO),
        };
        Self {
            eye: v4(camera.eye, 0.0),
            forward: v4(forward, tan_half),
            right: v4(right, w as f32 / h as f32),
            up: v4(up, rays.pixel_angle()),
            size: [w, h, settings.max_iterations, hull_layers],
            trace: [
                base.lipschitz,
                settings.hit_threshold * rays.pixel_angle(),
                settings.max_distance,
                size,
            ],
            integrator: [
                nlst.rk_tolerance_at(settings.hit_threshold),
                nlst.euler_below * base.bounds.size().length(),
                step_scale,
                shade_lipschitz,
            ],
            flags: [
                nlst.max_substeps,
                u32::from(!matches!(method, KernelMethod::Nlst(_)) || nlst.newton_start),
                u32::from(matches!(method, KernelMethod::Nlst(_)) && nlst.drift_correction),
                method.tag(),
            ],
            programs: [
                programs.base_range.start,
                programs.base_range.end,
                programs.edits_range.start,
                programs.edits_range.end,
            ],
            deform: [deformers, u32::from(light.ambient_occlusion), 0, 0],
            edits: [edits.map_or(0.0, |p| p.lipschitz), gap_lipschitz, 0.0, 0.0],
            edit_min: v4(edit_min, 0.0),
            edit_max: v4(edit_max, 0.0),
            bounds_min: v4(base.bounds.min, 0.0),
            bounds_max: v4(base.bounds.max, 0.0),
            light_dir: v4(light.direction, light.intensity),
            light_color: v4(light.color, light.shadow_hardness),
            sky: v4(light.sky_color, 0.0),
            horizon: v4(light.background_horizon, 0.0),
            zenith: v4(light.background_zenith, 0.0),
        }
    }
}

/// Bits of a pixel's termination word below the fold: `counts[2]` of a [`Pixel`] holds the
/// termination index in its low bits and, from this bit up, 0 or 1 + the stack index of the
/// deformer that folds space on the pixel's path ([`sinew_core::image::Render::fold`]).
pub const FOLD_SHIFT: u32 = 8;

/// A pixel's termination word split into the termination and the fold ([`FOLD_SHIFT`]).
pub fn split_termination(word: u32) -> (Termination, Option<u32>) {
    let termination = *Termination::ALL
        .get((word & ((1 << FOLD_SHIFT) - 1)) as usize)
        .unwrap_or(&Termination::MaxIterations);
    let fold = (word >> FOLD_SHIFT).checked_sub(1);
    (termination, fold)
}

/// The WGSL constants for the termination reasons, `const TERM_<NAME>: u32 = <index>u;`, indices
/// into [`Termination::ALL`] (generated, so the kernel never restates the table), and
/// `FOLD_SHIFT`.
pub fn termination_prelude() -> String {
    let mut out = String::from("// Generated from Termination::ALL; do not edit.\n");
    for (index, termination) in Termination::ALL.iter().enumerate() {
        out.push_str(&format!(
            "const TERM_{}: u32 = {index}u;\n",
            termination_name(*termination)
        ));
    }
    out.push_str(&format!("const FOLD_SHIFT: u32 = {FOLD_SHIFT}u;\n"));
    out
}

/// The WGSL name of a termination reason.
pub fn termination_name(termination: Termination) -> &'static str {
    match termination {
        Termination::Hit => "HIT",
        Termination::Miss => "MISS",
        Termination::MaxIterations => "MAX_ITERATIONS",
        Termination::FoldOver => "FOLD_OVER",
        Termination::NewtonFailure => "NEWTON_FAILURE",
    }
}

/// What the trace pass hands the shading pass per pixel. Keep in sync with `struct Hit` in
/// `nlst.wgsl`; it is as large as a [`Pixel`], so both buffers have the same size.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Hit {
    /// xyz: the undeformed hit point; w: t (negative where nothing was hit).
    pub point: [f32; 4],
    /// Termination index, S evaluations, deformer evaluations, and the fold: 0, or 1 + the
    /// stack index of the deformer that folds space on the pixel's path.
    pub state: [u32; 4],
}
