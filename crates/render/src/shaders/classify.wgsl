// Exact classification of every pixel's eye ray through the scene's glass primitives (boxes,
// cylinders solid or hollow, balls, convex polyhedra: vitreous-core's `glass::classify`, in f32):
// the ray splits at every surface into the reflected branch (Fresnel R, or 1 on total internal
// reflection) and the refracted one (1 - R), down to `max_events` events or `min_weight`. Each
// branch's class is its primitive and its event sequence, coded as sum_i digit_i radix^i with
// digit = 2 surface + (1 if reflect) + 1 and radix 13 (a polyhedron of more than 6 faces: 2 faces
// + 1, `radix`), and looked up in `slots` at prim * 13^4 + code for up to 4 events of radix 13, in
// the hash table `deep` (prim, code, slot) otherwise; a branch whose class is not drawn,
// or whose path goes on to a second primitive, goes to the background slot. Each pixel writes up
// to `PARTS - 1` slots packed as `slot << 16 | weight * 65535` in the order its branches end (the
// heaviest kept where more end), then the background's, then 0xffffffff: as `composite.wgsl`
// reads them. `glass_lib.wgsl` (appended) has the primitives.

// The variant: the kinds of primitive the scene has (`glass_lib.wgsl`), and the Fresnel model
// (0 exact, 1 Schlick, 2 off: every event weighs 1 and no reflectance is computed).
override FRESNEL: u32 = 0u;
// A branch cut at the event limit (`classify::CutBranches`): to the class of the path so far
// (true: the renderer's, that class's layer draws what its last segment meets inside the glass
// or a cup, and the background elsewhere), or to the background (false: the light no class
// carries to its end, `undrawn.rs`).
override CUT_TO_PREFIX: bool = true;

struct Params {
    // The camera: forward, and right and up scaled by tan(fov / 2) (and the aspect for right).
    forward: vec4<f32>,
    right: vec4<f32>,
    up: vec4<f32>,
    width: u32,
    height: u32,
    max_events: u32,
    // The entries of `deep`, a power of two.
    deep_slots: u32,
    min_weight: f32,
    background: u32,
    prims: u32,
    _pad1: u32,
}
@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> slots: array<u32>;
@group(0) @binding(2) var<storage, read_write> parts: array<u32>;
// The primitives (`MAX_PRIMS` entries, zeros past `params.prims`).
@group(0) @binding(3) var<uniform> prims: array<Prim, MAX_PRIMS>;
// The drawn classes of 5 to 8 events, and every drawn class of a polyhedron of more than 6
// faces: (prim, code, slot, 0) in an open-addressed table of `params.deep_slots` entries (slot
// 0xffffffff: empty).
@group(0) @binding(4) var<storage, read> deep: array<vec4<u32>>;
// The discovery variant (`DISCOVER`, `prepare::deep_classes_on_gpu`): every branch that leaves
// its primitive's glass (and meets no other) with more events than the primitive's listing holds
// (`Prim.index.z`; 0: nothing looked for, a curved primitive) adds its weight, in units of 2^-16,
// to its class's entry in `found`: primitive p's `FOUND` entries from 2 FOUND p, each the class's
// code + 1 (0: empty) and its weight, probed linearly from the code's hash. The slots are the
// ordinary variant's (the table is empty: every branch goes to the background).
override DISCOVER: bool = false;
const FOUND: u32 = 4096u;
@group(0) @binding(6) var<storage, read_write> found: array<atomic<u32>>;
const PARTS: u32 = 8u;
const NONE: u32 = 0xffffffffu;
const CODES: u32 = 28561u;
fn reflectance(cos_i: f32, n1: f32, n2: f32) -> f32 {
    let ci = min(abs(cos_i), 1.0);
    let eta = n1 / n2;
    // cos^2 of the refraction angle, free of cancellation at grazing incidence.
    let cos2_t = (1.0 - eta) * (1.0 + eta) + eta * eta * ci * ci;
    if cos2_t <= 0.0 {
        return 1.0;
    }
    let ct = sqrt(cos2_t);
    if FRESNEL == 1u {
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
    // The primitive the path has met (NONE: none yet).
    prim: u32,
}

// The pixel's output: its entries are written as its branches leave the glass. Each class has
// its own slot, and a branch's class is its event sequence, so no slot but the background's is
// met twice in a pixel: the background's light is summed in `rest`, every other branch takes the
// next entry. (No private array: llvmpipe indexes one by a ladder of branches.)
var<private> base: u32;
var<private> n_out: u32;
var<private> rest: f32;
// The scene's primitive where it has one (`SEVERAL` false), loaded once per invocation.
var<private> only: Prim;

fn quantize(w: f32) -> u32 {
    return u32(round(clamp(w, 0.0, 1.0) * 65535.0));
}

// Whether packed entry a would go to the background before b.
fn lighter(a: u32, b: u32) -> bool {
    let wa = a & 0xffffu;
    let wb = b & 0xffffu;
    return wa < wb || (wa == wb && (a >> 16u) > (b >> 16u));
}

fn add(slot: u32, w: f32) {
    if slot == params.background {
        rest += w;
        return;
    }
    let e = (slot << 16u) | quantize(w);
    if n_out < PARTS - 1u {
        parts[base + n_out] = e;
        n_out += 1u;
        return;
    }
    // Full: the lightest of the entries and this one goes to the background (of equal weights,
    // the higher slot: the pixel keeps its heaviest, the lower slot first, as `pack` does).
    var light = 0u;
    var le = 0u;
    for (var k = 0u; k < n_out; k++) {
        let x = parts[base + k];
        if k == 0u || lighter(x, le) {
            le = x;
            light = k;
        }
    }
    if lighter(le, e) {
        parts[base + light] = e;
        rest += f32(le & 0xffffu) / 65535.0;
    } else {
        rest += w;
    }
}

fn deep_hash(prim: u32, code: u32) -> u32 {
    return (((code ^ (prim * 0x9e3779b9u)) * 0x85ebca6bu) >> 16u) & (params.deep_slots - 1u);
}

// Adds a branch's light to its class's entry in `found` (DISCOVER), where its primitive looks
// for classes deeper than its listing and the branch is one. A full region drops it.
fn record(prim: u32, code: u32, len: u32, w: f32) {
    let listed = u32(prims[prim].index.z);
    if listed == 0u || len <= listed {
        return;
    }
    let key = code + 1u;
    var k = ((code * 0x85ebca6bu) >> 16u) & (FOUND - 1u);
    for (var probe = 0u; probe < 2u * FOUND; probe++) {
        let i = 2u * (prim * FOUND + k);
        let r = atomicCompareExchangeWeak(&found[i], 0u, key);
        if r.exchanged || r.old_value == key {
            atomicAdd(&found[i + 1u], u32(round(w * 65536.0)));
            return;
        }
        // Another class's entry: the next one (a spurious failure tries the same again).
        if r.old_value != 0u {
            k = (k + 1u) & (FOUND - 1u);
        }
    }
}

// The radix of a primitive's class codes: 13 (a digit 2 face + reflect + 1 for faces 0 to 5),
// or a polyhedron's own 2 faces + 1 where it has more faces (`shape.w`).
fn radix(p: Prim) -> u32 {
    return select(13u, p.shape.w, HAS_POLYHEDRON && p.shape.w != 0u);
}

fn slot_of(prim: u32, code: u32, len: u32) -> u32 {
    if len == 0u {
        return 0u;
    }
    var s = NONE;
    var dense = len <= 4u;
    if HAS_POLYHEDRON && prims[prim].shape.w != 0u {
        dense = false;
    }
    if dense {
        s = slots[prim * CODES + code];
    } else {
        // An open-addressed table of `params.deep_slots` entries, probed linearly from the key's hash
        // (`classify.rs` fills it the same way; at most a quarter full, so an empty entry ends
        // every probe). The loop's condition is the lane's own: llvmpipe runs a loop of a fixed
        // count to its end for lanes that do not take it too, masked.
        var k = deep_hash(prim, code);
        var e = deep[k];
        for (var probe = 1u; probe < params.deep_slots && e.z != NONE && !(e.x == prim && e.y == code); probe++) {
            k = (k + 1u) & (params.deep_slots - 1u);
            e = deep[k];
        }
        if e.x == prim && e.y == code {
            s = e.z;
        }
    }
    if s == NONE {
        return params.background;
    }
    return s;
}

// The eye ray's tree of branches, any glass: its leaves visited depth first without a stack
// (llvmpipe indexes a private array by a ladder of branches). A leaf is named by its choices,
// bit i of `path` set where event i reflects; each leaf is followed from the eye, and the next
// one turns the deepest refraction of the last into a reflection and drops the choices after it.
fn tree(d0: vec3<f32>) {
    var path = 0u;
    loop {
        var o = vec3<f32>(0.0);
        var d = d0;
        var w = 1.0;
        var code = 0u;
        var p13 = 1u;
        var len = 0u;
        var from_face = NO_SURFACE;
        var in_glass = false;
        // The primitive the path has met (NONE: none yet).
        var prim = NONE;
        loop {
            // Where the leaf ends (one call of `add` for every way: llvmpipe runs each inlined
            // copy, masked): where it is too light (0: a refraction past the critical angle,
            // which adds nothing), has left the glass for good (or missed it), goes on to a
            // second primitive (a path of two, which no class draws), or is out of events. Its
            // light goes to its class (`own`: it has left the glass; or it is out of events and
            // `CUT_TO_PREFIX`) or else to the background.
            var ends = w < params.min_weight;
            var own = false;
            // The nearest surface: of the primitive the ray is in, else of any.
            var h = no_hit();
            var hp = NONE;
            if !ends {
                if SEVERAL {
                    for (var k = 0u; k < params.prims; k++) {
                        if in_glass && k != prim {
                            continue;
                        }
                        var ff = NO_SURFACE;
                        if k == prim { ff = from_face; }
                        let hk = first_hit(prims[k], o, d, ff);
                        if hk.face != NO_SURFACE && hk.t < h.t {
                            h = hk;
                            hp = k;
                        }
                    }
                } else {
                    // One primitive: no loop over a storage array (a fifth of the pass on
                    // llvmpipe), its fields loaded once (`only`).
                    h = first_hit(only, o, d, from_face);
                    if h.face != NO_SURFACE {
                        hp = 0u;
                    }
                }
                if hp == NONE {
                    // Escaped, or (rounding) in the glass and nothing met: the chains' rule.
                    ends = true;
                    own = !in_glass || CUT_TO_PREFIX;
                } else if len > 0u && hp != prim {
                    ends = true;
                } else if len >= params.max_events {
                    ends = true;
                    own = CUT_TO_PREFIX;
                }
            }
            if ends {
                if DISCOVER && own && hp == NONE && len > 0u && w >= params.min_weight {
                    record(prim, code, len, w);
                }
                add(select(params.background, slot_of(prim, code, len), own), w);
                break;
            }
            o = o + h.t * d;
            var n = sides(only, in_glass);
            if SEVERAL {
                n = sides(prims[hp], in_glass);
            }
            let c = crossing(d, h.normal, n.x, n.y);
            let ws = split(w, c, n.x, n.y);
            if ((path >> len) & 1u) == 1u {
                w = ws.x;
                d = normalize(d - 2.0 * dot(d, h.normal) * h.normal);
                code += (2u * h.face + 2u) * p13;
            } else {
                // Refracted: no branch on total reflection (with Fresnel off `split` weighs it w).
                w = select(0.0, ws.y, c.cos2_t >= 0.0);
                if c.cos2_t >= 0.0 {
                    d = refracted(d, c);
                }
                code += (2u * h.face + 1u) * p13;
                in_glass = !in_glass;
            }
            len += 1u;
            if SEVERAL {
                p13 *= radix(prims[hp]);
            } else {
                p13 *= radix(only);
            }
            prim = hp;
            from_face = h.face;
        }
        // The leaf's choices are bits 0..len; the next leaf: the deepest refraction reflects.
        var j = i32(len) - 1;
        loop {
            if j < 0 || ((path >> u32(j)) & 1u) == 0u {
                break;
            }
            j -= 1;
        }
        if j < 0 {
            break;
        }
        path = (path & ((1u << u32(j)) - 1u)) | (1u << u32(j));
    }
}

// The variant for convex glass only (no hollow cylinder): a branch that leaves a primitive does
// not meet it again, so the tree is a chain inside the glass with a leaf at each exit, followed
// without a stack. A leaving branch is not tested against its own primitive (only rounding could
// make it meet it again): its light is its class's.
override CHAIN: bool = false;
// More than one primitive: a branch that leaves one may meet another.
override SEVERAL: bool = true;

// The weights of a branch's two continuations at a crossing from n1 into n2: reflected,
// refracted (0 on total reflection; both the branch's with Fresnel off).
fn split(w: f32, c: Crossing, n1: f32, n2: f32) -> vec2<f32> {
    if FRESNEL == 2u {
        return vec2<f32>(w, w);
    }
    if c.cos2_t < 0.0 {
        return vec2<f32>(w, 0.0);
    }
    let r = reflectance(c.ci, n1, n2);
    return vec2<f32>(w * r, w * (1.0 - r));
}

// A branch of primitive `prim` leaving its glass at o along d: its class's light, or the
// background's where it meets another primitive (convex glass is not met again).
fn leave(prim: u32, code: u32, len: u32, o: vec3<f32>, d: vec3<f32>, w: f32) {
    if w <= 0.0 {
        return;
    }
    // One call of `add` (llvmpipe runs every inlined copy of it, masked, where its lanes do not
    // all skip it).
    var met = w < params.min_weight;
    if SEVERAL && !met {
        for (var k = 0u; k < params.prims; k++) {
            if k != prim && first_hit(prims[k], o, d, NO_SURFACE).face != NO_SURFACE {
                met = true;
                break;
            }
        }
    }
    if DISCOVER && !met {
        record(prim, code, len, w);
    }
    add(select(slot_of(prim, code, len), params.background, met), w);
}

// The chain of primitive `k` (the first the eye ray meets, at h0): `k` is the same in every
// invocation that runs it, so the primitive's fields are loaded once, not per pixel.
fn chain_of(k: u32, d0: vec3<f32>, h0: Hit) {
    let pr = prims[k];
    var h = h0;
    var o = vec3<f32>(0.0);
    var d = d0;
    var w = 1.0;
    var code = 0u;
    var p13 = 1u;
    var in_glass = false;
    var len = 0u;
    for (; len < params.max_events; len++) {
        o = o + h.t * d;
        let n = sides(pr, in_glass);
        let c = crossing(d, h.normal, n.x, n.y);
        let tir = c.cos2_t < 0.0;
        let ws = split(w, c, n.x, n.y);
        let refl_code = code + (2u * h.face + 2u) * p13;
        let refr_code = code + (2u * h.face + 1u) * p13;
        let r_dir = normalize(d - 2.0 * dot(d, h.normal) * h.normal);
        var t_dir = d;
        if !tir {
            t_dir = refracted(d, c);
        }
        // The branch that leaves the glass (refracted out from inside, reflected off from
        // outside), and the one that goes on inside it. No refracted branch on total reflection
        // (from outside: a medium denser than the glass; with Fresnel off `split` weighs it w).
        // One call of `leave` for either side: llvmpipe runs both sides of a branch that its
        // lanes do not all take, masked.
        let t_w = select(0.0, ws.y, !tir);
        leave(
            k,
            select(refl_code, refr_code, in_glass),
            len + 1u,
            o,
            select(r_dir, t_dir, in_glass),
            select(ws.x, t_w, in_glass),
        );
        let go = select(t_dir, r_dir, in_glass);
        let go_w = select(t_w, ws.x, in_glass);
        let go_code = select(refr_code, refl_code, in_glass);
        w = go_w;
        if w < params.min_weight {
            break;
        }
        d = go;
        code = go_code;
        p13 *= radix(pr);
        in_glass = true;
        h = first_hit(pr, o, d, h.face);
        if h.face == NO_SURFACE {
            // Rounding: inside the glass and nothing met.
            len += 1u;
            break;
        }
    }
    if w > 0.0 {
        // Out of events (or of glass): the branch's own class (`CUT_TO_PREFIX`), if it carries
        // enough light.
        add(select(params.background, slot_of(k, code, len), CUT_TO_PREFIX && w >= params.min_weight), w);
    }
}

// The chain of box `k` in the box's own frame (its centre the origin, its axes the coordinate
// axes): a face's normal is an axis, so the exit is three divisions, a reflection flips one
// component, and no dot product with the axes is taken per event. `h0` is the eye ray's entry
// (world). Only boxes (`HAS_BOX` alone): the same classes as `chain_of`, to f32 rounding.
fn box_chain_of(k: u32, d0: vec3<f32>, h0: Hit) {
    let pr = prims[k];
    let a0 = pr.axis0.xyz;
    let a1 = pr.axis1.xyz;
    let a2 = pr.axis2.xyz;
    let half = pr.size.xyz;
    let ow = h0.t * d0 - pr.center.xyz;
    var o = vec3<f32>(dot(ow, a0), dot(ow, a1), dot(ow, a2));
    var d = vec3<f32>(dot(d0, a0), dot(d0, a1), dot(d0, a2));
    var face = h0.face;
    var w = 1.0;
    var code = 0u;
    var p13 = 1u;
    var in_glass = false;
    var len = 0u;
    for (; len < params.max_events; len++) {
        let ax = face / 2u;
        let da = comp(d, ax);
        // The normal facing the ray: minus the axis along the ray's component.
        var m = vec3<f32>(0.0);
        let s = select(1.0, -1.0, da > 0.0);
        if ax == 0u { m.x = s; } else if ax == 1u { m.y = s; } else { m.z = s; }
        let n = sides(pr, in_glass);
        let c = crossing(d, m, n.x, n.y);
        let tir = c.cos2_t < 0.0;
        let ws = split(w, c, n.x, n.y);
        let refl_code = code + (2u * face + 2u) * p13;
        let refr_code = code + (2u * face + 1u) * p13;
        var r_dir = d;
        if ax == 0u { r_dir.x = -d.x; } else if ax == 1u { r_dir.y = -d.y; } else { r_dir.z = -d.z; }
        var t_dir = d;
        if !tir {
            t_dir = refracted(d, c);
        }
        let t_w = select(0.0, ws.y, !tir);
        let out_dir = select(r_dir, t_dir, in_glass);
        var ow2 = vec3<f32>(0.0);
        var dw2 = vec3<f32>(0.0);
        if SEVERAL {
            // Back to the world for the other primitives.
            ow2 = pr.center.xyz + o.x * a0 + o.y * a1 + o.z * a2;
            dw2 = out_dir.x * a0 + out_dir.y * a1 + out_dir.z * a2;
        }
        leave(k, select(refl_code, refr_code, in_glass), len + 1u, ow2, dw2, select(ws.x, t_w, in_glass));
        w = select(t_w, ws.x, in_glass);
        if w < params.min_weight {
            break;
        }
        d = select(t_dir, r_dir, in_glass);
        code = select(refr_code, refl_code, in_glass);
        p13 *= 13u;
        in_glass = true;
        // The exit from inside: the nearest of the three slabs' far planes.
        let pos = d > vec3<f32>(0.0);
        let par = d == vec3<f32>(0.0);
        let t3 = select((select(-half, half, pos) - o) / select(d, vec3<f32>(1.0), par), vec3<f32>(3.4e38), par);
        let f3 = select(vec3<u32>(1u, 3u, 5u), vec3<u32>(0u, 2u, 4u), pos);
        var t = t3.x;
        var f = f3.x;
        if t3.y < t { t = t3.y; f = f3.y; }
        if t3.z < t { t = t3.z; f = f3.z; }
        if !(t > 0.0) || t >= 3.4e38 {
            // Rounding: inside the glass and nothing met.
            len += 1u;
            break;
        }
        o = o + t * d;
        face = f;
    }
    if w > 0.0 {
        add(select(params.background, slot_of(k, code, len), CUT_TO_PREFIX && w >= params.min_weight), w);
    }
}

// The chain of primitive k: a box's in its own frame where every primitive is a box.
fn chain_k(k: u32, d0: vec3<f32>, h0: Hit) {
    if HAS_BOX && !HAS_CYLINDER && !HAS_BALL {
        box_chain_of(k, d0, h0);
    } else {
        chain_of(k, d0, h0);
    }
}

fn chain(d0: vec3<f32>) {
    // The eye ray's first surface.
    if !SEVERAL {
        // One primitive: no loop over a storage array (a fifth of the pass on llvmpipe).
        let h = first_hit(only, vec3<f32>(0.0), d0, NO_SURFACE);
        if h.face == NO_SURFACE {
            add(0u, 1.0);
        } else {
            chain_k(0u, d0, h);
        }
        return;
    }
    var h = no_hit();
    var hp = NONE;
    for (var k = 0u; k < params.prims; k++) {
        let hk = first_hit(prims[k], vec3<f32>(0.0), d0, NO_SURFACE);
        if hk.face != NO_SURFACE && hk.t < h.t {
            h = hk;
            hp = k;
        }
    }
    if hp == NONE {
        add(0u, 1.0);
        return;
    }
    for (var k = 0u; k < params.prims; k++) {
        if k == hp {
            chain_k(k, d0, h);
        }
    }
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x >= params.width || gid.y >= params.height {
        return;
    }
    // `found` is bound in every variant (a binding only DISCOVER's code used would leave the
    // others' layouts without it); never true: `prims` is at most MAX_PRIMS.
    if params.prims > MAX_PRIMS {
        atomicAdd(&found[0], 0u);
    }
    base = (gid.y * params.width + gid.x) * PARTS;
    n_out = 0u;
    rest = 0.0;
    if !SEVERAL {
        only = prims[0];
    }
    let x = (2.0 * (f32(gid.x) + 0.5) / f32(params.width) - 1.0);
    let y = (1.0 - 2.0 * (f32(gid.y) + 0.5) / f32(params.height));
    let d0 = normalize(params.forward.xyz + x * params.right.xyz + y * params.up.xyz);
    if CHAIN {
        chain(d0);
    } else {
        tree(d0);
    }
    for (var k = n_out; k < PARTS; k++) {
        parts[base + k] = NONE;
    }
    if rest > 0.0 {
        parts[base + n_out] = (params.background << 16u) | quantize(rest);
    }
}
