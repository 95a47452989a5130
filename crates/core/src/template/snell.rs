/// Mirror reflection of a direction `d` at a plane of normal `n`: `d - 2 (d . n) n`.
#[inline]
pub fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - 2.0 * d.dot(n) * n
}

/// Refraction of a unit direction `d` at a plane of unit normal `n` (either orientation), from a
/// medium of index `n1` into one of index `n2`, by the vector form of Snell's law
/// `n1 sin(theta) = n2 sin(phi)` (Eq. 5):
/// `t = eta d + (eta cos_i - cos_t) m`, `eta = n1/n2`, `m` the normal facing the incoming light,
/// `cos_t = sqrt((1 - eta)(1 + eta) + eta^2 cos_i^2)` (`= sqrt(1 - eta^2 (1 - cos_i^2))`, written
/// to keep its digits at grazing incidence).
///
/// Returns `None` on total internal reflection (`eta^2 (1 - cos_i^2) > 1`).
#[inline]
pub fn refract(d: Vec3, n: Vec3, n1: Real, n2: Real) -> Option<Vec3> {
    let mut m = n;
    let mut cos_i = -d.dot(m);
    if cos_i < 0.0 {
        m = -m;
        cos_i = -cos_i;
    }
    let eta = n1 / n2;
    let cos2_t = (1.0 - eta) * (1.0 + eta) + (eta * cos_i) * (eta * cos_i);
    if cos2_t < 0.0 {
        return None;
    }
    let cos_t = math::sqrt(cos2_t);
    Some(eta * d + (eta * cos_i - cos_t) * m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refraction_obeys_snell_and_stays_unit() {
        let n = Vec3::new(0.0, 0.0, 1.0);
        let d = Vec3::new(0.6, 0.0, -0.8);
        let t = refract(d, n, 1.0, 1.5).unwrap();
        assert!((t.length() - 1.0).abs() < 1e-6);
        assert!((1.0 * 0.6 - 1.5 * t.x).abs() < 1e-6);
        assert!(t.z < 0.0);
    }

    #[test]
    fn beyond_the_critical_angle_there_is_no_refraction() {
        let n = Vec3::new(0.0, 0.0, 1.0);
        let d = Vec3::new(0.8, 0.0, 0.6);
        assert!(refract(d, n, 1.5, 1.0).is_none());
        assert!(refract(d, n, 1.0, 1.5).is_some());
    }
}
