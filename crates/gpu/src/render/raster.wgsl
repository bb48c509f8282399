// The hull pass: rasterizes the deformed hull so that every pixel gets, for one layer, the
// distance t along its camera ray to a hull crossing and the undeformed point there (the
// rasterizer's perspective-correct interpolation of the vertices' undeformed positions is the
// barycentric interpolation `HullHit::undeformed_point` does on the CPU).
//
// One draw per layer: front faces (entries) or back faces (exits), chosen by culling. Layer k > 0
// of a kind peels: it keeps only fragments farther than layer k − 1 of the same kind at that
// pixel (the same triangle gives the same t at the same pixel, so `<=` removes exactly the
// previous layer). The depth buffer holds t / far, written from the fragment, so the nearest
// remaining crossing wins with the precision of t itself. Keep `RasterParams` in sync with
// `crates/gpu/src/render/hull_pass.rs` (checked by a layout test).

struct RasterParams {
    // Rows: the clip-space transform of deformed points (x, y, z, w rows).
    clip_x: vec4<f32>,
    clip_y: vec4<f32>,
    clip_z: vec4<f32>,
    clip_w: vec4<f32>,
    // xyz: the eye; w: 1 / far (t maps to depth t / far).
    eye: vec4<f32>,
    // x: 1 when this layer peels the previous one of its kind.
    peel: vec4<u32>,
}

@group(0) @binding(0) var<uniform> params: RasterParams;
// The layer peeled before this one, as f32 bits (the layer format is integer, see LAYER_FORMAT).
@group(0) @binding(1) var previous: texture_2d<u32>;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) deformed: vec3<f32>,
    @location(1) undeformed: vec3<f32>,
}

@vertex
fn vs_main(@location(0) deformed: vec3<f32>, @location(1) undeformed: vec3<f32>) -> VertexOut {
    let p = vec4<f32>(deformed, 1.0);
    var out: VertexOut;
    out.clip = vec4<f32>(dot(params.clip_x, p), dot(params.clip_y, p), dot(params.clip_z, p), dot(params.clip_w, p));
    out.deformed = deformed;
    out.undeformed = undeformed;
    return out;
}

struct FragmentOut {
    @location(0) crossing: vec4<u32>,
    @builtin(frag_depth) depth: f32,
}

@fragment
fn fs_main(in: VertexOut) -> FragmentOut {
    let d = in.deformed - params.eye.xyz;
    let t = sqrt(dot(d, d));
    if params.peel.x != 0u {
        let before = bitcast<f32>(textureLoad(previous, vec2<u32>(in.clip.xy), 0).x);
        if before >= 0.0 && t <= before {
            discard;
        }
    }
    var out: FragmentOut;
    out.crossing = bitcast<vec4<u32>>(vec4<f32>(t, in.undeformed));
    out.depth = clamp(t * params.eye.w, 0.0, 1.0);
    return out;
}
