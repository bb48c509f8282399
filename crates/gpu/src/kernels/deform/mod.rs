//! The deformer stack kernel: position and chain-rule Jacobian of a list of
//! [`Deformer`]s at many points, matched to `sinew_core::deform::DeformerStack::eval`.
//!
//! A stack is uploaded as plain data ([`GpuDeformStack`]): one [`GpuLayer`] header per deformer
//! (a [`DeformKind`] tag and an offset) and one `f32` parameter buffer. Everything the CPU code
//! derives from the authored numbers before it touches a point (unit axes, the bend frame, the
//! Kelvinlet falloff radii and weights, β, the normalisation and gain, the FFD box size) is
//! computed here, on the CPU, with the same f32 operations as `sinew_core`, so both sides start
//! from the same numbers. `deform.wgsl` then mirrors each kind's `Deform::eval` operation for
//! operation, and composes the layers in order (`deformers[0]` first).
//!
//! A skin uploads each joint's motion (matrix, translation and dual quaternion, as
//! `SkinDeformer` computes them) and its weight grid's (at most four) weights per node, packed by
//! `GridWeights::top4` bit for bit; the kernel samples them trilinearly, as `GridWeights` does
//! on the CPU, so both skin with the same field.
//! Skins therefore need their weight fields ([`DeformEncoding::with_weights`]), and those must be
//! grids.

#[cfg(test)]
mod tests;

use crate::compute::{
    buffer_with, compute_pipelines, dispatch_and_read, storage_entry, uniform_entry,
};
use crate::context::{GpuContext, GpuError};
use bytemuck::{Pod, Zeroable};
use glam::{Mat3, Vec3};
use sinew_core::deform::{Bend, Deformer};
use sinew_core::deform::{
    DeformerStack, Falloff, Ffd, Kelvinlet, KelvinletBrush, Normalization, SharedWeights, Skin,
    SkinDeformer, SkinMode, Twist, WeightField,
};
use std::fmt::Write as _;
use wgpu::util::DeviceExt;

/// The deformer kinds' WGSL and `stack_eval`, shared by every kernel that deforms points.
pub const DEFORM_LIB_WGSL: &str = include_str!("deform_lib.wgsl");

/// The deform kernel's entry point and bindings, without the library and prelude.
pub const DEFORM_WGSL: &str = include_str!("deform.wgsl");

/// Invocations per workgroup; keep in sync with `@workgroup_size` in `deform.wgsl`.
const WORKGROUP_SIZE: u32 = 64;

/// `vec4`s written per point: the position, then the Jacobian's three columns.
const RESULT_VEC4S: u64 = 4;

/// What one layer of a [`GpuDeformStack`] computes. The WGSL `DEFORM_<NAME>` constants are
/// generated from [`DeformKind::ALL`] ([`prelude`]), so this is the only table of tags.
///
/// Kelvinlets get one tag per brush; their falloff is data (radii and weights).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DeformKind {
    /// Barr's twist ([`Twist`]).
    Twist = 0,
    /// Barr's bend ([`Bend`]).
    Bend = 1,
    /// Kelvinlet grab brush.
    KelvinletGrab = 2,
    /// Kelvinlet twist brush (its closed-form time-one flow).
    KelvinletTwist = 3,
    /// Kelvinlet scale brush.
    KelvinletScale = 4,
    /// Kelvinlet pinch brush.
    KelvinletPinch = 5,
    /// Cubic free-form deformation ([`Ffd`]), Bernstein or clamped B-spline per axis.
    Ffd = 6,
    /// Skinning over a skeleton (LBS or DQS) with each weight-grid node's (at most four) weights.
    Skin = 7,
}

impl DeformKind {
    /// Every kind with its WGSL name (`DEFORM_<NAME>`).
    pub const ALL: [(&'static str, DeformKind); 8] = [
        ("TWIST", DeformKind::Twist),
        ("BEND", DeformKind::Bend),
        ("KELVINLET_GRAB", DeformKind::KelvinletGrab),
        ("KELVINLET_TWIST", DeformKind::KelvinletTwist),
        ("KELVINLET_SCALE", DeformKind::KelvinletScale),
        ("KELVINLET_PINCH", DeformKind::KelvinletPinch),
        ("FFD", DeformKind::Ffd),
        ("SKIN", DeformKind::Skin),
    ];

    /// The kind a deformer is uploaded as.
    pub fn of(deformer: &Deformer) -> Self {
        match deformer {
            Deformer::Twist(_) => Self::Twist,
            Deformer::Bend(_) => Self::Bend,
            Deformer::Kelvinlet(k) => match k.brush {
                KelvinletBrush::Grab { .. } => Self::KelvinletGrab,
                KelvinletBrush::Twist { .. } => Self::KelvinletTwist,
                KelvinletBrush::Scale { .. } => Self::KelvinletScale,
                KelvinletBrush::Pinch { .. } => Self::KelvinletPinch,
            },
            Deformer::Ffd(_) => Self::Ffd,
            Deformer::Skin(_) => Self::Skin,
        }
    }
}

/// The WGSL constants the deform kernel starts with: `const DEFORM_<NAME>: u32 = <n>u;` for each
/// entry of [`DeformKind::ALL`].
pub fn prelude() -> String {
    let mut out = String::from("// Generated from DeformKind::ALL; do not edit.\n");
    for (name, kind) in DeformKind::ALL {
        let _ = writeln!(out, "const DEFORM_{name}: u32 = {}u;", kind as u32);
    }
    out
}

/// The assembled kernel source: the kind prelude, `deform_lib.wgsl`, `deform.wgsl`.
pub fn source() -> String {
    let mut out = prelude();
    for part in [DEFORM_LIB_WGSL, DEFORM_WGSL] {
        out.push('\n');
        out.push_str(part);
    }
    out
}

/// One layer's header. Keep in sync with `struct Layer` in `deform.wgsl` (checked by a layout
/// test).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct GpuLayer {
    /// The kind tag, `DeformKind as u32` (the WGSL `DEFORM_*` constants).
    pub kind: u32,
    /// Index of the layer's first parameter in the parameter buffer.
    pub offset: u32,
}

/// Per-dispatch parameters. Keep in sync with `struct DeformParams` in `deform.wgsl` (checked by
/// a layout test).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct DeformParams {
    /// Number of points.
    pub point_count: u32,
    /// Number of layers.
    pub layer_count: u32,
    /// Padding to 16 bytes.
    pub pad0: u32,
    /// Padding to 16 bytes.
    pub pad1: u32,
}

/// A deformer list flattened to headers and parameters, before upload.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DeformEncoding {
    /// One header per deformer, in list order.
    pub layers: Vec<GpuLayer>,
    /// The parameters every header points into (integers stored as their bits).
    pub data: Vec<f32>,
}

fn push_vec(data: &mut Vec<f32>, v: Vec3) {
    data.extend_from_slice(&v.to_array());
}

fn push_u32(data: &mut Vec<f32>, n: u32) {
    data.push(f32::from_bits(n));
}

/// Twist: origin, unit axis, rate.
fn encode_twist(d: &Twist, data: &mut Vec<f32>) {
    push_vec(data, d.origin);
    push_vec(data, d.axis.normalize());
    data.push(d.rate);
}

/// Bend: origin, frame columns (as `Bend::frame`), rate, range.
fn encode_bend(d: &Bend, data: &mut Vec<f32>) {
    let y = d.axis.normalize();
    let z = (d.towards - y * d.towards.dot(y)).normalize();
    push_vec(data, d.origin);
    push_vec(data, y.cross(z));
    push_vec(data, y);
    push_vec(data, z);
    data.extend_from_slice(&[d.rate, d.range[0], d.range[1]]);
}

/// The falloff radii, weights and count, as `Kelvinlet::scales`.
fn kelvinlet_scales(d: &Kelvinlet) -> ([f32; 3], [f32; 3], usize) {
    let e1 = d.radius;
    match d.falloff {
        Falloff::Single => ([e1, 0.0, 0.0], [1.0, 0.0, 0.0], 1),
        Falloff::BiScale { outer_radius } => ([e1, outer_radius, 0.0], [1.0, -1.0, 0.0], 2),
        Falloff::TriScale {
            middle_radius: e2,
            outer_radius: e3,
        } => {
            let (s1, s2, s3) = (e1 * e1, e2 * e2, e3 * e3);
            (
                [e1, e2, e3],
                [1.0, -(s3 - s1) / (s3 - s2), (s2 - s1) / (s3 - s2)],
                3,
            )
        }
    }
}

/// Kelvinlet: centre, scale count, radii, weights, β, 1 / normalisation, then the amount times the
/// gain (see `deform.wgsl`). The constants follow `Kelvinlet::{beta, profile, gain}`.
fn encode_kelvinlet(d: &Kelvinlet, data: &mut Vec<f32>) {
    let (radius, weight, count) = kelvinlet_scales(d);
    let sum =
        |f: &dyn Fn(f32) -> f32| -> f32 { (0..count).map(|i| weight[i] * f(radius[i])).sum() };
    let beta = 0.25 / (1.0 - d.poisson_ratio);
    let twist = sum(&|e| 2.5 / (e * e * e));
    let norm = match d.brush {
        KelvinletBrush::Grab { .. } => sum(&|e| (1.5 - beta) / e),
        KelvinletBrush::Twist { .. } | KelvinletBrush::Scale { .. } => twist,
        KelvinletBrush::Pinch { .. } => sum(&|e| (2.0 * beta - 2.5) / (e * e * e)),
    };
    let gain = if d.normalization == Normalization::Centre {
        1.0
    } else {
        let a = 1.0 / (4.0 * std::f32::consts::PI * d.shear_modulus);
        match d.brush {
            KelvinletBrush::Grab { .. } => a * sum(&|e| (1.5 - beta) / e),
            KelvinletBrush::Twist { .. } => -a * twist,
            KelvinletBrush::Scale { .. } => a * (2.0 * beta - 1.0) * twist,
            KelvinletBrush::Pinch { .. } => a * sum(&|e| (2.0 * beta - 2.5) / (e * e * e)),
        }
    };
    push_vec(data, d.centre);
    push_u32(data, count as u32);
    data.extend_from_slice(&radius);
    data.extend_from_slice(&weight);
    data.extend_from_slice(&[beta, 1.0 / norm]);
    match d.brush {
        KelvinletBrush::Grab { displacement } => push_vec(data, displacement * gain),
        KelvinletBrush::Twist { rotation } => {
            let omega = rotation * gain;
            let angle = omega.length();
            data.push(angle);
            push_vec(
                data,
                if angle == 0.0 {
                    Vec3::ZERO
                } else {
                    omega / angle
                },
            );
        }
        KelvinletBrush::Scale { rate } => data.push(rate * gain),
        KelvinletBrush::Pinch { matrix } => {
            data.extend_from_slice(&(matrix * gain).to_cols_array());
        }
    }
}

/// FFD: min, size, resolution, offsets (x fastest, then y, then z).
fn encode_ffd(d: &Ffd, data: &mut Vec<f32>) {
    push_vec(data, d.min);
    push_vec(data, d.max - d.min);
    for n in d.resolution {
        push_u32(data, n);
    }
    for &offset in &d.offsets {
        push_vec(data, offset);
    }
}

/// Skin: mode (0 LBS, 1 DQS), joint count, grid node counts, grid min, cell size; per joint its
/// motion matrix (columns), translation, real and dual quaternion (xyzw); per node its four joints
/// (as bits) and weights.
fn encode_skin(d: &Skin, weights: &SharedWeights, data: &mut Vec<f32>) -> Result<(), GpuError> {
    let grid = weights.grid().ok_or_else(|| {
        GpuError::Invalid(
            "a skin's weights must be a grid (GridWeights) for the GPU to sample them".into(),
        )
    })?;
    let deformer =
        SkinDeformer::new(d, grid).map_err(|e| GpuError::Invalid(format!("skin: {e}")))?;
    push_u32(data, u32::from(d.mode == SkinMode::Dqs));
    push_u32(data, d.joints.len() as u32);
    for n in grid.dims() {
        push_u32(data, n);
    }
    push_vec(data, grid.min());
    push_vec(data, grid.cell_size());
    for j in 0..d.joints.len() {
        let (matrix, translation) = deformer.joint_transform(j);
        let (real, dual) = deformer.joint_dual_quaternion(j);
        data.extend_from_slice(&matrix.to_cols_array());
        push_vec(data, translation);
        data.extend_from_slice(&real.to_array());
        data.extend_from_slice(&dual.to_array());
    }
    for (joints, node_weights) in grid.top4() {
        for j in joints {
            push_u32(data, j);
        }
        data.extend_from_slice(&node_weights);
    }
    Ok(())
}

impl DeformEncoding {
    /// Validates `deformers` as [`DeformerStack::new`] does and flattens them; fails on a skin,
    /// which needs its weights ([`DeformEncoding::with_weights`]).
    pub fn new(deformers: &[Deformer]) -> Result<Self, GpuError> {
        Self::with_weights(deformers, &[])
    }

    /// Validates `deformers` with `weights` (one field per skin, in order) as
    /// [`DeformerStack::new`] does and flattens them.
    ///
    /// Fails on an invalid deformer (the message names `deformers[i].field`), a skin without
    /// weights, and a skin whose weights are not a grid.
    pub fn with_weights(
        deformers: &[Deformer],
        weights: &[SharedWeights],
    ) -> Result<Self, GpuError> {
        DeformerStack::new(deformers, weights).map_err(|e| GpuError::Invalid(e.to_string()))?;
        let mut encoding = Self::default();
        let mut skins = weights.iter();
        for deformer in deformers {
            let kind = DeformKind::of(deformer);
            let offset = u32::try_from(encoding.data.len())
                .map_err(|_| GpuError::Invalid("too many deformer parameters".into()))?;
            encoding.layers.push(GpuLayer {
                kind: kind as u32,
                offset,
            });
            let data = &mut encoding.data;
            match deformer {
                Deformer::Twist(d) => encode_twist(d, data),
                Deformer::Bend(d) => encode_bend(d, data),
                Deformer::Kelvinlet(d) => encode_kelvinlet(d, data),
                Deformer::Ffd(d) => encode_ffd(d, data),
                Deformer::Skin(d) => {
                    let w = skins
                        .next()
                        .ok_or_else(|| GpuError::Invalid("a skin has no weight field".into()))?;
                    encode_skin(d, w, data)?;
                }
            }
        }
        Ok(encoding)
    }
}

/// A deformer list's headers and parameters in GPU buffers.
#[derive(Debug)]
pub struct GpuDeformStack {
    layer_count: usize,
    pub(crate) layer_buffer: wgpu::Buffer,
    pub(crate) data_buffer: wgpu::Buffer,
}

impl GpuDeformStack {
    /// Validates and uploads `deformers` (see [`DeformEncoding::new`]); `deformers[0]` acts first.
    pub fn new(context: &GpuContext, deformers: &[Deformer]) -> Result<Self, GpuError> {
        Self::with_weights(context, deformers, &[])
    }

    /// Validates and uploads `deformers` with the skins' `weights` (see
    /// [`DeformEncoding::with_weights`]).
    pub fn with_weights(
        context: &GpuContext,
        deformers: &[Deformer],
        weights: &[SharedWeights],
    ) -> Result<Self, GpuError> {
        let DeformEncoding {
            mut layers,
            mut data,
        } = DeformEncoding::with_weights(deformers, weights)?;
        let layer_count = layers.len();
        // Bindings may not be empty: pad with one unused element.
        if layers.is_empty() {
            layers.push(GpuLayer::zeroed());
        }
        if data.is_empty() {
            data.push(0.0);
        }
        let device = &context.device;
        let (layer_buffer, data_buffer) = context.checked("uploading a deformer stack", || {
            let layer_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("sinew deform layers"),
                contents: bytemuck::cast_slice(&layers),
                usage: wgpu::BufferUsages::STORAGE,
            });
            let data_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("sinew deform parameters"),
                contents: bytemuck::cast_slice(&data),
                usage: wgpu::BufferUsages::STORAGE,
            });
            (layer_buffer, data_buffer)
        })?;
        Ok(Self {
            layer_count,
            layer_buffer,
            data_buffer,
        })
    }

    /// Number of deformers in the stack.
    pub fn len(&self) -> usize {
        self.layer_count
    }

    /// Whether the stack holds no deformer (and so is the identity).
    pub fn is_empty(&self) -> bool {
        self.layer_count == 0
    }
}

/// The compute pipeline of the deformer stack kernel; one serves every stack.
#[derive(Debug)]
pub struct GpuDeformer<'a> {
    context: &'a GpuContext,
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
}

impl<'a> GpuDeformer<'a> {
    /// Builds the kernel on `context`'s device.
    pub fn new(context: &'a GpuContext) -> Result<Self, GpuError> {
        let (layout, [pipeline]) = compute_pipelines(
            context,
            "building the deform kernel",
            "sinew deform",
            &source(),
            &[
                uniform_entry(0),
                storage_entry(1, true),
                storage_entry(2, true),
                storage_entry(3, true),
                storage_entry(4, false),
            ],
            ["main"],
        )?;
        Ok(Self {
            context,
            layout,
            pipeline,
        })
    }

    /// The deformed position `D(x̂)` and the stack's Jacobian `∂x/∂x̂` at each of `points`, as
    /// `DeformerStack::eval` computes them on the CPU.
    pub fn eval(
        &self,
        stack: &GpuDeformStack,
        points: &[Vec3],
    ) -> Result<Vec<(Vec3, Mat3)>, GpuError> {
        if points.is_empty() {
            return Ok(Vec::new());
        }
        let context = self.context;
        let device = &context.device;
        let limits = device.limits();
        let groups = (points.len() as u64).div_ceil(WORKGROUP_SIZE as u64);
        let bytes = points.len() as u64 * 16 * RESULT_VEC4S;
        if groups > limits.max_compute_workgroups_per_dimension as u64
            || bytes > limits.max_storage_buffer_binding_size
        {
            return Err(GpuError::Invalid(format!(
                "{} points do not fit one dispatch on this device; split them",
                points.len()
            )));
        }
        let params = DeformParams {
            point_count: points.len() as u32,
            layer_count: stack.layer_count as u32,
            pad0: 0,
            pad1: 0,
        };
        let point_data: Vec<[f32; 4]> = points.iter().map(|p| [p.x, p.y, p.z, 0.0]).collect();

        let params_buffer = buffer_with(
            context,
            "sinew deform params",
            bytemuck::bytes_of(&params),
            wgpu::BufferUsages::UNIFORM,
        );
        let point_buffer = buffer_with(
            context,
            "sinew deform points",
            bytemuck::cast_slice(&point_data),
            wgpu::BufferUsages::STORAGE,
        );
        let bytes_back = dispatch_and_read(
            context,
            "running the deform kernel",
            &self.pipeline,
            &self.layout,
            &[
                &params_buffer,
                &stack.layer_buffer,
                &stack.data_buffer,
                &point_buffer,
            ],
            bytes,
            groups as u32,
        )?;
        let values: &[[f32; 4]] = bytemuck::cast_slice(&bytes_back);
        let xyz = |v: [f32; 4]| Vec3::new(v[0], v[1], v[2]);
        Ok(values
            .chunks_exact(RESULT_VEC4S as usize)
            .map(|c| (xyz(c[0]), Mat3::from_cols(xyz(c[1]), xyz(c[2]), xyz(c[3]))))
            .collect())
    }
}
