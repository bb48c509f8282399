// The deform kernel: position and Jacobian of a `GpuDeformStack` at one point per invocation, by
// `stack_eval` in `deform_lib.wgsl`. Keep `DeformParams` in sync with
// `crates/gpu/src/kernels/deform/mod.rs` (checked by a layout test).

struct DeformParams {
    point_count: u32,
    layer_count: u32,
    pad0: u32,
    pad1: u32,
}

@group(0) @binding(0) var<uniform> params: DeformParams;
@group(0) @binding(1) var<storage, read> layers: array<Layer>;
@group(0) @binding(2) var<storage, read> data: array<f32>;
@group(0) @binding(3) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> results: array<vec4<f32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= params.point_count {
        return;
    }
    let e = stack_eval(points[i].xyz, params.layer_count);
    let position = e.position;
    let jacobian = e.jacobian;
    results[4u * i] = vec4<f32>(position, 0.0);
    results[4u * i + 1u] = vec4<f32>(jacobian[0], 0.0);
    results[4u * i + 2u] = vec4<f32>(jacobian[1], 0.0);
    results[4u * i + 3u] = vec4<f32>(jacobian[2], 0.0);
}
