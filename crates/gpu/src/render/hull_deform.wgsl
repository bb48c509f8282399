// The hull deformation pass: moves each hull vertex from its undeformed position to D(x̂) by
// `stack_eval` in `deform_lib.wgsl`, the function the trace passes deform points with, so the
// hull the raster pass draws is the CPU's `HullMesh::deform` done on the GPU. The vertex buffer
// is the raster pass's: six f32 per vertex, the deformed position (written here) then the
// undeformed one (read). Keep `HullDeformParams` in sync with `hull_deform.rs`.

struct HullDeformParams {
    vertex_count: u32,
    layer_count: u32,
    pad0: u32,
    pad1: u32,
}

@group(0) @binding(0) var<uniform> params: HullDeformParams;
@group(0) @binding(1) var<storage, read> layers: array<Layer>;
@group(0) @binding(2) var<storage, read> data: array<f32>;
@group(0) @binding(3) var<storage, read_write> vertices: array<f32>;

@compute @workgroup_size(64)
fn deform_hull(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= params.vertex_count {
        return;
    }
    let base = 6u * i;
    let undeformed = vec3<f32>(vertices[base + 3u], vertices[base + 4u], vertices[base + 5u]);
    let deformed = stack_eval(undeformed, params.layer_count).position;
    vertices[base] = deformed.x;
    vertices[base + 1u] = deformed.y;
    vertices[base + 2u] = deformed.z;
}
