// The NLST compute passes: per pixel, trace the camera ray as a curve through undeformed space
// from the hull layers the raster pass wrote (`trace_curved`), or straight through S's bounds
// (`trace_undeformed`), then shade the hit (`shade`).
//
// Mirrors `sinew_core::trace::nlst` (`render_curved`, `nlst_trace`, `naive_trace`, `newton`,
// `velocity`), `sinew_core::deform::invert` and `sinew_core::trace::shade` operation for
// operation. Drivers inline every function call, so each entry point calls the interpreter
// (`eval_program`) and the deformer stack (`stack_eval`) from as few places as possible: loops
// carry the different uses through one call site. It is assembled after the generated preludes
// (`OP_*`, `DEFORM_*`, `TERM_*`), `sdf.wgsl` and `deform_lib.wgsl`. Keep `Frame`, `Pixel` and
// `Hit` in sync with `crates/gpu/src/render/frame.rs` (checked by a layout test).

struct Frame {
    // xyz: the eye.
    eye: vec4<f32>,
    // xyz: unit forward; w: tan(fov_y / 2).
    forward: vec4<f32>,
    // xyz: unit right; w: aspect (width / height).
    right: vec4<f32>,
    // xyz: unit up; w: the pixel angle.
    up: vec4<f32>,
    // width, height, max_iterations, hull layers (entry/exit pairs in the layer texture).
    size: vec4<u32>,
    // Lipschitz bound of S, hit distance per unit t, max distance, scene size (bounds diagonal).
    trace: vec4<f32>,
    // RK tolerance, Euler threshold (scaled by the scene size), naive step scale, shading
    // Lipschitz bound.
    integrator: vec4<f32>,
    // Most RK sub-steps, Newton start (0/1), drift correction (0/1), method (METHOD_*).
    flags: vec4<u32>,
    // Instructions of S: [x, y); of the edits: [z, w) (empty: no edits).
    programs: vec4<u32>,
    // Deformer layers, ambient occlusion (0/1), unused, unused.
    deform: vec4<u32>,
    // Lipschitz bound of the edits, the gap tracer's Lipschitz bound, unused, unused.
    edits: vec4<f32>,
    // Bounds of the edits (empty when none): min, max.
    edit_min: vec4<f32>,
    edit_max: vec4<f32>,
    // Bounds of S: min, max (for the undeformed method).
    bounds_min: vec4<f32>,
    bounds_max: vec4<f32>,
    // xyz: direction to the light (not normalized); w: intensity.
    light_dir: vec4<f32>,
    // xyz: light colour; w: shadow hardness.
    light_color: vec4<f32>,
    // xyz: sky colour.
    sky: vec4<f32>,
    // xyz: background at the horizon.
    horizon: vec4<f32>,
    // xyz: background at the zenith.
    zenith: vec4<f32>,
}

struct Pixel {
    // rgb: linear colour; w: depth (the hit's t, or -1 where nothing was hit).
    color: vec4<f32>,
    // S evaluations of the primary trace, S evaluations of shading, termination (TERM_*) with
    // the fold (0, or 1 + the deformer's stack index) shifted left by FOLD_SHIFT, deformer
    // evaluations.
    counts: vec4<u32>,
}


// The value standing for "no deformed shape here" in the edits' input (as the CPU's ABSENT).
const ABSENT: f32 = 1e30;

// A read-only storage buffer, not a uniform: lavapipe inlines uniform values into the shader and
// recompiles it (~30 s) whenever one that bounds a loop changes, e.g. the deformer count.
@group(0) @binding(0) var<storage, read> frame: Frame;
@group(0) @binding(1) var<storage, read> instrs: array<Instr>;
@group(0) @binding(2) var<storage, read> consts: array<f32>;
@group(0) @binding(3) var<storage, read> layers: array<Layer>;
@group(0) @binding(4) var<storage, read> data: array<f32>;
// Layer 2k: the k-th nearest front-facing hull crossing, layer 2k + 1: the k-th nearest
// back-facing one; x: t (negative where there is none), yzw: the interpolated undeformed point.
// Entry and exit crossings as f32 bits (an integer format renders on every backend).
@group(0) @binding(5) var hull_layers: texture_2d_array<u32>;
@group(0) @binding(6) var<storage, read_write> pixels: array<Pixel>;
// What the trace pass hands the shading pass, per pixel.
@group(0) @binding(7) var<storage, read_write> hits: array<Hit>;

// Volume mode's constants: density, edge, σ-step (scene units), max steps (bits), Lipschitz bound
// of S, emitted light (3), noise amplitude, octave count (bits), then 14 per octave: amplitude,
// frequency, rotation columns (9), phase (3). Written by `crates/gpu/src/render/volume.rs`.
@group(0) @binding(8) var<storage, read> volume: array<f32>;

struct Hit {
    // xyz: the undeformed hit point; w: t (negative where nothing was hit).
    point: vec4<f32>,
    // Termination (TERM_*), S evaluations, deformer evaluations, and 0 or 1 + the stack index
    // of the deformer that folds space where the trace met det J ≤ 0.
    state: vec4<u32>,
}

// ---- small maths, as glam computes it ----

fn normalized(v: vec3<f32>) -> vec3<f32> {
    return v * (1.0 / len3(v));
}

// glam's `normalize_or(fallback)`: the fallback where the length is zero or not finite.
fn normalize_or(v: vec3<f32>, fallback: vec3<f32>) -> vec3<f32> {
    let r = 1.0 / len3(v);
    if r > 0.0 && r < infinity() {
        return v * r;
    }
    return fallback;
}

fn det3(m: mat3x3<f32>) -> f32 {
    return dot(m[2], cross(m[0], m[1]));
}

// glam's `Mat3::inverse`: the cofactor columns over the determinant.
fn inverse3(m: mat3x3<f32>) -> mat3x3<f32> {
    let t0 = cross(m[1], m[2]);
    let t1 = cross(m[2], m[0]);
    let t2 = cross(m[0], m[1]);
    let inv_det = 1.0 / dot(m[2], t2);
    return transpose(mat3x3<f32>(t0, t1, t2)) * inv_det;
}

fn finite1(x: f32) -> bool {
    return abs(x) < infinity();
}

fn finite3(v: vec3<f32>) -> bool {
    return finite1(v.x) && finite1(v.y) && finite1(v.z);
}

// `x^y` for x ≥ 0, with 0^y = 0 (WGSL leaves pow(0, y) to exp2(y · log2 0)).
fn pow_pos(x: f32, y: f32) -> f32 {
    if x <= 0.0 {
        return 0.0;
    }
    return pow(x, y);
}

// ---- the traced field ----

fn stack(x: vec3<f32>) -> Evaluation {
    return stack_eval(x, frame.deform.x);
}

fn has_edits() -> bool {
    return frame.programs.w > frame.programs.z;
}

fn eval_base(x_hat: vec3<f32>) -> vec4<f32> {
    return eval_program(frame.programs.x, frame.programs.y, x_hat, vec4<f32>(infinity(), 0.0, 0.0, 0.0));
}

fn base_distance(x_hat: vec3<f32>) -> f32 {
    return eval_base(x_hat).x;
}

// The edits joined onto the deformed shape's value `s` (colour `c`) at deformed `x`.
fn eval_edits(x: vec3<f32>, s: f32, c: vec3<f32>) -> vec4<f32> {
    return eval_program(frame.programs.z, frame.programs.w, x, vec4<f32>(s, c));
}

// `CurveField::value`.
fn field_value(x_hat: vec3<f32>, x: vec3<f32>) -> f32 {
    let s = base_distance(x_hat);
    if !has_edits() {
        return s;
    }
    return eval_edits(x, s, vec3<f32>(0.0)).x;
}

// `CurveField::t_cap`.
fn t_cap(f: f32) -> f32 {
    if has_edits() && frame.edits.x > 0.0 {
        return f / frame.edits.x;
    }
    return infinity();
}

// ---- curve following ----

struct Velocity {
    ok: bool,
    u: vec3<f32>,
    dt: f32,
}

// `velocity`: (v/|v|, 1/|v|) with v = J⁻¹ω; not ok on fold-over.
fn velocity(x: vec3<f32>, dir: vec3<f32>) -> Velocity {
    let j = stack(x).jacobian;
    let det = det3(j);
    if !(finite1(det) && det > 0.0) {
        return Velocity(false, vec3<f32>(0.0), 0.0);
    }
    let v = inverse3(j) * dir;
    let speed = len3(v);
    if !(finite1(speed) && speed > 0.0) {
        return Velocity(false, vec3<f32>(0.0), 0.0);
    }
    return Velocity(true, v / speed, 1.0 / speed);
}

struct NewtonResult {
    x: vec3<f32>,
    evals: u32,
}

// `newton`: up to `steps` steps x̂ ← x̂ − J⁻¹(D(x̂) − goal), each kept only while the residual
// shrinks.
fn newton(start: vec3<f32>, goal: vec3<f32>, steps: u32) -> NewtonResult {
    var x = start;
    var evals = 0u;
    var residual = infinity();
    for (var k = 0u; k < steps; k++) {
        let e = stack(x);
        evals += 1u;
        let r = e.position - goal;
        let det = det3(e.jacobian);
        if det != det || det <= 0.0 || len3(r) >= residual {
            break;
        }
        residual = len3(r);
        let step = inverse3(e.jacobian) * r;
        if !finite3(step) {
            break;
        }
        x -= step;
    }
    return NewtonResult(x, evals);
}


struct Inverse {
    ok: bool,
    x: vec3<f32>,
}

// `deform::invert` with `NewtonOptions::default()`: damped Newton with a backtracking line search
// (one evaluation of D per trial point).
fn invert(goal: vec3<f32>, guess: vec3<f32>) -> Inverse {
    let tolerance = 1e-5 * max(len3(goal), 1.0);
    var point = guess;
    var trial = guess;
    var norm = infinity();
    var step = vec3<f32>(0.0);
    var damping = 1.0;
    var first = true;
    var iterations = 0u;
    for (var k = 0u; k < 40u * 12u; k++) {
        let e = stack(trial);
        let n = len3(e.position - goal);
        if first || (finite1(n) && n <= (1.0 - 1e-4 * damping) * norm) {
            if first && !finite1(n) {
                return Inverse(false, point);
            }
            first = false;
            point = trial;
            norm = n;
            if norm <= tolerance {
                return Inverse(true, point);
            }
            if iterations >= 40u {
                return Inverse(false, point);
            }
            iterations += 1u;
            let j = e.jacobian;
            let det = det3(j);
            let scale = len3(j[0]) * len3(j[1]) * len3(j[2]);
            if !finite1(det) || abs(det) <= 1e-6 * scale {
                return Inverse(false, point);
            }
            step = inverse3(j) * (goal - e.position);
            damping = 1.0;
        } else {
            damping *= 0.5;
            if damping < 1.0 / 1024.0 {
                return Inverse(false, point);
            }
        }
        trial = point + step * damping;
    }
    return Inverse(false, point);
}

// ---- hit refinement (`sinew_core::trace::refine`; REFINE_TOLERANCE, SECANT_REACH and
// MAX_REFINE_STEPS come from the generated prelude) ----

// `refine::slope`: (d_prev − d)/σ, at most 1, where the value fell over the last step; else −1.
fn refine_slope(d: f32, d_prev: f32, sigma: f32, have_prev: bool) -> f32 {
    if have_prev && sigma > 0.0 && d_prev > d {
        return min((d_prev - d) / sigma, 1.0);
    }
    return -1.0;
}

// `refine::step_length`.
fn step_length(d: f32, d_prev: f32, sigma: f32, have_prev: bool, near: f32, scaled: f32) -> f32 {
    let g = refine_slope(d, d_prev, sigma, have_prev);
    if g > 0.0 {
        let landing = d / g;
        if landing <= d + SECANT_REACH * near {
            return landing;
        }
    }
    // `refine::rising`: moving away from the surface, the step reaches farther.
    if have_prev && d >= d_prev {
        return scaled + near;
    }
    if d < near {
        return d + near;
    }
    return scaled;
}

// `refine::remaining`: (1, the correction to the depth) where the sample is the hit, else 0.
fn remaining(d: f32, d_prev: f32, sigma: f32, have_prev: bool, tol: f32) -> vec2<f32> {
    let g = refine_slope(d, d_prev, sigma, have_prev);
    if g > 0.0 {
        if d < 0.0 {
            if -d <= tol * g {
                return vec2<f32>(1.0, d / g);
            }
            return vec2<f32>(0.0);
        }
        if d <= tol * g {
            return vec2<f32>(1.0, d / g);
        }
        return vec2<f32>(0.0);
    }
    if !have_prev && d <= tol {
        return vec2<f32>(1.0, 0.0);
    }
    return vec2<f32>(0.0);
}

// `refine::Bracket`.
struct Bracket {
    a: f32,
    da: f32,
    b: f32,
    db: f32,
    side: i32,
    steps: u32,
}

fn bracket_next(br: Bracket) -> f32 {
    let s = br.a + (br.b - br.a) * (br.da / (br.da - br.db));
    if s > br.a && s < br.b {
        return s;
    }
    return 0.5 * (br.a + br.b);
}

// `Bracket::update`: true where the sample replaced the outside end.
fn bracket_update(br: ptr<function, Bracket>, s: f32, d: f32) -> bool {
    (*br).steps += 1u;
    if d > 0.0 {
        (*br).a = s;
        (*br).da = d;
        if (*br).side == 1 {
            (*br).db *= 0.5;
        }
        (*br).side = 1;
        return true;
    }
    (*br).b = s;
    (*br).db = d;
    if (*br).side == -1 {
        (*br).da *= 0.5;
    }
    (*br).side = -1;
    return false;
}

fn bracket_done(br: Bracket, tol: f32) -> bool {
    return br.b - br.a <= tol || br.steps >= MAX_REFINE_STEPS;
}

struct Trace {
    t: f32,
    x_hat: vec3<f32>,
    termination: u32,
    sdf_evals: u32,
    deformer_evals: u32,
}

// `nlst_trace` (method nlst) or `naive_trace` (method naive) of the stretch [t_start, t_end] of
// the ray from `start` (≈ D⁻¹ of the ray's point at t_start), with the hit refinement of
// `sinew_core::trace::refine`. The Newton start refinement and the drift correction share one
// call of `newton`: the correction after step k runs at the top of iteration k + 1, before S is
// evaluated there, which is where the CPU's takes effect. Every integration (a step, or a
// bracketed re-integration of the step that crossed) runs through one block from the state
// `from_*`.
fn trace_curve(origin: vec3<f32>, dir: vec3<f32>, t_start: f32, t_end: f32, start: vec3<f32>) -> Trace {
    let lipschitz = frame.trace.x;
    let hit_per_distance = frame.trace.y;
    var out = Trace(t_start, start, TERM_MAX_ITERATIONS, 0u, 0u);
    var x = start;
    var t = t_start;
    let naive = frame.flags.w == METHOD_NAIVE;
    var step_scale = 1.0;
    if naive {
        step_scale = frame.integrator.z;
    }
    var have_k1 = false;
    var k1 = Velocity(false, vec3<f32>(0.0), 0.0);
    var h_last = infinity();
    var d_last = 0.0;
    // Whether the last iteration took a step (not a bracketed re-integration): the drift
    // correction follows only those.
    var stepped = false;
    // The last step's start (`StepStart`) and the σ it covered.
    var have_prev = false;
    var from_x = vec3<f32>(0.0);
    var from_t = 0.0;
    var from_k = Velocity(false, vec3<f32>(0.0), 0.0);
    var from_limit = 0.0;
    var from_d = 0.0;
    var covered = 0.0;
    // The bracket once a step has crossed: its σ here, the outside end's state, and the length
    // of the step it refines.
    var in_bracket = false;
    var br = Bracket(0.0, 0.0, 0.0, 0.0, 0, 0u);
    var sigma_here = 0.0;
    var xa = vec3<f32>(0.0);
    var ta = 0.0;
    var crossed = 0.0;
    for (var it = 0u; it < frame.size.z; it++) {
        let refine = (it == 0u && frame.flags.y != 0u) || (stepped && frame.flags.z != 0u && !naive);
        if refine {
            var steps = 1u;
            if it == 0u {
                steps = 3u;
            }
            let projected = newton(x, origin + dir * t, steps);
            out.deformer_evals += projected.evals;
            let moved = len3(projected.x - x);
            if it == 0u {
                x = projected.x;
            } else if moved < 0.5 * d_last {
                if moved > 0.0 {
                    have_k1 = false;
                }
                x = projected.x;
            }
        }
        stepped = false;
        out.x_hat = x;
        out.t = t;
        let value = field_value(x, origin + dir * t);
        let d = value / lipschitz;
        d_last = d;
        out.sdf_evals += 1u;
        let near = hit_per_distance * max(t, 1e-3);
        let tol = REFINE_TOLERANCE * near;
        var sigma = 0.0;
        var step = 0.0;
        if in_bracket {
            let tol_b = tol * min(1.0 / from_k.dt, 1.0);
            if abs(d) <= tol_b {
                out.termination = TERM_HIT;
                return out;
            }
            if bracket_update(&br, sigma_here, d) {
                xa = x;
                ta = t;
            }
            if bracket_done(br, tol_b) {
                out.x_hat = xa;
                out.t = ta;
                out.termination = TERM_HIT;
                return out;
            }
            sigma_here = bracket_next(br);
            sigma = sigma_here;
            step = crossed;
        } else {
            if !have_k1 {
                out.deformer_evals += 1u;
                k1 = velocity(x, dir);
                have_k1 = k1.ok;
            }
            var tol_s = tol;
            if have_k1 {
                tol_s = tol * min(1.0 / k1.dt, 1.0);
            }
            let rest = remaining(d, from_d, covered, have_prev, tol_s);
            if rest.x > 0.0 {
                // The hit, moved to the secant's predicted crossing (a first sample inside:
                // where it is).
                if have_k1 {
                    out.x_hat = x + k1.u * rest.y;
                    out.t = t + k1.dt * rest.y;
                }
                out.termination = TERM_HIT;
                return out;
            }
            if d < 0.0 {
                // Past the surface after a step, its secant crossing more than τ back: bracket
                // the crossing in σ of that step.
                br = Bracket(0.0, from_d, covered, d, 0, 0u);
                sigma_here = bracket_next(br);
                in_bracket = true;
                crossed = covered;
                xa = from_x;
                ta = from_t;
                sigma = sigma_here;
                step = crossed;
            } else {
                if !have_k1 {
                    out.termination = TERM_FOLD_OVER;
                    out.x_hat = x;
                    return out;
                }
                sigma = step_length(d, from_d, covered, have_prev, near, step_scale * d);
                step = sigma;
                from_x = x;
                from_t = t;
                from_k = k1;
                from_limit = t + t_cap(value);
                from_d = d;
            }
        }
        // `integrate` from the step start over σ ∈ [0, sigma].
        x = from_x;
        t = from_t;
        k1 = from_k;
        let t_limit = from_limit;
        var done = 0.0;
        if naive || step < frame.integrator.y {
            // One Euler step, shortened so t stays within the edits' advance.
            done = min(sigma, (t_limit - t) / k1.dt);
            x += k1.u * done;
            t += k1.dt * done;
            have_k1 = false;
        } else {
            let rk_tol = max(frame.integrator.x * hit_per_distance * max(t, 1e-3), 1e-7);
            var h = min(h_last, sigma);
            var substeps = 0u;
            while done < sigma {
                h = min(h, sigma - done);
                let last_try = substeps >= frame.flags.x;
                substeps += 1u;
                // The three stages k2, k3, k4 through one call of `velocity`.
                var k: array<Velocity, 3>;
                var folded = false;
                var at = vec3<f32>(0.0);
                for (var s = 0u; s < 3u; s++) {
                    if s == 0u {
                        at = x + k1.u * (0.5 * h);
                    } else if s == 1u {
                        at = x + k[0].u * (0.75 * h);
                    } else {
                        at = x + (k1.u * (2.0 / 9.0) + k[0].u * (1.0 / 3.0) + k[1].u * (4.0 / 9.0)) * h;
                    }
                    out.deformer_evals += 1u;
                    k[s] = velocity(at, dir);
                    if !k[s].ok {
                        folded = true;
                        break;
                    }
                }
                if folded {
                    // The stage point where det J ≤ 0 was met, as the CPU's `folded`.
                    out.termination = TERM_FOLD_OVER;
                    out.x_hat = at;
                    return out;
                }
                let k2 = k[0];
                let k3 = k[1];
                let k4 = k[2];
                let xn = x + (k1.u * (2.0 / 9.0) + k2.u * (1.0 / 3.0) + k3.u * (4.0 / 9.0)) * h;
                let err = len3((k1.u * (-5.0 / 72.0) + k2.u * (1.0 / 12.0) + k3.u * (1.0 / 9.0)
                    + k4.u * (-1.0 / 8.0)) * h);
                let tn = t + (k1.dt * (2.0 / 9.0) + k2.dt * (1.0 / 3.0) + k3.dt * (4.0 / 9.0)) * h;
                if tn > t_limit && !last_try {
                    h *= 0.9 * clamp((t_limit - t) / (tn - t), 0.05, 1.0);
                    continue;
                }
                var factor = 5.0;
                if err > 0.0 {
                    factor = clamp(0.9 * pow(rk_tol / err, 1.0 / 3.0), 0.2, 5.0);
                }
                if err <= rk_tol || last_try {
                    t = tn;
                    x = xn;
                    done += h;
                    k1 = k4;
                    h_last = h;
                    if last_try || t >= t_limit - 1e-7 {
                        break;
                    }
                }
                h *= factor;
            }
            have_k1 = true;
        }
        if in_bracket {
            continue;
        }
        have_prev = true;
        covered = done;
        stepped = true;
        if t > t_end {
            if frame.flags.z != 0u && !naive {
                // The CPU corrects the drift before it reports the miss point.
                let projected = newton(x, origin + dir * t, 1u);
                out.deformer_evals += projected.evals;
                if len3(projected.x - x) < 0.5 * d {
                    x = projected.x;
                }
            }
            out.t = t_end;
            out.x_hat = x;
            out.termination = TERM_MISS;
            return out;
        }
    }
    out.x_hat = x;
    out.t = t;
    return out;
}

// `Aabb::ray_interval`; x > y when the ray misses the box.
fn ray_interval(bmin: vec3<f32>, bmax: vec3<f32>, origin: vec3<f32>, dir: vec3<f32>) -> vec2<f32> {
    let inv = 1.0 / dir;
    let t0 = (bmin - origin) * inv;
    let t1 = (bmax - origin) * inv;
    var lo = min(t0, t1);
    var hi = max(t0, t1);
    lo = select(lo, vec3<f32>(-infinity()), lo != lo);
    hi = select(hi, vec3<f32>(infinity()), hi != hi);
    let near = max(max_element(lo), 0.0);
    let far = min_element(hi);
    return vec2<f32>(near, far);
}

fn ray_direction(i: u32, j: u32) -> vec3<f32> {
    let w = f32(frame.size.x);
    let h = f32(frame.size.y);
    let tan_half = frame.forward.w;
    let x = ((f32(i) + 0.5) / w * 2.0 - 1.0) * tan_half * frame.right.w;
    let y = (1.0 - (f32(j) + 0.5) / h * 2.0) * tan_half;
    return normalized(frame.forward.xyz + frame.right.xyz * x + frame.up.xyz * y);
}

// ---- the trace passes ----

// Most intervals a pixel traces: one per entry layer, and one more when the eye is inside.
const MAX_INTERVALS: u32 = 8u;

struct Crossing {
    valid: bool,
    t: f32,
    x_hat: vec3<f32>,
}

fn crossing(i: u32, j: u32, layer: u32) -> Crossing {
    let v = bitcast<vec4<f32>>(textureLoad(hull_layers, vec2<u32>(i, j), layer, 0));
    return Crossing(v.x >= 0.0, v.x, v.yzw);
}

struct Intervals {
    count: u32,
    start: array<f32, MAX_INTERVALS>,
    end: array<f32, MAX_INTERVALS>,
    has_entry: array<bool, MAX_INTERVALS>,
    point: array<vec3<f32>, MAX_INTERVALS>,
}

// Pairs the front (entry) and back (exit) crossings as `hull::intervals_from_hits` does: an entry
// opens an interval, the next exit closes it; a first crossing that is an exit means the eye is
// inside (an interval from 0 without entry). Only the first `frame.size.w` crossings of each kind
// are known: once the entries run out, the open interval is closed by the next exit and the walk
// ends; an interval still open at the end runs to the maximum distance.
fn hull_intervals(i: u32, j: u32) -> Intervals {
    var out: Intervals;
    out.count = 0u;
    let count = frame.size.w;
    let t_max = frame.trace.z;
    var fi = 0u;
    var bi = 0u;
    var open = false;
    var open_start = 0.0;
    var open_entry = false;
    var open_point = vec3<f32>(0.0);
    let first_front = crossing(i, j, 0u);
    let first_back = crossing(i, j, 1u);
    if first_back.valid && (!first_front.valid || first_back.t < first_front.t) {
        open = true;
    }
    for (var guard = 0u; guard < 2u * count + 1u; guard++) {
        var front = Crossing(false, 0.0, vec3<f32>(0.0));
        var back = Crossing(false, 0.0, vec3<f32>(0.0));
        if fi < count {
            front = crossing(i, j, 2u * fi);
        }
        if bi < count {
            back = crossing(i, j, 2u * bi + 1u);
        }
        if !front.valid && !back.valid {
            break;
        }
        let take_front = front.valid && (!back.valid || front.t <= back.t);
        if take_front {
            if front.t > t_max {
                break;
            }
            if !open {
                open = true;
                open_start = front.t;
                open_entry = true;
                open_point = front.x_hat;
            }
            fi += 1u;
        } else {
            if back.t > t_max {
                break;
            }
            if open && out.count < MAX_INTERVALS {
                out.start[out.count] = open_start;
                out.end[out.count] = back.t;
                out.has_entry[out.count] = open_entry;
                out.point[out.count] = open_point;
                out.count += 1u;
                open = false;
            }
            bi += 1u;
            if fi >= count {
                return out;
            }
        }
    }
    if open && out.count < MAX_INTERVALS {
        out.start[out.count] = open_start;
        out.end[out.count] = t_max;
        out.has_entry[out.count] = open_entry;
        out.point[out.count] = open_point;
        out.count += 1u;
    }
    return out;
}

// The edits alone along the straight ray over [t_start, t_end] (`sphere_trace` of the gap
// evaluator, whose input is ABSENT, with its hit refinement).
fn trace_edits_gap(origin: vec3<f32>, dir: vec3<f32>, t_start: f32, t_end: f32) -> Trace {
    var t = t_start;
    let lipschitz = frame.edits.y;
    var have_prev = false;
    var t_prev = 0.0;
    var d_prev = 0.0;
    var in_bracket = false;
    var br = Bracket(0.0, 0.0, 0.0, 0.0, 0, 0u);
    var base = 0.0;
    for (var i = 0u; i < frame.size.z; i++) {
        let p = origin + dir * t;
        let d = eval_edits(p, ABSENT, vec3<f32>(0.0)).x / lipschitz;
        let near = frame.trace.y * max(t, 1e-3);
        let tol = REFINE_TOLERANCE * near;
        if in_bracket {
            if abs(d) <= tol {
                return Trace(t, p, TERM_HIT, i + 1u, 0u);
            }
            bracket_update(&br, t - base, d);
            if bracket_done(br, tol) {
                let ta = base + br.a;
                return Trace(ta, origin + dir * ta, TERM_HIT, i + 1u, 0u);
            }
            t = base + bracket_next(br);
            continue;
        }
        let rest = remaining(d, d_prev, t - t_prev, have_prev, tol);
        if rest.x > 0.0 {
            let th = t + rest.y;
            return Trace(th, origin + dir * th, TERM_HIT, i + 1u, 0u);
        }
        if d < 0.0 {
            br = Bracket(0.0, d_prev, t - t_prev, d, 0, 0u);
            base = t_prev;
            t = t_prev + bracket_next(br);
            in_bracket = true;
            continue;
        }
        let step = step_length(d, d_prev, t - t_prev, have_prev, near, d);
        t_prev = t;
        d_prev = d;
        have_prev = true;
        t += step;
        if t > t_end {
            return Trace(t_end, p, TERM_MISS, i + 1u, 0u);
        }
    }
    return Trace(t, origin + dir * t, TERM_MAX_ITERATIONS, frame.size.z, 0u);
}

fn write_hit(index: u32, found: bool, t: f32, x_hat: vec3<f32>, termination: u32, sdf: u32, deformer: u32) {
    var w = -1.0;
    if found {
        w = t;
    }
    hits[index] = Hit(vec4<f32>(x_hat, w), vec4<u32>(termination, sdf, deformer, 0u));
}

// The curved-ray methods: every hull interval in order, the edits alone in the gaps between
// them; the first hit wins (`render_curved`).
@compute @workgroup_size(8, 8)
fn trace_curved(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    let j = id.y;
    if i >= frame.size.x || j >= frame.size.y {
        return;
    }
    let index = j * frame.size.x + i;
    let origin = frame.eye.xyz;
    let dir = ray_direction(i, j);
    let intervals = hull_intervals(i, j);
    var gap_from = 0.0;
    var gap_to = -1.0;
    if has_edits() {
        let e = ray_interval(frame.edit_min.xyz, frame.edit_max.xyz, origin, dir);
        gap_from = e.x;
        gap_to = min(e.y, frame.trace.z);
    }
    var found = false;
    var hit_t = 0.0;
    var hit_x = vec3<f32>(0.0);
    var termination = TERM_MISS;
    var failure = TERM_HIT;
    var sdf_evals = 0u;
    var deformer_evals = 0u;
    // Where an interval's trace first stopped at a fold-over (`PixelTrace::fold_at`).
    var fold_found = false;
    var fold_at = vec3<f32>(0.0);
    // Stage s < count traces the gap before interval s, then the interval; stage count traces
    // the gap after the last one.
    for (var s = 0u; s <= intervals.count; s++) {
        var before = infinity();
        if s < intervals.count {
            before = intervals.start[s];
        }
        var gap_hit = false;
        let b = min(before, gap_to);
        if has_edits() && b > gap_from {
            let r = trace_edits_gap(origin, dir, gap_from, b);
            sdf_evals += r.sdf_evals;
            termination = r.termination;
            gap_hit = r.termination == TERM_HIT;
            hit_t = r.t;
        }
        if s == intervals.count && !gap_hit {
            break;
        }
        let needs_start = !gap_hit && !intervals.has_entry[s];
        var start = vec3<f32>(0.0);
        if gap_hit || needs_start {
            // x̂ of a hit on an edit, or of the eye inside the hull, by one Newton inversion.
            var goal = origin;
            if gap_hit {
                goal = origin + dir * hit_t;
            }
            let inv = invert(goal, goal);
            if gap_hit {
                found = true;
                hit_x = select(goal, inv.x, inv.ok);
                break;
            }
            if !inv.ok {
                if failure == TERM_HIT {
                    failure = TERM_NEWTON_FAILURE;
                }
                gap_from = max(gap_from, intervals.end[s]);
                continue;
            }
            start = inv.x;
        } else {
            start = intervals.point[s];
        }
        gap_from = max(gap_from, intervals.end[s]);
        let r = trace_curve(origin, dir, intervals.start[s], intervals.end[s], start);
        sdf_evals += r.sdf_evals;
        deformer_evals += r.deformer_evals;
        termination = r.termination;
        if r.termination == TERM_FOLD_OVER && !fold_found {
            fold_found = true;
            fold_at = r.x_hat;
        }
        if r.termination == TERM_HIT {
            found = true;
            hit_t = r.t;
            hit_x = r.x_hat;
            break;
        }
        if r.termination != TERM_MISS && failure == TERM_HIT {
            failure = r.termination;
        }
    }
    if !found && failure != TERM_HIT {
        termination = failure;
    }
    write_hit(index, found, hit_t, hit_x, termination, sdf_evals, deformer_evals);
    if fold_found {
        // `render_curved`: the deformer that folds, one more deformer evaluation.
        hits[index].state.z += 1u;
        hits[index].state.w = stack_fold_layer(fold_at, frame.deform.x) + 1u;
    }
}

// The undeformed method: plain sphere tracing of S inside its bounds (`trace::render`).
@compute @workgroup_size(8, 8)
fn trace_undeformed(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    let j = id.y;
    if i >= frame.size.x || j >= frame.size.y {
        return;
    }
    let index = j * frame.size.x + i;
    let origin = frame.eye.xyz;
    let dir = ray_direction(i, j);
    let iv = ray_interval(frame.bounds_min.xyz, frame.bounds_max.xyz, origin, dir);
    let t1 = min(iv.y, frame.trace.z);
    if iv.x > t1 {
        write_hit(index, false, 0.0, vec3<f32>(0.0), TERM_MISS, 0u, 0u);
        return;
    }
    // `sphere_trace` with its hit refinement.
    var t = iv.x;
    var have_prev = false;
    var t_prev = 0.0;
    var d_prev = 0.0;
    var in_bracket = false;
    var br = Bracket(0.0, 0.0, 0.0, 0.0, 0, 0u);
    var base = 0.0;
    for (var k = 0u; k < frame.size.z; k++) {
        let d = base_distance(origin + dir * t) / frame.trace.x;
        let near = frame.trace.y * max(t, 1e-3);
        let tol = REFINE_TOLERANCE * near;
        var hit = false;
        var t_hit = t;
        if in_bracket {
            if abs(d) <= tol {
                hit = true;
            } else {
                bracket_update(&br, t - base, d);
                if bracket_done(br, tol) {
                    hit = true;
                    t_hit = base + br.a;
                } else {
                    t = base + bracket_next(br);
                    continue;
                }
            }
        } else {
            let rest = remaining(d, d_prev, t - t_prev, have_prev, tol);
            if rest.x > 0.0 {
                hit = true;
                t_hit = t + rest.y;
            } else if d < 0.0 {
                br = Bracket(0.0, d_prev, t - t_prev, d, 0, 0u);
                base = t_prev;
                t = t_prev + bracket_next(br);
                in_bracket = true;
                continue;
            }
        }
        if hit {
            write_hit(index, true, t_hit, origin + dir * t_hit, TERM_HIT, k + 1u, 0u);
            return;
        }
        let step = step_length(d, d_prev, t - t_prev, have_prev, near, d);
        t_prev = t;
        d_prev = d;
        have_prev = true;
        t += step;
        if t > t1 {
            write_hit(index, false, 0.0, vec3<f32>(0.0), TERM_MISS, k + 1u, 0u);
            return;
        }
    }
    write_hit(index, false, 0.0, vec3<f32>(0.0), TERM_MAX_ITERATIONS, frame.size.z, 0u);
}

// ---- the shading pass ----

// The largest singular value of `m` by eight power-iteration steps on mᵀm (`spectral_norm`).
fn spectral_norm(m: mat3x3<f32>) -> f32 {
    let mtm = transpose(m) * m;
    var v = normalized(vec3<f32>(1.0));
    for (var k = 0; k < 8; k++) {
        v = normalize_or(mtm * v, vec3<f32>(1.0, 0.0, 0.0));
    }
    return len3(m * v);
}

fn background(dir: vec3<f32>) -> vec3<f32> {
    let up = pow_pos(clamp(dir.y, 0.0, 1.0), 0.6);
    return mix(frame.horizon.xyz, frame.zenith.xyz, up);
}

const TETRAHEDRON: array<vec3<f32>, 4> = array<vec3<f32>, 4>(
    vec3<f32>(1.0, -1.0, -1.0),
    vec3<f32>(-1.0, -1.0, 1.0),
    vec3<f32>(-1.0, 1.0, -1.0),
    vec3<f32>(1.0, 1.0, 1.0),
);

// Shading samples, all through one evaluation of S (and of the edits) per sample.
const PHASE_SHADOW: u32 = 0u;
const PHASE_OCCLUSION: u32 = 1u;
const PHASE_DONE: u32 = 2u;

// Colours the hits (`shade` with the field of `DeformedShadingField`, or of S itself for the
// undeformed method): normal J⁻ᵀ∇S (or the edited field's deformed-space gradient), albedo, key
// light with a soft shadow, sky with ambient occlusion, specular and fresnel.
//
// The deformed field at a deformed point q is S(x̂)/‖J⁻¹(x̂)‖₂ with x̂ = D⁻¹(q) by six Newton
// steps from the previous sample (else from q), the last good value where both fail. Without
// edits the shadow ray's curved image is followed from the Newton inverse of its start, as the
// CPU follows it inside the hull; the CPU also skips the space between hull intervals, which the
// GPU (with no hull for shadow rays) crosses along the curve.
@compute @workgroup_size(8, 8)
fn shade(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    let j = id.y;
    if i >= frame.size.x || j >= frame.size.y {
        return;
    }
    let index = j * frame.size.x + i;
    let dir = ray_direction(i, j);
    let hit = hits[index];
    if hit.point.w < 0.0 {
        pixels[index] = Pixel(vec4<f32>(background(dir), -1.0), vec4<u32>(hit.state.y, 0u, hit.state.x | (hit.state.w << FOLD_SHIFT), hit.state.z));
        return;
    }
    let undeformed = frame.flags.w == METHOD_UNDEFORMED;
    let edits = has_edits() && !undeformed;
    let origin = frame.eye.xyz;
    let t_hit = hit.point.w;
    let x_hit = hit.point.xyz;
    let p = origin + dir * t_hit;
    let size = frame.trace.w;
    let lipschitz = frame.integrator.w;
    let footprint = frame.up.w * t_hit;
    let h = max(0.5 * footprint, 1e-5 * size);
    var deformer_evals = hit.state.z;
    // 0, or 1 + the stack index of the deformer that folds space on the pixel's path.
    var fold = hit.state.w;

    // Normal (samples 0–3) and albedo (sample 4), one evaluation each.
    var g = vec3<f32>(0.0);
    var albedo = vec3<f32>(0.0);
    for (var k = 0u; k < 5u; k++) {
        var offset = vec3<f32>(0.0);
        if k < 4u {
            offset = TETRAHEDRON[k] * h;
        }
        let q = p + offset;
        var xs = x_hit + offset;
        if undeformed {
            xs = p + offset;
        } else if edits && k < 4u {
            // `edited_normal`: x̂ of each sample by four Newton steps from the hit's.
            xs = x_hit;
            for (var s = 0; s < 4; s++) {
                let ev = stack(xs);
                deformer_evals += 1u;
                let step = inverse3(ev.jacobian) * (ev.position - q);
                if !finite3(step) {
                    break;
                }
                xs -= step;
            }
        }
        var v = eval_base(xs);
        if edits {
            v = eval_edits(q, v.x, v.yzw);
        }
        if k < 4u {
            g += TETRAHEDRON[k] * v.x;
        } else {
            albedo = v.yzw;
        }
    }
    g = g / (4.0 * h);
    var n = vec3<f32>(0.0);
    if undeformed {
        n = normalize_or(g, -dir);
    } else {
        let e = stack(x_hit);
        deformer_evals += 1u;
        if edits {
            n = normalize_or(g, -dir);
        } else {
            n = normalize_or(transpose(inverse3(e.jacobian)) * g, -dir);
        }
        let det = det3(e.jacobian);
        if fold == 0u && (det != det || det <= 0.0) {
            // The hit lies in folded space: the J evaluated for its normal says so.
            fold = stack_fold_layer(x_hit, frame.deform.x) + 1u;
            deformer_evals += 1u;
        }
    }

    let to_light = normalized(frame.light_dir.xyz);
    let lambert = max(dot(n, to_light), 0.0);
    let hardness = frame.light_color.w;
    let curve_shadow = !undeformed && !edits;
    var phase = PHASE_OCCLUSION;
    if lambert > 0.0 && hardness > 0.0 {
        phase = PHASE_SHADOW;
    }
    if phase == PHASE_OCCLUSION && frame.deform.y == 0u {
        phase = PHASE_DONE;
    }
    var shading_evals = 5u;
    // Shadow state: from p + n·2e-3·size towards the light, t from 1e-3·size.
    let shadow_origin = p + n * (2e-3 * size);
    let t_start = 1e-3 * size;
    var res = 1.0;
    var shadow_t = t_start;
    var shadow_steps = 0u;
    var curve_t = 0.0;
    // Curved shadow: x̂ on the curve, set by a Newton hop to the ray's start at the first step.
    var curve_x = x_hit;
    var curve_u = vec3<f32>(0.0);
    var curve_started = false;
    // Occlusion state.
    var occ = 0.0;
    var occ_weight = 1.0;
    var occ_i = 1u;
    // Newton continuation state of the deformed field.
    var guess = x_hit;
    var last = 3.4028235e38;
    for (var guard = 0u; guard < 200u; guard++) {
        if phase == PHASE_DONE {
            break;
        }
        let in_shadow = phase == PHASE_SHADOW;
        var q = p;
        if in_shadow {
            q = shadow_origin + to_light * shadow_t;
        } else {
            q = p + n * (0.02 * size * f32(occ_i));
        }
        // Where S is evaluated for this sample and the factor from S/L to a deformed distance.
        var xs = q;
        var factor = 1.0;
        var usable = true;
        if !undeformed {
            if in_shadow && curve_shadow {
                if !curve_started {
                    curve_x = newton(x_hit, shadow_origin + to_light * t_start, 6u).x;
                    curve_started = true;
                }
                let k = velocity(curve_x, to_light);
                if !k.ok {
                    phase = select(PHASE_DONE, PHASE_OCCLUSION, frame.deform.y != 0u);
                    continue;
                }
                xs = curve_x;
                curve_u = k.u;
                factor = k.dt;
            } else {
                let tolerance = 1e-3 * (1.0 + len3(q));
                usable = false;
                for (var attempt = 0u; attempt < 2u; attempt++) {
                    let seed = select(q, guess, attempt == 0u);
                    let x = newton(seed, q, 6u).x;
                    let e = stack(x);
                    let det = det3(e.jacobian);
                    if len3(e.position - q) <= tolerance && !(det != det || det <= 0.0) {
                        usable = true;
                        guess = x;
                        xs = x;
                        factor = 1.0 / max(spectral_norm(inverse3(e.jacobian)), 1e-6);
                        break;
                    }
                }
            }
        }
        var value = last;
        if usable {
            value = eval_base(xs).x * factor;
            if edits {
                value = eval_edits(q, value, vec3<f32>(0.0)).x;
            }
            last = value;
        }
        let d = value / lipschitz;
        shading_evals += 1u;
        if in_shadow {
            let tt = select(shadow_t, curve_t + t_start, curve_shadow);
            shadow_steps += 1u;
            res = min(res, hardness * d / tt);
            let next = tt + clamp(d, 2e-3 * size, 0.04 * size);
            let more = res >= 1e-3 && next <= 2.0 * size && shadow_steps < 96u;
            if !more {
                phase = select(PHASE_DONE, PHASE_OCCLUSION, frame.deform.y != 0u);
                continue;
            }
            if curve_shadow {
                // Advance the deformed distance by the midpoint rule: σ = step / (dt/dσ).
                let sigma = (next - tt) / factor;
                let km = velocity(curve_x + curve_u * (0.5 * sigma), to_light);
                if !km.ok {
                    phase = select(PHASE_DONE, PHASE_OCCLUSION, frame.deform.y != 0u);
                    continue;
                }
                curve_x += km.u * sigma;
                curve_t += km.dt * sigma;
            } else {
                shadow_t = next;
            }
        } else {
            let hh = 0.02 * size * f32(occ_i);
            occ += max(hh - d, 0.0) * occ_weight;
            occ_weight *= 0.75;
            occ_i += 1u;
            if occ_i > 5u {
                phase = PHASE_DONE;
            }
        }
    }
    let r = clamp(res, 0.0, 1.0);
    let shadow = r * r * (3.0 - 2.0 * r);
    var ao = 1.0;
    if frame.deform.y != 0u {
        ao = clamp(1.0 - 2.5 * occ / (0.02 * size * 5.0), 0.0, 1.0);
    }
    let half_vec = normalized(to_light - dir);
    let specular = pow_pos(max(dot(n, half_vec), 0.0), 40.0) * 0.25 * shadow * sqrt(min(lambert, 1.0));
    let f = clamp(1.0 + dot(n, dir), 0.0, 1.0);
    let fresnel = f * f * f * f;
    let sky = frame.sky.xyz * (0.55 + 0.45 * n.y) * ao;
    let bounce = vec3<f32>(0.35, 0.3, 0.25) * max(0.5 - 0.5 * n.y, 0.0) * 0.4 * ao;
    let key = frame.light_color.xyz * frame.light_dir.w * lambert * shadow;
    let color = albedo * (key + sky + bounce) + frame.light_color.xyz * specular
        + frame.sky.xyz * fresnel * 0.2 * ao;
    pixels[index] = Pixel(vec4<f32>(color, t_hit), vec4<u32>(hit.state.y, shading_evals, TERM_HIT | (fold << FOLD_SHIFT), deformer_evals));
}

// ---- volume mode (`trace::volume`) ----

fn volume_u(i: u32) -> u32 {
    return bitcast<u32>(volume[i]);
}

// `DensityField::from_distance`: the density given S = `s` at `x_hat`.
fn density_from_distance(s: f32, x_hat: vec3<f32>) -> f32 {
    let ramp = clamp(0.5 - s / volume[1], 0.0, 1.0);
    if ramp == 0.0 {
        return 0.0;
    }
    var noise = 0.0;
    let count = volume_u(9u);
    for (var k = 0u; k < count; k++) {
        let o = 10u + 14u * k;
        let rotation = mat3x3<f32>(
            vec3<f32>(volume[o + 2u], volume[o + 3u], volume[o + 4u]),
            vec3<f32>(volume[o + 5u], volume[o + 6u], volume[o + 7u]),
            vec3<f32>(volume[o + 8u], volume[o + 9u], volume[o + 10u]),
        );
        let q = rotation * x_hat * volume[o + 1u] + vec3<f32>(volume[o + 11u], volume[o + 12u], volume[o + 13u]);
        noise += volume[o] * sin(q.x) * sin(q.y) * sin(q.z);
    }
    return volume[0] * ramp * max(1.0 + volume[8] * noise, 0.0);
}

struct VelocityDet {
    ok: bool,
    u: vec3<f32>,
    dt: f32,
    det: f32,
}

// `velocity_det`: (v/|v|, 1/|v|, det J) with v = J⁻¹ω; not ok on fold-over.
fn velocity_det(x: vec3<f32>, dir: vec3<f32>) -> VelocityDet {
    let j = stack(x).jacobian;
    let det = det3(j);
    if !(finite1(det) && det > 0.0) {
        return VelocityDet(false, vec3<f32>(0.0), 0.0, 0.0);
    }
    let v = inverse3(j) * dir;
    let speed = len3(v);
    if !(finite1(speed) && speed > 0.0) {
        return VelocityDet(false, vec3<f32>(0.0), 0.0, 0.0);
    }
    return VelocityDet(true, v / speed, 1.0 / speed, det);
}

// Volume mode: the density ρ(x̂)/det J integrated (emission–absorption) along the curved rays of
// every hull interval (`render_volume`, `march_ray`, `march_interval`). The CPU samples a step's
// end point inside the step; here the sample at the top of the next iteration completes the
// step, so one call evaluates S and J per iteration (the same samples in the same order).
@compute @workgroup_size(8, 8)
fn trace_volume(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    let j = id.y;
    if i >= frame.size.x || j >= frame.size.y {
        return;
    }
    let index = j * frame.size.x + i;
    let origin = frame.eye.xyz;
    let dir = ray_direction(i, j);
    let intervals = hull_intervals(i, j);
    let step = volume[2];
    let max_steps = volume_u(3u);
    let lipschitz = volume[4];
    let emit = vec3<f32>(volume[5], volume[6], volume[7]);
    let support = 0.5 * volume[1];
    var color = vec3<f32>(0.0);
    var transmittance = 1.0;
    var depth = -1.0;
    var evals = 0u;
    for (var s = 0u; s < intervals.count; s++) {
        let t_start = intervals.start[s];
        let t_end = intervals.end[s];
        // One Newton inversion of the ray's point at t_start: from the interpolated entry point,
        // or from the eye when the eye is inside (where failure skips the interval).
        var guess = origin;
        if intervals.has_entry[s] {
            guess = intervals.point[s];
        }
        let inv = invert(origin + dir * t_start, guess);
        if !intervals.has_entry[s] && !inv.ok {
            continue;
        }
        var x = select(guess, inv.x, inv.ok);
        var t = t_start;
        var have_here = false;
        var here_s = 0.0;
        var here_albedo = vec3<f32>(0.0);
        var here_u = vec3<f32>(0.0);
        var here_det = 1.0;
        // The step whose end point the next sample completes: its start's density and colour,
        // its length in t and its start t.
        var pending = false;
        var a_density = 0.0;
        var a_color = vec3<f32>(0.0);
        var pending_dt = 0.0;
        var pending_t = 0.0;
        var folded = false;
        for (var k = 0u; k < max_steps + 1u; k++) {
            if !pending && (t >= t_end || transmittance < 1e-4) {
                break;
            }
            if !have_here {
                let v = velocity_det(x, dir);
                if !v.ok {
                    folded = true;
                    break;
                }
                let sample = eval_base(x);
                evals += 1u;
                here_s = sample.x;
                here_albedo = sample.yzw;
                here_u = v.u;
                here_det = v.det;
                have_here = true;
            }
            if pending {
                // `accumulate`: trapezoid-averaged density and colour over the step.
                pending = false;
                let b_density = density_from_distance(here_s, x) / here_det;
                let b_color = here_albedo * emit;
                let tau = 0.5 * (a_density + b_density) * pending_dt;
                if tau > 0.0 {
                    var weight = 0.5;
                    if a_density + b_density > 0.0 {
                        weight = b_density / (a_density + b_density);
                    }
                    let c = mix(a_color, b_color, weight);
                    let t0 = transmittance;
                    let t1 = t0 * exp(-tau);
                    color += c * (t0 - t1);
                    if depth < 0.0 && t1 < 0.5 {
                        let f = clamp(log(2.0 * t0) / tau, 0.0, 1.0);
                        depth = pending_t + f * pending_dt;
                    }
                    transmittance = t1;
                }
                if t >= t_end || transmittance < 1e-4 {
                    break;
                }
            }
            let skip = (here_s - support) / lipschitz;
            var h = step;
            if skip > step {
                h = skip;
            }
            let mid = velocity_det(x + here_u * (0.5 * h), dir);
            if !mid.ok {
                folded = true;
                break;
            }
            let x_next = x + mid.u * h;
            let dt = min(mid.dt * h, max(t_end - t, 0.0));
            if skip <= step {
                pending = true;
                a_density = density_from_distance(here_s, x) / here_det;
                a_color = here_albedo * emit;
                pending_dt = dt;
                pending_t = t;
            }
            x = x_next;
            t += dt;
            have_here = false;
        }
        if transmittance < 1e-4 {
            break;
        }
    }
    let out = color + background(dir) * transmittance;
    var termination = TERM_MISS;
    if depth >= 0.0 {
        termination = TERM_HIT;
    }
    pixels[index] = Pixel(vec4<f32>(out, depth), vec4<u32>(evals, 0u, termination, 0u));
}
