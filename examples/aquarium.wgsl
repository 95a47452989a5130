// The aquarium example's one pass into the window: the presented frame (`Rgba8Unorm`, already
// sRGB-encoded, the window's size) copied texel for texel, with the HUD strip (the frame time as
// text, its alpha the text's coverage) mixed over its top rows. On an sRGB swapchain the encoded
// values are decoded first, so that the hardware's encoding gives them back.

override SRGB_TARGET: bool = false;

@group(0) @binding(0) var frame: texture_2d<f32>;
@group(0) @binding(1) var hud: texture_2d<f32>;

@vertex
fn vs_main(@builtin(vertex_index) vi: u32) -> @builtin(position) vec4<f32> {
    let x = f32((vi << 1u) & 2u);
    let y = f32(vi & 2u);
    return vec4<f32>(2.0 * x - 1.0, 1.0 - 2.0 * y, 0.0, 1.0);
}

fn decode(c: f32) -> f32 {
    if c <= 0.04045 {
        return c / 12.92;
    }
    return pow((c + 0.055) / 1.055, 2.4);
}

@fragment
fn fs_main(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<u32>(pos.xy);
    var c = textureLoad(frame, p, 0).rgb;
    let strip = textureDimensions(hud);
    if p.x < strip.x && p.y < strip.y {
        let t = textureLoad(hud, p, 0);
        c = mix(c, t.rgb, t.a);
    }
    if SRGB_TARGET {
        c = vec3<f32>(decode(c.r), decode(c.g), decode(c.b));
    }
    return vec4<f32>(c, 1.0);
}
