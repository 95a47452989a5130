//! Snell's law, mirror reflection and the Fresnel equations, written out from the textbook forms
//! (Born and Wolf, section 1.5) and not from vitreous-core's: the refracted direction from its
//! tangential component, the reflectance from Fresnel's sine and tangent laws at the two angles.

use glam::DVec3;

/// How events are weighted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fresnel {
    /// The Fresnel equations for unpolarised light.
    Exact,
    /// Schlick's approximation `F0 + (1 - F0)(1 - cos)^5`, at the angle in the less dense medium.
    Schlick,
    /// Every event weighs 1.
    Off,
}

/// What happens at a surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Interaction {
    /// The ray passes into the other medium.
    Refract,
    /// The ray is mirrored.
    Reflect,
}

/// The mirror image of the direction `d` at a surface of unit normal `n` (either orientation): the
/// tangential part is kept, the normal part reversed.
pub fn reflect(d: DVec3, n: DVec3) -> DVec3 {
    let normal_part = n * d.dot(n);
    (d - normal_part) - normal_part
}

/// The direction of the unit ray `d` after passing from index `n1` into index `n2` at a surface of
/// unit normal `n` (either orientation): the tangential component scales by `n1 / n2` (Snell's
/// law, `n1 sin(i) = n2 sin(t)`), the normal component keeps its sign and makes the result unit.
/// `None` when the tangential component would exceed 1 (total internal reflection).
pub fn refract(d: DVec3, n: DVec3, n1: f64, n2: f64) -> Option<DVec3> {
    let along = d.dot(n);
    let tangential = (d - n * along) * (n1 / n2);
    let s2 = tangential.length_squared();
    if s2 > 1.0 {
        return None;
    }
    let normal_len = (1.0 - s2).sqrt();
    Some(tangential + n * (normal_len * along.signum()))
}

/// The angle of incidence of the direction `d` at a surface of normal `n`, in `[0, pi/2]`, from
/// the sine and cosine together (accurate at normal and at grazing incidence).
pub fn incidence(d: DVec3, n: DVec3) -> f64 {
    d.cross(n).length().atan2(d.dot(n).abs())
}

/// The reflectance of unpolarised light arriving at angle `i` in index `n1` on index `n2`:
/// Fresnel's laws `r_s = -sin(i - t) / sin(i + t)`, `r_p = tan(i - t) / tan(i + t)`, with `t` the
/// angle of refraction, and `R = (r_s^2 + r_p^2) / 2`; at normal incidence their limit
/// `((n1 - n2) / (n1 + n2))^2`; 1 beyond the critical angle.
pub fn reflectance(i: f64, n1: f64, n2: f64) -> f64 {
    let sin_t = n1 / n2 * i.sin();
    if sin_t >= 1.0 {
        return 1.0;
    }
    let t = sin_t.asin();
    if i + t == 0.0 {
        let r = (n1 - n2) / (n1 + n2);
        return r * r;
    }
    if n1 == n2 {
        return 0.0;
    }
    let rs = -(i - t).sin() / (i + t).sin();
    let rp = (i - t).tan() / (i + t).tan();
    0.5 * (rs * rs + rp * rp)
}

/// Schlick's reflectance at angle `i` in `n1` on `n2`, evaluated at the angle on the side of the
/// smaller index; 1 beyond the critical angle.
pub fn reflectance_schlick(i: f64, n1: f64, n2: f64) -> f64 {
    let sin_t = n1 / n2 * i.sin();
    if sin_t >= 1.0 {
        return 1.0;
    }
    let angle = if n1 <= n2 { i } else { sin_t.asin() };
    let f0 = ((n1 - n2) / (n1 + n2)).powi(2);
    f0 + (1.0 - f0) * (1.0 - angle.cos()).powi(5)
}

/// The weight of one event at angle `i` from `n1` towards `n2`: the reflectance for a reflection
/// (1 on total internal reflection), the transmittance `1 - R` for a refraction.
pub fn weight(model: Fresnel, interaction: Interaction, i: f64, n1: f64, n2: f64) -> f64 {
    let r = match model {
        Fresnel::Off => return 1.0,
        Fresnel::Exact => reflectance(i, n1, n2),
        Fresnel::Schlick => reflectance_schlick(i, n1, n2),
    };
    match interaction {
        Interaction::Reflect => r,
        Interaction::Refract => 1.0 - r,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snell_holds_and_the_ray_stays_unit() {
        let n = DVec3::Z;
        for k in 0..90 {
            let a = (k as f64).to_radians();
            let d = DVec3::new(a.sin(), 0.0, -a.cos());
            let t = refract(d, n, 1.0, 1.5).unwrap();
            assert!((t.length() - 1.0).abs() < 1e-15);
            assert!((a.sin() - 1.5 * t.x).abs() < 1e-15);
            assert!(t.z < 0.0);
            let back = refract(t, -n, 1.5, 1.0).unwrap();
            assert!((back - d).length() < 1e-14);
        }
        assert!(refract(DVec3::new(0.8, 0.0, 0.6), n, 1.5, 1.0).is_none());
    }

    #[test]
    fn fresnel_limits_brewster_and_reciprocity() {
        let f0 = (0.5f64 / 2.5).powi(2);
        assert!((reflectance(0.0, 1.0, 1.5) - f0).abs() < 1e-16);
        assert!((reflectance(1e-9, 1.0, 1.5) - f0).abs() < 1e-15);
        // At Brewster's angle the p-wave is not reflected: R = r_s^2 / 2.
        let b = 1.5f64.atan();
        let t = (b.sin() / 1.5).asin();
        let rs = (b - t).sin() / (b + t).sin();
        assert!((reflectance(b, 1.0, 1.5) - 0.5 * rs * rs).abs() < 1e-15);
        // The same reflectance from either side (to 1e-13: at 87 degrees outside, the angle inside
        // is within 3 degrees of the critical, where asin amplifies a rounding 20 times).
        for k in 1..89 {
            let i = (k as f64).to_radians();
            let t = (i.sin() / 1.5).asin();
            let (a, b) = (reflectance(i, 1.0, 1.5), reflectance(t, 1.5, 1.0));
            assert!((a - b).abs() < 1e-13, "{k} deg: {a} vs {b}");
        }
        assert_eq!(reflectance(1.2, 1.5, 1.0), 1.0);
        assert!((reflectance(std::f64::consts::FRAC_PI_2, 1.0, 1.5) - 1.0).abs() < 1e-12);
    }
}
