// Adds one class's layer, weighted per pixel by the class's share of the pixel's eye ray (exact
// classification), into the accumulated image (additive blending). A full-screen triangle;
// instance_index is the class slot. Each pixel keeps its `frame.parts` largest classes, packed as
// `slot << 16 | weight * 65535` (slot 0xffff: none). The pass of the pixel's heaviest class also
// writes, into the id target, the slot + 1 of what its layer shows there (the layer's alpha: the
// class itself, or an inside prefix whose object hides it; 0 there: the class, showing the
// background).

// With VERTEX_FRESNEL a layer's own class carries its weight per vertex (`mesh_common.wgsl`): its
// fragments are masked by the pixel's classification, not weighted by it.
override VERTEX_FRESNEL: bool = false;

struct Frame {
    width: u32,
    parts: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> parts: array<u32>;
@group(0) @binding(2) var layer: texture_2d<f32>;

struct Out {
    @builtin(position) pos: vec4<f32>,
    @location(0) @interpolate(flat) slot: u32,
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32, @builtin(instance_index) slot: u32) -> Out {
    let x = f32((vi << 1u) & 2u);
    let y = f32(vi & 2u);
    var o: Out;
    o.pos = vec4<f32>(2.0 * x - 1.0, 1.0 - 2.0 * y, 0.0, 1.0);
    o.slot = slot;
    return o;
}

struct Targets {
    @location(0) color: vec4<f32>,
    @location(1) id: vec4<f32>,
}

@fragment
fn fs_main(in: Out) -> Targets {
    let p = vec2<u32>(in.pos.xy);
    let base = (p.y * frame.width + p.x) * frame.parts;
    var w = 0.0;
    var best_w = 0u;
    var best = 0xffffffffu;
    for (var k = 0u; k < frame.parts; k++) {
        let e = parts[base + k];
        if e == 0xffffffffu {
            continue;
        }
        if (e >> 16u) == in.slot {
            w += f32(e & 0xffffu) / 65535.0;
        }
        if (e & 0xffffu) > best_w {
            best_w = e & 0xffffu;
            best = e >> 16u;
        }
    }
    let c = textureLoad(layer, p, 0);
    if VERTEX_FRESNEL && c.a == f32(in.slot) + 1.0 {
        w = select(0.0, 1.0, w > 0.0);
    }
    var t: Targets;
    t.color = vec4<f32>(w * c.rgb, 0.0);
    t.id = vec4<f32>(0.0);
    if best == in.slot {
        t.id.x = select(f32(in.slot) + 1.0, c.a, c.a > 0.0);
        t.id.y = f32(best_w) / 65535.0;
    }
    return t;
}
