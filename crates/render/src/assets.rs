//! The chapter's scenes, built in code and reproducibly: `vitreous assets` writes them as glTF to
//! `assets/scenes`, and [`builtin`] returns them by name. Textures are generated (lettering with
//! [`crate::font`], checkerboards).
use glam::DVec3;
use vitreous_core::FresnelModel;
use vitreous_core::f64::{Cuboid, Cylinder, Plane, Polyhedron, Sphere, Wall};

use crate::scene::{Camera, Glass, Mesh, Primitive, Scene, Texture};
use crate::{SceneError, font};

/// The built-in scenes: name and one line.
pub const SCENES: &[(&str, &str)] = &[
    (
        "cube-graphics",
        "GRAPHICS on a white card under a glass cube (n = 1.5), from above at an angle (Figs. 10-13)",
    ),
    (
        "cube-eraser",
        "a lettered eraser behind a glass cube, the front face in four regions (Figs. 14-15)",
    ),
    (
        "cube-three-faces",
        "the eraser seen through three faces of the cube at once (Figs. 16-17)",
    ),
    (
        "cylinder-eraser",
        "the eraser behind a hollow drinking glass with a solid bottom (Fig. 19)",
    ),
    (
        "plate",
        "a thick glass plate over a checkered floor: reflection, refraction, internal reflections (Figs. 1-9)",
    ),
    (
        "water-tank",
        "a cuboid of water (n = 1.33) with an object in it and one behind: adjacent-face exits",
    ),
    (
        "paperweight",
        "a lettered block inside a glass ball (n = 1.5) on a checkered floor",
    ),
    (
        "display-case",
        "two pieces of glass at once: a cube (n = 1.5) and a ball (n = 1.77) before the eraser, on a floor",
    ),
    (
        "prism",
        "an equilateral glass prism (n = 1.5) before a lettered card: deviation, and the floor mirrored by total reflection on its base",
    ),
];

/// The default scene.
pub const DEFAULT_SCENE: &str = "cube-graphics";

/// A built-in scene by name, else (with the `gltf` feature) a `.gltf` / `.glb` file by path.
pub fn open(name_or_path: &str) -> Result<Scene, SceneError> {
    open_noted(name_or_path).map(|l| l.scene)
}

/// [`open`], with what opening decided (glass from materials, a file's camera framed:
/// [`crate::load_noted`]).
pub fn open_noted(name_or_path: &str) -> Result<crate::Loaded, SceneError> {
    if SCENES.iter().any(|(n, _)| *n == name_or_path) {
        return builtin(name_or_path).map(|scene| crate::Loaded {
            scene,
            notes: Vec::new(),
            framed: None,
        });
    }
    #[cfg(feature = "gltf")]
    let path = std::path::Path::new(name_or_path);
    #[cfg(feature = "gltf")]
    if path.extension().is_some_and(|e| e == "gltf" || e == "glb") || path.exists() {
        return crate::load_noted(path);
    }
    Err(SceneError::UnknownScene(name_or_path.to_string()))
}

/// A built-in scene by name.
pub fn builtin(name: &str) -> Result<Scene, SceneError> {
    Ok(match name {
        "cube-graphics" => cube_graphics(),
        "cube-eraser" => cube_eraser(false),
        "cube-three-faces" => cube_eraser(true),
        "cylinder-eraser" => cylinder_eraser(),
        "plate" => plate(),
        "water-tank" => water_tank(),
        "paperweight" => paperweight(),
        "display-case" => display_case(),
        "prism" => prism(),
        _ => return Err(SceneError::UnknownScene(name.to_string())),
    })
}

/// A texture with `text` centred on a background, `cols` x `rows` pixels.
pub fn lettering(
    text: &str,
    cols: u32,
    rows: u32,
    ink: [u8; 4],
    paper: [u8; 4],
    border: Option<[u8; 4]>,
) -> Texture {
    let mut rgba = vec![paper; (cols * rows) as usize];
    if let Some(b) = border {
        for x in 0..cols {
            for t in 0..3 {
                rgba[(t * cols + x) as usize] = b;
                rgba[((rows - 1 - t) * cols + x) as usize] = b;
            }
        }
        for y in 0..rows {
            for t in 0..3 {
                rgba[(y * cols + t) as usize] = b;
                rgba[(y * cols + cols - 1 - t) as usize] = b;
            }
        }
    }
    let scale = ((cols * 9 / 10) / font::text_width(text, 1).max(1))
        .min(rows * 7 / 10 / 7)
        .max(1);
    let w = font::text_width(text, scale) as i64;
    let h = 7 * scale as i64;
    font::draw_text(
        &mut rgba,
        cols,
        (cols as i64 - w) / 2,
        (rows as i64 - h) / 2,
        scale,
        text,
        ink,
    );
    Texture {
        width: cols,
        height: rows,
        rgba,
    }
}

/// A checkerboard of `n` x `n` squares of `px` pixels.
pub fn checker(n: u32, px: u32, a: [u8; 4], b: [u8; 4]) -> Texture {
    let size = n * px;
    let rgba = (0..size * size)
        .map(|k| {
            let (x, y) = (k % size / px, k / size / px);
            if (x + y) % 2 == 0 { a } else { b }
        })
        .collect();
    Texture {
        width: size,
        height: size,
        rgba,
    }
}

/// A quad `p0 p1 p2 p3` (counter-clockwise seen from its front) with the texture's corners
/// top-left, top-right, bottom-right, bottom-left at `p3, p2, p1, p0`... as given by `uv`.
fn quad(name: &str, p: [DVec3; 4], uv: [[f64; 2]; 4], texture: usize) -> Mesh {
    Mesh {
        name: name.to_string(),
        positions: p.to_vec(),
        uvs: uv.to_vec(),
        indices: vec![[0, 1, 2], [0, 2, 3]],
        texture,
        factor: [1.0; 3],
    }
}

/// A box with the texture on each face, upright, seen the right way from outside.
fn textured_box(name: &str, center: DVec3, half: DVec3, texture: usize) -> Mesh {
    let mut m = Mesh {
        name: name.to_string(),
        positions: Vec::new(),
        uvs: Vec::new(),
        indices: Vec::new(),
        texture,
        factor: [1.0; 3],
    };
    // (outward normal, right, up) per face.
    let faces = [
        (DVec3::Z, DVec3::X, DVec3::Y),
        (-DVec3::Z, -DVec3::X, DVec3::Y),
        (DVec3::X, -DVec3::Z, DVec3::Y),
        (-DVec3::X, DVec3::Z, DVec3::Y),
        (DVec3::Y, DVec3::X, -DVec3::Z),
        (-DVec3::Y, DVec3::X, DVec3::Z),
    ];
    for (n, r, u) in faces {
        let c = center + n * n.abs().dot(half);
        let (hr, hu) = (r.abs().dot(half), u.abs().dot(half));
        let base = m.positions.len() as u32;
        m.positions.extend([
            c - r * hr - u * hu,
            c + r * hr - u * hu,
            c + r * hr + u * hu,
            c - r * hr + u * hu,
        ]);
        m.uvs.extend([[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]]);
        m.indices
            .extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
    }
    m
}

fn floor(name: &str, y: f64, half: f64, texture: usize, repeat: f64) -> Mesh {
    quad(
        name,
        [
            DVec3::new(-half, y, half),
            DVec3::new(half, y, half),
            DVec3::new(half, y, -half),
            DVec3::new(-half, y, -half),
        ],
        [[0.0, repeat], [repeat, repeat], [repeat, 0.0], [0.0, 0.0]],
        texture,
    )
}

fn cube(center: DVec3, half: f64, n: f64, medium: f64) -> Primitive {
    Primitive::Cuboid(Cuboid::axis_aligned(center, [half; 3], n, medium).expect("valid cube"))
}

const GREY: [f64; 3] = [0.18, 0.18, 0.2];
const WHITE: [u8; 4] = [250, 250, 250, 255];
const INK: [u8; 4] = [20, 20, 30, 255];

fn scene(name: &str, camera: Camera, meshes: Vec<Mesh>, textures: Vec<Texture>, glass: Vec<Glass>) -> Scene {
    Scene {
        name: name.to_string(),
        camera,
        meshes,
        textures,
        glass,
        background: GREY,
        medium_ior: 1.0,
        fresnel: FresnelModel::Exact,
    }
}

fn cube_graphics() -> Scene {
    // The card lies just under the cube (2 mm: no coplanar faces), the word across the card.
    let card = quad(
        "card",
        [
            DVec3::new(-3.0, -0.002, 1.2),
            DVec3::new(3.0, -0.002, 1.2),
            DVec3::new(3.0, -0.002, -1.2),
            DVec3::new(-3.0, -0.002, -1.2),
        ],
        [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]],
        0,
    );
    let tex = lettering("GRAPHICS", 600, 240, INK, WHITE, Some([180, 40, 40, 255]));
    let glass = Glass {
        name: "cube".into(),
        primitive: cube(DVec3::new(0.0, 1.0, 0.0), 1.0, 1.5, 1.0),
    };
    let cam = Camera::look_at(
        DVec3::new(2.4, 6.8, 3.6),
        DVec3::new(0.0, 0.5, 0.0),
        DVec3::Y,
        40f64.to_radians(),
    );
    scene("cube-graphics", cam, vec![card], vec![tex], vec![glass])
}

fn eraser(center: DVec3) -> (Mesh, Texture) {
    let tex = lettering(
        "ERASER",
        320,
        120,
        [30, 60, 160, 255],
        [245, 240, 225, 255],
        Some([30, 60, 160, 255]),
    );
    (textured_box("eraser", center, DVec3::new(0.9, 0.35, 0.4), 0), tex)
}

fn cube_eraser(three: bool) -> Scene {
    let (e, tex) = eraser(DVec3::new(0.0, 0.0, -2.0));
    let glass = Glass {
        name: "cube".into(),
        primitive: cube(DVec3::ZERO, 1.0, 1.5, 1.0),
    };
    let (name, eye) = if three {
        ("cube-three-faces", DVec3::new(3.2, 2.6, 3.6))
    } else {
        ("cube-eraser", DVec3::new(1.3, 1.6, 4.0))
    };
    let cam = Camera::look_at(eye, DVec3::new(0.0, -0.2, -0.6), DVec3::Y, 40f64.to_radians());
    scene(name, cam, vec![e], vec![tex], vec![glass])
}

fn cylinder_eraser() -> Scene {
    let (e, tex) = eraser(DVec3::new(0.0, 0.6, -2.2));
    let cup = Cylinder::new(
        DVec3::ZERO,
        DVec3::Y,
        2.4,
        1.0,
        Some(Wall {
            thickness: 0.08,
            bottom: 0.25,
        }),
        1.5,
        1.0,
    )
    .expect("valid cylinder");
    let glass = Glass {
        name: "glass".into(),
        primitive: Primitive::Cylinder(cup),
    };
    let cam = Camera::look_at(
        DVec3::new(0.6, 1.6, 5.0),
        DVec3::new(0.0, 0.9, -0.5),
        DVec3::Y,
        40f64.to_radians(),
    );
    scene("cylinder-eraser", cam, vec![e], vec![tex], vec![glass])
}

fn plate() -> Scene {
    let floor = floor("floor", 0.0, 6.0, 0, 6.0);
    let tex = checker(8, 16, [230, 230, 230, 255], [40, 90, 160, 255]);
    let slab =
        Cuboid::axis_aligned(DVec3::new(0.0, 0.8, 0.0), [2.5, 0.3, 2.5], 1.5, 1.0).expect("valid plate");
    let glass = Glass {
        name: "plate".into(),
        primitive: Primitive::Cuboid(slab),
    };
    let cam = Camera::look_at(
        DVec3::new(0.0, 4.5, 5.5),
        DVec3::new(0.0, 0.4, 0.0),
        DVec3::Y,
        45f64.to_radians(),
    );
    scene("plate", cam, vec![floor], vec![tex], vec![glass])
}

fn water_tank() -> Scene {
    let tex = lettering("FISH", 160, 80, [200, 90, 20, 255], [250, 230, 120, 255], None);
    let inside = textured_box("fish", DVec3::new(-0.4, 0.0, 0.0), DVec3::new(0.5, 0.25, 0.2), 0);
    let (mut behind, etex) = eraser(DVec3::new(0.8, 0.0, -2.2));
    behind.texture = 1;
    let tank = Cuboid::axis_aligned(DVec3::ZERO, [2.0, 1.2, 1.0], 1.33, 1.0).expect("valid tank");
    let glass = Glass {
        name: "water".into(),
        primitive: Primitive::Cuboid(tank),
    };
    let cam = Camera::look_at(
        DVec3::new(3.5, 1.5, 4.5),
        DVec3::new(0.0, 0.0, -0.3),
        DVec3::Y,
        45f64.to_radians(),
    );
    scene(
        "water-tank",
        cam,
        vec![inside, behind],
        vec![tex, etex],
        vec![glass],
    )
}

fn paperweight() -> Scene {
    let tex = lettering(
        "VITREOUS",
        320,
        100,
        [140, 20, 60, 255],
        [250, 250, 240, 255],
        None,
    );
    let block = textured_box(
        "block",
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(0.45, 0.15, 0.15),
        0,
    );
    let floor = floor("floor", 0.0, 5.0, 1, 5.0);
    let ftex = checker(8, 16, [235, 235, 235, 255], [60, 60, 60, 255]);
    let ball = Sphere::new(DVec3::new(0.0, 1.0, 0.0), 1.0, 1.5, 1.0).expect("valid ball");
    let glass = Glass {
        name: "ball".into(),
        primitive: Primitive::Sphere(ball),
    };
    let cam = Camera::look_at(
        DVec3::new(0.5, 2.6, 4.2),
        DVec3::new(0.0, 0.9, 0.0),
        DVec3::Y,
        40f64.to_radians(),
    );
    scene(
        "paperweight",
        cam,
        vec![block, floor],
        vec![tex, ftex],
        vec![glass],
    )
}

fn display_case() -> Scene {
    let (mut e, tex) = eraser(DVec3::new(0.0, 0.35, -2.0));
    e.texture = 0;
    let floor = floor("floor", 0.0, 5.0, 1, 5.0);
    let ftex = checker(8, 16, [235, 235, 235, 255], [70, 110, 70, 255]);
    let glass = vec![
        // 2 mm above the floor, as the card under cube-graphics: a face coplanar with the floor
        // leaves which of the two a ray meets first to rounding (the tracer drew the sky below
        // the floor through the cube's bottom on 2 % of the pixels).
        Glass {
            name: "cube".into(),
            primitive: cube(DVec3::new(-1.1, 0.602, 0.0), 0.6, 1.5, 1.0),
        },
        Glass {
            name: "ball".into(),
            primitive: Primitive::Sphere(
                Sphere::new(DVec3::new(1.0, 0.7, 0.2), 0.7, 1.77, 1.0).expect("valid ball"),
            ),
        },
    ];
    let cam = Camera::look_at(
        DVec3::new(0.6, 2.4, 5.0),
        DVec3::new(0.0, 0.4, -0.5),
        DVec3::Y,
        45f64.to_radians(),
    );
    scene("display-case", cam, vec![e, floor], vec![tex, ftex], glass)
}

/// An equilateral prism of edge `edge` along the x axis (from `-length / 2` to `length / 2`), its
/// base face down at height `base`, its apex up: five planes (base, front, back, right, left).
pub fn equilateral_prism(edge: f64, length: f64, base: f64, n: f64, medium: f64) -> Primitive {
    let s = 3f64.sqrt() / 2.0;
    let y = base;
    let planes = [
        Plane::new(DVec3::new(0.0, y, 0.0), -DVec3::Y),
        Plane::new(DVec3::new(0.0, y, 0.5 * edge), DVec3::new(0.0, 0.5, s)),
        Plane::new(DVec3::new(0.0, y, -0.5 * edge), DVec3::new(0.0, 0.5, -s)),
        Plane::new(DVec3::new(0.5 * length, y, 0.0), DVec3::X),
        Plane::new(DVec3::new(-0.5 * length, y, 0.0), -DVec3::X),
    ]
    .map(|p| p.expect("valid plane"));
    Primitive::Polyhedron(Polyhedron::new(&planes, n, medium).expect("valid prism"))
}

/// A round brilliant of girdle diameter `d` centred on `center`, table up: a table, 8 bezel
/// facets (34.5 degrees) and 8 steeper upper girdle facets on the crown, a girdle of 16 flat
/// faces, 8 main facets (40.75 degrees) and 8 steeper lower girdle facets on the pavilion: 49
/// faces, cut from a box.
pub fn brilliant(center: DVec3, d: f64, n: f64, medium: f64) -> Primitive {
    let r = 0.5 * d;
    let (girdle, crown, pavilion) = (0.015 * d, 34.5f64.to_radians(), 40.75f64.to_radians());
    let table = girdle + (r - 0.285 * d) * crown.tan();
    let box_planes: Vec<Plane> = (0..6)
        .map(|f| {
            let axis = [DVec3::X, DVec3::Y, DVec3::Z][f / 2];
            let n = if f % 2 == 0 { axis } else { -axis };
            Plane::new(center + d * n, n).expect("a plane")
        })
        .collect();
    let mut gem = Polyhedron::new(&box_planes, n, medium).expect("a box");
    let mut cut = |point: DVec3, normal: DVec3| {
        if let Ok(next) = gem.cut(Plane::new(center + point, normal).expect("a plane")) {
            gem = next;
        }
    };
    cut(DVec3::new(0.0, table, 0.0), DVec3::Y);
    for k in 0..16 {
        let a = k as f64 * std::f64::consts::PI / 8.0;
        let radial = DVec3::new(a.cos(), 0.0, a.sin());
        cut(r * radial, radial);
    }
    for k in 0..8 {
        let a = k as f64 * std::f64::consts::FRAC_PI_4;
        let b = a + std::f64::consts::PI / 8.0;
        let (ra, rb) = (
            DVec3::new(a.cos(), 0.0, a.sin()),
            DVec3::new(b.cos(), 0.0, b.sin()),
        );
        // Crown: the bezel through the girdle's top at its azimuth; the upper girdle facet
        // steeper between two bezels.
        cut(
            r * ra + girdle * DVec3::Y,
            crown.sin() * ra + crown.cos() * DVec3::Y,
        );
        let upper = crown + 8f64.to_radians();
        cut(
            r * rb + girdle * DVec3::Y,
            upper.sin() * rb + upper.cos() * DVec3::Y,
        );
        let star = crown - 13f64.to_radians();
        cut(
            0.33 * d * rb + table * DVec3::Y,
            star.sin() * rb + star.cos() * DVec3::Y,
        );
        // Pavilion: the main facet to the culet; the lower girdle facet steeper between mains.
        cut(
            r * ra - girdle * DVec3::Y,
            pavilion.sin() * ra - pavilion.cos() * DVec3::Y,
        );
        let lower = pavilion + 2.5f64.to_radians();
        cut(
            r * rb - girdle * DVec3::Y,
            lower.sin() * rb - lower.cos() * DVec3::Y,
        );
    }
    Primitive::Polyhedron(gem)
}

/// A round brilliant ([`brilliant`], n = 2.42, diamond) over a patterned cloth, seen from above
/// at an angle. Not among the built-in scenes yet: the GPU renderer leaves out most of its light
/// (paths of more than 4 events at 49 faces, and classes it does not tessellate finely enough).
pub fn gem() -> Scene {
    let cloth = floor("cloth", 0.0, 3.0, 0, 6.0);
    let tex = checker(8, 16, [235, 225, 200, 255], [40, 60, 120, 255]);
    let glass = Glass {
        name: "gem".into(),
        primitive: brilliant(DVec3::new(0.0, 0.7, 0.0), 1.4, 2.42, 1.0),
    };
    let cam = Camera::look_at(
        DVec3::new(0.9, 2.6, 2.2),
        DVec3::new(0.0, 0.6, 0.0),
        DVec3::Y,
        35f64.to_radians(),
    );
    scene("gem", cam, vec![cloth], vec![tex], vec![glass])
}

fn prism() -> Scene {
    // The card stands on the floor behind the prism; the prism's base 0.25 above the floor.
    let card = quad(
        "card",
        [
            DVec3::new(-2.4, 0.0, -1.6),
            DVec3::new(2.4, 0.0, -1.6),
            DVec3::new(2.4, 2.4, -1.6),
            DVec3::new(-2.4, 2.4, -1.6),
        ],
        [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]],
        0,
    );
    let tex = lettering("PRISM", 500, 250, INK, WHITE, Some([40, 90, 180, 255]));
    let floor = floor("floor", 0.0, 5.0, 1, 5.0);
    let ftex = checker(8, 16, [235, 235, 235, 255], [150, 60, 40, 255]);
    let glass = Glass {
        name: "prism".into(),
        primitive: equilateral_prism(1.2, 2.4, 0.25, 1.5, 1.0),
    };
    let cam = Camera::look_at(
        DVec3::new(0.7, 1.5, 4.6),
        DVec3::new(0.0, 0.9, 0.0),
        DVec3::Y,
        45f64.to_radians(),
    );
    scene("prism", cam, vec![card, floor], vec![tex, ftex], vec![glass])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_builds_and_the_list_is_complete() {
        for (name, _) in SCENES {
            let s = builtin(name).unwrap();
            assert_eq!(s.name, *name);
            assert!(!s.meshes.is_empty() && !s.glass.is_empty());
            for m in &s.meshes {
                assert!(m.texture < s.textures.len());
                assert!(
                    m.indices
                        .iter()
                        .flatten()
                        .all(|&i| (i as usize) < m.positions.len())
                );
            }
            // The camera is outside every glass.
            for g in &s.glass {
                assert!(!g.primitive.glass().encloses(s.camera.eye), "{name}");
            }
        }
        assert!(builtin("nope").is_err());
    }
}
