//! The exact quartic of refraction through a parallel slab in one medium (the air-glass-air case of
//! Agrawal, Ramalingam, Taguchi and Chari, CVPR 2012): an independent oracle for the iterative
//! slab solver, in f64.
//!
//! With the eye a depth `A` in front of a slab of thickness `H` and relative index `mu = n2/n1`,
//! the point a depth `B` behind it at lateral offset `X`, and `p = sin^2(theta)`, the slab equation
//! (Eq. 6) `X = (A + B) tan(theta) + H tan(phi)` squared twice becomes
//!
//! `[X^2 (1-p)(mu^2-p) + a^2 p (mu^2-p) - H^2 p (1-p)]^2 - 4 X^2 a^2 p (1-p)(mu^2-p)^2 = 0`, `a = A + B`,
//!
//! a quartic in `p`. It is solved in closed form (Ferrari, with Cardano's resolvent cubic); the root
//! that satisfies the unsquared equation is returned.

type Poly = [f64; 5];

fn mul(a: &Poly, b: &Poly) -> Poly {
    let mut r = [0.0; 5];
    for i in 0..5 {
        for j in 0..5 - i {
            r[i + j] += a[i] * b[j];
        }
    }
    r
}

fn add(a: &Poly, b: &Poly, sb: f64) -> Poly {
    let mut r = [0.0; 5];
    for i in 0..5 {
        r[i] = a[i] + sb * b[i];
    }
    r
}

fn eval(p: &Poly, x: f64) -> (f64, f64) {
    let (mut v, mut d) = (0.0, 0.0);
    for i in (0..5).rev() {
        d = d * x + v;
        v = v * x + p[i];
    }
    (v, d)
}

fn sqrt(x: f64) -> f64 {
    crate::f64::math::sqrt(x)
}

fn abs(x: f64) -> f64 {
    crate::f64::math::abs(x)
}

fn cbrt(x: f64) -> f64 {
    if x == 0.0 {
        return 0.0;
    }
    let y = crate::f64::math::exp(crate::f64::math::ln(abs(x)) / 3.0);
    // One Newton step polishes exp/ln rounding.
    let y = y - (y * y * y - abs(x)) / (3.0 * y * y);
    if x < 0.0 { -y } else { y }
}

/// The largest real root of `z^3 + b z^2 + c z + d` (Cardano, or the trigonometric form for three
/// real roots).
pub fn cubic_largest_root(b: f64, c: f64, d: f64) -> f64 {
    let p = c - b * b / 3.0;
    let q = 2.0 * b * b * b / 27.0 - b * c / 3.0 + d;
    let disc = q * q / 4.0 + p * p * p / 27.0;
    let t = if disc >= 0.0 {
        let s = sqrt(disc);
        cbrt(-q / 2.0 + s) + cbrt(-q / 2.0 - s)
    } else {
        let r = sqrt(-p / 3.0);
        let cos_arg = (-q / 2.0 / (r * r * r)).clamp(-1.0, 1.0);
        // cos(acos(x)/3) through atan2 to stay in the math shim.
        let ang = crate::f64::math::atan2(sqrt(1.0 - cos_arg * cos_arg), cos_arg) / 3.0;
        2.0 * r * cos_shim(ang)
    };
    let mut z = t - b / 3.0;
    for _ in 0..3 {
        let f = ((z + b) * z + c) * z + d;
        let df = (3.0 * z + 2.0 * b) * z + c;
        if df != 0.0 {
            z -= f / df;
        }
    }
    z
}

fn cos_shim(x: f64) -> f64 {
    // cos through tan(x/2): cos x = (1 - t^2)/(1 + t^2), t = tan(x/2) = sin/(1+cos) is avoided by a
    // short Taylor series: |x| <= pi/3 here.
    let x2 = x * x;
    let mut term = 1.0;
    let mut sum = 1.0;
    for k in 1..14 {
        term *= -x2 / ((2 * k - 1) as f64 * (2 * k) as f64);
        sum += term;
    }
    sum
}

/// The real roots of `c[4] x^4 + c[3] x^3 + c[2] x^2 + c[1] x + c[0]` (Ferrari), each polished by
/// Newton on the quartic. Returns up to four roots and their count.
pub fn quartic_real_roots(c: &[f64; 5]) -> ([f64; 4], usize) {
    let mut out = [0.0; 4];
    let mut count = 0;
    if c[4] == 0.0 || !c.iter().all(|v| v.is_finite()) {
        return (out, 0);
    }
    let (b, cc, d, e) = (c[3] / c[4], c[2] / c[4], c[1] / c[4], c[0] / c[4]);
    // Depressed quartic y^4 + P y^2 + Q y + R, x = y - b/4.
    let s = b / 4.0;
    let pp = cc - 6.0 * s * s;
    let qq = d - 2.0 * cc * s + 8.0 * s * s * s;
    let rr = e - d * s + cc * s * s - 3.0 * s * s * s * s;
    let mut push = |y: f64| {
        if count < 4 {
            out[count] = y - s;
            count += 1;
        }
    };
    let scale = 1.0 + abs(pp) + sqrt(abs(rr));
    if abs(qq) <= 1e-14 * scale * sqrt(scale) {
        // Biquadratic: y^2 = (-P +- sqrt(P^2 - 4R)) / 2.
        let disc = pp * pp - 4.0 * rr;
        if disc >= -1e-14 * pp * pp {
            let sd = sqrt(disc.max(0.0));
            for y2 in [(-pp + sd) / 2.0, (-pp - sd) / 2.0] {
                if y2 >= 0.0 {
                    push(sqrt(y2));
                    push(-sqrt(y2));
                }
            }
        }
    } else {
        // Resolvent cubic 8m^3 + 8P m^2 + (2P^2 - 8R) m - Q^2 = 0 has a root m > 0.
        let m = cubic_largest_root(pp, (2.0 * pp * pp - 8.0 * rr) / 8.0, -qq * qq / 8.0);
        let m = m.max(f64::MIN_POSITIVE);
        let sm = sqrt(2.0 * m);
        for sign in [1.0, -1.0] {
            // y^2 - sign*sm*y + (P/2 + m + sign*Q/(2 sm)) = 0
            let bq = -sign * sm;
            let cq = pp / 2.0 + m + sign * qq / (2.0 * sm);
            let disc = bq * bq - 4.0 * cq;
            if disc >= -1e-12 * (bq * bq + abs(cq)) {
                let sd = sqrt(disc.max(0.0));
                push((-bq + sd) / 2.0);
                push((-bq - sd) / 2.0);
            }
        }
    }
    for r in out.iter_mut().take(count) {
        for _ in 0..4 {
            let (v, dv) = eval(c, *r);
            if dv != 0.0 && (v / dv).is_finite() {
                *r -= v / dv;
            }
        }
    }
    (out, count)
}

/// `sin^2(theta)` of the eye ray that reaches, through a slab of thickness `h` and relative index
/// `mu = n_glass / n_medium`, a point at lateral offset `x` whose total medium depth (eye side plus
/// far side) is `a`. `None` when no root satisfies the unsquared equation.
///
/// Domain: `a > 0`, `h > 0`, `x >= 0`, `mu > 0`; the oracle is meant for moderate geometry (it loses
/// digits at grazing incidence, where the iterative solver does not).
pub fn slab_sin2_theta(a: f64, h: f64, x: f64, mu: f64) -> Option<f64> {
    if !(a > 0.0 && h > 0.0 && x >= 0.0 && mu > 0.0) {
        return None;
    }
    if x == 0.0 {
        return Some(0.0);
    }
    let l = a.max(h).max(x);
    let (a, h, x) = (a / l, h / l, x / l);
    let one_m_p: Poly = [1.0, -1.0, 0.0, 0.0, 0.0];
    let mu2_m_p: Poly = [mu * mu, -1.0, 0.0, 0.0, 0.0];
    let p: Poly = [0.0, 1.0, 0.0, 0.0, 0.0];
    let t1 = mul(&one_m_p, &mu2_m_p);
    let t2 = mul(&p, &mu2_m_p);
    let t3 = mul(&p, &one_m_p);
    let bracket = add(&add(&t1.map(|v| v * x * x), &t2, a * a), &t3, -h * h);
    let lhs = mul(&mul(&p, &one_m_p), &mul(&mu2_m_p, &mu2_m_p)).map(|v| v * 4.0 * x * x * a * a);
    let mut q = add(&mul(&bracket, &bracket), &lhs, -1.0);
    // Rescale p by its paraxial estimate so that the roots near normal incidence are O(1) for
    // Ferrari's formulas (p = sin^2 is tiny there).
    let est = (x / (a + h / mu)) * (x / (a + h / mu));
    let est = est.clamp(f64::MIN_POSITIVE, 1.0);
    let mut f = 1.0;
    for c in q.iter_mut() {
        *c *= f;
        f *= est;
    }
    let (mut roots, n) = quartic_real_roots(&q);
    for r in roots.iter_mut() {
        *r *= est;
    }
    let p_max = 1.0f64.min(mu * mu);
    let mut best: Option<(f64, f64)> = None;
    for &r in &roots[..n] {
        if !(r > 0.0 && r < p_max) {
            continue;
        }
        let tan_t = sqrt(r / (1.0 - r));
        let tan_p = sqrt(r / (mu * mu - r));
        let resid = abs(a * tan_t + h * tan_p - x);
        if best.is_none_or(|(_, b)| resid < b) {
            best = Some((r, resid));
        }
    }
    best.filter(|(_, res)| *res <= 1e-6 * (1.0 + x)).map(|(r, _)| r)
}

/// `tan(theta)` from [`slab_sin2_theta`].
pub fn slab_tan_theta(a: f64, h: f64, x: f64, mu: f64) -> Option<f64> {
    slab_sin2_theta(a, h, x, mu).map(|p| sqrt(p / (1.0 - p)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quartic_with_known_roots() {
        // (x-1)(x-2)(x+0.5)(x-3) expanded.
        let roots = [1.0, 2.0, -0.5, 3.0];
        let mut c: Poly = [1.0, 0.0, 0.0, 0.0, 0.0];
        for r in roots {
            c = mul(&c, &[-r, 1.0, 0.0, 0.0, 0.0]);
        }
        let (found, n) = quartic_real_roots(&c);
        assert_eq!(n, 4);
        for r in roots {
            assert!(
                found[..n].iter().any(|f| (f - r).abs() < 1e-10),
                "{r} not in {found:?}"
            );
        }
    }

    #[test]
    fn cubic_largest_root_three_real() {
        // (z-1)(z-2)(z-4) = z^3 - 7z^2 + 14z - 8
        assert!((cubic_largest_root(-7.0, 14.0, -8.0) - 4.0).abs() < 1e-12);
        // z^3 - 1: one real root
        assert!((cubic_largest_root(0.0, 0.0, -1.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn oracle_satisfies_the_slab_equation() {
        let (a, h, mu) = (2.0, 1.0, 1.5);
        for x in [0.01, 0.5, 1.0, 3.0, 20.0] {
            let p = slab_sin2_theta(a, h, x, mu).expect("root");
            let t = (p / (1.0 - p)).sqrt();
            let tp = (p / (mu * mu - p)).sqrt();
            assert!((a * t + h * tp - x).abs() < 1e-10 * (1.0 + x));
        }
    }
}
