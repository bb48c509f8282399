// The eval kernel: distance and colour of a program at one point per invocation, by the
// interpreter in `sdf.wgsl`. Keep the structs in sync with
// `crates/gpu/src/{program.rs,kernels/eval/mod.rs}` (checked by a layout test).

struct ProgramHeader {
    instr_count: u32,
    const_count: u32,
    point_depth: u32,
    value_depth: u32,
}

struct EvalParams {
    point_count: u32,
    // 0: Input pushes (+inf, black); 1: Input pushes `inputs[i]`.
    has_input: u32,
    pad0: u32,
    pad1: u32,
}

@group(0) @binding(0) var<uniform> header: ProgramHeader;
@group(0) @binding(1) var<storage, read> instrs: array<Instr>;
@group(0) @binding(2) var<storage, read> consts: array<f32>;
@group(0) @binding(3) var<uniform> params: EvalParams;
// xyz: the point; w unused.
@group(0) @binding(4) var<storage, read> points: array<vec4<f32>>;
// x: the distance, yzw: the colour Input pushes at each point.
@group(0) @binding(5) var<storage, read> inputs: array<vec4<f32>>;
// x: the distance, yzw: the colour.
@group(0) @binding(6) var<storage, read_write> results: array<vec4<f32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let index = id.x;
    if index >= params.point_count {
        return;
    }
    var input_value = vec4<f32>(infinity(), 0.0, 0.0, 0.0);
    if params.has_input != 0u {
        input_value = inputs[index];
    }
    results[index] = eval_program(0u, header.instr_count, points[index].xyz, input_value);
}
