// The glass primitives as the GPU meets them (vitreous-core's `Glass::first_hit`, in f32): boxes,
// cylinders solid or hollow, balls, convex polyhedra (their face planes in `poly_planes`). Shared by `classify.wgsl` and `shoot.wgsl`, appended to each;
// the override constants compile out the kinds a scene lacks.

override HAS_BOX: bool = true;
override HAS_CYLINDER: bool = true;
override HAS_BALL: bool = true;
override HAS_POLYHEDRON: bool = true;

// The most glass primitives, and polyhedron face planes, of a scene on the GPU
// (`classify::MAX_PRIMS`, `classify::MAX_PLANES`): both are uniform arrays, 16 KiB at most each
// (the least any adapter allows), which llvmpipe reads at a fraction of a storage buffer's cost
// (a storage load is made lane by lane: the primitive's fields alone were a third of the
// classification).
const MAX_PRIMS: u32 = 128u;
const MAX_PLANES: u32 = 1024u;

// Every polyhedron's face planes, relative to the eye: the outward normal, and n . x on the
// plane; a polyhedron's are `shape.y` of them from `shape.z` (zeros past the last).
@group(0) @binding(5) var<uniform> poly_planes: array<vec4<f32>, MAX_PLANES>;

// One primitive, relative to the eye.
struct Prim {
    // Box: its centre; cylinder: the centre of its base; ball: its centre.
    center: vec4<f32>,
    // Box: half extents; cylinder: radius, height, inner radius, floor height; ball: radius.
    size: vec4<f32>,
    // Box: its axes; cylinder: axis0 is its axis.
    axis0: vec4<f32>,
    axis1: vec4<f32>,
    axis2: vec4<f32>,
    // Kind (0 box, 1 cylinder, 2 ball, 3 polyhedron); whether a cylinder is hollow, or a
    // polyhedron's number of faces, its first plane in `poly_planes`, and the radix of its
    // classes' codes (0: 13, `classify.wgsl`).
    shape: vec4<u32>,
    // The glass's index, the medium's.
    index: vec4<f32>,
}

const NO_SURFACE: u32 = 255u;
const EPS: f32 = 1.1920929e-7;

fn axis(p: Prim, i: u32) -> vec3<f32> {
    if i == 0u { return p.axis0.xyz; }
    if i == 1u { return p.axis1.xyz; }
    return p.axis2.xyz;
}

fn comp(v: vec3<f32>, i: u32) -> f32 {
    if i == 0u { return v.x; }
    if i == 1u { return v.y; }
    return v.z;
}

// A surface met along d from index n1 into n2: the normal turned to face the ray, the cosine of
// incidence, eta = n1 / n2 and cos^2 of the refraction angle, (1 - eta)(1 + eta) + eta^2 cos^2,
// free of cancellation at grazing incidence (below 0: total internal reflection).
struct Crossing {
    m: vec3<f32>,
    ci: f32,
    eta: f32,
    cos2_t: f32,
}

fn crossing(d: vec3<f32>, normal: vec3<f32>, n1: f32, n2: f32) -> Crossing {
    var m = normal;
    var ci = -dot(d, m);
    if ci < 0.0 {
        m = -m;
        ci = -ci;
    }
    let eta = n1 / n2;
    return Crossing(m, ci, eta, (1.0 - eta) * (1.0 + eta) + eta * eta * ci * ci);
}

// The refracted direction (vector Snell's law), where there is one (cos2_t >= 0).
fn refracted(d: vec3<f32>, c: Crossing) -> vec3<f32> {
    return normalize(c.eta * d + (c.eta * c.ci - sqrt(c.cos2_t)) * c.m);
}

// The indices either side of primitive p's surface for a ray in its glass or outside it: the
// ray's own (n1), then the other (n2).
fn sides(p: Prim, in_glass: bool) -> vec2<f32> {
    if in_glass {
        return p.index.xy;
    }
    return p.index.yx;
}

struct Hit {
    t: f32,
    face: u32,
    normal: vec3<f32>,
}

fn no_hit() -> Hit {
    var h: Hit;
    h.t = 3.4e38;
    h.face = NO_SURFACE;
    h.normal = vec3<f32>(0.0);
    return h;
}

// The first face of a box met by o + t d, t > 0, leaving face `from_face` (faces 2a: +half on
// axis a, 2a + 1: -half). The slabs' entry and exit: from outside the nearer entry, from inside
// (or the face left, inward) the exit, which is never the face left. A ray within 64 ulp of the
// exit's distance past an edge (t_near <= t_far (1 + 64 eps)) still meets the box; a ray
// parallel to a slab is within it to 64 ulp of its half extent.
fn box_hit(p: Prim, o: vec3<f32>, d: vec3<f32>, from_face: u32) -> Hit {
    let q = o - p.center.xyz;
    let lo = vec3<f32>(dot(q, p.axis0.xyz), dot(q, p.axis1.xyz), dot(q, p.axis2.xyz));
    let ld = vec3<f32>(dot(d, p.axis0.xyz), dot(d, p.axis1.xyz), dot(d, p.axis2.xyz));
    let half = p.size.xyz;
    let pos = ld > vec3<f32>(0.0);
    let exit_plane = select(-half, half, pos);
    let par = ld == vec3<f32>(0.0);
    let safe = select(ld, vec3<f32>(1.0), par);
    var t_exit = (exit_plane - lo) / safe;
    var t_entry = (-exit_plane - lo) / safe;
    let within = abs(lo) <= half * (1.0 + 64.0 * EPS);
    t_exit = select(t_exit, select(vec3<f32>(-3.4e38), vec3<f32>(3.4e38), within), par);
    t_entry = select(t_entry, vec3<f32>(-3.4e38), par);
    let exit_face = select(vec3<u32>(1u, 3u, 5u), vec3<u32>(0u, 2u, 4u), pos);
    let entry_face = select(vec3<u32>(0u, 2u, 4u), vec3<u32>(1u, 3u, 5u), pos);
    var t_far = t_exit.x;
    var f_far = exit_face.x;
    if t_exit.y < t_far { t_far = t_exit.y; f_far = exit_face.y; }
    if t_exit.z < t_far { t_far = t_exit.z; f_far = exit_face.z; }
    var t_near = t_entry.x;
    var f_near = entry_face.x;
    if t_entry.y > t_near { t_near = t_entry.y; f_near = entry_face.y; }
    if t_entry.z > t_near { t_near = t_entry.z; f_near = entry_face.z; }
    var h = no_hit();
    var t = t_near;
    var f = f_near;
    if from_face != NO_SURFACE || !(t_near > 0.0) {
        t = t_far;
        f = f_far;
    }
    if !(t > 0.0) || f == from_face || t_near > t_far * (1.0 + 64.0 * EPS) {
        return h;
    }
    h.t = t;
    h.face = f;
    h.normal = select(-1.0, 1.0, f % 2u == 0u) * axis(p, f / 2u);
    return h;
}

// The positive roots, in increasing order, of |q + t d|^2 = r^2 (-1: none); on the surface the
// ray starts from, the root nearest zero is the start and is dropped (vitreous-core's
// `quadric_roots`). The discriminant d.d (r - l)(r + l) comes from the line's closest approach l,
// free of the cancellation of h^2 - a c for a far origin near the silhouette.
fn quadric_roots(q: vec3<f32>, d: vec3<f32>, r: f32, on_surface: bool) -> vec2<f32> {
    let none = vec2<f32>(-1.0, -1.0);
    let a = dot(d, d);
    if !(a > 0.0) {
        return none;
    }
    let h = dot(q, d);
    let l = length(q - (h / a) * d);
    let disc = a * (r - l) * (r + l);
    if !(disc >= 0.0) {
        return none;
    }
    let sq = sqrt(disc);
    let c = dot(q, q) - r * r;
    var qq = -h + sq;
    if h >= 0.0 { qq = -(h + sq); }
    var t1 = 0.0;
    var t2 = 0.0;
    if qq != 0.0 {
        t1 = qq / a;
        t2 = c / qq;
    }
    if t1 > t2 {
        let s = t1;
        t1 = t2;
        t2 = s;
    }
    if on_surface {
        var far = t2;
        if abs(t1) > abs(t2) { far = t1; }
        return vec2<f32>(select(-1.0, far, far > 0.0), -1.0);
    }
    if t1 > 0.0 { return vec2<f32>(t1, select(-1.0, t2, t2 > 0.0)); }
    return vec2<f32>(select(-1.0, t2, t2 > 0.0), -1.0);
}

// The first crossing, nearer than best.t, of a wall of radius r (surface s) that lies on the
// finite wall z in [z_lo, height] (a ray into a tube's open end crosses the inner wall's surface
// first above the rim); `sign` turns the normal outward of the glass.
fn wall_hit(best: Hit, oh: vec3<f32>, dh: vec3<f32>, oz: f32, dz: f32, r: f32, z_lo: f32, height: f32, tol: f32, s: u32, sign: f32, from_face: u32) -> Hit {
    var out = best;
    let roots = quadric_roots(oh, dh, r, from_face == s);
    let z1 = oz + roots.x * dz;
    let z2 = oz + roots.y * dz;
    let on1 = roots.x > 0.0 && z1 >= z_lo - tol && z1 <= height + tol;
    let on2 = roots.y > 0.0 && z2 >= z_lo - tol && z2 <= height + tol;
    var t = -1.0;
    if on1 {
        t = roots.x;
    } else if on2 {
        t = roots.y;
    }
    if t > 0.0 && t < best.t {
        out.t = t;
        out.face = s;
        out.normal = sign * normalize(oh + t * dh);
    }
    return out;
}

// The crossing, nearer than best.t, of the cap plane z = zf (surface s) within radii
// [r_lo, r_hi]; `sign` turns the normal outward of the glass.
fn cap_hit(best: Hit, oh: vec3<f32>, dh: vec3<f32>, oz: f32, dz: f32, ax: vec3<f32>, zf: f32, r_lo: f32, r_hi: f32, tol: f32, s: u32, sign: f32) -> Hit {
    var out = best;
    let t = (zf - oz) / dz;
    if dz != 0.0 && t > 0.0 && t < best.t {
        let r = length(oh + t * dh);
        if r >= r_lo - tol && r <= r_hi + tol {
            out.t = t;
            out.face = s;
            out.normal = sign * ax;
        }
    }
    return out;
}

// A cylinder's surfaces: 0 outer wall, 1 inner wall, 2 top, 3 bottom, 4 the cup's floor.
fn cylinder_hit(p: Prim, o: vec3<f32>, d: vec3<f32>, from_face: u32) -> Hit {
    let ax = p.axis0.xyz;
    let q = o - p.center.xyz;
    let oz = dot(q, ax);
    let oh = q - oz * ax;
    let dz = dot(d, ax);
    let dh = d - dz * ax;
    let radius = p.size.x;
    let height = p.size.y;
    let ri = p.size.z;
    let bottom = p.size.w;
    let hollow = p.shape.y != 0u;
    let tol = 64.0 * EPS * (radius + height);
    var best = wall_hit(no_hit(), oh, dh, oz, dz, radius, 0.0, height, tol, 0u, 1.0, from_face);
    if hollow {
        best = wall_hit(best, oh, dh, oz, dz, ri, bottom, height, tol, 1u, -1.0, from_face);
    }
    let tube = hollow && bottom == 0.0;
    if from_face != 2u {
        best = cap_hit(best, oh, dh, oz, dz, ax, height, ri, radius, tol, 2u, 1.0);
    }
    if from_face != 3u {
        best = cap_hit(best, oh, dh, oz, dz, ax, 0.0, select(0.0, ri, tube), radius, tol, 3u, -1.0);
    }
    if from_face != 4u && bottom > 0.0 {
        best = cap_hit(best, oh, dh, oz, dz, ax, bottom, 0.0, ri, tol, 4u, 1.0);
    }
    return best;
}

fn ball_hit(p: Prim, o: vec3<f32>, d: vec3<f32>, from_face: u32) -> Hit {
    let q = o - p.center.xyz;
    let r = p.size.x;
    let t = quadric_roots(q, d, r, from_face == 0u).x;
    var h = no_hit();
    if t > 0.0 {
        h.t = t;
        h.face = 0u;
        h.normal = normalize(q + t * d);
    }
    return h;
}

// The first face of a convex polyhedron met by o + t d, t > 0, leaving face `from_face`: the
// interval inside every face's half-space, [t_in, t_out]; from outside the face that sets t_in,
// from inside (or the face left, inward) the one that sets t_out. The face left counts at t = 0.
// A ray within 64 ulp of an edge still meets the solid (t_in <= t_out + 64 eps |t_out|).
fn poly_hit(p: Prim, o: vec3<f32>, d: vec3<f32>, from_face: u32) -> Hit {
    var t_in = -3.4e38;
    var t_out = 3.4e38;
    var f_in = NO_SURFACE;
    var f_out = NO_SURFACE;
    var n_in = vec3<f32>(0.0);
    var n_out = vec3<f32>(0.0);
    var h = no_hit();
    for (var f = 0u; f < p.shape.y; f++) {
        let pl = poly_planes[p.shape.z + f];
        let den = dot(d, pl.xyz);
        var num = pl.w - dot(o, pl.xyz);
        if f == from_face {
            num = 0.0;
        }
        if den == 0.0 {
            if num < 0.0 {
                return h;
            }
            continue;
        }
        let t = num / den;
        if den < 0.0 {
            if t > t_in {
                t_in = t;
                f_in = f;
                n_in = pl.xyz;
            }
        } else if t < t_out {
            t_out = t;
            f_out = f;
            n_out = pl.xyz;
        }
    }
    if t_in > t_out + 64.0 * EPS * abs(t_out) {
        return h;
    }
    if t_in > 0.0 && f_in != from_face {
        h.t = t_in;
        h.face = f_in;
        h.normal = n_in;
    } else if t_out > 0.0 && t_out < 3.4e38 && f_out != from_face {
        h.t = t_out;
        h.face = f_out;
        h.normal = n_out;
    }
    return h;
}

fn first_hit(p: Prim, o: vec3<f32>, d: vec3<f32>, from_face: u32) -> Hit {
    if HAS_BOX && p.shape.x == 0u { return box_hit(p, o, d, from_face); }
    if HAS_CYLINDER && p.shape.x == 1u { return cylinder_hit(p, o, d, from_face); }
    if HAS_BALL && p.shape.x == 2u { return ball_hit(p, o, d, from_face); }
    if HAS_POLYHEDRON && p.shape.x == 3u { return poly_hit(p, o, d, from_face); }
    return no_hit();
}
