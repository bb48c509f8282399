// The deformer stack, as a library: `stack_eval` gives the position and chain-rule Jacobian of a
// `GpuDeformStack` at a point, mirroring `sinew_core::deform` (`DeformerStack::eval` and each kind's `Deform::eval`) operation
// for operation. The `DEFORM_*` kind tags come from the generated prelude. Kernels that include
// it declare `layers: array<Layer>` and `data: array<f32>` storage bindings of their own.
//
// Parameter layouts (offsets from `Layer.offset` into `data`) are written by
// `crates/gpu/src/kernels/deform/mod.rs`; keep the two in sync.

struct Layer {
    kind: u32,
    offset: u32,
}

struct Evaluation {
    position: vec3<f32>,
    jacobian: mat3x3<f32>,
}

struct Basis {
    first: u32,
    values: vec4<f32>,
    derivs: vec4<f32>,
}

const IDENTITY: mat3x3<f32> = mat3x3<f32>(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);

fn f1(i: u32) -> f32 {
    return data[i];
}

fn u1(i: u32) -> u32 {
    return bitcast<u32>(data[i]);
}

fn v3(i: u32) -> vec3<f32> {
    return vec3<f32>(data[i], data[i + 1u], data[i + 2u]);
}

fn m3(i: u32) -> mat3x3<f32> {
    return mat3x3<f32>(v3(i), v3(i + 3u), v3(i + 6u));
}

// `a bᵀ`, as `sinew_core::deform::outer`.
fn outer(a: vec3<f32>, b: vec3<f32>) -> mat3x3<f32> {
    return mat3x3<f32>(a * b.x, a * b.y, a * b.z);
}

fn diagonal(s: f32) -> mat3x3<f32> {
    return mat3x3<f32>(s, 0.0, 0.0, 0.0, s, 0.0, 0.0, 0.0, s);
}

// glam's `Mat3::from_axis_angle`, term for term.
fn axis_angle(axis: vec3<f32>, angle: f32) -> mat3x3<f32> {
    let s = sin(angle);
    let c = cos(angle);
    let xs = axis * s;
    let x = axis.x;
    let y = axis.y;
    let z = axis.z;
    let sq = axis * axis;
    let omc = 1.0 - c;
    let xyomc = x * y * omc;
    let xzomc = x * z * omc;
    let yzomc = y * z * omc;
    return mat3x3<f32>(
        vec3<f32>(sq.x * omc + c, xyomc + xs.z, xzomc - xs.y),
        vec3<f32>(xyomc - xs.z, sq.y * omc + c, yzomc + xs.x),
        vec3<f32>(xzomc + xs.y, yzomc - xs.x, sq.z * omc + c),
    );
}

// Twist: origin (3), unit axis (3), rate (1).
fn eval_twist(o: u32, p: vec3<f32>) -> Evaluation {
    let origin = v3(o);
    let n = v3(o + 3u);
    let rate = f1(o + 6u);
    let r = p - origin;
    let rotation = axis_angle(n, rate * dot(r, n));
    let turned = rotation * r;
    return Evaluation(origin + turned, rotation + outer(cross(n, turned), n * rate));
}

// `(sin θ, cos θ, sin θ / k, (1 − cos θ) / k)` for `θ = k y`, as `bend.rs::arc`.
fn arc(k: f32, y: f32) -> vec4<f32> {
    if k == 0.0 {
        return vec4<f32>(0.0, 1.0, y, 0.0);
    }
    let theta = k * y;
    let s = sin(theta);
    let c = cos(theta);
    let half = sin(0.5 * theta);
    return vec4<f32>(s, c, s / k, 2.0 * half * half / k);
}

// Bend: origin (3), frame columns x, y, z (9), rate, range start, range end.
fn eval_bend(o: u32, p: vec3<f32>) -> Evaluation {
    let origin = v3(o);
    let frame = m3(o + 3u);
    let k = f1(o + 12u);
    let lo = f1(o + 13u);
    let hi = f1(o + 14u);
    let l = transpose(frame) * (p - origin);
    let y_hat = clamp(l.y, lo, hi);
    let a = arc(k, y_hat);
    let s = a.x;
    let c = a.y;
    let beyond = l.y - y_hat;
    let position = vec3<f32>(l.x, -s * l.z + a.z + c * beyond, c * l.z + a.w + s * beyond);
    var stretch = 1.0;
    if l.y >= lo && l.y <= hi {
        stretch = 1.0 - k * l.z;
    }
    let jacobian = mat3x3<f32>(
        vec3<f32>(1.0, 0.0, 0.0),
        vec3<f32>(0.0, c * stretch, s * stretch),
        vec3<f32>(0.0, -s, c),
    );
    return Evaluation(origin + frame * position, frame * jacobian * transpose(frame));
}

// Kelvinlet: centre (3), scale count (u32 bits), radii (3), weights (3), β, 1 / normalisation,
// then the amount: grab Δ·gain (3); twist |ω| (1) and ω̂ (3); scale σ (1); pinch F·gain (9).
// Returns the radial profiles (A, A′/ρ-style factor, B, B′ factor), as `Kelvinlet::profile`.
fn kelvinlet_profile(kind: u32, o: u32, r2: f32) -> vec4<f32> {
    let count = u1(o + 3u);
    let beta = f1(o + 10u);
    let inv_norm = f1(o + 11u);
    var a = 0.0;
    var a_r = 0.0;
    var b = 0.0;
    var b_r = 0.0;
    for (var i = 0u; i < count; i++) {
        let e = f1(o + 4u + i);
        let w = f1(o + 7u + i);
        let e2 = e * e;
        let inv = 1.0 / sqrt(r2 + e2);
        let inv2 = inv * inv;
        let inv3 = inv2 * inv;
        if kind == DEFORM_KELVINLET_GRAB {
            a += w * ((1.0 - beta) * inv + 0.5 * e2 * inv3);
            a_r += w * (-(1.0 - beta) * inv3 - 1.5 * e2 * inv3 * inv2);
            b += w * beta * inv3;
            b_r += w * (-3.0 * beta * inv3 * inv2);
        } else if kind == DEFORM_KELVINLET_PINCH {
            let inv5 = inv3 * inv2;
            let inv7 = inv5 * inv2;
            a += w * ((2.0 * beta - 1.0) * inv3 - 1.5 * e2 * inv5);
            a_r += w * (-3.0 * (2.0 * beta - 1.0) * inv5 + 7.5 * e2 * inv7);
            b += w * (-3.0 * beta * inv5);
            b_r += w * (15.0 * beta * inv7);
        } else {
            let inv5 = inv3 * inv2;
            a += w * (inv3 + 1.5 * e2 * inv5);
            a_r += w * (-3.0 * inv5 - 7.5 * e2 * inv5 * inv2);
        }
    }
    return vec4<f32>(a * inv_norm, a_r * inv_norm, b * inv_norm, b_r * inv_norm);
}

fn eval_kelvinlet(kind: u32, o: u32, p: vec3<f32>) -> Evaluation {
    let centre = v3(o);
    let r = p - centre;
    let prof = kelvinlet_profile(kind, o, dot(r, r));
    let at = o + 12u;
    switch kind {
        case DEFORM_KELVINLET_GRAB: {
            let d = v3(at);
            let rd = dot(r, d);
            let u = d * prof.x + r * (prof.z * rd);
            let du = outer(d, r * prof.y) + (outer(r, d) + diagonal(rd)) * prof.z
                + outer(r, r * (prof.w * rd));
            return Evaluation(p + u, IDENTITY + du);
        }
        case DEFORM_KELVINLET_TWIST: {
            let angle = f1(at);
            if angle == 0.0 {
                return Evaluation(p, IDENTITY);
            }
            let n = v3(at + 1u);
            let rotation = axis_angle(n, angle * prof.x);
            let turned = rotation * r;
            return Evaluation(
                centre + turned,
                rotation + outer(cross(n, turned), r * (angle * prof.y)),
            );
        }
        case DEFORM_KELVINLET_SCALE: {
            let sigma = f1(at);
            return Evaluation(
                p + r * (sigma * prof.x),
                diagonal(1.0 + sigma * prof.x) + outer(r, r * (sigma * prof.y)),
            );
        }
        default: {
            // DEFORM_KELVINLET_PINCH
            let f = m3(at);
            let fr = f * r;
            let rfr = dot(r, fr);
            let u = fr * prof.x + r * (prof.z * rfr);
            let du = f * prof.x + outer(fr, r * prof.y)
                + (diagonal(rfr) + outer(r, fr * 2.0)) * prof.z
                + outer(r, r * (prof.w * rfr));
            return Evaluation(p + u, IDENTITY + du);
        }
    }
}

fn knot(k: i32, m: i32) -> f32 {
    return f32(clamp(k - 3, 0, m));
}

// `quadratic` holds the degree-2 functions span−2 ..= span; `N_{i,2} / (t_{i+3} − t_i)`.
fn spline_term(i: i32, span: i32, m: i32, quadratic: array<f32, 3>) -> f32 {
    let at = i - (span - 2);
    var quad = 0.0;
    if at >= 0 && at < 3 {
        quad = quadratic[at];
    }
    let width = knot(i + 3, m) - knot(i, m);
    if width > 0.0 {
        return quad / width;
    }
    return 0.0;
}

// The non-zero basis functions of `n` control points at `s`, as `ffd.rs::basis`.
fn ffd_basis(n: u32, s: f32) -> Basis {
    if n == 4u {
        let t = 1.0 - s;
        return Basis(
            0u,
            vec4<f32>(t * t * t, 3.0 * s * t * t, 3.0 * s * s * t, s * s * s),
            vec4<f32>(
                -3.0 * t * t,
                3.0 * t * t - 6.0 * s * t,
                6.0 * s * t - 3.0 * s * s,
                3.0 * s * s,
            ),
        );
    }
    let m = i32(n) - 3;
    let u = s * f32(m);
    let span = clamp(i32(floor(u)), 0, m - 1) + 3;
    var values = array<f32, 4>(1.0, 0.0, 0.0, 0.0);
    var quadratic = array<f32, 3>(0.0, 0.0, 0.0);
    var left = array<f32, 4>(0.0, 0.0, 0.0, 0.0);
    var right = array<f32, 4>(0.0, 0.0, 0.0, 0.0);
    for (var d = 1; d <= 3; d++) {
        left[d] = u - knot(span + 1 - d, m);
        right[d] = knot(span + d, m) - u;
        var saved = 0.0;
        for (var r = 0; r < d; r++) {
            let temp = values[r] / (right[r + 1] + left[d - r]);
            values[r] = saved + right[r + 1] * temp;
            saved = left[d - r] * temp;
        }
        values[d] = saved;
        if d == 2 {
            quadratic = array<f32, 3>(values[0], values[1], values[2]);
        }
    }
    let first = span - 3;
    var derivs = vec4<f32>(0.0);
    for (var r = 0; r < 4; r++) {
        let i = first + r;
        derivs[r] = 3.0 * (spline_term(i, span, m, quadratic) - spline_term(i + 1, span, m, quadratic))
            * f32(m);
    }
    return Basis(u32(first), vec4<f32>(values[0], values[1], values[2], values[3]), derivs);
}

// FFD: min (3), size = max − min (3), resolution (3 × u32 bits), offsets (3 per control point,
// x fastest, then y, then z).
fn eval_ffd(o: u32, p: vec3<f32>) -> Evaluation {
    let lo = v3(o);
    let size = v3(o + 3u);
    let nx = u1(o + 6u);
    let ny = u1(o + 7u);
    let nz = u1(o + 8u);
    let base = o + 9u;
    let s = (p - lo) / size;
    if !(all(s >= vec3<f32>(0.0)) && all(s <= vec3<f32>(1.0))) {
        return Evaluation(p, IDENTITY);
    }
    let bx = ffd_basis(nx, s.x);
    let by = ffd_basis(ny, s.y);
    let bz = ffd_basis(nz, s.z);
    var offset = vec3<f32>(0.0);
    var g0 = vec3<f32>(0.0);
    var g1 = vec3<f32>(0.0);
    var g2 = vec3<f32>(0.0);
    for (var c = 0u; c < 4u; c++) {
        for (var b = 0u; b < 4u; b++) {
            let row = bx.first + nx * ((by.first + b) + ny * (bz.first + c));
            let wyz = by.values[b] * bz.values[c];
            let dyz_y = by.derivs[b] * bz.values[c];
            let dyz_z = by.values[b] * bz.derivs[c];
            for (var a = 0u; a < 4u; a++) {
                let delta = v3(base + 3u * (row + a));
                offset += delta * (bx.values[a] * wyz);
                g0 += delta * (bx.derivs[a] * wyz);
                g1 += delta * (bx.values[a] * dyz_y);
                g2 += delta * (bx.values[a] * dyz_z);
            }
        }
    }
    return Evaluation(p + offset, IDENTITY + mat3x3<f32>(g0 / size.x, g1 / size.y, g2 / size.z));
}

// ---- skins ----

// A quaternion (xyz vector part, w scalar part) product, as `skin.rs::Q::mul`.
fn q_mul(a: vec4<f32>, b: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(b.xyz * a.w + a.xyz * b.w + cross(a.xyz, b.xyz), a.w * b.w - dot(a.xyz, b.xyz));
}

fn q_conj(q: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(-q.xyz, q.w);
}

// The matrix of x ↦ vec(q x q*), as `Q::sandwich`.
fn q_sandwich(q: vec4<f32>) -> mat3x3<f32> {
    let w = q.w;
    let v = q.xyz;
    return diagonal(w * w - dot(v, v)) + outer(v, v * 2.0)
        + mat3x3<f32>(vec3<f32>(0.0, v.z, -v.y), vec3<f32>(-v.z, 0.0, v.x), vec3<f32>(v.y, -v.x, 0.0)) * (2.0 * w);
}

// vec(a x b*) for a point x, as `Q::sandwich2`.
fn q_sandwich2(a: vec4<f32>, x: vec3<f32>, b: vec4<f32>) -> vec3<f32> {
    return q_mul(q_mul(a, vec4<f32>(x, 0.0)), q_conj(b)).xyz;
}

// Skin: mode (0 LBS, 1 DQS), joints, node counts (3), grid min (3), cell size (3), then 20 per
// joint (matrix columns, translation, real and dual quaternion), then 8 per node (four joints as
// bits, four weights: the grid's own values, `GridWeights::top4`). The weights are sampled as
// `GridWeights` samples them on the CPU: every corner of the point's
// cell contributes its four joints with its trilinear coefficient, and since LBS and the DQS
// blend are linear in the weights and their gradients, contributions of one joint simply add.
fn eval_skin(o: u32, p: vec3<f32>) -> Evaluation {
    let dqs = u1(o) != 0u;
    let joint_count = u1(o + 1u);
    let nodes = vec3<u32>(u1(o + 2u), u1(o + 3u), u1(o + 4u));
    let grid_min = v3(o + 5u);
    let cell = v3(o + 8u);
    let motions = o + 11u;
    let node_data = motions + 20u * joint_count;
    // `GridWeights::locate`.
    let g = (p - grid_min) / cell;
    var base = vec3<u32>(0u);
    var frac = vec3<f32>(0.0);
    var slope = vec3<f32>(0.0);
    for (var a = 0u; a < 3u; a++) {
        let last = f32(nodes[a] - 1u);
        let clamped = clamp(g[a], 0.0, last);
        let i = min(u32(floor(clamped)), nodes[a] - 2u);
        base[a] = i;
        frac[a] = clamped - f32(i);
        if g[a] >= 0.0 && g[a] <= last {
            slope[a] = 1.0 / cell[a];
        }
    }
    var position = vec3<f32>(0.0);
    var jacobian = mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
    var real = vec4<f32>(0.0);
    var dual = vec4<f32>(0.0);
    var d_real: array<vec4<f32>, 3>;
    var d_dual: array<vec4<f32>, 3>;
    for (var k = 0u; k < 3u; k++) {
        d_real[k] = vec4<f32>(0.0);
        d_dual[k] = vec4<f32>(0.0);
    }
    for (var c = 0u; c < 8u; c++) {
        let off = vec3<u32>(c & 1u, (c >> 1u) & 1u, (c >> 2u) & 1u);
        let f = select(vec3<f32>(1.0) - frac, frac, off == vec3<u32>(1u));
        let df = select(vec3<f32>(-1.0), vec3<f32>(1.0), off == vec3<u32>(1u));
        let coefficient = f.x * f.y * f.z;
        let d_coefficient = vec3<f32>(df.x * f.y * f.z, f.x * df.y * f.z, f.x * f.y * df.z) * slope;
        let at = base + off;
        let node = at.x + nodes.x * (at.y + nodes.y * at.z);
        let n = node_data + 8u * node;
        for (var s = 0u; s < 4u; s++) {
            let weight = f1(n + 4u + s);
            if weight <= 0.0 {
                continue;
            }
            let m = motions + 20u * u1(n + s);
            let w = weight * coefficient;
            let gw = d_coefficient * weight;
            if dqs {
                let qr = vec4<f32>(f1(m + 12u), f1(m + 13u), f1(m + 14u), f1(m + 15u));
                let qd = vec4<f32>(f1(m + 16u), f1(m + 17u), f1(m + 18u), f1(m + 19u));
                real += qr * w;
                dual += qd * w;
                for (var k = 0u; k < 3u; k++) {
                    d_real[k] += qr * gw[k];
                    d_dual[k] += qd * gw[k];
                }
            } else {
                let a = m3(m);
                let y = a * p + v3(m + 9u);
                position += y * w;
                jacobian += a * w + outer(y, gw);
            }
        }
    }
    if !dqs {
        return Evaluation(position, jacobian);
    }
    // D = (vec(b x̂ b*) + 2 vec(b_d b*)) / |b|², as `eval_dqs`.
    let norm = dot(real, real);
    let sandwich = q_sandwich(real);
    let numerator = sandwich * p + q_mul(dual, q_conj(real)).xyz * 2.0;
    let pos = numerator / norm;
    var columns: array<vec3<f32>, 3>;
    for (var k = 0u; k < 3u; k++) {
        let dr = d_real[k];
        let dd = d_dual[k];
        let d_numerator = q_sandwich2(dr, p, real) + q_sandwich2(real, p, dr)
            + (q_mul(dd, q_conj(real)).xyz + q_mul(dual, q_conj(dr)).xyz) * 2.0;
        let d_norm = 2.0 * dot(real, dr);
        columns[k] = (d_numerator - pos * d_norm) / norm;
    }
    return Evaluation(pos, sandwich * (1.0 / norm) + mat3x3<f32>(columns[0], columns[1], columns[2]));
}

// D = Dₙ ∘ … ∘ D₁ of the first `layer_count` layers at `point`: the position and J = Jₙ(xₙ₋₁) ⋯ J₁(x̂),
// as `DeformerStack::eval`.
// Layer `l` of the stack, on its own, at `position`.
fn layer_eval(l: u32, position: vec3<f32>) -> Evaluation {
    let layer = layers[l];
    var e = Evaluation(position, IDENTITY);
    switch layer.kind {
        case DEFORM_TWIST: {
            e = eval_twist(layer.offset, position);
        }
        case DEFORM_BEND: {
            e = eval_bend(layer.offset, position);
        }
        case DEFORM_KELVINLET_GRAB, DEFORM_KELVINLET_TWIST, DEFORM_KELVINLET_SCALE,
            DEFORM_KELVINLET_PINCH: {
            e = eval_kelvinlet(layer.kind, layer.offset, position);
        }
        case DEFORM_FFD: {
            e = eval_ffd(layer.offset, position);
        }
        case DEFORM_SKIN: {
            e = eval_skin(layer.offset, position);
        }
        default: {}
    }
    return e;
}

fn stack_eval(point: vec3<f32>, layer_count: u32) -> Evaluation {
    var position = point;
    var jacobian = IDENTITY;
    for (var l = 0u; l < layer_count; l++) {
        let e = layer_eval(l, position);
        // D = Dₙ ∘ … ∘ D₁: J = Jₙ(xₙ₋₁) ⋯ J₁(x̂), as `DeformerStack::eval`.
        position = e.position;
        jacobian = e.jacobian * jacobian;
    }
    return Evaluation(position, jacobian);
}

// `DeformerStack::fold_layer`: the first layer whose own det J ≤ 0 (or NaN) at the point it
// receives, else the one with the smallest det.
fn stack_fold_layer(point: vec3<f32>, layer_count: u32) -> u32 {
    var position = point;
    var smallest = 0u;
    var smallest_det = 3.4e38;
    for (var l = 0u; l < layer_count; l++) {
        let e = layer_eval(l, position);
        let det = dot(e.jacobian[2], cross(e.jacobian[0], e.jacobian[1]));
        if det != det || det <= 0.0 {
            return l;
        }
        if det < smallest_det {
            smallest = l;
            smallest_det = det;
        }
        position = e.position;
    }
    return smallest;
}
