//! The extreme cases of the stability table, one named test each: every solve is checked by
//! tracing its eye ray forward with exact Snell's law (see `vitreous::stability`).
use vitreous::stability::{self, CaseReport};

fn check(name: &str) -> CaseReport {
    let r = stability::run_named(name).unwrap_or_else(|| panic!("no case named {name}"));
    assert!(r.instances > 0, "{name}: the case built no instance");
    assert!(
        r.passed(),
        "{name}: miss f64 {:.3e} (bound {:.0e}), f32 deviation {:.3e}, failures {}, false solutions {}; worst: {}",
        r.max_rel_miss_f64,
        r.f64_bound,
        r.max_rel_dev_f32,
        r.failures,
        r.false_solutions,
        r.worst
    );
    r
}

macro_rules! named {
    ($($test:ident => $case:expr),* $(,)?) => {
        $(#[test] fn $test() { check($case); })*
    };
}

named! {
    random_slab => "random_slab",
    normal_incidence_and_point_on_the_normal => "normal_incidence_on_the_normal",
    grazing_incidence_89_9999_deg => "grazing_incidence_89_9999_deg",
    ior_1_0_identity => "ior_1_0_identity",
    ior_1_0001 => "ior_1_0001",
    ior_1_33 => "ior_1_33",
    ior_1_5 => "ior_1_5",
    ior_2_14 => "ior_2_14",
    ior_2_42 => "ior_2_42",
    ior_4_0 => "ior_4_0",
    eye_under_water_n1_greater_than_n2 => "eye_under_water_n1_gt_n2",
    slab_1e_9_thin_against_distances_1e_3_to_1e8 => "slab_1e-9_thin_distances_1e-3_to_1e8",
    slab_1e6_thick_against_distances_1e_3_to_1e8 => "slab_1e6_thick_distances_1e-3_to_1e8",
    far_point_at_1e8 => "far_point_1e8",
    point_on_the_back_surface => "point_on_back_surface",
    point_on_the_front_surface => "point_on_front_surface",
    lateral_offset_beyond_reach_has_no_solution => "beyond_reach_no_solution",
    critical_angle_minus_1e_9_refraction => "critical_angle_minus_1e-9_refract",
    critical_angle_plus_1e_9_refraction_has_no_path => "critical_angle_plus_1e-9_refract",
    critical_angle_minus_1e_9_reflection => "critical_angle_minus_1e-9_reflect",
    critical_angle_plus_1e_9_reflection => "critical_angle_plus_1e-9_reflect",
    nan_and_infinite_inputs_are_errors => "nan_and_infinite_inputs",
    internal_round_trips_k1 => "internal_round_trips_k1",
    internal_round_trips_k3 => "internal_round_trips_k3",
    side_face_total_reflection_once => "side_face_tir_once",
    side_face_total_reflection_twice => "side_face_tir_twice",
    side_face_total_reflection_three_times => "side_face_tir_three_times",
    prism_chain => "prism_chain",
    water_cube_adjacent_face_exit => "water_cube_adjacent_faces",
    mirror_reflection => "mirror_reflection",
    polyhedron_random => "polyhedron_random",
    gem_of_24_facets_at_diamond_s_index => "gem_24_facets_ior_2_42",
    prism_at_its_minimum_deviation => "prism_minimum_deviation",
    polyhedron_grazing_89_9_deg => "polyhedron_grazing_89_9_deg",
    polyhedron_rays_at_its_corners => "polyhedron_rays_at_its_corners",
    cube_random => "cube_random",
    cube_ior_1_0 => "cube_ior_1_0",
    cube_ior_1_33_water_with_adjacent_face_exits => "cube_ior_1_33_water",
    cube_ior_2_42 => "cube_ior_2_42",
    cube_eye_1e_6_from_a_face => "cube_eye_1e-6_from_a_face",
    cube_grazing_89_9_deg_on_each_face => "cube_grazing_89_9_deg_each_face",
    cube_points_on_edges_and_corners => "cube_points_on_edges_and_corners",
    cube_points_inside_the_glass => "cube_points_inside_the_glass",
    cube_point_in_front_has_no_solution => "cube_point_in_front_no_solution",
    cylinder_random => "cylinder_random",
    cylinder_ior_1_0 => "cylinder_ior_1_0",
    cylinder_ior_1_33 => "cylinder_ior_1_33",
    cylinder_ior_2_42 => "cylinder_ior_2_42",
    cylinder_four_refractions => "cylinder_four_refractions",
    cylinder_point_on_the_axis => "cylinder_point_on_axis",
    cylinder_silhouette_1e_6 => "cylinder_silhouette_1e-6",
    cylinder_points_inside_the_glass => "cylinder_points_inside_the_glass",
    sphere_random => "sphere_random",
    sphere_ior_1_0 => "sphere_ior_1_0",
    sphere_grazing_1e_6 => "sphere_grazing_1e-6",
    sphere_points_inside => "sphere_points_inside",
    sphere_point_in_front_has_no_solution => "sphere_point_in_front_no_solution",
}

#[test]
fn every_case_has_a_named_test() {
    // The list above must cover the table: a new case without a test fails here.
    let src = include_str!("extreme.rs");
    for c in stability::cases() {
        assert!(
            src.contains(&format!("\"{}\"", c.name)),
            "case {} has no named test",
            c.name
        );
    }
}
