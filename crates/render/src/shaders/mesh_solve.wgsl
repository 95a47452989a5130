// The vertex mode: like `mesh.wgsl`, but the vertex shader solves the virtual vertex itself (the
// parallel-stack classes; no compute pass). Slots whose class is not a stack (`slot_class` is
// 0xffffffff) read the virtual vertices solved elsewhere, as `mesh.wgsl` does.

struct Camera {
    view_proj: mat4x4<f32>,
    vertices: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> cam: Camera;
@group(0) @binding(1) var<storage, read> vv: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> uvs: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> tris: array<u32>;
@group(0) @binding(4) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> class_data: array<f32>;
@group(0) @binding(6) var<storage, read> slot_class: array<u32>;
@group(1) @binding(0) var tex: texture_2d<f32>;
@group(1) @binding(1) var samp: sampler;

struct Out {
    @builtin(position) pos: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

fn vertex_of(i: u32, slot: u32) -> vec4<f32> {
    let c = slot_class[slot];
    if c == 0xffffffffu {
        return vv[slot * cam.vertices + i];
    }
    return stack_solve(c, points[i].xyz, 64u);
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32, @builtin(instance_index) slot: u32) -> Out {
    let t = vi / 3u;
    let corner = vi % 3u;
    let a = vertex_of(tris[3u * t], slot);
    let b = vertex_of(tris[3u * t + 1u], slot);
    let c = vertex_of(tris[3u * t + 2u], slot);
    var o: Out;
    if a.w != 0.0 || b.w != 0.0 || c.w != 0.0 {
        o.pos = vec4<f32>(2.0, 2.0, 2.0, 1.0);
        o.uv = vec2<f32>(0.0, 0.0);
        return o;
    }
    var p = a;
    if corner == 1u { p = b; }
    if corner == 2u { p = c; }
    o.pos = cam.view_proj * vec4<f32>(p.xyz, 1.0);
    o.uv = uvs[tris[vi]];
    return o;
}

@fragment
fn fs_main(in: Out) -> @location(0) vec4<f32> {
    return vec4<f32>(textureSample(tex, samp, in.uv).rgb, 1.0);
}
