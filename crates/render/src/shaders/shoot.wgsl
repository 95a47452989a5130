// Virtual vertices of the classes the stack solver does not take (curved glass, a box's
// non-parallel chains) by shooting: vitreous-core's polish (`Solution::polished`) in f32. From the
// current eye direction of each (vertex, class) (the preparation's core solve, or the last
// frame's), Gauss-Newton on the direction: the class's path is followed forward through the
// primitive's surfaces with exact Snell (`glass_lib.wgsl`), its miss of the point measured, and
// the 3 x 2 least-squares step taken with a forward-difference Jacobian, while the miss falls.
// The virtual vertex is the core's for these classes: the eye ray at the path's length,
// V = L d. Status (w): 0 solved; where the shooting cannot improve on its start the start stays,
// marked -5 (the f32 path misses a face the start meets) or -7 (the miss will not fall under the
// f32 bound), and is drawn; a vertex without a path at the start (w > 0) keeps its status.
//
// Per class (12 u32): its output slot, its primitive, k events, 0, then each event as
// surface | reflect << 8.

struct ShootParams {
    vertices: u32,
    classes: u32,
    max_iterations: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> sp: ShootParams;
@group(0) @binding(1) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> classes: array<u32>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;
@group(0) @binding(4) var<uniform> prims: array<Prim, MAX_PRIMS>;

const CLASS_WORDS: u32 = 12u;

struct Followed {
    ok: bool,
    // The point minus its nearest point on the last ray.
    miss: vec3<f32>,
    // The path's length to that nearest point.
    length: f32,
}

fn follow(c: u32, d0: vec3<f32>, m: vec3<f32>) -> Followed {
    var f: Followed;
    f.ok = false;
    f.miss = vec3<f32>(0.0);
    f.length = 0.0;
    let base = c * CLASS_WORDS;
    let p = prims[classes[base + 1u]];
    let k = classes[base + 2u];
    var o = vec3<f32>(0.0);
    var d = d0;
    var in_glass = false;
    var from_face = NO_SURFACE;
    var len = 0.0;
    for (var i = 0u; i < k; i++) {
        let ev = classes[base + 4u + i];
        let surface = ev & 0xffu;
        let h = first_hit(p, o, d, from_face);
        if h.face != surface {
            return f;
        }
        o = o + h.t * d;
        len += h.t;
        if (ev >> 8u) != 0u {
            d = normalize(d - 2.0 * dot(d, h.normal) * h.normal);
        } else {
            let n = sides(p, in_glass);
            let c = crossing(d, h.normal, n.x, n.y);
            if c.cos2_t < 0.0 {
                return f;
            }
            d = refracted(d, c);
            in_glass = !in_glass;
        }
        from_face = surface;
    }
    let s = dot(m - o, d);
    if !(s >= 0.0) {
        return f;
    }
    f.ok = true;
    f.miss = (m - o) - s * d;
    f.length = len + s;
    return f;
}

// Two unit vectors perpendicular to d and to each other.
fn basis(d: vec3<f32>) -> array<vec3<f32>, 2> {
    var a = vec3<f32>(1.0, 0.0, 0.0);
    if abs(d.x) > 0.7 {
        a = vec3<f32>(0.0, 1.0, 0.0);
    }
    let e1 = normalize(cross(d, a));
    return array<vec3<f32>, 2>(e1, cross(d, e1));
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let v = gid.x;
    let c = gid.y;
    if v >= sp.vertices || c >= sp.classes {
        return;
    }
    let idx = classes[c * CLASS_WORDS] * sp.vertices + v;
    let cur = out[idx];
    if cur.w > 0.0 {
        return;
    }
    let m = points[v].xyz;
    var d = normalize(cur.xyz);
    var f = follow(c, d, m);
    if !f.ok {
        out[idx] = vec4<f32>(cur.xyz, -5.0);
        return;
    }
    // A small step: a thin wall's class is narrow in direction.
    let h = 3e-5;
    for (var it = 0u; it < sp.max_iterations; it++) {
        if length(f.miss) <= 4.0 * EPS * f.length {
            break;
        }
        let e = basis(d);
        let f1 = follow(c, normalize(d + h * e[0]), m);
        let f2 = follow(c, normalize(d + h * e[1]), m);
        if !f1.ok || !f2.ok {
            break;
        }
        let j1 = (f1.miss - f.miss) / h;
        let j2 = (f2.miss - f.miss) / h;
        let a = dot(j1, j1);
        let b = dot(j1, j2);
        let cc = dot(j2, j2);
        let r1 = -dot(j1, f.miss);
        let r2 = -dot(j2, f.miss);
        let det = a * cc - b * b;
        if !(det > 0.0) {
            break;
        }
        let x1 = (cc * r1 - b * r2) / det;
        let x2 = (a * r2 - b * r1) / det;
        let d2 = normalize(d + x1 * e[0] + x2 * e[1]);
        let g = follow(c, d2, m);
        if !g.ok || length(g.miss) >= length(f.miss) {
            break;
        }
        d = d2;
        f = g;
    }
    // Held to the f32 bound of the core's twin.
    if length(f.miss) <= 1e-5 * f.length {
        out[idx] = vec4<f32>(f.length * d, 0.0);
    } else {
        out[idx] = vec4<f32>(cur.xyz, -7.0);
    }
}
