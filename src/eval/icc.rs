//! Intraclass correlations of an `n` subjects × `k` sessions table `x_ij`
//! (Shrout & Fleiss 1979; McGraw & Wong 1996), from the two-way ANOVA:
//! `MSR = k·Σ_i (x̄_i − x̄)²/(n − 1)` (subjects), `MSC = n·Σ_j (x̄_j − x̄)²/(k − 1)`
//! (sessions), `MSE = SS_error/((n − 1)(k − 1))`.
//! - ICC(3,1), consistency: `(MSR − MSE)/(MSR + (k − 1)·MSE)`; 95 % interval
//!   from `F = MSR/MSE` and the F quantiles with `(n − 1, (n − 1)(k − 1))` df.
//! - ICC(2,1), absolute agreement: `(MSR − MSE)/(MSR + (k − 1)·MSE + k·(MSC − MSE)/n)`;
//!   95 % interval with Satterthwaite's `v` (McGraw & Wong 1996, Table 7),
//!   the form pingouin's `intraclass_corr` computes.

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor};

use crate::fit::interval::Interval;

/// A table the ICCs cannot be computed from.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IccError {
    #[error(
        "the ICC needs at least 2 subjects × 2 sessions, every subject in each; got {subjects} subjects"
    )]
    TooSmall { subjects: usize },
    #[error("the table has a non-finite entry")]
    NonFinite,
    #[error("the sessions agree exactly (no error variance): no interval")]
    NoErrorVariance,
}

/// The two single-measure ICCs of a table and their 95 % intervals.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Icc {
    pub icc_2_1: f64,
    pub icc_3_1: f64,
    pub ci95_2_1: Interval,
    pub ci95_3_1: Interval,
}

/// The ICCs of `table[subject][session]` (every row the same length `k ≥ 2`,
/// `n ≥ 2` rows). A table without any error variance (the sessions agree
/// exactly) has no interval: an error, as is a non-finite entry.
pub fn icc(table: &[Vec<f64>]) -> Result<Icc, IccError> {
    let n = table.len();
    let k = table.first().map_or(0, Vec::len);
    if n < 2 || k < 2 || table.iter().any(|row| row.len() != k) {
        return Err(IccError::TooSmall { subjects: n });
    }
    if table.iter().flatten().any(|v| !v.is_finite()) {
        return Err(IccError::NonFinite);
    }
    let (nf, kf) = (n as f64, k as f64);
    let grand = table.iter().flatten().sum::<f64>() / (nf * kf);
    let ss_rows = kf
        * table
            .iter()
            .map(|row| (row.iter().sum::<f64>() / kf - grand).powi(2))
            .sum::<f64>();
    let ss_cols = nf
        * (0..k)
            .map(|j| (table.iter().map(|row| row[j]).sum::<f64>() / nf - grand).powi(2))
            .sum::<f64>();
    let ss_total = table
        .iter()
        .flatten()
        .map(|v| (v - grand).powi(2))
        .sum::<f64>();
    let ss_error = ss_total - ss_rows - ss_cols;
    let (df_rows, df_error) = (nf - 1.0, (nf - 1.0) * (kf - 1.0));
    let msr = ss_rows / df_rows;
    let msc = ss_cols / (kf - 1.0);
    let mse = ss_error / df_error;
    if mse.is_nan() || mse <= 0.0 {
        return Err(IccError::NoErrorVariance);
    }
    let icc_3_1 = (msr - mse) / (msr + (kf - 1.0) * mse);
    let icc_2_1 = (msr - mse) / (msr + (kf - 1.0) * mse + kf * (msc - mse) / nf);

    let upper_f = |d1: f64, d2: f64| {
        FisherSnedecor::new(d1, d2)
            .map(|f| f.inverse_cdf(1.0 - super::stats::ALPHA / 2.0))
            .map_err(|_| IccError::NonFinite)
    };
    let f3 = msr / mse;
    let (f3_lo, f3_hi) = (
        f3 / upper_f(df_rows, df_error)?,
        f3 * upper_f(df_error, df_rows)?,
    );
    let ci95_3_1 = Interval {
        lo: (f3_lo - 1.0) / (f3_lo + kf - 1.0),
        hi: (f3_hi - 1.0) / (f3_hi + kf - 1.0),
    };

    let fc = msc / mse;
    let common = nf * (1.0 + (kf - 1.0) * icc_2_1) - kf * icc_2_1;
    let v = (kf - 1.0) * (nf - 1.0) * (kf * icc_2_1 * fc + common).powi(2)
        / ((nf - 1.0) * kf * kf * icc_2_1 * icc_2_1 * fc * fc + common * common);
    let (f2_hi, f2_lo) = (upper_f(df_rows, v)?, upper_f(v, df_rows)?);
    let spread = kf * msc + (kf * nf - kf - nf) * mse;
    let ci95_2_1 = Interval {
        lo: nf * (msr - f2_hi * mse) / (f2_hi * spread + nf * msr),
        hi: nf * (f2_lo * msr - mse) / (spread + nf * f2_lo * msr),
    };
    Ok(Icc {
        icc_2_1,
        icc_3_1,
        ci95_2_1,
        ci95_3_1,
    })
}
