//! The statistics vitreous reports: one definition of a median and a percentile, used by the
//! command line's bench, `render --repeat` and report, and by the viewer's scripted orbit.

/// The `p` quantile of `v` by nearest rank (`p` in `[0, 1]`): the smallest value that at least a
/// fraction `p` of the values do not exceed; `None` for an empty list. NaNs sort last.
pub fn percentile(v: &[f64], p: f64) -> Option<f64> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        return None;
    }
    let k = ((p * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1;
    Some(s[k])
}

/// The median by nearest rank (of an even count, the lower of the middle two); `None` for an
/// empty list.
pub fn median(v: &[f64]) -> Option<f64> {
    percentile(v, 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_by_nearest_rank() {
        let v: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.95), Some(19.0));
        assert_eq!(median(&v), Some(10.0));
        assert_eq!(median(&[5.0, 1.0, 3.0]), Some(3.0));
        assert_eq!(percentile(&[3.0], 0.95), Some(3.0));
        assert_eq!(median(&[]), None);
    }
}
