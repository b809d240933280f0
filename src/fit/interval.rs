//! Percentile intervals of bootstrap values: numpy's default quantile
//! (linear interpolation between order statistics, Hyndman & Fan type 7),
//! so an interval here is `np.percentile(values, [2.5, 97.5])`.

use serde::ser::{Serialize, SerializeTuple, Serializer};

/// A closed interval `[lo, hi]`; serialised as the two-element array `[lo, hi]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
}

impl Interval {
    /// True when `value` lies in the interval (ends included).
    pub fn contains(&self, value: f64) -> bool {
        self.lo <= value && value <= self.hi
    }

    /// True when the interval lies wholly above or below zero.
    pub fn excludes_zero(&self) -> bool {
        self.lo > 0.0 || self.hi < 0.0
    }
}

impl Serialize for Interval {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut pair = serializer.serialize_tuple(2)?;
        pair.serialize_element(&self.lo)?;
        pair.serialize_element(&self.hi)?;
        pair.end()
    }
}

/// The `q`-quantile (`0 ≤ q ≤ 1`) of ascending `sorted` values: with
/// `h = (n − 1)·q`, `x[⌊h⌋] + (h − ⌊h⌋)·(x[⌊h⌋ + 1] − x[⌊h⌋])`. `None` when empty.
pub fn quantile_sorted(sorted: &[f64], q: f64) -> Option<f64> {
    let last = sorted.len().checked_sub(1)?;
    let h = last as f64 * q.clamp(0.0, 1.0);
    let below = h.floor() as usize;
    let above = (below + 1).min(last);
    Some(sorted[below] + (h - below as f64) * (sorted[above] - sorted[below]))
}

/// The percentile interval holding the central `level` (0.95: from the
/// 2.5th to the 97.5th percentile) of `values`, which are sorted in place.
/// `None` when there are none or one is not finite.
pub fn percentile_interval(values: &mut [f64], level: f64) -> Option<Interval> {
    if values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let tail = (1.0 - level) / 2.0;
    Some(Interval {
        lo: quantile_sorted(values, tail)?,
        hi: quantile_sorted(values, 1.0 - tail)?,
    })
}

/// `angle` moved by whole turns to lie within half a turn of `reference`
/// (so a rotation's resamples near ±π stay together), radians.
pub fn unwrap_angle_rad(angle: f64, reference: f64) -> f64 {
    let turn = std::f64::consts::TAU;
    reference + (angle - reference - turn * ((angle - reference) / turn).round())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        // np.percentile([1, 2, 3, 4], [0, 25, 50, 97.5, 100]) = 1, 1.75, 2.5, 3.925, 4
        let x = [1.0, 2.0, 3.0, 4.0];
        let q = |p: f64| quantile_sorted(&x, p).unwrap_or(f64::NAN);
        assert_eq!(q(0.0), 1.0);
        assert!((q(0.25) - 1.75).abs() < 1e-15);
        assert!((q(0.5) - 2.5).abs() < 1e-15);
        assert!((q(0.975) - 3.925).abs() < 1e-12);
        assert_eq!(q(1.0), 4.0);
        assert_eq!(quantile_sorted(&[], 0.5), None);
        assert_eq!(quantile_sorted(&[7.0], 0.975), Some(7.0));
    }

    #[test]
    fn angles_unwrap_to_the_reference() {
        let pi = std::f64::consts::PI;
        assert!((unwrap_angle_rad(-pi + 0.1, pi - 0.1) - (pi + 0.1)).abs() < 1e-12);
        assert!((unwrap_angle_rad(0.3, 0.2) - 0.3).abs() < 1e-15);
    }

    #[test]
    fn an_interval_with_a_nan_is_none() {
        assert_eq!(percentile_interval(&mut [1.0, f64::NAN], 0.95), None);
        let mut v = [3.0, 1.0, 2.0];
        let i = percentile_interval(&mut v, 0.95).unwrap_or(Interval { lo: 0.0, hi: 0.0 });
        assert!(
            (i.lo - 1.05).abs() < 1e-12 && (i.hi - 2.95).abs() < 1e-12,
            "{i:?}"
        );
    }
}
