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
///
/// Compiled also for AVX2 (the same bits; see Cargo.toml's `multiversion`).
#[multiversion::multiversion(targets("x86_64+avx2"))]
pub fn median_of_roots(squares_bits: &mut [u64]) -> f64 {
    let n = squares_bits.len();
    if n == 0 {
        return f64::NAN;
    }
    let mid = n / 2;
    let (lower_middle, upper_middle) = middle_pair(squares_bits, mid);
    let upper_middle = f64::from_bits(upper_middle).sqrt();
    if n % 2 == 1 {
        return upper_middle;
    }
    0.5 * (f64::from_bits(lower_middle).sqrt() + upper_middle)
}

/// Order statistics `k − 1` and `k` (0-based; `k ≥ 1`, or the first is
/// meaningless) of `values`. Floyd and Rivest's sampling (1975): a sorted
/// sample of every 16th value brackets the two between two of its values;
/// one pass counts the values below the bracket and keeps those within, and
/// the selection runs on those few. Exact: when the bracket misses (rare),
/// the whole slice is selected instead.
#[inline(always)]
fn middle_pair(values: &mut [u64], k: usize) -> (u64, u64) {
    const STRIDE: usize = 16;
    let n = values.len();
    if n >= 64 * STRIDE {
        let mut sample: Vec<u64> = values.iter().step_by(STRIDE).copied().collect();
        let m = sample.len();
        // ±3 standard deviations of the sample rank of the k-th value: the
        // two order statistics of the sample by selection (no sort).
        let at = k * m / n;
        let margin = 3 * m.isqrt() / 2 + 2;
        let (lo_rank, hi_rank) = (at.saturating_sub(margin), (at + margin).min(m - 1));
        let (_, &mut lo, above) = sample.select_nth_unstable(lo_rank);
        let hi = match hi_rank - lo_rank {
            0 => lo,
            above_lo => *above.select_nth_unstable(above_lo - 1).1,
        };
        // Without a branch a value: each is written at the end of those
        // kept so far, which grows by one when it is within; past
        // `capacity` (twice the expected count) the last slot takes the
        // rest and the whole slice is selected instead.
        let capacity = 4 * margin * STRIDE;
        let mut within = vec![0u64; capacity + 1];
        let (mut kept, mut below) = (0usize, 0usize);
        let span = hi - lo;
        for &v in values.iter() {
            within[kept.min(capacity)] = v;
            kept += usize::from(v.wrapping_sub(lo) <= span);
            below += usize::from(v < lo);
        }
        if kept <= capacity && below < k && k < below + kept {
            let within = &mut within[..kept];
            let (lower, &mut kth, _) = within.select_nth_unstable(k - below);
            return (lower.iter().copied().fold(0, u64::max), kth);
        }
    }
    let (lower, &mut kth, _) = values.select_nth_unstable(k);
    (lower.iter().copied().fold(0, u64::max), kth)
}

#[cfg(test)]
mod tests {
    use super::{median_by_selection, median_of_roots};

    /// The sorted median of the roots, the plain way.
    fn sorted_median(squares: &[f64]) -> f64 {
        let mut roots: Vec<f64> = squares.iter().map(|v| v.sqrt()).collect();
        median_by_selection(&mut roots)
    }

    fn check(squares: &[f64]) {
        let mut bits: Vec<u64> = squares.iter().map(|v| v.to_bits()).collect();
        assert_eq!(
            median_of_roots(&mut bits).to_bits(),
            sorted_median(squares).to_bits(),
            "{} values",
            squares.len()
        );
    }

    #[test]
    fn the_sampled_selection_and_its_fallback_are_exact() {
        // Smooth and spread: the sample brackets the middle.
        let smooth: Vec<f64> = (0..5001)
            .map(|i| (1e-3 * (i as f64 * 0.01).sin()).powi(2))
            .collect();
        check(&smooth);
        check(&smooth[..5000]);
        // Every 16th value 0, the rest large: the sample (all zeros) misses, the fallback selects.
        let misleading: Vec<f64> = (0..4096)
            .map(|i| if i % 16 == 0 { 0.0 } else { 1.0 + i as f64 })
            .collect();
        check(&misleading);
        check(&misleading[..4095]);
        // All equal: every value within the bracket, past its buffer.
        check(&[0.5; 2048]);
    }

    use proptest::strategy::Strategy as _;

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// Any squares, many of them repeated or not, long enough to sample.
        #[test]
        fn the_median_of_roots_is_the_sorted_one(
            squares in proptest::collection::vec(
                proptest::prop_oneof![0.0..1e-2f64, (0u8..6).prop_map(|k| f64::from(k) * 1e-3)],
                1024..4000,
            ),
        ) {
            check(&squares);
        }
    }
}
