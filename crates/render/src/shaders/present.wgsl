// Presents a frame for display: the box average of each output pixel's `ss x ss` samples of the
// accumulated linear image, sRGB-encoded into an 8-bit target that is not itself sRGB (a UI that
// composes in gamma space shows it as is), optionally mixed with the class map's colour of the
// pixel's centre sample (`overlay` in [0, 1]; the palette is per slot + 1, 0 where nothing was
// composited).

struct Present {
    ss: u32,
    overlay: f32,
    colors: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> u: Present;
@group(0) @binding(1) var accum: texture_2d<f32>;
@group(0) @binding(2) var ids: texture_2d<f32>;
@group(0) @binding(3) var<storage, read> palette: array<vec4<f32>>;

@vertex
fn vs_main(@builtin(vertex_index) vi: u32) -> @builtin(position) vec4<f32> {
    let x = f32((vi << 1u) & 2u);
    let y = f32(vi & 2u);
    return vec4<f32>(2.0 * x - 1.0, 1.0 - 2.0 * y, 0.0, 1.0);
}

fn encode(c: f32) -> f32 {
    let x = clamp(c, 0.0, 1.0);
    if x <= 0.0031308 {
        return 12.92 * x;
    }
    return 1.055 * pow(x, 1.0 / 2.4) - 0.055;
}

@fragment
fn fs_main(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<u32>(pos.xy) * u.ss;
    var sum = vec3<f32>(0.0);
    for (var b = 0u; b < u.ss; b++) {
        for (var a = 0u; a < u.ss; a++) {
            sum += textureLoad(accum, p + vec2<u32>(a, b), 0).rgb;
        }
    }
    let c = sum / f32(u.ss * u.ss);
    var out = vec3<f32>(encode(c.r), encode(c.g), encode(c.b));
    if u.overlay > 0.0 {
        let id = min(u32(round(textureLoad(ids, p + vec2<u32>(u.ss / 2u), 0).r)), u.colors - 1u);
        out = mix(out, palette[id].rgb, u.overlay);
    }
    return vec4<f32>(out, 1.0);
}
