// The parallel-stack solve of one point for one class (vitreous-core's `stack::solve_stack`, in
// f32), shared by the compute pass (`stack.wgsl`) and the vertex mode (`mesh_solve.wgsl`). The
// including shader declares `class_data: array<f32>` (48 floats a class, see `stack.wgsl`).
// Returns V.xyz relative to the eye and a status in w: 0 solved, 3 wrong side, 5 unreachable,
// 7 not converged.

const EPS: f32 = 1.1920929e-7;

fn cf(c: u32, i: u32) -> f32 {
    return class_data[c * 48u + i];
}

fn layer_tan(tau: f32, n_min: f32, n_j: f32) -> f32 {
    let r = n_min / n_j;
    let c = ((n_j - n_min) / n_j) * ((n_j + n_min) / n_j);
    if tau <= 1.0 {
        return r * tau / sqrt(1.0 + c * tau * tau);
    }
    let q = 1.0 / tau;
    return r / sqrt(q * q + c);
}

fn tan_ratio(tau: f32, n_min: f32, n_0: f32, n_j: f32) -> f32 {
    let c0 = ((n_0 - n_min) / n_0) * ((n_0 + n_min) / n_0);
    let cj = ((n_j - n_min) / n_j) * ((n_j + n_min) / n_j);
    var ratio: f32;
    if tau <= 1.0 {
        ratio = sqrt((1.0 + c0 * tau * tau) / (1.0 + cj * tau * tau));
    } else {
        let q2 = 1.0 / (tau * tau);
        ratio = sqrt((q2 + c0) / (q2 + cj));
    }
    return (n_0 / n_j) * ratio;
}

fn stack_solve(c: u32, m: vec3<f32>, max_iterations: u32) -> vec4<f32> {
    let a = mat3x3<f32>(
        vec3<f32>(cf(c, 0u), cf(c, 1u), cf(c, 2u)),
        vec3<f32>(cf(c, 3u), cf(c, 4u), cf(c, 5u)),
        vec3<f32>(cf(c, 6u), cf(c, 7u), cf(c, 8u)),
    );
    let p = a * m + vec3<f32>(cf(c, 9u), cf(c, 10u), cf(c, 11u));
    let u = vec3<f32>(cf(c, 12u), cf(c, 13u), cf(c, 14u));
    let k = u32(cf(c, 15u));
    // Layer thicknesses along u; within rounding of zero is zero, below it the wrong side.
    var h: array<f32, 17>;
    var n: array<f32, 17>;
    var prev = 0.0;
    for (var j = 0u; j < k; j++) {
        let s = cf(c, 16u + j);
        h[j] = s - prev;
        prev = s;
    }
    h[k] = dot(p, u) - prev;
    var n_min = 1e30;
    for (var j = 0u; j <= k; j++) {
        n[j] = cf(c, 32u + j);
        n_min = min(n_min, n[j]);
        let err = 2.0 * EPS * (abs(prev) + length(p));
        if h[j] < -err {
            return vec4<f32>(m, 3.0);
        }
        if h[j] <= err {
            h[j] = 0.0;
        }
    }
    let lateral = p - dot(p, u) * u;
    let x = length(lateral);
    // The stack equation g(tau) = sum h_j r_j tau / sqrt(1 + c_j tau^2) - X, safeguarded Newton.
    var s_sum = 0.0;
    var h_min = 0.0;
    var sup = 0.0;
    var curv = 0.0;
    for (var j = 0u; j <= k; j++) {
        let r = n_min / n[j];
        let cc = ((n[j] - n_min) / n[j]) * ((n[j] + n_min) / n[j]);
        s_sum += h[j] * r;
        if cc == 0.0 {
            h_min += h[j];
        } else {
            let sc = sqrt(cc);
            sup += h[j] * r / sc;
            curv += h[j] * r / (2.0 * cc * sc);
        }
    }
    var tau = 0.0;
    if x > 0.0 {
        if !(s_sum > 0.0) {
            return vec4<f32>(m, 5.0);
        }
        // A second lower bound (vitreous-core's `solve_tan`): the layers of larger index reach
        // at most `sup` laterally, those of the smallest carry the rest.
        var lo = x / s_sum;
        if h_min > 0.0 && x > sup {
            lo = max(lo, (x - sup) / h_min);
        }
        var hi: f32;
        if h_min > 0.0 {
            hi = x / h_min;
        } else {
            if !(x < sup) {
                return vec4<f32>(m, 5.0);
            }
            hi = sqrt(curv / (sup - x));
        }
        var lo_b = lo;
        var hi_b = max(hi, lo);
        var t = lo;
        var done = false;
        for (var it = 0u; it < max_iterations; it++) {
            var g = -x;
            var dg = 0.0;
            for (var j = 0u; j <= k; j++) {
                let r = n_min / n[j];
                let cc = ((n[j] - n_min) / n[j]) * ((n[j] + n_min) / n[j]);
                if t <= 1.0 {
                    let w = 1.0 + cc * t * t;
                    let sw = sqrt(w);
                    g += h[j] * r * t / sw;
                    dg += h[j] * r / (w * sw);
                } else {
                    let q = 1.0 / t;
                    let w = q * q + cc;
                    let sw = sqrt(w);
                    g += h[j] * r / sw;
                    dg += h[j] * r * (q * q * q) / (w * sw);
                }
            }
            if g == 0.0 {
                done = true;
                break;
            }
            if g < 0.0 { lo_b = t; } else { hi_b = t; }
            if hi_b - lo_b <= 4.0 * EPS * hi_b {
                done = true;
                break;
            }
            let step = g / dg;
            // At the rounding floor of g (its terms sum to about 2 x), or of t.
            if abs(step) <= 2.0 * EPS * t || abs(g) <= 8.0 * EPS * x {
                t = t - step;
                done = true;
                break;
            }
            var next = t - step;
            if !(next > lo_b && next < hi_b) {
                if lo_b > 0.0 && hi_b > 4.0 * lo_b { next = sqrt(lo_b * hi_b); } else { next = 0.5 * (lo_b + hi_b); }
            }
            t = next;
        }
        // A budget under 64 is a choice of speed over accuracy: its last iterate is drawn. With
        // the full budget, a solve that has not converged has no answer.
        if !done && max_iterations >= 64u {
            return vec4<f32>(m, 7.0);
        }
        tau = t;
    }
    // V = E + (sum_j h_j tan(theta_j) / tan(theta_0)) u + X e, with E at the origin.
    var depth_v = 0.0;
    for (var j = 0u; j <= k; j++) {
        depth_v += h[j] * tan_ratio(tau, n_min, n[0], n[j]);
    }
    var vv = depth_v * u;
    if x > 0.0 {
        vv += lateral;
    }
    return vec4<f32>(vv, 0.0);
}
