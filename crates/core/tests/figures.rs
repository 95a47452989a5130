//! The chapter's cube figures reproduced by exact classification, the pruning checked against the
//! rays, the boundary-line search of Section 4.1 measured against the exact boundary, and the
//! cylinder construction of Section 5.1. Every ray here is traced by the independent oracle
//! (`vitreous-oracle`), not by the core's `glass` module.
mod common;
use oracle::{Branch, classify, follow};
use vitreous_core::f64::glass::{ClassifyLimits, Glass};
use vitreous_core::f64::snell::refract;
use vitreous_core::f64::{Cuboid, Cylinder, Sphere, Vec2, Vec3, Wall, rings};
use vitreous_core::{
    ClassKey, ClassOptions, ClassSet, FresnelModel, Interaction, Pruned, SolveOptions, Status,
};

/// The oracle in the shapes the core's classifier and follower return, for the figures.
mod oracle {
    use vitreous_core::f64::Vec3;
    use vitreous_core::f64::glass::ClassifyLimits;
    use vitreous_core::{ClassKey, FresnelModel};
    use vitreous_oracle::Oracle;
    use vitreous_oracle::convert::{fresnel, key, steps};

    /// One branch of a ray.
    #[derive(Clone, Copy, Debug)]
    pub struct Branch {
        pub key: ClassKey,
        pub weight: f64,
        pub origin: Vec3,
        pub direction: Vec3,
        pub escaped: bool,
    }

    /// The branches of a ray.
    pub struct Branches(Vec<Branch>);

    impl Branches {
        pub fn as_slice(&self) -> &[Branch] {
            &self.0
        }
        pub fn find(&self, k: &ClassKey) -> Option<&Branch> {
            self.0.iter().find(|b| b.key == *k)
        }
    }

    /// The oracle's branches of `eye + t dir`, to the limits.
    pub fn classify<G: Oracle>(g: &G, eye: Vec3, dir: Vec3, limits: &ClassifyLimits) -> Result<Branches, ()> {
        let b = vitreous_oracle::branches(
            &g.oracle(),
            eye,
            dir,
            limits.max_events,
            limits.min_weight,
            fresnel(limits.fresnel),
        );
        Ok(Branches(
            b.into_iter()
                .filter_map(|b| {
                    Some(Branch {
                        key: key(&b.steps)?,
                        weight: b.weight,
                        origin: b.origin,
                        direction: b.direction,
                        escaped: b.escaped,
                    })
                })
                .collect(),
        ))
    }

    /// The ray after a class's events.
    pub struct Traced(vitreous_oracle::Followed);

    impl Traced {
        pub fn relative_miss(&self, point: Vec3, eye: Vec3) -> f64 {
            self.0.miss(point, eye)
        }
    }

    impl std::ops::Deref for Traced {
        type Target = vitreous_oracle::Followed;
        fn deref(&self) -> &Self::Target {
            &self.0
        }
    }

    /// A followed ray.
    pub struct Followed {
        pub traced: Traced,
    }

    impl Followed {
        pub fn reaches(&self, point: Vec3, eye: Vec3, tol: f64) -> bool {
            self.traced.0.reaches(point, eye, tol)
        }
    }

    /// The oracle's ray `eye + t dir` through the events of `k`.
    pub fn follow<G: Oracle>(
        g: &G,
        k: &ClassKey,
        eye: Vec3,
        dir: Vec3,
        model: FresnelModel,
    ) -> Result<Followed, vitreous_oracle::Stop> {
        let f = vitreous_oracle::follow(&g.oracle(), &steps(k), eye, dir, fresnel(model))?;
        Ok(Followed { traced: Traced(f) })
    }
}

fn cube(n: f64) -> Cuboid {
    Cuboid::axis_aligned(Vec3::ZERO, [1.0, 1.0, 1.0], n, 1.0).unwrap()
}

/// The strongest branch of the eye ray through `p` that went into the glass.
fn refracted(glass: &Cuboid, eye: Vec3, p: Vec3) -> Option<Branch> {
    let b = classify(glass, eye, p - eye, &ClassifyLimits::default()).unwrap();
    b.as_slice()
        .iter()
        .filter(|br| br.key.get(0).is_some_and(|e| e.1 == Interaction::Refract) && br.escaped)
        .fold(None, |acc: Option<Branch>, br| match acc {
            Some(a) if a.weight >= br.weight => Some(a),
            _ => Some(*br),
        })
}

/// A grid over a face: `(u, v)` in `[-1, 1]^2` along the two other axes.
fn face_point(axis: usize, sign: f64, u: f64, v: f64) -> Vec3 {
    let mut q = [0.0; 3];
    q[axis] = sign;
    let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
    q[a.min(b)] = u;
    q[a.max(b)] = v;
    Vec3::new(q[0], q[1], q[2])
}

/// The labels of the dominant refracted class over a face, with a sample point of each.
fn regions(
    glass: &Cuboid,
    set: &ClassSet,
    eye: Vec3,
    axis: usize,
    sign: f64,
    n: usize,
) -> Vec<(String, Vec3)> {
    let mut out: Vec<(String, Vec3)> = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let u = -1.0 + 2.0 * (i as f64 + 0.5) / n as f64;
            let v = -1.0 + 2.0 * (j as f64 + 0.5) / n as f64;
            let p = face_point(axis, sign, u, v);
            if let Some(b) = refracted(glass, eye, p) {
                let label = set.find(&b.key).map_or("other".to_string(), |c| c.label.clone());
                if !out.iter().any(|(l, _)| *l == label) {
                    out.push((label, p));
                }
            }
        }
    }
    out
}

/// The orientation of the image in a region: the signs of the Jacobian's diagonal of the map from
/// a face point to where its eye ray, through the class of the region, meets the plane `plane_axis
/// = at` (the card or the eraser behind the glass).
fn flips(
    glass: &Cuboid,
    eye: Vec3,
    key: &ClassKey,
    p: Vec3,
    face_axis: usize,
    plane_axis: usize,
    at: f64,
) -> [f64; 2] {
    let hit = |q: Vec3| -> Vec3 {
        let f = follow(glass, key, eye, q - eye, FresnelModel::Off).unwrap();
        let t = (at - f.traced.origin[plane_axis]) / f.traced.direction[plane_axis];
        f.traced.origin + t * f.traced.direction
    };
    let (a, b) = ((face_axis + 1) % 3, (face_axis + 2) % 3);
    let (a, b) = (a.min(b), a.max(b));
    let h = 1e-4;
    let mut ea = Vec3::ZERO;
    ea[a] = h;
    let mut eb = Vec3::ZERO;
    eb[b] = h;
    let direct = |q: Vec3| {
        // The same plane seen directly (no glass), as the orientation of reference.
        let t = (at - eye[plane_axis]) / (q - eye)[plane_axis];
        eye + t * (q - eye)
    };
    let ja = (hit(p + ea) - hit(p - ea))[a] / (direct(p + ea) - direct(p - ea))[a];
    let jb = (hit(p + eb) - hit(p - eb))[b] / (direct(p + eb) - direct(p - eb))[b];
    [ja.signum(), jb.signum()]
}

#[test]
fn fig_10_11_the_top_face_in_four_regions() {
    // GRAPHICS on a card under a glass cube (n = 1.5), seen from above at an angle.
    let glass = cube(1.5);
    let eye = Vec3::new(1.6, 4.0, 2.4);
    let set = glass.classes(eye, &ClassOptions::default()).unwrap();
    let found = regions(&glass, &set, eye, 1, 1.0, 64);
    let labels: Vec<&str> = found.iter().map(|(l, _)| l.as_str()).collect();
    // (1) two refractions; (2), (3) one total reflection on a side; (4) one on each (in either
    // order: two classes, one image).
    for want in ["top>bottom", "top>tir(left)>bottom", "top>tir(back)>bottom"] {
        assert!(labels.contains(&want), "{want} missing from {labels:?}");
    }
    assert!(
        labels.contains(&"top>tir(left)>tir(back)>bottom")
            || labels.contains(&"top>tir(back)>tir(left)>bottom"),
        "region (4) missing from {labels:?}"
    );
    for l in &labels {
        assert!(
            [
                "top>bottom",
                "top>tir(left)>bottom",
                "top>tir(back)>bottom",
                "top>tir(left)>tir(back)>bottom",
                "top>tir(back)>tir(left)>bottom"
            ]
            .contains(l),
            "unexpected region {l}"
        );
    }
    // Which regions are flipped, and how: a total reflection on the left face mirrors x, one on
    // the back face mirrors z. The card lies just under the cube.
    for (label, p) in &found {
        let key = set.by_label(label).unwrap().key;
        let [fx, fz] = flips(&glass, eye, &key, *p, 1, 1, -1.01);
        let left = label.contains("tir(left)");
        let back = label.contains("tir(back)");
        assert_eq!(fx, if left { -1.0 } else { 1.0 }, "{label}: x orientation");
        assert_eq!(fz, if back { -1.0 } else { 1.0 }, "{label}: z orientation");
    }
}

#[test]
fn fig_14_15_the_front_face_in_four_regions() {
    // A textured eraser behind a glass cube, the front face seen from the front, above and to
    // the right: a side reflection flips the lettering horizontally, the bottom one vertically.
    let glass = cube(1.5);
    let eye = Vec3::new(1.3, 1.6, 4.0);
    let set = glass.classes(eye, &ClassOptions::default()).unwrap();
    let found = regions(&glass, &set, eye, 2, 1.0, 64);
    let labels: Vec<&str> = found.iter().map(|(l, _)| l.as_str()).collect();
    for want in ["front>back", "front>tir(left)>back", "front>tir(bottom)>back"] {
        assert!(labels.contains(&want), "{want} missing from {labels:?}");
    }
    assert!(
        labels.contains(&"front>tir(left)>tir(bottom)>back")
            || labels.contains(&"front>tir(bottom)>tir(left)>back"),
        "the side-and-bottom region missing from {labels:?}"
    );
    for (label, p) in &found {
        let key = set.by_label(label).unwrap().key;
        let [fx, fy] = flips(&glass, eye, &key, *p, 2, 2, -1.5);
        assert_eq!(
            fx,
            if label.contains("tir(left)") { -1.0 } else { 1.0 },
            "{label}: horizontal"
        );
        assert_eq!(
            fy,
            if label.contains("tir(bottom)") { -1.0 } else { 1.0 },
            "{label}: vertical"
        );
    }
}

#[test]
fn fig_16_17_three_faces() {
    // The same eraser seen at the cube's corner: two front faces and the top at once.
    let glass = cube(1.5);
    let eye = Vec3::new(3.2, 2.6, 3.6);
    let set = glass.classes(eye, &ClassOptions::default()).unwrap();
    let mut labels: Vec<String> = Vec::new();
    for (axis, sign) in [(0, 1.0), (2, 1.0)] {
        labels.extend(
            regions(&glass, &set, eye, axis, sign, 48)
                .into_iter()
                .map(|(l, _)| l),
        );
    }
    // (a), (b): two refractions through each front face and its opposite; (d), (e): the same
    // with a total reflection on the bottom.
    for want in [
        "front>back",
        "right>left",
        "front>tir(bottom)>back",
        "right>tir(bottom)>left",
    ] {
        assert!(labels.iter().any(|l| l == want), "{want} missing from {labels:?}");
    }
    // (c): the direct reflection on the top, visible and kept.
    let top = set.by_label("reflect(top)").unwrap();
    assert_eq!(top.pruned, None);
    let b = classify(
        &glass,
        eye,
        Vec3::new(0.2, 1.0, 0.3) - eye,
        &ClassifyLimits::default(),
    )
    .unwrap();
    assert!(b.find(&top.key).is_some_and(|br| br.weight > 0.0));
}

#[test]
fn pruning_is_sound_for_every_ray_the_classifier_finds() {
    // No ray the exact classifier finds takes a class pruned as hidden or impossible, nor is it
    // heavier than the class's bound: over many eyes, indices and rays.
    let mut checked = 0;
    for (k, n) in [1.0, 1.2, 1.33, 1.45, 1.5, 2.42].into_iter().enumerate() {
        let glass = Cuboid::axis_aligned(Vec3::new(0.1, 0.0, -0.2), [1.0, 0.6, 1.4], n, 1.0).unwrap();
        for e in 0..24 {
            let a = e as f64 * 0.7 + k as f64;
            let eye = Vec3::new(4.0 * a.cos(), 3.0 * (1.3 * a).sin(), 4.0 * a.sin());
            if glass.contains(eye) {
                continue;
            }
            let opts = ClassOptions {
                inside: true,
                min_weight: 0.0,
                ..ClassOptions::default()
            };
            let set = glass.classes(eye, &opts).unwrap();
            for r in 0..64 {
                let t = Vec3::new(
                    ((r * 7) % 9) as f64 / 4.0 - 1.0,
                    ((r * 5) % 7) as f64 / 3.0 - 1.0,
                    ((r * 3) % 11) as f64 / 5.0 - 1.0,
                );
                let b = classify(
                    &glass,
                    eye,
                    glass.center + t * 1.1 - eye,
                    &ClassifyLimits {
                        min_weight: 1e-9,
                        ..ClassifyLimits::default()
                    },
                )
                .unwrap();
                for br in b.as_slice().iter().filter(|br| !br.key.is_empty()) {
                    let Some(c) = set.find(&br.key) else { continue };
                    assert!(
                        !matches!(
                            c.pruned,
                            Some(Pruned::HiddenFace) | Some(Pruned::ImpossibleForIor)
                        ),
                        "n {n}: ray of {} pruned as {:?}",
                        c.label,
                        c.pruned
                    );
                    assert!(
                        br.weight <= c.max_weight * (1.0 + 1e-9) + 1e-12,
                        "n {n}: {} weighs {} > bound {}",
                        c.label,
                        br.weight,
                        c.max_weight
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 10_000, "{checked} branches checked");
}

#[test]
fn adjacent_face_exits_are_impossible_above_sqrt_2_and_kept_for_water() {
    let eye = Vec3::new(1.6, 4.0, 2.4);
    let glass = cube(1.5);
    let set = glass.classes(eye, &ClassOptions::default()).unwrap();
    let c = set.by_label("top>left").unwrap();
    assert_eq!(c.pruned, Some(Pruned::ImpossibleForIor));
    // Water: light enters the top and leaves through the left face; the chain solver finds it.
    // From this eye the rays through the top are too steep to leave by the side even in water:
    // the bound, from the face's range of incidence angles, says so.
    let water = cube(1.33);
    let set = water.classes(eye, &ClassOptions::default()).unwrap();
    assert_eq!(
        set.by_label("top>left").unwrap().pruned,
        Some(Pruned::ImpossibleForIor)
    );
    // Low over the top, at grazing incidence, they can.
    let eye = Vec3::new(6.0, 1.6, 0.2);
    let set = water.classes(eye, &ClassOptions::default()).unwrap();
    let c = set.by_label("top>left").unwrap();
    assert_eq!(c.pruned, None);
    let b = classify(
        &water,
        eye,
        Vec3::new(0.0, 1.0, 0.2) - eye,
        &ClassifyLimits::default(),
    )
    .unwrap();
    let br = b.find(&c.key).expect("a ray leaves through the left face");
    let point = br.origin + 2.0 * br.direction;
    let s = water.solve(eye, point, &c.key, &SolveOptions::default());
    assert_eq!(s.status, Status::Solved);
    let f = follow(&water, &c.key, eye, s.direction, FresnelModel::Exact).unwrap();
    assert!(f.reaches(point, eye, 1e-10));
}

#[test]
fn weak_and_hidden_classes_are_pruned_with_their_reason() {
    let glass = cube(1.5);
    let eye = Vec3::new(0.05, 5.0, 0.02);
    let set = glass.classes(eye, &ClassOptions::default()).unwrap();
    // Two partial internal reflections at near-normal incidence: 0.96^2 0.04^2, under 1/512.
    let weak = set.by_label("top>r(bottom)>r(top)>bottom").unwrap();
    assert_eq!(weak.pruned, Some(Pruned::BelowWeight));
    assert!(weak.max_weight < 1.0 / 512.0);
    assert_eq!(
        set.by_label("bottom>top").unwrap().pruned,
        Some(Pruned::HiddenFace)
    );
    assert_eq!(set.by_label("top>bottom").unwrap().pruned, None);
    // With the Fresnel weights off nothing is light enough to prune.
    let off = glass
        .classes(
            eye,
            &ClassOptions {
                fresnel: FresnelModel::Off,
                ..ClassOptions::default()
            },
        )
        .unwrap();
    assert_eq!(off.by_label("top>r(bottom)>r(top)>bottom").unwrap().pruned, None);
    // Ids do not depend on the eye.
    let other = glass
        .classes(Vec3::new(-3.0, 0.5, 4.0), &ClassOptions::default())
        .unwrap();
    for c in set.all() {
        assert_eq!(other.get(c.id).unwrap().key, c.key);
    }
}

/// The exact boundary on the top face between the direct region and the one reflected on the
/// side face of `side_axis = side_sign`: where the refracted ray's first internal hit changes from
/// the bottom to the side. Bisection on the coordinate across the face at `along`.
fn exact_boundary(glass: &Cuboid, eye: Vec3, along: f64) -> Option<f64> {
    let first = |x: f64| -> Option<u8> {
        let p = Vec3::new(x, 1.0, along);
        let d = refract((p - eye).normalize(), Vec3::Y, 1.0, glass.n_glass)?;
        glass.first_hit(p, d, Some(2)).map(|h| h.surface)
    };
    // From the side face (left, 1) to the exit face (bottom, 3); elsewhere the back face comes
    // first and the two regions do not meet.
    let (mut a, mut c) = (-1.0 + 1e-9, 1.0 - 1e-9);
    if first(a)? != 1 || first(c)? != 3 {
        return None;
    }
    for _ in 0..80 {
        let m = 0.5 * (a + c);
        match first(m)? {
            1 => a = m,
            3 => c = m,
            _ => return None,
        }
    }
    Some(0.5 * (a + c))
}

#[test]
fn section_4_1_boundary_bisection_against_the_exact_boundary() {
    let glass = cube(1.5);
    let eye = Vec3::new(1.6, 4.0, 2.4);
    let p = glass.boundary_bisection(eye, 2, 1, 80).unwrap();
    // In its own cross-section (the eye's z, clamped to the face) the chapter's search lands on the
    // exact boundary.
    let at = exact_boundary(&glass, eye, p.z).unwrap();
    assert!((at - p.x).abs() < 1e-9, "bisection {} vs exact {at}", p.x);
    // Elsewhere the exact boundary (the refracted image of the edge EF) is curved, while the
    // chapter draws a straight line through P parallel to the edge: measure how far apart.
    let mut worst: f64 = 0.0;
    for i in 0..=200 {
        let z = -1.0 + 2.0 * i as f64 / 200.0;
        if let Some(x) = exact_boundary(&glass, eye, z) {
            worst = worst.max((x - p.x).abs());
        }
    }
    eprintln!(
        "Section 4.1 boundary line: largest deviation from the exact boundary {worst:.4} (face width 2)"
    );
    // The chapter's line is 0.0463 of the face's width 2 from the exact boundary (measured
    // 2026-12-16): a curve, by that much.
    assert!(worst > 0.04 && worst < 0.05, "{worst}");
}

#[test]
fn section_5_1_line_construction_lands_on_the_solved_eye_ray() {
    // A drinking glass, the eye at the point's height: the chapter's 2-D set-up, four refractions.
    let glass = common::drinking_glass();
    let eye = Vec3::new(5.0, 0.4, 1.5);
    let point = Vec3::new(-2.5, -0.6, 1.5);
    let key = ClassKey::from_events(&[
        (0, Interaction::Refract),
        (1, Interaction::Refract),
        (1, Interaction::Refract),
        (0, Interaction::Refract),
    ])
    .unwrap();
    let (s, section) = glass.solve_detailed(eye, point, &key, &SolveOptions::default());
    assert_eq!(s.status, Status::Solved);
    let f = follow(&glass, &key, eye, s.direction, FresnelModel::Exact).unwrap();
    assert!(f.reaches(point, eye, 1e-10));
    let sec = section.unwrap();
    assert_eq!(sec.count, 4);
    let q = rings::line_construction(sec.eye, &sec.hits[..4], Vec2::ZERO, sec.point).unwrap();
    // Q' lies on the line from the eye along the solved ray.
    let off = (q - sec.eye).perp_dot(sec.direction).abs();
    assert!(off < 1e-9, "Q' is {off:e} off the eye ray");
    // And it moved: the construction displaces the vertex, it is not the point itself.
    assert!((q - sec.point).length() > 1e-3);
}

#[test]
fn cylinder_points_on_the_axis_and_at_the_silhouette() {
    let glass = Cylinder::new(
        Vec3::ZERO,
        Vec3::Z,
        2.0,
        1.0,
        Some(Wall {
            thickness: 0.15,
            bottom: 0.2,
        }),
        1.5,
        1.0,
    )
    .unwrap();
    let eye = Vec3::new(6.0, 0.0, 1.6);
    let opts = SolveOptions::default();
    // On the axis, inside the cup: seen through the outer and inner walls.
    let into_cup = ClassKey::from_events(&[(0, Interaction::Refract), (1, Interaction::Refract)]).unwrap();
    let point = Vec3::new(0.0, 0.0, 1.0);
    let s = glass.solve(eye, point, &into_cup, &opts);
    assert_eq!(s.status, Status::Solved);
    let f = follow(&glass, &into_cup, eye, s.direction, FresnelModel::Exact).unwrap();
    assert!(f.reaches(point, eye, 1e-10));
    // At the silhouette: eye rays grazing the outer wall, 1e-6 inside its edge.
    let through = ClassKey::from_events(&[(0, Interaction::Refract), (0, Interaction::Refract)]).unwrap();
    let solid = Cylinder::new(Vec3::ZERO, Vec3::Z, 2.0, 1.0, None, 1.5, 1.0).unwrap();
    let graze = (1.0f64 / 6.0).asin() * (1.0 - 1e-6);
    let dir = Vec3::new(-graze.cos(), graze.sin(), -0.05).normalize();
    let all = ClassifyLimits {
        min_weight: 0.0,
        ..ClassifyLimits::default()
    };
    let b = classify(&solid, eye, dir, &all).unwrap();
    let br = b.find(&through).expect("the grazing ray crosses the cylinder");
    let point = br.origin + 3.0 * br.direction;
    let s = solid.solve(eye, point, &through, &opts);
    assert_eq!(s.status, Status::Solved);
    let f = follow(&solid, &through, eye, s.direction, FresnelModel::Exact).unwrap();
    assert!(
        f.reaches(point, eye, 1e-9),
        "miss {:e}",
        f.traced.relative_miss(point, eye)
    );
}

#[test]
fn sphere_inverts_its_image_and_sees_inside() {
    let ball = Sphere::new(Vec3::ZERO, 1.0, 1.5, 1.0).unwrap();
    let eye = Vec3::new(0.0, 0.0, 6.0);
    let opts = SolveOptions::default();
    let through = ClassKey::from_events(&[(0, Interaction::Refract), (0, Interaction::Refract)]).unwrap();
    // A point far behind the ball, raised: its image through the ball is lowered (a ball lens
    // inverts beyond its focus).
    let p = Vec3::new(0.0, 0.3, -8.0);
    let s = ball.solve(eye, p, &through, &opts);
    assert_eq!(s.status, Status::Solved);
    assert!(s.direction.y < 0.0, "inverted: {:?}", s.direction);
    let f = follow(&ball, &through, eye, s.direction, FresnelModel::Exact).unwrap();
    assert!(f.reaches(p, eye, 1e-10));
    // An object inside the ball (a paperweight): one refraction on the way in.
    let inside = ClassKey::from_events(&[(0, Interaction::Refract)]).unwrap();
    let q = Vec3::new(0.2, -0.1, 0.1);
    let s = ball.solve(eye, q, &inside, &opts);
    assert_eq!(s.status, Status::Solved);
    let f = follow(&ball, &inside, eye, s.direction, FresnelModel::Exact).unwrap();
    assert!(f.reaches(q, eye, 1e-10));
    // A point in front of the ball cannot be seen through it.
    let s = ball.solve(eye, Vec3::new(0.0, 0.0, 3.0), &through, &opts);
    assert!(!s.is_solved());
}

#[test]
fn bad_primitives_and_eyes_inside_are_refused() {
    use vitreous_core::InvalidInput;
    assert_eq!(
        Cuboid::axis_aligned(Vec3::ZERO, [1.0, 0.0, 1.0], 1.5, 1.0),
        Err(InvalidInput::BadPrimitive)
    );
    assert_eq!(
        Cuboid::axis_aligned(Vec3::ZERO, [1.0, 1.0, 1.0], 0.0, 1.0),
        Err(InvalidInput::NonPositiveIndex)
    );
    assert_eq!(
        Cuboid::axis_aligned(Vec3::ZERO, [1.0, f64::NAN, 1.0], 1.5, 1.0),
        Err(InvalidInput::NonFinite)
    );
    assert_eq!(
        Sphere::new(Vec3::ZERO, -1.0, 1.5, 1.0),
        Err(InvalidInput::BadPrimitive)
    );
    assert_eq!(
        Cylinder::new(
            Vec3::ZERO,
            Vec3::Z,
            1.0,
            1.0,
            Some(Wall {
                thickness: 1.0,
                bottom: 0.0
            }),
            1.5,
            1.0
        ),
        Err(InvalidInput::BadPrimitive)
    );
    assert_eq!(
        Cylinder::new(Vec3::ZERO, Vec3::ZERO, 1.0, 1.0, None, 1.5, 1.0),
        Err(InvalidInput::ZeroNormal)
    );
    let glass = cube(1.5);
    assert!(matches!(
        glass.classes(Vec3::new(0.1, 0.2, 0.3), &ClassOptions::default()),
        Err(vitreous_core::NoPath::EyeInsideGlass)
    ));
    let key = ClassKey::from_events(&[(2, Interaction::Refract), (3, Interaction::Refract)]).unwrap();
    let s = glass.solve(
        Vec3::new(0.1, 0.2, 0.3),
        Vec3::new(0.0, -3.0, 0.0),
        &key,
        &SolveOptions::default(),
    );
    assert_eq!(s.status, Status::NoPath(vitreous_core::NoPath::EyeInsideGlass));
    let s = glass.solve(
        Vec3::new(0.0, 3.0, 0.0),
        Vec3::new(f64::NAN, -3.0, 0.0),
        &key,
        &SolveOptions::default(),
    );
    assert!(!s.is_solved() && s.virtual_vertex.is_finite());
    let foreign = ClassKey::from_events(&[(9, Interaction::Refract)]).unwrap();
    assert!(
        !glass
            .solve(
                Vec3::new(0.0, 3.0, 0.0),
                Vec3::ZERO,
                &foreign,
                &SolveOptions::default()
            )
            .is_solved()
    );
}

#[test]
fn unfolding_a_path_without_refractions_is_well_defined() {
    // A mirror-only path unfolds to no plane: parallel by definition, not a panic.
    let plane = vitreous_core::f64::Plane::new(Vec3::ZERO, Vec3::Y).unwrap();
    let u = vitreous_core::f64::Path::new(1.0)
        .reflect(plane, 1.5)
        .unfold(Vec3::new(0.0, 1.0, 0.0));
    assert_eq!(u.refractions, 0);
    assert!(u.is_parallel());
    let one = vitreous_core::f64::Path::new(1.0)
        .refract(plane, 1.5)
        .unfold(Vec3::new(0.0, -1.0, 0.0));
    assert!(one.is_parallel());
}
