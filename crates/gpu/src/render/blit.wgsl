// Paints a recorded frame's colours into a render target: one triangle covering the viewport,
// each fragment reading the traced pixel under it. Colours are linear; where the target is not
// an sRGB format, they are encoded here as `sinew_core::image::linear_to_srgb8` encodes them.

override encode_srgb: bool = false;

struct BlitParams {
    size: vec2<u32>,
    pad: vec2<u32>,
}

struct Pixel {
    color: vec4<f32>,
    counts: vec4<u32>,
}

@group(0) @binding(0) var<uniform> params: BlitParams;
@group(0) @binding(1) var<storage, read> pixels: array<Pixel>;

struct VertexOut {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn vs_blit(@builtin(vertex_index) index: u32) -> VertexOut {
    let uv = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    var out: VertexOut;
    out.position = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
    out.uv = uv;
    return out;
}

fn srgb(c: f32) -> f32 {
    let x = clamp(c, 0.0, 1.0);
    if x <= 0.0031308 {
        return 12.92 * x;
    }
    return 1.055 * pow(x, 1.0 / 2.4) - 0.055;
}

@fragment
fn fs_blit(in: VertexOut) -> @location(0) vec4<f32> {
    let size = params.size;
    let p = min(vec2<u32>(in.uv * vec2<f32>(size)), size - vec2<u32>(1u, 1u));
    var c = pixels[p.y * size.x + p.x].color.rgb;
    // NaN or infinite colours paint black, as the CPU image encodes them.
    c = select(vec3<f32>(0.0), c, abs(c) < vec3<f32>(1e30));
    if encode_srgb {
        c = vec3<f32>(srgb(c.r), srgb(c.g), srgb(c.b));
    }
    return vec4<f32>(clamp(c, vec3<f32>(0.0), vec3<f32>(1.0)), 1.0);
}
