//! The class layers and their compositing (`mesh.wgsl` or `mesh_solve.wgsl`, then
//! `composite.wgsl`): built once per view, recorded into a frame's command buffer. Each drawn
//! class's virtual meshes go into its tile of the atlas (`atlas.rs`), one render pass per page;
//! one compositing pass adds every pixel's classes, weighted by their share of its eye ray.
use glam::DMat4;
use wgpu::util::DeviceExt;

use super::prepare::{self, Meshes};
use super::render::FrameWork;
use super::{Gpu, GpuError, SHADERS};
use crate::scene::Scene;

/// The classes kept per pixel for compositing.
const PARTS: usize = super::classify::PARTS;

/// Depth bands per layer: a class's virtual objects, and over them those of its inside prefixes
/// (`mesh_common.wgsl`).
const BANDS: u32 = 8;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct CameraU {
    view_proj: [[f32; 4]; 4],
    vertices: u32,
    pad: [u32; 3],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct FrameU {
    width: u32,
    parts: u32,
    background: u32,
    slots: u32,
    color: [f32; 4],
}

/// One draw of a class layer, as `mesh_common.wgsl` reads it: an instance-rate vertex buffer
/// ([`DrawU::ATTRIBUTES`]), the draw's first instance its index.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
struct DrawU {
    /// The slot whose virtual vertices are drawn (the layer's own, or an inside prefix's).
    slot: u32,
    /// The depth band, nearest first.
    band: u32,
    /// 1 for the layer's own class.
    own: u32,
    /// p + 1 for a class of primitive p that ends inside its glass, else 0.
    inside: u32,
    /// The frame's clip coordinates onto the layer's tile: `sx, ox, sy, oy`.
    to_tile: [f32; 4],
}

impl DrawU {
    /// `Draw` of `mesh_common.wgsl`: `which` (slot, band, own, inside) at location 1, `to_tile`
    /// at location 2.
    const ATTRIBUTES: [wgpu::VertexAttribute; 2] = [
        wgpu::VertexAttribute {
            format: wgpu::VertexFormat::Uint32x4,
            offset: std::mem::offset_of!(DrawU, slot) as u64,
            shader_location: 1,
        },
        wgpu::VertexAttribute {
            format: wgpu::VertexFormat::Float32x4,
            offset: std::mem::offset_of!(DrawU, to_tile) as u64,
            shader_location: 2,
        },
    ];
}

/// The virtual vertices (`[f32; 4]`: the position relative to the eye, and the status or the
/// inside mark in w) as `mesh_common.wgsl`'s attribute 0.
const VIRTUAL_VERTEX: [wgpu::VertexAttribute; 1] = [wgpu::VertexAttribute {
    format: wgpu::VertexFormat::Float32x4,
    offset: 0,
    shader_location: 0,
}];

/// Where a virtual vertex of a slot lands, for the culling of a layer's triangles.
#[derive(Clone, Copy)]
enum Corner {
    /// No path through the slot's class, or the vertex is on the wrong side of the glass: no
    /// triangle of it is drawn.
    Off,
    /// Behind the eye: its triangle may cross the view.
    Behind,
    /// In pixels.
    At(glam::Vec2),
}

/// One draw call of a class layer: a run of the index list (the mesh's vertices, three a
/// triangle) from the base vertex of the draw's slot, the mesh's texture, and the draw
/// ([`DrawU`]) as its instance.
#[derive(Clone, Debug, PartialEq)]
struct DrawCall {
    indices: std::ops::Range<u32>,
    base_vertex: i32,
    texture: usize,
    draw: u32,
}

/// The page of a slot without a tile: its layer is the background everywhere.
const NO_TILE: u32 = u32::MAX;

/// A slot's tile as `composite.wgsl` reads it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
struct TileU {
    offset: [i32; 2],
    page: u32,
    shown: u32,
}

/// The width of the tiles texture: the most slots, or the largest power of two the adapter's
/// textures allow (then rows of it: the slots are a power of two).
fn tiles_width(max_dimension: u32) -> u32 {
    let most = super::render::MAX_SLOTS as u32;
    if max_dimension >= most {
        most
    } else {
        1 << max_dimension.max(1).ilog2()
    }
}

/// The transform of a frame's clip coordinates (frame `w x h`) onto `tile` of a `page`-sized page.
fn to_tile(tile: &super::atlas::Tile, (w, h): (u32, u32), page: (u32, u32)) -> [f32; 4] {
    let [dx, dy] = tile.offset().map(f64::from);
    let (w, h, pw, ph) = (w as f64, h as f64, page.0 as f64, page.1 as f64);
    [
        (w / pw) as f32,
        ((w + 2.0 * dx) / pw - 1.0) as f32,
        (h / ph) as f32,
        (1.0 - h / ph - 2.0 * dy / ph) as f32,
    ]
}

/// A texture's mip chain, each level the 2 x 2 box average of the one above in linear light
/// (odd sizes clamp), from the first level no wider or higher than `max_dim` (a texture larger
/// than the adapter allows is drawn from its smaller levels): the first level's size, the level
/// count and the bytes, level after level. Works in f32 (16 bytes per texel of the largest level).
fn mip_chain(t: &crate::scene::Texture, max_dim: u32) -> ((u32, u32), u32, Vec<u8>) {
    let lut: Vec<f32> = (0..=255u8).map(|c| crate::srgb_to_linear(c) as f32).collect();
    let (mut w, mut h) = (t.width as usize, t.height as usize);
    let max = max_dim.max(1) as usize;
    let mut data: Vec<u8> = Vec::new();
    let mut first: Option<(u32, u32)> = None;
    let mut levels = 0;
    let fits = |w: usize, h: usize| w <= max && h <= max;
    if fits(w, h) {
        data.extend(t.rgba.iter().flatten());
        first = Some((w as u32, h as u32));
        levels = 1;
    }
    let mut cur: Vec<[f32; 4]> = t
        .rgba
        .iter()
        .map(|p| {
            [
                lut[p[0] as usize],
                lut[p[1] as usize],
                lut[p[2] as usize],
                p[3] as f32,
            ]
        })
        .collect();
    while w > 1 || h > 1 {
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let mut next = vec![[0.0f32; 4]; nw * nh];
        for j in 0..nh {
            for i in 0..nw {
                let mut acc = [0.0f32; 4];
                for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let p = cur[(2 * j + dj).min(h - 1) * w + (2 * i + di).min(w - 1)];
                    for k in 0..4 {
                        acc[k] += 0.25 * p[k];
                    }
                }
                next[j * nw + i] = acc;
            }
        }
        cur = next;
        (w, h) = (nw, nh);
        if fits(w, h) {
            for p in &cur {
                data.extend([
                    crate::linear_to_srgb(p[0] as f64),
                    crate::linear_to_srgb(p[1] as f64),
                    crate::linear_to_srgb(p[2] as f64),
                    p[3].round().clamp(0.0, 255.0) as u8,
                ]);
            }
            first.get_or_insert((w as u32, h as u32));
            levels += 1;
        }
    }
    (first.unwrap_or((1, 1)), levels.max(1), data)
}

fn f16_to_f32(h: u16) -> f32 {
    let s = ((h >> 15) & 1) as u32;
    let e = ((h >> 10) & 0x1f) as i32;
    let m = (h & 0x3ff) as u32;
    let v = if e == 0 {
        (m as f32) * 2f32.powi(-24)
    } else if e == 31 {
        if m == 0 { f32::INFINITY } else { f32::NAN }
    } else {
        (1.0 + m as f32 / 1024.0) * 2f32.powi(e - 15)
    };
    if s == 1 { -v } else { v }
}

/// The scene's textures on the GPU, each with its mip chain, bound with the sampler the meshes
/// read them through: made once per scene, kept when the camera moves.
pub(super) struct SceneTextures {
    /// Per texture of the scene, its bind group (group 1 of `mesh.wgsl`).
    bind_groups: Vec<wgpu::BindGroup>,
    /// The mesh pipeline whose layout they are made for (a pipeline's own layout: another
    /// variant's cannot use them).
    pipeline: String,
}

impl SceneTextures {
    fn new(gpu: &Gpu, scene: &Scene, pipeline: String, layout: &wgpu::BindGroupLayout) -> Self {
        let dev = &gpu.device;
        let max_dim = dev.limits().max_texture_dimension_2d;
        let sampler = dev.create_sampler(&wgpu::SamplerDescriptor {
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        let bind_groups = scene
            .textures
            .iter()
            .map(|t| {
                let ((tw, th), levels, data) = mip_chain(t, max_dim);
                let tex = dev.create_texture_with_data(
                    &gpu.queue,
                    &wgpu::TextureDescriptor {
                        label: Some("texture"),
                        size: wgpu::Extent3d {
                            width: tw,
                            height: th,
                            depth_or_array_layers: 1,
                        },
                        mip_level_count: levels,
                        sample_count: 1,
                        dimension: wgpu::TextureDimension::D2,
                        format: wgpu::TextureFormat::Rgba8UnormSrgb,
                        usage: wgpu::TextureUsages::TEXTURE_BINDING,
                        view_formats: &[],
                    },
                    wgpu::util::TextureDataOrder::LayerMajor,
                    &data,
                );
                let view = tex.create_view(&Default::default());
                dev.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("texture"),
                    layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::TextureView(&view),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::Sampler(&sampler),
                        },
                    ],
                })
            })
            .collect();
        Self {
            bind_groups,
            pipeline,
        }
    }
}

/// The image and class-id targets of a frame.
pub(super) struct Targets {
    accum: wgpu::Texture,
    ids: wgpu::Texture,
}

/// What a renderer's next view keeps of its last: the scene's textures and the targets.
pub(super) struct Kept {
    /// The scene's textures, unless they changed.
    textures: Option<std::sync::Arc<SceneTextures>>,
    targets: Targets,
}

/// The GPU objects of a frame, built once: pipelines, buffers, textures, targets.
pub(super) struct Raster {
    pub(super) w: u32,
    mesh_p: wgpu::RenderPipeline,
    comp_p: wgpu::RenderPipeline,
    mesh_bg: wgpu::BindGroup,
    comp_bg: wgpu::BindGroup,
    /// The scene's textures (shared by the renderers of its views).
    textures: std::sync::Arc<SceneTextures>,
    atlas: super::atlas::Atlas,
    /// Per page of the atlas, its layer and depth views.
    page_v: Vec<(wgpu::TextureView, wgpu::TextureView)>,
    /// Per slot, its draw calls.
    calls: Vec<Vec<DrawCall>>,
    /// The slots' tiles, a texel each ([`TileU`]).
    tiles_t: wgpu::Texture,
    accum_v: wgpu::TextureView,
    pub(super) accum: wgpu::Texture,
    pub(super) ids: wgpu::Texture,
    ids_v: wgpu::TextureView,
    bg_color: wgpu::Color,
    pub(super) vv_b: wgpu::Buffer,
    /// The draws ([`DrawU`]), an instance-rate vertex buffer.
    draws_b: wgpu::Buffer,
    /// The draws' indices.
    index_b: wgpu::Buffer,
}

impl Raster {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        gpu: &Gpu,
        scene: &Scene,
        w: u32,
        h: u32,
        vv: &[[f32; 4]],
        vw: &[f32],
        meshes: &Meshes,
        weights: &[u32],
        slots: &prepare::Slots,
        vertex_mode: Option<(&wgpu::Buffer, &wgpu::Buffer, &wgpu::Buffer)>,
        iterations: u32,
        kept: Option<Kept>,
        laps: &mut super::laps::Laps,
    ) -> Result<Self, GpuError> {
        let (uvs, tris, ranges) = (&meshes.uvs, &meshes.tris, &meshes.ranges);
        let (nv, size) = (meshes.positions.len(), meshes.size);
        let dev = &gpu.device;
        let limits = dev.limits();
        for (what, bytes) in [
            ("virtual vertices", vv.len() * 16),
            ("pixel weights", weights.len() * 4),
        ] {
            if bytes as u64 > limits.max_storage_buffer_binding_size {
                return Err(GpuError::Limits(format!("{what}: {bytes} bytes")));
            }
        }
        if tris.is_empty() {
            return Err(GpuError::Work("the scene has no triangles".into()));
        }
        let module = |name: &str| {
            let src = SHADERS
                .iter()
                .find(|s| s.0 == name)
                .map(|s| s.1)
                .unwrap_or_default();
            dev.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(name),
                source: wgpu::ShaderSource::Wgsl(src.into()),
            })
        };
        let mesh_name = if vertex_mode.is_some() {
            "mesh_solve.wgsl"
        } else {
            "mesh.wgsl"
        };
        let hdr = wgpu::TextureFormat::Rgba16Float;
        let usage_rt = wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC;
        let tex2d = |label: &str, format, usage| gpu.texture_2d(label, (w, h), format, usage);
        let background = slots.background();
        // The image: the compositing sums the classes in f32 and writes the sum once, kept in f32
        // where the device also blends f32 (as it did when each class was blended in), else in
        // half floats.
        let sum_format = if dev.features().contains(wgpu::Features::FLOAT32_BLENDABLE) {
            wgpu::TextureFormat::Rgba32Float
        } else {
            hdr
        };
        // A new view keeps the targets of the same size and format, and the scene's textures.
        let (targets, scene_textures) = match kept {
            Some(k) => (
                Some(k.targets).filter(|t| {
                    (t.accum.width(), t.accum.height()) == (w, h) && t.accum.format() == sum_format
                }),
                k.textures,
            ),
            None => (None, None),
        };
        let Targets { accum, ids } = targets.unwrap_or_else(|| Targets {
            accum: tex2d("accumulated", sum_format, usage_rt),
            ids: tex2d("class ids", hdr, usage_rt),
        });
        let (accum_v, ids_v) = (
            accum.create_view(&Default::default()),
            ids.create_view(&Default::default()),
        );
        // The camera at the origin (coordinates relative to the eye), the tracer's pinhole.
        let cam = &scene.camera;
        let (f, u) = (cam.forward, cam.up);
        let r = f.cross(u);
        let view = DMat4::from_cols(
            glam::DVec4::new(r.x, u.x, -f.x, 0.0),
            glam::DVec4::new(r.y, u.y, -f.y, 0.0),
            glam::DVec4::new(r.z, u.z, -f.z, 0.0),
            glam::DVec4::W,
        );
        // Right-handed perspective to wgpu's depth range [0, 1].
        let (near, far) = (1e-4 * size, 1e3 * size);
        let fy = 1.0 / (0.5 * cam.yfov).tan();
        let aspect = w as f64 / h as f64;
        let proj = DMat4::from_cols(
            glam::DVec4::new(fy / aspect, 0.0, 0.0, 0.0),
            glam::DVec4::new(0.0, fy, 0.0, 0.0),
            glam::DVec4::new(0.0, 0.0, far / (near - far), -1.0),
            glam::DVec4::new(0.0, 0.0, near * far / (near - far), 0.0),
        );
        let cam_u = CameraU {
            view_proj: (proj * view).as_mat4().to_cols_array_2d(),
            vertices: nv as u32,
            pad: [0; 3],
        };
        let buf = |label: &str, contents: &[u8], usage| {
            dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let storage = wgpu::BufferUsages::STORAGE;
        let cam_b = buf("camera", bytemuck::bytes_of(&cam_u), wgpu::BufferUsages::UNIFORM);
        let vv_b = buf(
            "virtual vertices",
            bytemuck::cast_slice(vv),
            storage | wgpu::BufferUsages::VERTEX,
        );
        let vw_b = buf("vertex weights", bytemuck::cast_slice(vw), storage);
        let uv_b = buf("uvs", bytemuck::cast_slice(uvs), storage);
        let replace = |format| {
            Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })
        };
        let bg = scene.background;
        let frame_u = FrameU {
            width: w,
            parts: PARTS as u32,
            background,
            slots: slots.len() as u32,
            color: [bg[0] as f32, bg[1] as f32, bg[2] as f32, 0.0],
        };
        // Each layer's draws: its inside prefixes' virtual objects, nearest first, then its own.
        let mut draws: Vec<DrawU> = Vec::new();
        let mut calls: Vec<Vec<DrawCall>> = vec![Vec::new(); slots.len()];
        let mut index_list: Vec<u32> = Vec::new();
        let view_proj = glam::Mat4::from_cols_array_2d(&cam_u.view_proj);
        let margin = 2.0;
        // Where each vertex's virtual vertex of slot `s` lands on screen, projected once per slot
        // that some layer draws (a vertex is in as many triangles as it has neighbours).
        let corners = |s: usize, inside: u32| -> Vec<Corner> {
            (0..nv)
                .map(|i| {
                    let v = vv[s * nv + i];
                    let m = vv[i][3];
                    let side = if m >= 2.0 {
                        inside == m as u32 - 1
                    } else {
                        inside == 0
                    };
                    if v[3] > 0.0 || !side {
                        return Corner::Off;
                    }
                    let q = view_proj * glam::Vec4::new(v[0], v[1], v[2], 1.0);
                    if q.w <= 0.0 {
                        return Corner::Behind;
                    }
                    Corner::At(glam::Vec2::new(
                        (q.x / q.w + 1.0) * 0.5 * w as f32,
                        (1.0 - q.y / q.w) * 0.5 * h as f32,
                    ))
                })
                .collect()
        };
        let lands = |corners: &[Corner], tri: &[u32], b: &[u32; 4]| -> bool {
            let mut lo = glam::Vec2::splat(f32::INFINITY);
            let mut hi = glam::Vec2::splat(f32::NEG_INFINITY);
            let mut behind = false;
            for &i in tri {
                match corners[i as usize] {
                    Corner::Off => return false,
                    Corner::Behind => behind = true,
                    Corner::At(px) => {
                        lo = lo.min(px);
                        hi = hi.max(px);
                    }
                }
            }
            behind
                || (hi.x + margin >= b[0] as f32
                    && lo.x - margin <= b[2] as f32
                    && hi.y + margin >= b[1] as f32
                    && lo.y - margin <= b[3] as f32)
        };
        // The draws, in order: each shown layer's bands (its inside prefixes, then itself).
        struct Job {
            slot: usize,
            s: u32,
            inside: u32,
            draw: u32,
        }
        let mut jobs: Vec<Job> = Vec::new();
        for slot in 0..slots.len() {
            if !slots.active[slot] || slot as u32 == background {
                continue;
            }
            let over = &slots.overlays[slot];
            let layer = over.iter().copied().chain([slot as u32]).enumerate();
            for (band, s) in layer.take(BANDS as usize) {
                let inside = slots
                    .class(s)
                    .filter(|c| c.inside)
                    .map_or(0, |c| c.prim as u32 + 1);
                jobs.push(Job {
                    slot,
                    s,
                    inside,
                    draw: draws.len() as u32,
                });
                draws.push(DrawU {
                    slot: s,
                    band: band as u32,
                    own: u32::from(s == slot as u32),
                    inside,
                    to_tile: [0.0; 4],
                });
            }
        }
        // Each drawn slot's corners once, the slots in parallel.
        let mut inside_of: Vec<Option<u32>> = vec![None; slots.len()];
        for j in &jobs {
            inside_of[j.s as usize] = Some(j.inside);
        }
        let projected: Vec<Option<Vec<Corner>>> =
            crate::par::map_range(slots.len(), |s| inside_of[s].map(|inside| corners(s, inside)));
        // Only the triangles that can land in the tile: every corner with a path through the
        // class and on the class's side of the glass, and the virtual triangle's pixels (2 of
        // margin) meeting the tile. The draws in parallel, each mesh's run apart.
        let landing: Vec<Vec<Vec<u32>>> = crate::par::map(&jobs, |j| {
            let corners = projected[j.s as usize].as_deref().unwrap_or(&[]);
            let bounds = slots.bounds[j.slot];
            ranges
                .iter()
                .map(|&(first, end, _)| {
                    (first / 3..end / 3)
                        .filter(|&t| lands(corners, &tris[3 * t as usize..][..3], &bounds))
                        .collect()
                })
                .collect()
        });
        for (j, runs) in jobs.iter().zip(landing) {
            for (&(_, _, texture), run) in ranges.iter().zip(runs) {
                if run.is_empty() {
                    continue;
                }
                let start = index_list.len() as u32;
                index_list.extend(run.iter().flat_map(|&t| &tris[3 * t as usize..][..3]));
                calls[j.slot].push(DrawCall {
                    indices: start..index_list.len() as u32,
                    base_vertex: i32::try_from(j.s as usize * nv)
                        .map_err(|_| GpuError::Limits(format!("{} virtual vertices", vv.len())))?,
                    texture,
                    draw: j.draw,
                });
            }
        }
        // The class layers: a tile per slot that draws something, on pages of the frame's size.
        let tile_bounds: Vec<Option<[u32; 4]>> = (0..slots.len())
            .map(|s| (!calls[s].is_empty()).then_some(slots.bounds[s]))
            .collect();
        let atlas = super::atlas::Atlas::pack(&tile_bounds, (w, h), limits.max_texture_dimension_2d);
        if atlas.pages > limits.max_texture_array_layers {
            return Err(GpuError::Limits(format!(
                "the class layers need {} pages of {} x {}; this adapter has at most {}",
                atlas.pages, atlas.page_size.0, atlas.page_size.1, limits.max_texture_array_layers
            )));
        }
        // wgpu's GL backend makes a texture of one layer a plain 2-D texture, which an array view
        // (the compositing's) cannot read: there, one page is allocated as two.
        let layers = if atlas.pages == 1 && gpu.info.backend == wgpu::Backend::Gl {
            2
        } else {
            atlas.pages
        };
        let pages =
            |label: &str, format, usage| gpu.texture_layers(label, atlas.page_size, layers, format, usage);
        let layer = pages("class layers", hdr, usage_rt);
        let layer_depth = pages(
            "class layers' depth",
            wgpu::TextureFormat::Depth32Float,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        let page_view = |t: &wgpu::Texture, p: u32| {
            t.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::D2),
                base_array_layer: p,
                array_layer_count: Some(1),
                ..Default::default()
            })
        };
        let page_v: Vec<(wgpu::TextureView, wgpu::TextureView)> = (0..atlas.pages)
            .map(|p| (page_view(&layer, p), page_view(&layer_depth, p)))
            .collect();
        let layer_v = layer.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        // The sum of the layers in f32 where the device blends it (a half float's rounding, added
        // over dozens of layers, shows), else in half floats.
        for (slot, tile) in atlas.tiles.iter().enumerate() {
            let Some(tile) = tile else { continue };
            for c in &calls[slot] {
                draws[c.draw as usize].to_tile = to_tile(tile, (w, h), atlas.page_size);
            }
        }
        if index_list.is_empty() {
            index_list.push(0);
        }
        let index_b = buf(
            "drawn triangles",
            bytemuck::cast_slice(&index_list),
            wgpu::BufferUsages::INDEX,
        );
        if draws.is_empty() {
            draws.push(bytemuck::Zeroable::zeroed());
        }
        let draws_b = buf("draws", bytemuck::cast_slice(&draws), wgpu::BufferUsages::VERTEX);
        // The compositing's inputs are textures (llvmpipe fetches texels in bulk, and loads a
        // storage buffer lane by lane): the tiles, one texel a slot (`TileU` is an Rgba32Sint
        // texel) in rows of `tiles_width`, written each frame, and the pixels' packed class
        // weights, entries 0 to 3 of every pixel in layer 0 and 4 to 7 in layer 1 (of the
        // image's size: they fit wherever the image does). The tiles' size is the most slots',
        // whatever the view's: llvmpipe compiles a shader again for a texture whose size turns
        // to or from a power of two.
        let tiles_width = tiles_width(limits.max_texture_dimension_2d);
        let tiles_t = gpu.texture_2d(
            "tiles",
            (tiles_width, super::render::MAX_SLOTS as u32 / tiles_width),
            wgpu::TextureFormat::Rgba32Sint,
            wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        );
        let frame_b = buf("frame", bytemuck::bytes_of(&frame_u), wgpu::BufferUsages::UNIFORM);
        let parts_t = gpu.texture_layers(
            "pixel weights",
            (w, h),
            2,
            wgpu::TextureFormat::Rgba32Uint,
            wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        );
        let pixels: &[[[u32; 4]; 2]] = bytemuck::cast_slice(weights);
        for layer in 0..2 {
            let texels: Vec<[u32; 4]> = crate::par::map(pixels, |px| px[layer]);
            gpu.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &parts_t,
                    mip_level: 0,
                    origin: wgpu::Origin3d {
                        x: 0,
                        y: 0,
                        z: layer as u32,
                    },
                    aspect: wgpu::TextureAspect::All,
                },
                bytemuck::cast_slice(&texels),
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(16 * w),
                    rows_per_image: Some(h),
                },
                wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
            );
        }
        let parts_v = parts_t.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        // The variant: per-vertex Fresnel weights or per-pixel ones.
        let vertex_fresnel = [("VERTEX_FRESNEL", if vw.len() > 1 { 1.0 } else { 0.0 })];
        let mesh_constants = [vertex_fresnel[0], ("STACK_ITERATIONS", iterations as f64)];
        let variant = || wgpu::PipelineCompilationOptions {
            constants: &vertex_fresnel,
            ..Default::default()
        };
        // The vertex mode's shader also has the stack solver's budget.
        let mesh_variant = || wgpu::PipelineCompilationOptions {
            constants: if vertex_mode.is_some() {
                &mesh_constants
            } else {
                &vertex_fresnel
            },
            ..Default::default()
        };
        laps.lap("buffers and draw lists");
        // Compiled once per device: keyed by the shader, its constants and the target formats.
        let mesh_key = format!(
            "{} {hdr:?}",
            super::pipelines::key(mesh_name, mesh_variant().constants)
        );
        let mesh_p = gpu.pipelines().render(mesh_key.clone(), || {
            let mesh_sm = module(mesh_name);
            dev.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("virtual meshes"),
                layout: None,
                vertex: wgpu::VertexState {
                    module: &mesh_sm,
                    entry_point: Some("vs_main"),
                    compilation_options: mesh_variant(),
                    buffers: &[
                        Some(wgpu::VertexBufferLayout {
                            array_stride: 16,
                            step_mode: wgpu::VertexStepMode::Vertex,
                            attributes: &VIRTUAL_VERTEX,
                        }),
                        Some(wgpu::VertexBufferLayout {
                            array_stride: std::mem::size_of::<DrawU>() as u64,
                            step_mode: wgpu::VertexStepMode::Instance,
                            attributes: &DrawU::ATTRIBUTES,
                        }),
                    ],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: wgpu::TextureFormat::Depth32Float,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &mesh_sm,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: hdr,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        });
        let comp_key = format!(
            "{} {sum_format:?} {hdr:?}",
            super::pipelines::key("composite.wgsl", &vertex_fresnel)
        );
        let comp_p = gpu.pipelines().render(comp_key, || {
            let comp_sm = module("composite.wgsl");
            dev.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("composite"),
                layout: None,
                vertex: wgpu::VertexState {
                    module: &comp_sm,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &comp_sm,
                    entry_point: Some("fs_main"),
                    compilation_options: variant(),
                    targets: &[replace(sum_format), replace(hdr)],
                }),
                multiview_mask: None,
                cache: None,
            })
        });
        laps.lap("pipelines");
        let mut entries = vec![
            wgpu::BindGroupEntry {
                binding: 0,
                resource: cam_b.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: uv_b.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 7,
                resource: vw_b.as_entire_binding(),
            },
        ];
        if let Some((points, data, slot_class)) = vertex_mode {
            for (binding, b) in [(4, points), (5, data), (6, slot_class)] {
                entries.push(wgpu::BindGroupEntry {
                    binding,
                    resource: b.as_entire_binding(),
                });
            }
        }
        let mesh_bg = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mesh"),
            layout: &mesh_p.get_bind_group_layout(0),
            entries: &entries,
        });
        let textures = match scene_textures.filter(|t| t.pipeline == mesh_key) {
            Some(t) => t,
            None => std::sync::Arc::new(SceneTextures::new(
                gpu,
                scene,
                mesh_key.clone(),
                &mesh_p.get_bind_group_layout(1),
            )),
        };
        laps.lap("textures");
        let comp_bg = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("composite"),
            layout: &comp_p.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: frame_b.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&parts_v),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&layer_v),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::TextureView(&tiles_t.create_view(&Default::default())),
                },
            ],
        });
        let bg_color = wgpu::Color {
            r: bg[0],
            g: bg[1],
            b: bg[2],
            a: 1.0,
        };
        Ok(Self {
            w,
            mesh_p,
            comp_p,
            mesh_bg,
            comp_bg,
            textures,
            atlas,
            page_v,
            calls,
            tiles_t,
            accum_v,
            accum,
            ids,
            ids_v,
            bg_color,
            vv_b,
            draws_b,
            index_b,
        })
    }

    /// What the next view keeps: the targets, and the scene's textures where they stay.
    pub(super) fn kept(&self, textures: bool) -> Kept {
        Kept {
            textures: textures.then(|| self.textures.clone()),
            targets: Targets {
                accum: self.accum.clone(),
                ids: self.ids.clone(),
            },
        }
    }

    /// Draws every active slot's layer and composites it. A slot's layer holds its class's virtual
    /// objects and, nearer than them, those of its inside prefixes: an object inside the glass hides
    /// what the rest of the path would show behind it.
    pub(super) fn draw(&self, gpu: &Gpu, slots: &prepare::Slots, active: &[bool]) {
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("layers"),
            });
        self.encode(&gpu.queue, &mut enc, slots, active, None);
        gpu.queue.submit([enc.finish()]);
    }

    /// Records [`Raster::draw`]'s passes into `enc` (and the slots' visibility into the queue):
    /// one render pass per page of the atlas, each drawing every shown slot's layer into its
    /// tile, then one compositing pass. Returns what it recorded.
    pub(super) fn encode(
        &self,
        queue: &wgpu::Queue,
        enc: &mut wgpu::CommandEncoder,
        slots: &prepare::Slots,
        shown: &[bool],
        timer: Option<&super::timer::Timer>,
    ) -> FrameWork {
        let mut work = FrameWork::default();
        let tiles: Vec<TileU> = (0..slots.len())
            .map(|s| {
                let t = self.atlas.tiles[s];
                TileU {
                    offset: t.map_or([0, 0], |t| t.offset()),
                    page: t.map_or(NO_TILE, |t| t.page),
                    shown: u32::from(shown.get(s).copied().unwrap_or(false)),
                }
            })
            .collect();
        // Whole rows of the tiles texture, the slots' first.
        let width = self.tiles_t.width() as usize;
        let mut tiles = tiles;
        tiles.resize(tiles.len().div_ceil(width).max(1) * width, TileU::default());
        queue.write_texture(
            self.tiles_t.as_image_copy(),
            bytemuck::cast_slice(&tiles),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some((width * std::mem::size_of::<TileU>()) as u32),
                rows_per_image: None,
            },
            wgpu::Extent3d {
                width: width as u32,
                height: (tiles.len() / width) as u32,
                depth_or_array_layers: 1,
            },
        );
        let mut layer_clear = self.bg_color;
        layer_clear.a = 0.0;
        for (page, (color_v, depth_v)) in self.page_v.iter().enumerate() {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("class layers"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: color_v,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(layer_clear),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: depth_v,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: timer.and_then(|t| t.render(2, page == 0, false)),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            work.passes += 1;
            pass.set_pipeline(&self.mesh_p);
            pass.set_bind_group(0, &self.mesh_bg, &[]);
            pass.set_vertex_buffer(0, self.vv_b.slice(..));
            pass.set_vertex_buffer(1, self.draws_b.slice(..));
            pass.set_index_buffer(self.index_b.slice(..), wgpu::IndexFormat::Uint32);
            for (slot, tile) in self.atlas.on_page(page as u32) {
                if !shown.get(slot as usize).copied().unwrap_or(false) {
                    continue;
                }
                pass.set_scissor_rect(tile.x, tile.y, tile.width(), tile.height());
                for c in &self.calls[slot as usize] {
                    pass.set_bind_group(1, &self.textures.bind_groups[c.texture], &[]);
                    pass.draw_indexed(c.indices.clone(), c.base_vertex, c.draw..c.draw + 1);
                    work.draws += 1;
                    work.triangles += (c.indices.end - c.indices.start) / 3;
                }
            }
        }
        let clear_to = |view| wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                store: wgpu::StoreOp::Store,
            },
        };
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("composite"),
            color_attachments: &[Some(clear_to(&self.accum_v)), Some(clear_to(&self.ids_v))],
            depth_stencil_attachment: None,
            timestamp_writes: timer.and_then(|t| t.render(2, false, true)),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.comp_p);
        pass.set_bind_group(0, &self.comp_bg, &[]);
        pass.draw(0..3, 0..1);
        work.passes += 1;
        work.draws += 1;
        work
    }

    /// Reads one of the `Rgba16Float` targets back, RGB.
    pub(super) fn read(&self, gpu: &Gpu, accum: &wgpu::Texture) -> Result<Vec<f32>, GpuError> {
        // RGB of each texel, from f32 or half floats.
        let data = gpu.read_texture(accum)?;
        let texel = if accum.format() == wgpu::TextureFormat::Rgba32Float {
            16
        } else {
            8
        };
        let mut linear = Vec::with_capacity(data.len() / texel * 3);
        for px in data.chunks_exact(texel) {
            for c in 0..3 {
                linear.push(if texel == 16 {
                    f32::from_le_bytes([px[4 * c], px[4 * c + 1], px[4 * c + 2], px[4 * c + 3]])
                } else {
                    f16_to_f32(u16::from_le_bytes([px[2 * c], px[2 * c + 1]]))
                });
            }
        }
        Ok(linear)
    }
}

#[cfg(test)]
mod layouts {
    //! Every struct the frame shares with WGSL has one definition on each side; this ties them:
    //! the Rust struct's size and field offsets against naga's layout of the shader's.
    use super::*;

    use super::super::wgsl_layout as wgsl;

    macro_rules! agree {
        ($shader:literal, $wgsl:literal, $rust:ty, $($field:ident),+) => {{
            let (size, members) = wgsl($shader, $wgsl);
            assert_eq!(size as usize, std::mem::size_of::<$rust>(), "{} in {}: size", $wgsl, $shader);
            $(
                let at = members.iter().find(|m| m.0 == stringify!($field)).map(|m| m.1);
                assert_eq!(
                    at,
                    Some(std::mem::offset_of!($rust, $field) as u32),
                    "{}.{} in {}", $wgsl, stringify!($field), $shader
                );
            )+
        }};
    }

    #[test]
    fn rust_and_wgsl_agree_on_every_shared_struct() {
        agree!(
            "composite.wgsl",
            "Frame",
            FrameU,
            width,
            parts,
            background,
            slots,
            color
        );
        // A tile is one Rgba32Sint texel of `composite.wgsl`'s `tiles`: x, y, page, shown.
        assert_eq!(
            std::mem::size_of::<TileU>() as u64,
            wgpu::TextureFormat::Rgba32Sint.block_copy_size(None).unwrap_or(0) as u64
        );
        assert_eq!(std::mem::offset_of!(TileU, page), 8);
        assert_eq!(std::mem::offset_of!(TileU, shown), 12);
        agree!("mesh.wgsl", "Camera", CameraU, view_proj, vertices);
    }

    /// The vertex shaders' inputs are the vertex buffers' attributes: location, and a vector of
    /// four of the attribute format's scalar kind.
    #[test]
    fn the_vertex_buffers_feed_the_vertex_shader_s_inputs() {
        let attributes: Vec<wgpu::VertexAttribute> =
            VIRTUAL_VERTEX.iter().chain(&DrawU::ATTRIBUTES).copied().collect();
        assert_eq!(
            DrawU::ATTRIBUTES[1].offset as usize + 16,
            std::mem::size_of::<DrawU>()
        );
        for shader in ["mesh.wgsl", "mesh_solve.wgsl"] {
            let src = SHADERS.iter().find(|s| s.0 == shader).expect("a shader").1;
            let module = naga::front::wgsl::parse_str(src).expect("parses");
            let vs = module
                .entry_points
                .iter()
                .find(|e| e.name == "vs_main")
                .expect("vs_main");
            // (location, scalar kind, components) of every input, in structs too.
            let mut inputs = Vec::new();
            let mut add = |binding: &Option<naga::Binding>, ty: naga::Handle<naga::Type>| {
                if let Some(naga::Binding::Location { location, .. }) = binding
                    && let naga::TypeInner::Vector { size, scalar } = module.types[ty].inner
                {
                    inputs.push((*location, scalar.kind, size as u32));
                }
            };
            for arg in &vs.function.arguments {
                match &module.types[arg.ty].inner {
                    naga::TypeInner::Struct { members, .. } => {
                        for m in members {
                            add(&m.binding, m.ty);
                        }
                    }
                    _ => add(&arg.binding, arg.ty),
                }
            }
            inputs.sort_by_key(|i| i.0);
            let wanted: Vec<(u32, naga::ScalarKind, u32)> = attributes
                .iter()
                .map(|a| {
                    let kind = match a.format {
                        wgpu::VertexFormat::Uint32x4 => naga::ScalarKind::Uint,
                        wgpu::VertexFormat::Float32x4 => naga::ScalarKind::Float,
                        f => panic!("{f:?}"),
                    };
                    (a.shader_location, kind, 4)
                })
                .collect();
            assert_eq!(inputs, wanted, "{shader}");
        }
    }

    /// The tiles texture holds every slot in rows of a power of two the adapter allows.
    #[test]
    fn the_tiles_texture_fits_every_adapter() {
        let most = super::super::render::MAX_SLOTS as u32;
        for (max, want) in [(16384, most), (2048, 2048), (1000, 512), (256, 256)] {
            let w = tiles_width(max);
            assert_eq!(w, want);
            assert!(w <= max && most % w == 0 && most / w <= max);
        }
    }

    #[test]
    fn a_tile_transform_puts_the_frame_s_pixels_on_the_tile() {
        // Frame pixel (x, y) of a tile at (tx, ty) for bounds from (x0, y0) lands at
        // (x - x0 + tx, y - y0 + ty) on the page.
        let tile = super::super::atlas::Tile {
            page: 0,
            x: 300,
            y: 17,
            bounds: [40, 90, 140, 150],
        };
        let (frame, page) = ((640, 480), (640, 480));
        let m = to_tile(&tile, frame, page);
        for (x, y) in [(40.0, 90.0), (139.5, 149.5), (77.25, 100.0)] {
            // Clip coordinates of the frame pixel (w = 1), then the page's pixel.
            let (cx, cy) = (2.0 * x / frame.0 as f32 - 1.0, 1.0 - 2.0 * y / frame.1 as f32);
            let (ax, ay) = (cx * m[0] + m[1], cy * m[2] + m[3]);
            let (px, py) = ((ax + 1.0) * 0.5 * page.0 as f32, (1.0 - ay) * 0.5 * page.1 as f32);
            assert!((px - (x - 40.0 + 300.0)).abs() < 1e-3, "{px}");
            assert!((py - (y - 90.0 + 17.0)).abs() < 1e-3, "{py}");
        }
    }
}
