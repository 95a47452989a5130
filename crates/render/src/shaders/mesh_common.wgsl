// What `mesh.wgsl` and `mesh_solve.wgsl` share: the camera, the mesh, the texture, and a vertex
// shader that draws one class slot's triangles at the virtual vertices `vertex_at` gives. Each
// draw is indexed: its indices are the mesh's vertices of the triangles that can land in the
// layer's tile, its base vertex is slot x vertices (so vertex_index is the slot's entry of the
// virtual vertices, which arrive as vertex attribute 0), and the CPU has left out every triangle
// with a vertex that has no path through the class or lies on the wrong side of solid glass
// (`raster.rs`, `lands`). Every input is a vertex attribute or a uniform but the texture
// coordinates: llvmpipe loads a storage buffer lane by lane, and fetches attributes in bulk.
//
// The draw (`Draw`, `raster::DrawU`) is an instance-rate attribute pair: the class slot whose
// virtual vertices are drawn, the depth band (of BANDS, nearest first: a layer draws the objects
// inside the glass seen through a class's prefixes over the class's own), whether this is the
// layer's own class (not an overlay), and the layer's tile in the atlas: the frame's clip
// coordinates are scaled and moved onto it (x' = x sx + w ox, y' = y sy + w oy), and the pass's
// scissor keeps the tile's pixels.
//
// With VERTEX_FRESNEL the layer's own class is weighted per vertex (`vw`, the solver's Fresnel
// weight of the path at each vertex, interpolated), and the compositing only masks it. The
// fragment writes slot + 1 in alpha, which the compositing reads to tell which class a pixel shows.

override VERTEX_FRESNEL: bool = false;

const BANDS: f32 = 8.0;

struct Camera {
    view_proj: mat4x4<f32>,
    vertices: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> cam: Camera;
@group(0) @binding(2) var<storage, read> uvs: array<vec2<f32>>;
@group(0) @binding(7) var<storage, read> vw: array<f32>;
@group(1) @binding(0) var tex: texture_2d<f32>;
@group(1) @binding(1) var samp: sampler;

struct Draw {
    // slot, band, own, inside (the CPU's culling reads it; the shader does not).
    @location(1) which: vec4<u32>,
    // sx, ox, sy, oy.
    @location(2) to_tile: vec4<f32>,
}

struct Out {
    @builtin(position) pos: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) @interpolate(flat) slot: u32,
    @location(2) weight: f32,
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32, @location(0) v: vec4<f32>, d: Draw) -> Out {
    let slot = d.which.x;
    let band = f32(d.which.y);
    let own = d.which.z != 0u;
    // The mesh's vertex (the draw's base vertex is slot x vertices).
    let i = vi - slot * cam.vertices;
    let p = vertex_at(i, slot, v);
    var o: Out;
    o.slot = slot;
    o.weight = 1.0;
    let q = cam.view_proj * vec4<f32>(p.xyz, 1.0);
    let xy = vec2<f32>(q.x * d.to_tile.x + q.w * d.to_tile.y, q.y * d.to_tile.z + q.w * d.to_tile.w);
    o.pos = vec4<f32>(xy, (q.z + band * q.w) / BANDS, q.w);
    o.uv = uvs[i];
    if VERTEX_FRESNEL && own {
        o.weight = vw[vi];
    }
    return o;
}

@fragment
fn fs_main(in: Out) -> @location(0) vec4<f32> {
    return vec4<f32>(in.weight * textureSample(tex, samp, in.uv).rgb, f32(in.slot) + 1.0);
}
