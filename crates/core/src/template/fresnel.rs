use crate::{FresnelModel, Interaction};

/// The exact unpolarised Fresnel reflectance `R = (Rs + Rp) / 2` of light arriving in a medium of
/// index `n1` at an interface with a medium of index `n2`, with `cos_i` the cosine of the angle of
/// incidence (its sign is ignored):
/// `rs = (n1 cos_i - n2 cos_t)/(n1 cos_i + n2 cos_t)`, `rp = (n1 cos_t - n2 cos_i)/(n1 cos_t + n2 cos_i)`.
///
/// `cos_t^2 = 1 - eta^2 sin^2(i)` is taken as `(1 - eta)(1 + eta) + eta^2 cos_i^2`, which keeps
/// its digits at grazing incidence (the first form cancels there: for `eta = 1` at a cosine of 1e-6
/// it gave `R = 2.5e-11` where `R = 0`).
///
/// Domain: any positive indices and any angle; beyond the critical angle (total internal reflection)
/// it is exactly 1. By reciprocity `R` is the same from either side of the interface.
pub fn reflectance_exact(cos_i: Real, n1: Real, n2: Real) -> Real {
    let ci = math::abs(cos_i).min(1.0);
    let Some(ct) = cos_refracted(ci, n1 / n2) else {
        return 1.0;
    };
    let rs = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct);
    let rp = (n1 * ct - n2 * ci) / (n1 * ct + n2 * ci);
    (0.5 * (rs * rs + rp * rp)).clamp(0.0, 1.0)
}

/// The cosine of the refraction angle for the cosine `ci >= 0` of incidence and `eta = n1 / n2`:
/// `sqrt((1 - eta)(1 + eta) + eta^2 ci^2)` (Snell's law, free of cancellation at grazing
/// incidence); `None` at and beyond the critical angle, where it is not positive.
pub fn cos_refracted(ci: Real, eta: Real) -> Option<Real> {
    let cos2 = (1.0 - eta) * (1.0 + eta) + (eta * ci) * (eta * ci);
    (cos2 > 0.0).then(|| math::sqrt(cos2))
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
        let Some(ct) = cos_refracted(ci, n1 / n2) else {
            return 1.0;
        };
        ct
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

/// The cosine of incidence, from `n1` on `n2`, at which the reflectance of `model` is least.
///
/// Schlick's reflectance falls monotonically towards normal incidence (cosine 1). The exact
/// reflectance of unpolarised light does not: `R_p` falls to 0 at Brewster's angle while `R_s`
/// rises, and their mean dips below its normal-incidence value for glass more than about 2.6 times
/// denser than its medium (by 5e-4 of it at n = 3.8, near 43 degrees), and inside the glass before
/// it rises to total reflection. It is unimodal in the cosine over `[cos(critical), 1]`, so a
/// golden-section search finds the minimum.
pub fn least_reflectance_cos(model: FresnelModel, n1: Real, n2: Real) -> Real {
    if model != FresnelModel::Exact || !(n1 > 0.0 && n2 > 0.0) || n1 == n2 {
        return 1.0;
    }
    let mut lo: Real = if n1 > n2 {
        math::sqrt(1.0 - (n2 / n1) * (n2 / n1))
    } else {
        0.0
    };
    let mut hi: Real = 1.0;
    let g: Real = 0.618_034;
    let r = |c: Real| reflectance_exact(c, n1, n2);
    let (mut a, mut b) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut ra, mut rb) = (r(a), r(b));
    for _ in 0..64 {
        if ra <= rb {
            hi = b;
            b = a;
            rb = ra;
            a = hi - g * (hi - lo);
            ra = r(a);
        } else {
            lo = a;
            a = b;
            ra = rb;
            b = lo + g * (hi - lo);
            rb = r(b);
        }
    }
    // The normal-incidence end, where the minimum lies for most glass.
    if r(1.0) <= ra.min(rb) {
        1.0
    } else if ra <= rb {
        a
    } else {
        b
    }
}

/// The least reflectance of `model` over cosines of incidence in `[lo, hi]`, given the cosine
/// `least` where it is least over all angles ([`least_reflectance_cos`]): the reflectance is
/// unimodal in the cosine, so that is its value at `least` clamped to the range.
pub fn least_reflectance_over(
    model: FresnelModel,
    least: Real,
    lo: Real,
    hi: Real,
    n1: Real,
    n2: Real,
) -> Real {
    reflectance(model, least.clamp(lo, hi), n1, n2)
}

/// The greatest reflectance of `model` over cosines of incidence in `[lo, hi]`: at an end, the
/// reflectance being unimodal in the cosine with a least value between.
pub fn greatest_reflectance_over(model: FresnelModel, lo: Real, hi: Real, n1: Real, n2: Real) -> Real {
    reflectance(model, lo, n1, n2).max(reflectance(model, hi, n1, n2))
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
    fn the_least_reflectance_of_dense_glass_is_not_at_normal_incidence() {
        // n = 3.8: the minimum near 43 degrees, below the normal-incidence value.
        let c = least_reflectance_cos(FresnelModel::Exact, 1.0, 3.8);
        assert!(c < 0.8 && c > 0.7, "{c}");
        assert!(reflectance_exact(c, 1.0, 3.8) < reflectance_exact(1.0, 1.0, 3.8));
        // Ordinary glass: at normal incidence, where the reflectance is flat to fourth order.
        let c = least_reflectance_cos(FresnelModel::Exact, 1.0, 1.5);
        assert!((reflectance_exact(c, 1.0, 1.5) - reflectance_exact(1.0, 1.0, 1.5)).abs() < 1e-6);
        assert_eq!(least_reflectance_cos(FresnelModel::Schlick, 1.0, 3.8), 1.0);
        // No sampled cosine is lower than the one found.
        for (n1, n2) in [(1.0, 3.8), (3.8, 1.0), (1.0, 1.33), (1.5, 1.0), (1.0, 2.42)] {
            let c = least_reflectance_cos(FresnelModel::Exact, n1, n2);
            let least = reflectance_exact(c, n1, n2);
            for i in 0..=1000 {
                let x = i as Real / 1000.0;
                assert!(
                    reflectance_exact(x, n1, n2) >= least * (1.0 - 1e-5),
                    "{n1} {n2} {x}"
                );
            }
        }
    }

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
