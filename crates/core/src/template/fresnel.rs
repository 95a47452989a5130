use crate::{FresnelModel, Interaction};

/// The exact unpolarised Fresnel reflectance `R = (Rs + Rp) / 2` of light arriving in a medium of
/// index `n1` at an interface with a medium of index `n2`, with `cos_i` the cosine of the angle of
/// incidence (its sign is ignored):
/// `rs = (n1 cos_i - n2 cos_t)/(n1 cos_i + n2 cos_t)`, `rp = (n1 cos_t - n2 cos_i)/(n1 cos_t + n2 cos_i)`.
///
/// Domain: any positive indices and any angle; beyond the critical angle (total internal reflection)
/// it is exactly 1. By reciprocity `R` is the same from either side of the interface.
pub fn reflectance_exact(cos_i: Real, n1: Real, n2: Real) -> Real {
    let ci = math::abs(cos_i).min(1.0);
    let eta = n1 / n2;
    let sin2_t = eta * eta * (1.0 - ci * ci).max(0.0);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let ct = math::sqrt(1.0 - sin2_t);
    let rs = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct);
    let rp = (n1 * ct - n2 * ci) / (n1 * ct + n2 * ci);
    (0.5 * (rs * rs + rp * rp)).clamp(0.0, 1.0)
}

/// Schlick's approximation `R = F0 + (1 - F0)(1 - c)^5`, `F0 = ((n1 - n2)/(n1 + n2))^2` (Eqs. 29-30 with
/// the square that Eq. 30 lacks), evaluated at the angle `c` on the side of the *smaller* index: the
/// incidence angle when `n1 <= n2`, the refraction angle when light leaves the denser medium (not
/// the inside angle of the chapter's Eqs. 33-38). Total internal reflection gives 1.
pub fn reflectance_schlick(cos_i: Real, n1: Real, n2: Real) -> Real {
    let ci = math::abs(cos_i).min(1.0);
    let c = if n1 <= n2 {
        ci
    } else {
        let eta = n1 / n2;
        let sin2_t = eta * eta * (1.0 - ci * ci).max(0.0);
        if sin2_t >= 1.0 {
            return 1.0;
        }
        math::sqrt(1.0 - sin2_t)
    };
    let f0 = ((n1 - n2) / (n1 + n2)) * ((n1 - n2) / (n1 + n2));
    let m = 1.0 - c;
    let m2 = m * m;
    (f0 + (1.0 - f0) * m2 * m2 * m).clamp(0.0, 1.0)
}

/// The reflectance under a model (`Off` gives 0: nothing is reflected away from a transmission).
pub fn reflectance(model: FresnelModel, cos_i: Real, n1: Real, n2: Real) -> Real {
    match model {
        FresnelModel::Exact => reflectance_exact(cos_i, n1, n2),
        FresnelModel::Schlick => reflectance_schlick(cos_i, n1, n2),
        FresnelModel::Off => 0.0,
    }
}

/// The weight of one event of a path: the reflectance `R` for a reflection (1 for total internal
/// reflection), the transmittance `1 - R` for a refraction (Eqs. 31-38: a path's weight is the
/// product of its events' weights). With [`FresnelModel::Off`] every event weighs 1.
pub fn event_weight(model: FresnelModel, interaction: Interaction, cos_i: Real, n1: Real, n2: Real) -> Real {
    if model == FresnelModel::Off {
        return 1.0;
    }
    let r = reflectance(model, cos_i, n1, n2);
    match interaction {
        Interaction::Reflect => r,
        Interaction::Refract => 1.0 - r,
    }
}

/// The critical angle `asin(n2/n1)` of light in a medium `n1` at an interface with `n2 < n1`, as its
/// sine; `None` when `n2 >= n1` (no total reflection).
pub fn critical_sine(n1: Real, n2: Real) -> Option<Real> {
    if n2 < n1 { Some(n2 / n1) } else { None }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_incidence_is_f0_for_both_models() {
        let f0 = (0.5 / 2.5) * (0.5 / 2.5);
        assert!((reflectance_exact(1.0, 1.0, 1.5) - f0).abs() < 1e-6);
        assert!((reflectance_schlick(1.0, 1.0, 1.5) - f0).abs() < 1e-6);
        assert!((reflectance_exact(1.0, 1.5, 1.0) - f0).abs() < 1e-6);
    }

    #[test]
    fn reciprocity_of_the_exact_reflectance() {
        // Light at 40 degrees in air refracts to phi in glass; R must be the same from inside at phi.
        let (n1, n2) = (1.0, 1.5);
        let ci: Real = 0.766_044_4;
        let si = math::sqrt(1.0 - ci * ci);
        let st = si * n1 / n2;
        let ct = math::sqrt(1.0 - st * st);
        assert!((reflectance_exact(ci, n1, n2) - reflectance_exact(ct, n2, n1)).abs() < 1e-6);
        // Schlick at the outside angle is reciprocal by construction.
        assert!((reflectance_schlick(ci, n1, n2) - reflectance_schlick(ct, n2, n1)).abs() < 1e-6);
    }

    #[test]
    fn total_reflection_weighs_one_and_transmits_nothing() {
        assert_eq!(reflectance_exact(0.3, 1.5, 1.0), 1.0);
        assert_eq!(
            event_weight(FresnelModel::Exact, Interaction::Reflect, 0.3, 1.5, 1.0),
            1.0
        );
        assert_eq!(
            event_weight(FresnelModel::Exact, Interaction::Refract, 0.3, 1.5, 1.0),
            0.0
        );
        assert_eq!(
            event_weight(FresnelModel::Off, Interaction::Refract, 0.3, 1.5, 1.0),
            1.0
        );
    }
}
