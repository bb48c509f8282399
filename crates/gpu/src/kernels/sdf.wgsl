// The interpreter of a sinew program, as a library: `eval_program` gives the distance and colour
// at one point. Kernels that include it declare `instrs: array<Instr>` and `consts: array<f32>`
// storage bindings of their own.
//
// Mirrors `sinew_core::eval::Evaluator::run` op for op (one lane); the primitive distance
// functions mirror `sinew_core::brush::sdf`. The `OP_*` and `MAX_STACK` constants come from the
// generated prelude. Keep `Instr` in sync with `crates/gpu/src/program.rs` (checked by a layout
// test).

struct Instr {
    op: u32,
    offset: u32,
}

fn k3(i: u32) -> vec3<f32> {
    return vec3<f32>(consts[i], consts[i + 1u], consts[i + 2u]);
}

// Column-major 3×3 matrix at consts[i..i + 9].
fn k_mat3(i: u32) -> mat3x3<f32> {
    return mat3x3<f32>(k3(i), k3(i + 3u), k3(i + 6u));
}

// The glam spelling of length: sqrt of the dot product.
fn len3(v: vec3<f32>) -> f32 {
    return sqrt(dot(v, v));
}

fn len2(v: vec2<f32>) -> f32 {
    return sqrt(dot(v, v));
}

fn max_element(v: vec3<f32>) -> f32 {
    return max(v.x, max(v.y, v.z));
}

fn min_element(v: vec3<f32>) -> f32 {
    return min(v.x, min(v.y, v.z));
}

// Rust's `f32::round`: halves away from zero (WGSL's `round` rounds halves to even).
fn round_away(x: vec3<f32>) -> vec3<f32> {
    let t = trunc(x);
    return t + select(vec3<f32>(0.0), sign(x), abs(x - t) >= vec3<f32>(0.5));
}

// Positive infinity, read from a variable: WGSL has no infinite literal, and a constant
// expression may not evaluate to infinity.
var<private> INFINITY_BITS: u32 = 0x7f800000u;
var<private> NAN_BITS: u32 = 0x7fc00000u;

fn infinity() -> f32 {
    return bitcast<f32>(INFINITY_BITS);
}

fn sphere_distance(p: vec3<f32>, r: f32) -> f32 {
    return len3(p) - r;
}

fn box_distance(p: vec3<f32>, h: vec3<f32>) -> f32 {
    let q = abs(p) - h;
    return len3(max(q, vec3<f32>(0.0))) + min(max_element(q), 0.0);
}

fn rounded_box_distance(p: vec3<f32>, h: vec3<f32>, r: f32) -> f32 {
    return box_distance(p, h - vec3<f32>(r)) - r;
}

fn capsule_distance(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>, r: f32) -> f32 {
    let pa = p - a;
    let ba = b - a;
    let len_sq = dot(ba, ba);
    var h = 0.0;
    if len_sq > 0.0 {
        h = clamp(dot(pa, ba) / len_sq, 0.0, 1.0);
    }
    return len3(pa - ba * h) - r;
}

fn cylinder_distance(p: vec3<f32>, r: f32, h: f32) -> f32 {
    let d = vec2<f32>(len2(p.xz) - r, abs(p.y) - h);
    return min(max(d.x, d.y), 0.0) + len2(max(d, vec2<f32>(0.0)));
}

fn cone_distance(p: vec3<f32>, r1: f32, r2: f32, h: f32) -> f32 {
    let q = vec2<f32>(len2(p.xz), p.y);
    let cap_radius = select(r2, r1, q.y < 0.0);
    let to_cap = vec2<f32>(q.x - min(q.x, cap_radius), abs(q.y) - h);
    let top = vec2<f32>(r2, h);
    let side = vec2<f32>(r2 - r1, 2.0 * h);
    let s = clamp(dot(top - q, side) / dot(side, side), 0.0, 1.0);
    let to_side = q - top + side * s;
    let inside = to_side.x < 0.0 && to_cap.y < 0.0;
    let d = sqrt(min(dot(to_cap, to_cap), dot(to_side, to_side)));
    return select(d, -d, inside);
}

fn torus_distance(p: vec3<f32>, major: f32, minor: f32) -> f32 {
    return len2(vec2<f32>(len2(p.xz) - major, p.y)) - minor;
}

fn ellipsoid_distance(p: vec3<f32>, radii: vec3<f32>) -> f32 {
    return (len3(p / radii) - 1.0) * min_element(radii);
}

// The distance of the primitive `op` with constants at `o`, at `q` in its frame.
fn primitive_distance(op: u32, o: u32, q: vec3<f32>) -> f32 {
    switch op {
        case OP_SPHERE: {
            return sphere_distance(q, consts[o + 3u]);
        }
        case OP_BOX: {
            return box_distance(q, k3(o + 3u));
        }
        case OP_ROUNDED_BOX: {
            return rounded_box_distance(q, k3(o + 3u), consts[o + 6u]);
        }
        case OP_CAPSULE: {
            return capsule_distance(q, k3(o + 3u), k3(o + 6u), consts[o + 9u]);
        }
        case OP_CYLINDER: {
            return cylinder_distance(q, consts[o + 3u], consts[o + 4u]);
        }
        case OP_CONE: {
            return cone_distance(q, consts[o + 3u], consts[o + 4u], consts[o + 5u]);
        }
        case OP_TORUS: {
            return torus_distance(q, consts[o + 3u], consts[o + 4u]);
        }
        case OP_ELLIPSOID: {
            return ellipsoid_distance(q, k3(o + 3u));
        }
        // OP_PLANE
        default: {
            return q.y;
        }
    }
}

// The joined distance of `a` and `b` by the CSG op `op` (x) and the weight of `a`'s colour (y).
fn join(op: u32, o: u32, a: f32, b: f32) -> vec2<f32> {
    switch op {
        case OP_UNION: {
            return select(vec2<f32>(b, 0.0), vec2<f32>(a, 1.0), a <= b);
        }
        case OP_INTERSECT: {
            return select(vec2<f32>(b, 0.0), vec2<f32>(a, 1.0), a >= b);
        }
        case OP_SUBTRACT: {
            return select(vec2<f32>(-b, 0.0), vec2<f32>(a, 1.0), a >= -b);
        }
        case OP_SMOOTH_UNION: {
            let k = consts[o];
            let h = clamp(0.5 + 0.5 * (b - a) / k, 0.0, 1.0);
            return vec2<f32>(b + (a - b) * h - k * h * (1.0 - h), h);
        }
        case OP_SMOOTH_INTERSECT: {
            let k = consts[o];
            let h = clamp(0.5 - 0.5 * (b - a) / k, 0.0, 1.0);
            return vec2<f32>(b + (a - b) * h + k * h * (1.0 - h), h);
        }
        // OP_SMOOTH_SUBTRACT
        default: {
            let k = consts[o];
            let nb = -b;
            let h = clamp(0.5 - 0.5 * (nb - a) / k, 0.0, 1.0);
            return vec2<f32>(nb + (a - nb) * h + k * h * (1.0 - h), h);
        }
    }
}

// `d` plus bounded noise at `p`: amplitude · sin(q.x) sin(q.y) sin(q.z) added octave by octave.
fn displaced(o: u32, p: vec3<f32>, d: f32) -> f32 {
    let octaves = u32(consts[o]);
    var sum = d;
    for (var i = 0u; i < octaves; i++) {
        let c = o + 1u + 14u * i;
        let amplitude = consts[c];
        let frequency = consts[c + 1u];
        let q = k_mat3(c + 2u) * p * frequency + k3(c + 11u);
        sum += amplitude * sin(q.x) * sin(q.y) * sin(q.z);
    }
    return sum;
}

// Distance (x) and colour (yzw) of the program whose instructions are `instrs[start..end]`
// (several programs may share the buffers; jump targets are absolute) at `point`, with `Input`
// pushing `input_value`.
fn eval_program(start: u32, end: u32, point: vec3<f32>, input_value: vec4<f32>) -> vec4<f32> {
    // Point stack: xyz the saved point, w the saved scale. Value stack: distances and colours.
    var saved: array<vec4<f32>, MAX_STACK>;
    var dists: array<f32, MAX_STACK>;
    var colors: array<vec3<f32>, MAX_STACK>;
    var p = point;
    var scale = 1.0;
    var pd = 0u;
    var vd = 0u;
    var pc = start;

    loop {
        if pc >= end {
            break;
        }
        let ins = instrs[pc];
        pc += 1u;
        let o = ins.offset;
        switch ins.op {
            case OP_PUSH_TRANSFORM: {
                saved[pd] = vec4<f32>(p, scale);
                pd += 1u;
                p = k_mat3(o) * (p - k3(o + 9u));
                scale *= consts[o + 12u];
            }
            case OP_POP_POINT: {
                pd -= 1u;
                p = saved[pd].xyz;
                scale = saved[pd].w;
            }
            case OP_REPEAT_BEGIN: {
                let period = k3(o);
                let count = k3(o + 3u);
                let gap = consts[o + 6u];
                let all_center = k3(o + 7u);
                let all_half = k3(o + 10u);
                saved[pd] = vec4<f32>(p, scale);
                pd += 1u;
                let cell = clamp(round_away(p / period), -count, count);
                let q = p - period * cell;
                var bound = infinity();
                for (var axis = 0u; axis < 3u; axis++) {
                    let half = period[axis] * 0.5;
                    if cell[axis] < count[axis] {
                        bound = min(bound, half - q[axis]);
                    }
                    if cell[axis] > -count[axis] {
                        bound = min(bound, q[axis] + half);
                    }
                }
                let to_all = max(box_distance(p - all_center, all_half), 0.0);
                dists[vd] = max(bound + gap, to_all) * scale;
                vd += 1u;
                p = q;
            }
            case OP_REPEAT_END: {
                pd -= 1u;
                p = saved[pd].xyz;
                scale = saved[pd].w;
                vd -= 1u;
                dists[vd - 1u] = min(dists[vd], dists[vd - 1u]);
                colors[vd - 1u] = colors[vd];
            }
            case OP_SPHERE, OP_BOX, OP_ROUNDED_BOX, OP_CAPSULE, OP_CYLINDER, OP_CONE, OP_TORUS,
                OP_ELLIPSOID, OP_PLANE: {
                dists[vd] = primitive_distance(ins.op, o, p) * scale;
                colors[vd] = k3(o);
                vd += 1u;
            }
            case OP_UNION, OP_INTERSECT, OP_SUBTRACT, OP_SMOOTH_UNION, OP_SMOOTH_INTERSECT,
                OP_SMOOTH_SUBTRACT: {
                vd -= 1u;
                let joined = join(ins.op, o, dists[vd - 1u], dists[vd]);
                dists[vd - 1u] = joined.x;
                // glam's `cb.lerp(ca, w)`: cb · (1 − w) + ca · w.
                colors[vd - 1u] = colors[vd] * (1.0 - joined.y) + colors[vd - 1u] * joined.y;
            }
            case OP_DISPLACE: {
                dists[vd - 1u] = displaced(o, p, dists[vd - 1u]);
            }
            case OP_SHELL: {
                dists[vd - 1u] = abs(dists[vd - 1u]) - consts[o];
            }
            case OP_SKIP_IF_FAR: {
                let d = box_distance(p - k3(o), k3(o + 3u));
                let slope = consts[o + 6u];
                let k = consts[o + 7u];
                let acc = dists[vd - 1u];
                let needed = select(acc + k, k - acc, consts[o + 8u] != 0.0);
                if d > 0.0 && slope * d >= needed {
                    pc = u32(consts[o + 9u]);
                }
            }
            case OP_INPUT: {
                dists[vd] = input_value.x;
                colors[vd] = input_value.yzw;
                vd += 1u;
            }
            default: {
                // An unknown opcode: stop with NaN rather than a plausible value (`break` here would
                // only leave the switch).
                dists[0] = bitcast<f32>(NAN_BITS);
                pc = end;
            }
        }
    }
    return vec4<f32>(dists[0], colors[0]);
}
