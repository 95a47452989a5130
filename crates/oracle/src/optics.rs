//! Snell's law, mirror reflection and the Fresnel equations, written out from the textbook forms
//! (Born and Wolf, section 1.5) and not from vitreous-core's: the refracted direction from its
//! tangential component, the transmittance from the transmitted power (not as `1 - R`).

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
/// unit normal `n` (either orientation): the tangential component scales by `eta = n1 / n2`
/// (Snell's law, `n1 sin(i) = n2 sin(t)`), the normal component keeps its sign and has the length
/// `cos(t) = sqrt(1 - eta^2 + eta^2 cos^2(i))`, written so that it keeps its digits at grazing
/// incidence (`1 - |tangential|^2` would lose them to cancellation). `None` beyond the critical
/// angle (total internal reflection).
pub fn refract(d: DVec3, n: DVec3, n1: f64, n2: f64) -> Option<DVec3> {
    let along = d.dot(n);
    let eta = n1 / n2;
    let tangential = (d - n * along) * eta;
    let cos2 = (1.0 - eta) * (1.0 + eta) + (eta * along) * (eta * along);
    if cos2 < 0.0 {
        return None;
    }
    Some(tangential + n * (cos2.sqrt() * along.signum()))
}

/// The cosine and sine of the angle of incidence of the direction `d` at a surface of normal
/// `n`, both `>= 0`, each from its own product (`|d.n|`, `|d x n|`): accurate at normal and at
/// grazing incidence alike.
pub fn incidence(d: DVec3, n: DVec3) -> (f64, f64) {
    let (c, s) = (d.dot(n).abs(), d.cross(n).length());
    let l = c.hypot(s);
    (c / l, s / l)
}

/// The cosine of the refraction angle, `sqrt((1 - eta)(1 + eta) + eta^2 cos^2(i))` with
/// `eta = n1 / n2` (free of cancellation at grazing incidence); `None` beyond the critical angle.
fn cos_refracted(cos_i: f64, eta: f64) -> Option<f64> {
    let c2 = (1.0 - eta) * (1.0 + eta) + (eta * cos_i) * (eta * cos_i);
    (c2 >= 0.0).then(|| c2.sqrt())
}

/// The reflectance of unpolarised light arriving at the angle `i` (its cosine and sine) in index
/// `n1` on index `n2`: `R = (r_s^2 + r_p^2) / 2` with the amplitude ratios
/// `r_s = (n1 cos i - n2 cos t) / (n1 cos i + n2 cos t)`,
/// `r_p = (n2 cos i - n1 cos t) / (n2 cos i + n1 cos t)` (Born and Wolf 1.5.2); 1 beyond the
/// critical angle.
pub fn reflectance(cos_i: f64, _sin_i: f64, n1: f64, n2: f64) -> f64 {
    let Some(cos_t) = cos_refracted(cos_i, n1 / n2) else {
        return 1.0;
    };
    let rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t);
    let rp = (n2 * cos_i - n1 * cos_t) / (n2 * cos_i + n1 * cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// The transmittance `1 - R`, from the transmitted power of each polarisation
/// `T = 4 n1 cos i n2 cos t / (n1 cos i + n2 cos t)^2` (and with the indices' roles crossed for
/// `p`), not by subtracting `R` from 1: near grazing incidence, where `R` tends to 1, it keeps
/// its relative digits. 0 beyond the critical angle.
pub fn transmittance(cos_i: f64, n1: f64, n2: f64) -> f64 {
    let Some(cos_t) = cos_refracted(cos_i, n1 / n2) else {
        return 0.0;
    };
    let prod = 4.0 * n1 * cos_i * n2 * cos_t;
    let ts = prod / (n1 * cos_i + n2 * cos_t).powi(2);
    let tp = prod / (n2 * cos_i + n1 * cos_t).powi(2);
    if prod == 0.0 { 0.0 } else { 0.5 * (ts + tp) }
}

/// Schlick's reflectance at the angle `i` in `n1` on `n2`, evaluated at the angle on the side of
/// the smaller index; 1 beyond the critical angle.
pub fn reflectance_schlick(cos_i: f64, n1: f64, n2: f64) -> f64 {
    let Some(cos_t) = cos_refracted(cos_i, n1 / n2) else {
        return 1.0;
    };
    let c = if n1 <= n2 { cos_i } else { cos_t };
    let f0 = ((n1 - n2) / (n1 + n2)).powi(2);
    f0 + (1.0 - f0) * (1.0 - c).powi(5)
}

/// The weight of one event at the angle of incidence `(cos, sin)` from `n1` towards `n2`: the
/// reflectance for a reflection (1 on total internal reflection), the transmittance `1 - R` for
/// a refraction.
pub fn weight(model: Fresnel, interaction: Interaction, (cos_i, sin_i): (f64, f64), n1: f64, n2: f64) -> f64 {
    match (model, interaction) {
        (Fresnel::Off, _) => 1.0,
        (Fresnel::Exact, Interaction::Reflect) => reflectance(cos_i, sin_i, n1, n2),
        (Fresnel::Exact, Interaction::Refract) => transmittance(cos_i, n1, n2),
        (Fresnel::Schlick, Interaction::Reflect) => reflectance_schlick(cos_i, n1, n2),
        (Fresnel::Schlick, Interaction::Refract) => 1.0 - reflectance_schlick(cos_i, n1, n2),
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

    /// The reflectance at the angle `i`.
    fn r(i: f64, n1: f64, n2: f64) -> f64 {
        reflectance(i.cos(), i.sin(), n1, n2)
    }

    #[test]
    fn fresnel_limits_brewster_and_reciprocity() {
        let f0 = (0.5f64 / 2.5).powi(2);
        assert!((r(0.0, 1.0, 1.5) - f0).abs() < 1e-16);
        assert!((r(1e-9, 1.0, 1.5) - f0).abs() < 1e-15);
        // At Brewster's angle the p-wave is not reflected: R = r_s^2 / 2.
        let b = 1.5f64.atan();
        let t = (b.sin() / 1.5).asin();
        let rs = (b - t).sin() / (b + t).sin();
        assert!((r(b, 1.0, 1.5) - 0.5 * rs * rs).abs() < 1e-15);
        // The same reflectance from either side (to 1e-13: at 87 degrees outside, the angle inside
        // is within 3 degrees of the critical, where asin amplifies a rounding 20 times).
        for k in 1..89 {
            let i = (k as f64).to_radians();
            let t = (i.sin() / 1.5).asin();
            let (a, b) = (r(i, 1.0, 1.5), r(t, 1.5, 1.0));
            assert!((a - b).abs() < 1e-13, "{k} deg: {a} vs {b}");
        }
        assert_eq!(r(1.2, 1.5, 1.0), 1.0);
        assert!((r(std::f64::consts::FRAC_PI_2, 1.0, 1.5) - 1.0).abs() < 1e-12);
        // Near grazing, a glass of nearly the medium's index: the transmittance to full relative
        // precision (the angle of refraction from its sine and cosine, not from asin).
        let c: f64 = 1e-6;
        let t = transmittance(c, 1.0, 1.0001);
        // 50-digit arithmetic: 2.8282392418567748e-4; to 1e-12, as 1 - n1/n2 is rounded to
        // eps / 1e-4 of itself.
        let expect = 2.828_239_241_856_775e-4;
        assert!((t - expect).abs() < 1e-12 * expect, "{t:e}");
        // Energy: R + T = 1 wherever light is transmitted.
        for k in 0..90 {
            let i = (k as f64).to_radians();
            for (n1, n2) in [(1.0, 1.5), (1.5, 1.0), (1.33, 1.0), (1.0, 3.8)] {
                let sum = r(i, n1, n2) + transmittance(i.cos(), n1, n2);
                assert!(
                    r(i, n1, n2) == 1.0 || (sum - 1.0).abs() < 1e-15,
                    "{k} {n1} {n2}: {sum}"
                );
            }
        }
    }
}
