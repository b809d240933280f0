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

/// The median of `√v` over the non-negative numbers whose bits are
/// `squares_bits` (squared distances, `f64::to_bits`): equal, bit for bit, to
/// [`median_by_selection`] of the roots, as `√` is monotone (the roots' order
/// statistics are the order statistics' roots), but only one or two roots
/// are taken, and the selection compares integers (a non-negative float's
/// bits order as the float). Reorders the values; NaN for none.
pub fn median_of_roots(squares_bits: &mut [u64]) -> f64 {
    let n = squares_bits.len();
    if n == 0 {
        return f64::NAN;
    }
    let mid = n / 2;
    let (lower, &mut upper_middle, _) = squares_bits.select_nth_unstable(mid);
    let upper_middle = f64::from_bits(upper_middle).sqrt();
    if n % 2 == 1 {
        return upper_middle;
    }
    let lower_middle = f64::from_bits(lower.iter().copied().fold(0, u64::max)).sqrt();
    0.5 * (lower_middle + upper_middle)
}
