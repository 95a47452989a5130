use std::path::Path;

use glam::{DMat4, DVec3};
use gltf::accessor::{DataType, Dimensions};
use serde_json::Value;
use vitreous_core::FresnelModel;
use vitreous_core::f64::{Cuboid, Cylinder, Polyhedron, Sphere, Wall};

use crate::SceneError;
use crate::gltf_check::{Wanted, check};
use crate::scene::{Camera, Glass, Loaded, Mesh, Primitive, Scene, Texture};

/// How far a transmissive mesh may be from a polyhedron, relative to its size
/// ([`Polyhedron::from_mesh`]: vertices welded on a grid of cells of it, triangles merged into
/// one face where their planes agree within it); glTF's f32 positions are good to about 1e-7.
const POLYHEDRON_TOLERANCE: f64 = 1e-6;

/// Loads a glTF 2.0 scene (`.gltf` with its buffers and textures, or `.glb`), as [`load_noted`]
/// does, without its notes.
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    load_noted(path).map(|l| l.scene)
}

/// Loads a glTF 2.0 scene (`.gltf` with its buffers and textures, or `.glb`).
///
/// The camera is the first perspective camera of the default scene; a scene with none is framed
/// as glTF viewers do ([`Camera::framing`] of its bounds), and [`Loaded::framed`] says so. A mesh
/// whose material is transmissive (`KHR_materials_transmission` with a factor over 0) is glass
/// where it is a closed convex mesh of at most 64 flat faces (a box, else a polyhedron; its index
/// `KHR_materials_ior`'s, else 1.5), and drawn opaque with a note saying why otherwise. Other meshes are opaque and unlit: what the eye sees is the base-colour texture
/// times its factor. A node whose `extras` hold
/// `{"vitreous": {"glass": ...}}` is a glass primitive (its own mesh is only for other viewers).
/// Errors name the node and the field.
pub fn load_noted(path: &Path) -> Result<Loaded, SceneError> {
    let gltf_err = |e: gltf::Error| SceneError::Gltf {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    check_file(path, None)?;
    let bytes = std::fs::read(path).map_err(|e| SceneError::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    let gltf::Gltf { document, blob } =
        guarded(path.display().to_string(), || gltf::Gltf::from_slice(&bytes))?.map_err(gltf_err)?;
    drop(bytes);
    let base = path.parent().unwrap_or(Path::new("."));
    check_referenced_files(path, base, &document)?;
    let (buffers, images) = guarded(path.display().to_string(), || {
        let buffers = gltf::import_buffers(&document, Some(base), blob)?;
        let images = gltf::import_images(&document, Some(base), &buffers)?;
        Ok((buffers, images))
    })?
    .map_err(gltf_err)?;
    let name = path
        .file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
    build(&name, &document, &buffers, &images)
}

/// The most bytes of a file a scene may read: the scene file itself, or a buffer or an image it
/// refers to (2 GiB; a scene of `MAX_TRIANGLES` needs well under 1 GiB). The glTF library reads a
/// referenced file whole, so a device such as `/dev/zero`, a pipe or a file of terabytes would
/// otherwise eat all memory or wait forever: only regular files within the bound are read.
pub const MAX_FILE_BYTES: u64 = 2 << 30;

/// `Ok` when `path` is a regular file of at most `MAX_FILE_BYTES`; else the error naming it, and
/// `of`, which scene refers to it (`None` for the scene file itself).
fn check_file(path: &Path, of: Option<&str>) -> Result<(), SceneError> {
    use std::io::ErrorKind::{InvalidInput, NotFound};
    let refuse = |kind, why: String| SceneError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::new(
            kind,
            match of {
                Some(of) => format!("{why} ({of})"),
                None => why,
            },
        ),
    };
    let meta = std::fs::metadata(path).map_err(|e| match e.kind() {
        NotFound => refuse(NotFound, "no such file".into()),
        _ => SceneError::Io {
            path: path.to_path_buf(),
            source: e,
        },
    })?;
    if !meta.is_file() {
        return Err(refuse(
            InvalidInput,
            "not a regular file (a folder, a device or a pipe), so it is not read".into(),
        ));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(refuse(
            InvalidInput,
            format!(
                "{} bytes, more than the {MAX_FILE_BYTES} (2 GiB) a scene may read from one file",
                meta.len()
            ),
        ));
    }
    Ok(())
}

/// Each file the document refers to (a buffer, an image), resolved as the glTF library resolves
/// it, is there, is a regular file and is within `MAX_FILE_BYTES`; else the error naming it.
fn check_referenced_files(path: &Path, base: &Path, doc: &gltf::Document) -> Result<(), SceneError> {
    let uris = doc
        .buffers()
        .filter_map(|b| match b.source() {
            gltf::buffer::Source::Uri(u) => Some(("buffer", b.index(), u)),
            gltf::buffer::Source::Bin => None,
        })
        .chain(doc.images().filter_map(|i| match i.source() {
            gltf::image::Source::Uri { uri, .. } => Some(("image", i.index(), uri)),
            gltf::image::Source::View { .. } => None,
        }));
    for (what, index, uri) in uris {
        // gltf 1.4.1's `Scheme::parse`: `file://` and `file:` name a path as written; any other
        // scheme (data URIs included) reads no file; no scheme is a percent-encoded relative path.
        let file = if let Some(rest) = uri.strip_prefix("file://").or(uri.strip_prefix("file:")) {
            std::path::PathBuf::from(rest)
        } else if uri.contains(':') {
            continue;
        } else {
            match urlencoding::decode(uri) {
                Ok(rel) => base.join(&*rel),
                Err(_) => {
                    return Err(SceneError::Gltf {
                        path: path.display().to_string(),
                        message: format!("{what} {index}: its URI {uri:?} is not UTF-8 once decoded"),
                    });
                }
            }
        };
        // The glTF library reads it; here it is only checked.
        check_file(&file, Some(&format!("{what} {index} of {}", path.display())))?;
    }
    Ok(())
}

/// Loads a scene from the bytes of a `.glb` (or a `.gltf` whose buffers are embedded).
pub fn load_slice(bytes: &[u8], name: &str) -> Result<Scene, SceneError> {
    let (doc, buffers, images) =
        guarded("<memory>".into(), || gltf::import_slice(bytes))?.map_err(|e| SceneError::Gltf {
            path: "<memory>".into(),
            message: e.to_string(),
        })?;
    build(name, &doc, &buffers, &images).map(|l| l.scene)
}

/// Runs the glTF library on a file, turning a panic of its own into an error: its validation
/// indexes accessors without a bounds check (gltf-json 1.4.1, `mesh.rs:151`: a POSITION accessor
/// index past the accessors; found by the `scene` fuzz target).
///
/// The panic's message is not printed: a hook, installed once and chaining to the one before it,
/// stays quiet on the thread that is loading (other threads' panics print as before).
fn guarded<T>(path: String, import: impl FnOnce() -> T) -> Result<T, SceneError> {
    thread_local! {
        static LOADING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    }
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let before = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !LOADING.with(|l| l.get()) {
                before(info);
            }
        }));
    });
    LOADING.with(|l| l.set(true));
    let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(import));
    LOADING.with(|l| l.set(false));
    out.map_err(|p| SceneError::Gltf {
        path,
        message: format!(
            "the glTF library failed on this file ({}); an index in it is probably out of range",
            crate::panic_message(p.as_ref())
        ),
    })
}

fn node_name(n: &gltf::Node) -> String {
    n.name().map_or_else(|| format!("#{}", n.index()), str::to_string)
}

/// Refuses a node graph that is not a set of disjoint trees (glTF 2.0 requires it): a node that
/// is the child of two nodes (it would be drawn twice), a root of the scene that is some node's
/// child or is listed twice, a node that is its own descendant (the walk down the graph would not end). In time
/// linear in the nodes.
fn check_node_graph(doc: &gltf::Document, gscene: &gltf::Scene) -> Result<(), SceneError> {
    let nodes: Vec<gltf::Node> = doc.nodes().collect();
    let name = |k: usize| node_name(&nodes[k]);
    let mut parent: Vec<Option<usize>> = vec![None; nodes.len()];
    for node in &nodes {
        for child in node.children() {
            let c = child.index();
            if let Some(p) = parent[c] {
                return Err(SceneError::node(
                    &name(c),
                    "children",
                    format!(
                        "the child of two nodes, {:?} and {:?}: a glTF node graph is disjoint trees",
                        name(p),
                        node_name(node)
                    ),
                ));
            }
            parent[c] = Some(node.index());
        }
    }
    let mut rooted = vec![false; nodes.len()];
    for root in gscene.nodes() {
        if std::mem::replace(&mut rooted[root.index()], true) {
            return Err(SceneError::node(
                &name(root.index()),
                "scene.nodes",
                "listed twice among the scene's roots (it would be drawn twice)",
            ));
        }
        if let Some(p) = parent[root.index()] {
            return Err(SceneError::node(
                &name(root.index()),
                "scene.nodes",
                format!("a root of the scene and the child of {:?}", name(p)),
            ));
        }
    }
    // With one parent each, a cycle is a ring of parents: walk up from every node, marking the
    // walk with its start, and stop at a node an earlier walk has cleared.
    const CLEAR: usize = usize::MAX;
    let mut mark = vec![None; nodes.len()];
    for start in 0..nodes.len() {
        let mut k = Some(start);
        while let Some(n) = k {
            match mark[n] {
                Some(CLEAR) => break,
                Some(m) if m == start => {
                    return Err(SceneError::node(
                        &name(n),
                        "children",
                        "its own descendant: a glTF node graph has no cycles",
                    ));
                }
                _ => {}
            }
            mark[n] = Some(start);
            k = parent[n];
        }
        let mut k = Some(start);
        while let Some(n) = k.filter(|&n| mark[n] == Some(start)) {
            mark[n] = Some(CLEAR);
            k = parent[n];
        }
    }
    Ok(())
}

fn extras(raw: &gltf::json::Extras) -> Option<Value> {
    raw.as_ref()
        .and_then(|r| serde_json::from_str::<Value>(r.get()).ok())
}

fn build(
    name: &str,
    doc: &gltf::Document,
    buffers: &[gltf::buffer::Data],
    images: &[gltf::image::Data],
) -> Result<Loaded, SceneError> {
    let gscene = doc
        .default_scene()
        .or_else(|| doc.scenes().next())
        .ok_or_else(|| SceneError::Gltf {
            path: name.into(),
            message: "the file has no scene".into(),
        })?;
    check_node_graph(doc, &gscene)?;
    let settings = extras(gscene.extras()).and_then(|v| v.get("vitreous").cloned());
    let (background, medium_ior, fresnel) = parse_settings(settings.as_ref())?;
    let mut out = Scene {
        name: name.to_string(),
        camera: Camera::look_at(DVec3::Z, DVec3::ZERO, DVec3::Y, 1.0),
        meshes: Vec::new(),
        textures: Vec::new(),
        glass: Vec::new(),
        background,
        medium_ior,
        fresnel,
    };
    let mut camera = None;
    // What the loader decided, for the user: glass from materials (the framed camera apart).
    let mut notes: Vec<String> = Vec::new();
    let mut texture_of_image: Vec<Option<usize>> = vec![None; images.len()];
    // Depth first in the document's order (popped from the end: pushed in reverse), so that the
    // glass keeps its order (class ids of several primitives depend on it), and so do the meshes.
    let mut stack: Vec<(gltf::Node, DMat4)> = gscene.nodes().map(|n| (n, DMat4::IDENTITY)).collect();
    stack.reverse();
    while let Some((node, parent)) = stack.pop() {
        let nname = node_name(&node);
        let local = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent * local;
        if !world.is_finite() {
            return Err(SceneError::node(&nname, "transform", "NaN or infinite"));
        }
        let children: Vec<gltf::Node> = node.children().collect();
        for child in children.into_iter().rev() {
            stack.push((child, world));
        }
        if let Some(v) = extras(node.extras()).and_then(|v| v.get("vitreous").cloned()) {
            let primitive = parse_glass(&nname, &v, &world, medium_ior)?;
            out.glass.push(Glass {
                name: nname,
                primitive,
            });
            continue;
        }
        if let Some(cam) = node.camera() {
            if camera.is_none() {
                if let gltf::camera::Projection::Perspective(p) = cam.projection() {
                    let yfov = f64::from(p.yfov());
                    if !(yfov > 0.0 && yfov < std::f64::consts::PI) {
                        return Err(SceneError::Camera(format!(
                            "node {nname:?}: yfov {yfov} is not in (0, pi)"
                        )));
                    }
                    let eye = world.w_axis.truncate();
                    let forward = (-world.z_axis.truncate()).normalize_or_zero();
                    let up = world.y_axis.truncate().normalize_or_zero();
                    if forward == DVec3::ZERO || up == DVec3::ZERO || forward.cross(up).length() < 1e-9 {
                        return Err(SceneError::Camera(format!(
                            "node {nname:?}: degenerate orientation"
                        )));
                    }
                    camera = Some(Camera::look_at(eye, eye + forward, up, yfov));
                }
            }
        }
        if let Some(mesh) = node.mesh() {
            for (k, prim) in mesh.primitives().enumerate() {
                // The checks in `gltf_check` refuse what the glTF library's reader is known to
                // panic on; the guard turns any other panic of the library into an error.
                let textures_before = out.textures.len();
                let m = guarded(name.into(), || {
                    read_primitive(
                        &nname,
                        k,
                        &prim,
                        &world,
                        buffers,
                        images,
                        &mut out,
                        &mut texture_of_image,
                    )
                })??;
                // A transmissive material (KHR_materials_transmission, a factor over 0) makes
                // glass of a closed convex mesh, its index the material's (KHR_materials_ior,
                // else the extension's 1.5); any other shape is drawn opaque, with a note.
                let material = prim.material();
                let transmissive = material
                    .transmission()
                    .is_some_and(|t| t.transmission_factor() > 0.0);
                if transmissive {
                    let what = if mesh.primitives().len() > 1 {
                        format!("node {nname:?}, mesh primitive {k}")
                    } else {
                        format!("node {nname:?}")
                    };
                    let ior = f64::from(material.ior().unwrap_or(1.5));
                    let as_glass = |e: vitreous_core::InvalidInput| {
                        SceneError::node(&nname, "material", format!("its mesh as glass: {e}"))
                    };
                    // A box is the cuboid (the fast special case), any other closed convex mesh a
                    // polyhedron; else the mesh is drawn as it is.
                    let glass = match crate::box_fit::fit_box(&m.positions, &m.indices) {
                        Ok(b) => Ok((
                            Primitive::Cuboid(
                                Cuboid::new(b.center, b.axes, b.half, ior, medium_ior).map_err(as_glass)?,
                            ),
                            "a box".to_string(),
                        )),
                        Err(_) => match Polyhedron::from_mesh(
                            &m.positions,
                            &m.indices,
                            POLYHEDRON_TOLERANCE,
                            ior,
                            medium_ior,
                        ) {
                            Ok(q) => Ok((
                                Primitive::Polyhedron(q),
                                format!("a convex polyhedron of {} faces", q.faces()),
                            )),
                            Err(why) => Err(why),
                        },
                    };
                    match glass {
                        Ok((primitive, shape)) => {
                            notes.push(format!(
                                "{what}: a transmissive material on {shape}: glass, n = {ior}"
                            ));
                            out.glass.push(Glass {
                                name: nname.clone(),
                                primitive,
                            });
                            // Its mesh is not drawn: nor is the texture read for it alone.
                            out.textures.truncate(textures_before);
                            for t in texture_of_image.iter_mut() {
                                if t.is_some_and(|t| t >= textures_before) {
                                    *t = None;
                                }
                            }
                            continue;
                        }
                        Err(why) => notes.push(format!(
                            "{what}: a transmissive material, drawn opaque: the mesh is not a closed convex \
                             polyhedron ({why}); `extras.vitreous` makes a cylinder or a sphere"
                        )),
                    }
                }
                out.meshes.push(m);
            }
        }
    }
    let mut framed = None;
    out.camera = match camera {
        Some(c) => c,
        // No bounds to frame (no triangles, or positions that are not finite): the placeholder,
        // and `validate` names what is wrong with the meshes.
        None => match out.bounds().filter(|b| b.min.is_finite() && b.max.is_finite()) {
            None => out.camera,
            Some(bounds) => {
                let c = Camera::framing(bounds);
                let v = |p: DVec3| format!("({:.3}, {:.3}, {:.3})", p.x, p.y, p.z);
                framed = Some(format!(
                    "no perspective camera: framed from the front, {:.0} degrees above, a {:.0} degree \
                 field of view: eye {}, looking at {}",
                    crate::scene::FRAMING_ELEVATION.to_degrees(),
                    crate::scene::FRAMING_YFOV.to_degrees(),
                    v(c.eye),
                    v(0.5 * (bounds.min + bounds.max))
                ));
                c
            }
        },
    };
    // What the renderer and the tracer check of any scene (the camera outside the glass, one
    // medium, ...), the same for a loaded one.
    out.validate()?;
    Ok(Loaded {
        scene: out,
        notes,
        framed,
    })
}

fn parse_settings(v: Option<&Value>) -> Result<([f64; 3], f64, FresnelModel), SceneError> {
    let bad = |field: &str, problem: &str| SceneError::Settings {
        field: field.into(),
        problem: problem.into(),
    };
    let mut background = [0.18, 0.18, 0.2];
    let mut medium = 1.0;
    let mut fresnel = FresnelModel::Exact;
    let Some(v) = v else {
        return Ok((background, medium, fresnel));
    };
    if let Some(b) = v.get("background") {
        let arr = b
            .as_array()
            .filter(|a| a.len() == 3)
            .ok_or_else(|| bad("background", "want [r, g, b]"))?;
        for (k, c) in arr.iter().enumerate() {
            background[k] = c
                .as_f64()
                .filter(|x| x.is_finite() && *x >= 0.0)
                .ok_or_else(|| bad("background", "components must be finite and >= 0"))?;
        }
    }
    if let Some(m) = v.get("medium_ior") {
        medium = m
            .as_f64()
            .filter(|x| x.is_finite() && (1e-3..=1e3).contains(x))
            .ok_or_else(|| bad("medium_ior", "must be a number in [1e-3, 1e3]"))?;
    }
    if let Some(f) = v.get("fresnel") {
        fresnel = match f.as_str() {
            Some("exact") => FresnelModel::Exact,
            Some("schlick") => FresnelModel::Schlick,
            Some("off") => FresnelModel::Off,
            _ => return Err(bad("fresnel", "must be \"exact\", \"schlick\" or \"off\"")),
        };
    }
    Ok((background, medium, fresnel))
}

fn parse_glass(node: &str, v: &Value, world: &DMat4, medium: f64) -> Result<Primitive, SceneError> {
    let field = |f: &str| format!("extras.vitreous.{f}");
    let num = |f: &str| -> Result<f64, SceneError> {
        v.get(f)
            .ok_or_else(|| SceneError::node(node, &field(f), "missing"))?
            .as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| SceneError::node(node, &field(f), "must be a finite number"))
    };
    let opt = |f: &str| -> Result<Option<f64>, SceneError> {
        if v.get(f).is_some() {
            num(f).map(Some)
        } else {
            Ok(None)
        }
    };
    let arr = |f: &str, n: usize| -> Result<Vec<f64>, SceneError> {
        let a = v
            .get(f)
            .ok_or_else(|| SceneError::node(node, &field(f), "missing"))?
            .as_array()
            .filter(|a| a.len() == n)
            .ok_or_else(|| SceneError::node(node, &field(f), format!("must be an array of {n} numbers")))?;
        a.iter()
            .map(|x| {
                x.as_f64()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| SceneError::node(node, &field(f), "must hold finite numbers"))
            })
            .collect()
    };
    let ior = num("ior")?;
    // The node's frame: translation, rotation, one uniform scale.
    let t = world.w_axis.truncate();
    let cols = [
        world.x_axis.truncate(),
        world.y_axis.truncate(),
        world.z_axis.truncate(),
    ];
    let s = cols[0].length();
    if !(s > 0.0) || cols.iter().any(|c| (c.length() - s).abs() > 1e-6 * s) {
        return Err(SceneError::node(
            node,
            "transform",
            "glass needs a uniform, non-zero scale",
        ));
    }
    let axes = cols.map(|c| c / s);
    if axes[0].dot(axes[1]).abs() > 1e-6
        || axes[1].dot(axes[2]).abs() > 1e-6
        || axes[0].dot(axes[2]).abs() > 1e-6
    {
        return Err(SceneError::node(
            node,
            "transform",
            "glass needs a rotation without shear",
        ));
    }
    let invalid = |e: vitreous_core::InvalidInput| SceneError::node(node, "extras.vitreous", e.to_string());
    let kind = v.get("glass").and_then(Value::as_str).ok_or_else(|| {
        SceneError::node(
            node,
            &field("glass"),
            "missing (cuboid, cylinder, sphere, slab or polyhedron)",
        )
    })?;
    Ok(match kind {
        "cuboid" => {
            let h = arr("half_extents", 3)?;
            Primitive::Cuboid(
                Cuboid::new(t, axes, [h[0] * s, h[1] * s, h[2] * s], ior, medium).map_err(invalid)?,
            )
        }
        "slab" => {
            let h = arr("half_extents", 2)?;
            let th = num("thickness")?;
            Primitive::Cuboid(
                Cuboid::new(t, axes, [h[0] * s, 0.5 * th * s, h[1] * s], ior, medium).map_err(invalid)?,
            )
        }
        "cylinder" => {
            let wall = match opt("wall")? {
                Some(w) => Some(Wall {
                    thickness: w * s,
                    bottom: opt("bottom")?.unwrap_or(0.0) * s,
                }),
                None => None,
            };
            Primitive::Cylinder(
                Cylinder::new(
                    t,
                    axes[1],
                    num("height")? * s,
                    num("radius")? * s,
                    wall,
                    ior,
                    medium,
                )
                .map_err(invalid)?,
            )
        }
        "sphere" => Primitive::Sphere(Sphere::new(t, num("radius")? * s, ior, medium).map_err(invalid)?),
        "polyhedron" => {
            let list = v.get("planes").and_then(Value::as_array).ok_or_else(|| {
                SceneError::node(
                    node,
                    &field("planes"),
                    "missing (an array of [px, py, pz, nx, ny, nz])",
                )
            })?;
            let mut planes = Vec::with_capacity(list.len());
            for (k, item) in list.iter().enumerate() {
                let x: Vec<f64> = item
                    .as_array()
                    .filter(|a| a.len() == 6)
                    .and_then(|a| a.iter().map(|x| x.as_f64().filter(|x| x.is_finite())).collect())
                    .ok_or_else(|| {
                        SceneError::node(
                            node,
                            &field(&format!("planes[{k}]")),
                            "must be 6 finite numbers: a point, a normal",
                        )
                    })?;
                let point = t + s * (axes[0] * x[0] + axes[1] * x[1] + axes[2] * x[2]);
                let normal = axes[0] * x[3] + axes[1] * x[4] + axes[2] * x[5];
                planes.push(vitreous_core::f64::Plane::new(point, normal).map_err(invalid)?);
            }
            Primitive::Polyhedron(
                vitreous_core::f64::Polyhedron::new(&planes, ior, medium).map_err(|e| {
                    SceneError::node(
                        node,
                        &field("planes"),
                        format!(
                            "{e} (4 to {} planes that bound a convex solid, each touching it in a face)",
                            vitreous_core::f64::polyhedron::MAX_FACES
                        ),
                    )
                })?,
            )
        }
        other => {
            return Err(SceneError::node(
                node,
                &field("glass"),
                format!("{other:?} is not one of cuboid, cylinder, sphere, slab, polyhedron"),
            ));
        }
    })
}

#[allow(clippy::too_many_arguments)]
fn read_primitive(
    node: &str,
    k: usize,
    prim: &gltf::Primitive,
    world: &DMat4,
    buffers: &[gltf::buffer::Data],
    images: &[gltf::image::Data],
    scene: &mut Scene,
    texture_of_image: &mut [Option<usize>],
) -> Result<Mesh, SceneError> {
    let place = format!("mesh primitive {k}");
    if prim.mode() != gltf::mesh::Mode::Triangles {
        return Err(SceneError::node(node, &place, "only triangle lists are drawn"));
    }
    // Refused before it is read: more triangles than the loader holds.
    let declared = prim
        .indices()
        .or_else(|| prim.get(&gltf::Semantic::Positions))
        .map_or(0, |a| a.count())
        / 3;
    let before: usize = scene.meshes.iter().map(|m| m.indices.len()).sum();
    if before.saturating_add(declared) > MAX_TRIANGLES {
        return Err(SceneError::node(
            node,
            &place,
            format!(
                "{declared} triangles, with the {before} before them more than the {MAX_TRIANGLES} a scene may hold"
            ),
        ));
    }
    let vertices = Wanted {
        types: &[DataType::F32],
        dims: Dimensions::Vec3,
        most: 3 * MAX_TRIANGLES,
    };
    let uv = Wanted {
        types: &[DataType::F32, DataType::U8, DataType::U16],
        dims: Dimensions::Vec2,
        most: 3 * MAX_TRIANGLES,
    };
    let index = Wanted {
        types: &[DataType::U8, DataType::U16, DataType::U32],
        dims: Dimensions::Scalar,
        most: 3 * MAX_TRIANGLES,
    };
    for (what, acc, want) in [
        ("POSITION", prim.get(&gltf::Semantic::Positions), &vertices),
        ("TEXCOORD_0", prim.get(&gltf::Semantic::TexCoords(0)), &uv),
        ("indices", prim.indices(), &index),
    ] {
        if let Some(acc) = acc {
            check(&acc, want).map_err(|why| SceneError::node(node, &format!("{place} {what}"), why))?;
        }
    }
    let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
    let positions: Vec<DVec3> = reader
        .read_positions()
        .ok_or_else(|| {
            let why = if prim.get(&gltf::Semantic::Positions).is_some() {
                "its data lies outside its buffer (a buffer view or accessor past the end)"
            } else {
                "missing"
            };
            SceneError::node(node, &format!("{place} POSITION"), why)
        })?
        .map(|p| world.transform_point3(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)))
        .collect();
    if positions.iter().any(|p| !p.is_finite()) {
        return Err(SceneError::node(
            node,
            &format!("{place} POSITION"),
            "NaN or infinite coordinates",
        ));
    }
    let uvs: Vec<[f64; 2]> = match reader.read_tex_coords(0) {
        Some(t) => t.into_f32().map(|u| [u[0] as f64, u[1] as f64]).collect(),
        None => vec![[0.0, 0.0]; positions.len()],
    };
    if uvs.len() != positions.len() {
        return Err(SceneError::node(
            node,
            &format!("{place} TEXCOORD_0"),
            "count differs from POSITION",
        ));
    }
    let flat: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..positions.len() as u32).collect(),
    };
    if flat.len() % 3 != 0 {
        return Err(SceneError::node(
            node,
            &format!("{place} indices"),
            "not a multiple of 3",
        ));
    }
    if let Some(bad) = flat.iter().find(|&&i| i as usize >= positions.len()) {
        return Err(SceneError::node(
            node,
            &format!("{place} indices"),
            format!("index {bad} out of range ({} vertices)", positions.len()),
        ));
    }
    let indices = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let pbr = prim.material().pbr_metallic_roughness();
    let f = pbr.base_color_factor();
    let texture = match pbr.base_color_texture() {
        Some(info) => {
            let img = info.texture().source().index();
            match texture_of_image.get(img).copied().flatten() {
                Some(t) => t,
                None => {
                    let data = images.get(img).ok_or_else(|| {
                        SceneError::node(node, &format!("{place} baseColorTexture"), "no such image")
                    })?;
                    scene.textures.push(to_rgba8(node, data)?);
                    let t = scene.textures.len() - 1;
                    if let Some(slot) = texture_of_image.get_mut(img) {
                        *slot = Some(t);
                    }
                    t
                }
            }
        }
        None => {
            scene.textures.push(Texture::solid([255; 4]));
            scene.textures.len() - 1
        }
    };
    Ok(Mesh {
        name: node.to_string(),
        positions,
        uvs,
        indices,
        texture,
        factor: [f[0] as f64, f[1] as f64, f[2] as f64],
    })
}

/// The most triangles a scene may hold (about 100 bytes each once loaded: 1.6 GB).
pub const MAX_TRIANGLES: usize = 16_000_000;

/// The most texels a texture may have (8192 x 8192: 256 MiB as RGBA8). The glTF reader decodes
/// an image within the image library's default allocation limit (512 MiB) before this is checked.
pub const MAX_TEXTURE_PIXELS: u64 = 8192 * 8192;

fn to_rgba8(node: &str, d: &gltf::image::Data) -> Result<Texture, SceneError> {
    use gltf::image::Format;
    if d.width as u64 * d.height as u64 > MAX_TEXTURE_PIXELS {
        return Err(SceneError::node(
            node,
            "baseColorTexture",
            format!(
                "the image is {} x {}, more than the {MAX_TEXTURE_PIXELS} texels (8192 x 8192) a texture may have",
                d.width, d.height
            ),
        ));
    }
    let n = (d.width as usize) * (d.height as usize);
    let px: Vec<[u8; 4]> = match d.format {
        Format::R8G8B8A8 => d
            .pixels
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect(),
        Format::R8G8B8 => d
            .pixels
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2], 255])
            .collect(),
        Format::R8G8 => d
            .pixels
            .chunks_exact(2)
            .map(|c| [c[0], c[0], c[0], c[1]])
            .collect(),
        Format::R8 => d.pixels.iter().map(|&c| [c, c, c, 255]).collect(),
        other => {
            return Err(SceneError::node(
                node,
                "baseColorTexture",
                format!("unsupported pixel format {other:?}"),
            ));
        }
    };
    if px.len() != n || n == 0 {
        return Err(SceneError::node(
            node,
            "baseColorTexture",
            "image size does not match its data",
        ));
    }
    Ok(Texture {
        width: d.width,
        height: d.height,
        rgba: px,
    })
}
