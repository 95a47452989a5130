// What `mesh.wgsl` and `mesh_solve.wgsl` share: the camera, the mesh, the texture, and a vertex
// shader that draws the triangles of the index buffer (vertex_index) for one class slot
// (instance_index) at the virtual vertices `vertex_of(i, slot)` gives. A triangle with a vertex
// that has no path through the class (status != 0) is dropped (placed outside the clip volume).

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
@group(1) @binding(0) var tex: texture_2d<f32>;
@group(1) @binding(1) var samp: sampler;

struct Out {
    @builtin(position) pos: vec4<f32>,
    @location(0) uv: vec2<f32>,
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
