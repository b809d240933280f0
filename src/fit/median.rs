//! The median of numbers, as numpy's `median` (the mean of the two middle
//! values for an even count): the error metric's and the importer's.

/// The median by selection (no full sort; NaN for no values); reorders `values`.
pub fn median_by_selection(values: &mut [f64]) -> f64 {
    let n = values.len();
    if n == 0 {
        return f64::NAN;
    }
    let mid = n / 2;
    let (lower, &mut upper_middle, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
    if n % 2 == 1 {
        return upper_middle;
    }
    let lower_middle = lower.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    0.5 * (lower_middle + upper_middle)
}
