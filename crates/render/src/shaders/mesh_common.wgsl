// What `mesh.wgsl` and `mesh_solve.wgsl` share: the camera, the mesh, the texture, and a vertex
// shader that draws the triangles of the index buffer (vertex_index) for one class slot at the
// virtual vertices `vertex_of(i, slot)` gives. A triangle with a vertex that has no path through
// the class (status > 0) is dropped (placed outside the clip volume), and so is one with a vertex
// on the wrong side of solid glass: slot 0's w is 2 + p for a point inside solid primitive p,
// which only a class of p that ends inside can show.
//
// instance_index is the draw (`draws`, `render/draws.rs`): the class slot whose virtual vertices
// are drawn, the depth band (of BANDS, nearest first: a layer draws the objects inside the glass
// seen through a class's prefixes over the class's own), whether this is the layer's own class
// (not an overlay), p + 1 for a class of primitive p that ends inside its glass (else 0), and the
// layer's tile in the atlas: the frame's clip coordinates are scaled and moved onto it
// (x' = x sx + w ox, y' = y sy + w oy), and the pass's scissor keeps the tile's pixels.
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
@group(0) @binding(1) var<storage, read> vv: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> uvs: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> tris: array<u32>;
@group(0) @binding(7) var<storage, read> vw: array<f32>;
@group(0) @binding(8) var<storage, read> draws: array<Draw>;
// The triangles each draw call draws (a run of this list, three vertices per triangle).
@group(0) @binding(9) var<storage, read> drawn: array<u32>;
@group(1) @binding(0) var tex: texture_2d<f32>;
@group(1) @binding(1) var samp: sampler;

struct Draw {
    slot: u32,
    band: u32,
    own: u32,
    inside: u32,
    // sx, ox, sy, oy.
    to_tile: vec4<f32>,
}

struct Out {
    @builtin(position) pos: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) @interpolate(flat) slot: u32,
    @location(2) weight: f32,
}

// Whether a vertex is on the side of the glass the class shows: slot 0's w is 2 + p inside
// solid primitive p; `inside` is p + 1 for a class of p that ends inside, else 0.
fn on_side(i: u32, inside: u32) -> bool {
    let m = vv[i].w;
    if m >= 2.0 {
        return inside == u32(m) - 1u;
    }
    return inside == 0u;
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32, @builtin(instance_index) instance: u32) -> Out {
    let d = draws[instance];
    let slot = d.slot;
    let band = f32(d.band);
    let own = d.own != 0u;
    let inside = d.inside;
    let t = drawn[vi / 3u];
    let corner = vi % 3u;
    let ia = tris[3u * t];
    let ib = tris[3u * t + 1u];
    let ic = tris[3u * t + 2u];
    let a = vertex_of(ia, slot);
    let b = vertex_of(ib, slot);
    let c = vertex_of(ic, slot);
    var o: Out;
    o.slot = slot;
    o.weight = 1.0;
    let sides = on_side(ia, inside) && on_side(ib, inside) && on_side(ic, inside);
    if a.w > 0.0 || b.w > 0.0 || c.w > 0.0 || !sides {
        o.pos = vec4<f32>(2.0, 2.0, 2.0, 1.0);
        o.uv = vec2<f32>(0.0, 0.0);
        return o;
    }
    var p = a;
    if corner == 1u { p = b; }
    if corner == 2u { p = c; }
    let q = cam.view_proj * vec4<f32>(p.xyz, 1.0);
    let xy = vec2<f32>(q.x * d.to_tile.x + q.w * d.to_tile.y, q.y * d.to_tile.z + q.w * d.to_tile.w);
    o.pos = vec4<f32>(xy, (q.z + band * q.w) / BANDS, q.w);
    let i = tris[3u * t + corner];
    o.uv = uvs[i];
    if VERTEX_FRESNEL && own {
        o.weight = vw[slot * cam.vertices + i];
    }
    return o;
}

@fragment
fn fs_main(in: Out) -> @location(0) vec4<f32> {
    return vec4<f32>(in.weight * textureSample(tex, samp, in.uv).rgb, f32(in.slot) + 1.0);
}
