// Exact classification of every pixel's eye ray through a glass box (vitreous-core's
// `glass::classify` for a `Cuboid`, in f32): the ray splits at every face into the reflected branch
// (Fresnel R, or 1 on total internal reflection) and the refracted one (1 - R), down to
// `max_events` events or `min_weight`. Each branch's class is its event sequence, coded as
// sum_i digit_i 13^i with digit = 2 face + (1 if reflect) + 1, and looked up in `slots`; a branch
// whose class is not drawn goes to the background slot. Each pixel writes its `PARTS` heaviest
// slots packed as `slot << 16 | weight * 65535` (0xffffffff: none), as `composite.wgsl` reads them.

struct Params {
    // The box, relative to the eye: centre and half extents (w unused), and its axes.
    center: vec4<f32>,
    half: vec4<f32>,
    axis0: vec4<f32>,
    axis1: vec4<f32>,
    axis2: vec4<f32>,
    // The camera: forward, and right and up scaled by tan(fov / 2) (and the aspect for right).
    forward: vec4<f32>,
    right: vec4<f32>,
    up: vec4<f32>,
    width: u32,
    height: u32,
    max_events: u32,
    // 0 exact, 1 Schlick, 2 off.
    fresnel: u32,
    n_glass: f32,
    n_medium: f32,
    min_weight: f32,
    background: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> slots: array<u32>;
@group(0) @binding(2) var<storage, read_write> parts: array<u32>;

const PARTS: u32 = 8u;
const NONE: u32 = 0xffffffffu;

fn axis(i: u32) -> vec3<f32> {
    if i == 0u { return params.axis0.xyz; }
    if i == 1u { return params.axis1.xyz; }
    return params.axis2.xyz;
}

fn comp(v: vec3<f32>, i: u32) -> f32 {
    if i == 0u { return v.x; }
    if i == 1u { return v.y; }
    return v.z;
}

struct Hit {
    t: f32,
    face: u32,
    normal: vec3<f32>,
}

// The first face met by o + t d, t > 0, leaving face `from` (6: none).
fn first_hit(o: vec3<f32>, d: vec3<f32>, from_face: u32) -> Hit {
    let q = o - params.center.xyz;
    let lo = vec3<f32>(dot(q, params.axis0.xyz), dot(q, params.axis1.xyz), dot(q, params.axis2.xyz));
    let ld = vec3<f32>(dot(d, params.axis0.xyz), dot(d, params.axis1.xyz), dot(d, params.axis2.xyz));
    let half = params.half.xyz;
    var best: Hit;
    best.t = 3.4e38;
    best.face = 6u;
    for (var f = 0u; f < 6u; f++) {
        if f == from_face {
            continue;
        }
        let a = f / 2u;
        var sign = 1.0;
        if f % 2u == 1u { sign = -1.0; }
        let da = comp(ld, a);
        if da == 0.0 {
            continue;
        }
        let t = (sign * comp(half, a) - comp(lo, a)) / da;
        if !(t > 0.0) || t >= best.t {
            continue;
        }
        var inside = true;
        for (var j = 0u; j < 3u; j++) {
            if j != a && abs(comp(lo, j) + t * comp(ld, j)) > comp(half, j) * (1.0 + 64.0 * 1.1920929e-7) {
                inside = false;
            }
        }
        if inside {
            best.t = t;
            best.face = f;
            best.normal = sign * axis(a);
        }
    }
    return best;
}

fn reflectance(cos_i: f32, n1: f32, n2: f32) -> f32 {
    let ci = min(abs(cos_i), 1.0);
    let eta = n1 / n2;
    let sin2_t = eta * eta * max(1.0 - ci * ci, 0.0);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let ct = sqrt(1.0 - sin2_t);
    if params.fresnel == 1u {
        var c = ci;
        if n1 > n2 { c = ct; }
        let f0 = ((n1 - n2) / (n1 + n2)) * ((n1 - n2) / (n1 + n2));
        let m = 1.0 - c;
        return clamp(f0 + (1.0 - f0) * m * m * m * m * m, 0.0, 1.0);
    }
    let rs = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct);
    let rp = (n1 * ct - n2 * ci) / (n1 * ct + n2 * ci);
    return clamp(0.5 * (rs * rs + rp * rp), 0.0, 1.0);
}

struct Branch {
    o: vec3<f32>,
    d: vec3<f32>,
    w: f32,
    code: u32,
    len: u32,
    from_face: u32,
    in_glass: u32,
}

var<private> acc_slot: array<u32, 16>;
var<private> acc_w: array<f32, 16>;
var<private> acc_n: u32;

fn add(slot: u32, w: f32) {
    for (var k = 0u; k < acc_n; k++) {
        if acc_slot[k] == slot {
            acc_w[k] += w;
            return;
        }
    }
    if acc_n < 16u {
        acc_slot[acc_n] = slot;
        acc_w[acc_n] = w;
        acc_n += 1u;
        return;
    }
    // Full (not reached with 4 events): the background carries it.
    for (var k = 0u; k < acc_n; k++) {
        if acc_slot[k] == params.background {
            acc_w[k] += w;
            return;
        }
    }
    acc_slot[15] = params.background;
    acc_w[15] += w;
}

fn slot_of(code: u32, len: u32) -> u32 {
    if len == 0u {
        return 0u;
    }
    let s = slots[code];
    if s == NONE {
        return params.background;
    }
    return s;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x >= params.width || gid.y >= params.height {
        return;
    }
    acc_n = 0u;
    let x = (2.0 * (f32(gid.x) + 0.5) / f32(params.width) - 1.0);
    let y = (1.0 - 2.0 * (f32(gid.y) + 0.5) / f32(params.height));
    let d0 = normalize(params.forward.xyz + x * params.right.xyz + y * params.up.xyz);
    var stack: array<Branch, 12>;
    var top = 1u;
    stack[0] = Branch(vec3<f32>(0.0), d0, 1.0, 0u, 0u, 6u, 0u);
    var pow13 = array<u32, 5>(1u, 13u, 169u, 2197u, 28561u);
    loop {
        if top == 0u {
            break;
        }
        top -= 1u;
        let b = stack[top];
        let h = first_hit(b.o, b.d, b.from_face);
        if h.face == 6u {
            // Left the box for good (or missed it).
            add(slot_of(b.code, b.len), b.w);
            continue;
        }
        if b.len >= params.max_events {
            add(slot_of(b.code, b.len), b.w);
            continue;
        }
        let o = b.o + h.t * b.d;
        var n1 = params.n_medium;
        var n2 = params.n_glass;
        if b.in_glass == 1u {
            n1 = params.n_glass;
            n2 = params.n_medium;
        }
        let cos_i = abs(dot(b.d, h.normal));
        // Refraction (vector Snell) unless total internal reflection.
        var m = h.normal;
        var ci = -dot(b.d, m);
        if ci < 0.0 {
            m = -m;
            ci = -ci;
        }
        let eta = n1 / n2;
        let sin2_t = eta * eta * max(1.0 - ci * ci, 0.0);
        var r = 1.0;
        if params.fresnel == 2u {
            r = 1.0;
        } else {
            r = reflectance(cos_i, n1, n2);
        }
        let tir = sin2_t > 1.0;
        var w_r = b.w * r;
        var w_t = b.w * (1.0 - r);
        if params.fresnel == 2u {
            w_r = b.w;
            w_t = b.w;
        }
        if tir {
            w_r = b.w;
        }
        let refl_code = b.code + (2u * h.face + 2u) * pow13[b.len];
        let refr_code = b.code + (2u * h.face + 1u) * pow13[b.len];
        if !tir {
            let t_dir = normalize(eta * b.d + (eta * ci - sqrt(1.0 - sin2_t)) * m);
            if w_t >= params.min_weight && w_t > 0.0 && top < 12u {
                stack[top] = Branch(o, t_dir, w_t, refr_code, b.len + 1u, h.face, 1u - b.in_glass);
                top += 1u;
            } else if w_t > 0.0 {
                add(params.background, w_t);
            }
        }
        let r_dir = normalize(b.d - 2.0 * dot(b.d, h.normal) * h.normal);
        if w_r >= params.min_weight && w_r > 0.0 && top < 12u {
            stack[top] = Branch(o, r_dir, w_r, refl_code, b.len + 1u, h.face, b.in_glass);
            top += 1u;
        } else if w_r > 0.0 {
            add(params.background, w_r);
        }
    }
    // The PARTS heaviest, the rest to the background.
    let base = (gid.y * params.width + gid.x) * PARTS;
    var rest = 0.0;
    var n = 0u;
    for (var k = 0u; k < PARTS; k++) {
        parts[base + k] = NONE;
    }
    for (var pick = 0u; pick < acc_n; pick++) {
        var best = 0u;
        var bw = -1.0;
        for (var k = 0u; k < acc_n; k++) {
            if acc_w[k] > bw {
                bw = acc_w[k];
                best = k;
            }
        }
        if bw < 0.0 {
            break;
        }
        let s = acc_slot[best];
        acc_w[best] = -1.0;
        if s == params.background || n >= PARTS - 1u {
            rest += bw;
            continue;
        }
        parts[base + n] = (s << 16u) | u32(round(clamp(bw, 0.0, 1.0) * 65535.0));
        n += 1u;
    }
    if rest > 0.0 {
        parts[base + n] = (params.background << 16u) | u32(round(clamp(rest, 0.0, 1.0) * 65535.0));
    }
}
