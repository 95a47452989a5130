// Composites every drawn class's layer in one full-screen pass: each pixel adds its classes'
// layers, weighted by the class's share of the pixel's eye ray (exact classification). Each pixel
// keeps its `frame.parts` largest classes, packed as `slot << 16 | weight * 65535`, then
// 0xffffffff for none; a slot's layer is read from its tile of the atlas (`tiles`: the offset from a frame pixel
// to the tile's, its page, whether it is shown); the background slot's, and that of a slot that
// draws nothing, is the background colour.
// The pixel's heaviest class also writes, into the id target, the slot + 1 of what its layer shows
// there (the layer's alpha: the class itself, or an inside prefix whose object hides it; 0 there:
// the class, showing the background) and its weight.

// With VERTEX_FRESNEL a layer's own class carries its weight per vertex (`mesh_common.wgsl`): its
// fragments are masked by the pixel's classification, not weighted by it.
override VERTEX_FRESNEL: bool = false;

struct Frame {
    width: u32,
    parts: u32,
    background: u32,
    slots: u32,
    // The background colour (the layer of light no drawn class carries, and of empty texels).
    color: vec4<f32>,
}

@group(0) @binding(0) var<uniform> frame: Frame;
// The pixels' entries: 0 to 3 in layer 0, 4 to 7 in layer 1 (textures, not storage buffers:
// llvmpipe fetches texels in bulk and loads a storage buffer lane by lane).
@group(0) @binding(1) var parts: texture_2d_array<u32>;
@group(0) @binding(2) var atlas: texture_2d_array<f32>;
// A texel per slot (`raster::TileU`), in rows of the texture's width: the offset from a frame
// pixel to the tile's (xy), its page (z, as i32: -1 for NO_TILE), whether it is shown (w).
@group(0) @binding(3) var tiles: texture_2d<i32>;

struct Out {
    @builtin(position) pos: vec4<f32>,
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32) -> Out {
    let x = f32((vi << 1u) & 2u);
    let y = f32(vi & 2u);
    var o: Out;
    o.pos = vec4<f32>(2.0 * x - 1.0, 1.0 - 2.0 * y, 0.0, 1.0);
    return o;
}

struct Targets {
    @location(0) color: vec4<f32>,
    @location(1) id: vec4<f32>,
}

// The page of a slot whose layer draws nothing (the background everywhere).
const NO_TILE: u32 = 0xffffffffu;

@fragment
fn fs_main(in: Out) -> Targets {
    let p = vec2<u32>(in.pos.xy);
    var entries = textureLoad(parts, p, 0, 0);
    let tiles_width = textureDimensions(tiles).x;
    var color = vec3<f32>(0.0);
    var best_w = 0u;
    var best = 0xffffffffu;
    // What the heaviest's layer shows (its alpha), and whether it is shown.
    var best_a = 0.0;
    var best_shown = false;
    // Each entry's tile is read once and its layer's texel at most once (the pass costs about
    // a third less on llvmpipe than reading them again for the heaviest).
    for (var k = 0u; k < frame.parts; k++) {
        if k == 4u {
            entries = textureLoad(parts, p, 1, 0);
        }
        let e = entries[k & 3u];
        // The entries in the order the pixel's branches ended, then none.
        if e == 0xffffffffu {
            break;
        }
        let s = min(e >> 16u, frame.slots - 1u);
        let q = e & 0xffffu;
        let tile = textureLoad(tiles, vec2<u32>(s % tiles_width, s / tiles_width), 0);
        let page = bitcast<u32>(tile.z);
        let shown = tile.w != 0;
        // What slot s's layer shows here: the background's colour for the background slot
        // and a slot that draws nothing (or is hidden).
        var c = vec4<f32>(frame.color.rgb, 0.0);
        if s != frame.background && page != NO_TILE && shown {
            c = textureLoad(atlas, vec2<i32>(p) + tile.xy, i32(page), 0);
        }
        // The heaviest names the pixel (of equal weights, the lower slot: whatever the order).
        if q > 0u && (q > best_w || (q == best_w && s < best)) {
            best_w = q;
            best = s;
            best_a = c.a;
            best_shown = shown;
        }
        if !shown {
            continue;
        }
        var w = f32(q) / 65535.0;
        if VERTEX_FRESNEL && c.a == f32(s) + 1.0 && w > 0.0 {
            w = 1.0;
        }
        color += w * c.rgb;
    }
    var o: Targets;
    o.color = vec4<f32>(color, 0.0);
    o.id = vec4<f32>(0.0);
    if best != 0xffffffffu && best_shown {
        o.id.x = select(f32(best) + 1.0, best_a, best_a > 0.0);
        o.id.y = f32(best_w) / 65535.0;
    }
    return o;
}
