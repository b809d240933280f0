//! The statistics of Section V: a two-way ANOVA without replication (model
//! fixed, subject random) and Tukey-Kramer pairwise comparisons.
//!
//! On an `n` subjects × `k` models table `x_sm`: `SS_model = n·Σ_m (x̄_m − x̄)²`,
//! `SS_subject = k·Σ_s (x̄_s − x̄)²`, `SS_total = Σ (x_sm − x̄)²`,
//! `SS_error = SS_total − SS_model − SS_subject`; `F = MS_model / MS_error`
//! with df `(k − 1, (k − 1)(n − 1))`; `η² = SS_model / SS_total`, partial
//! `η² = SS_model / (SS_model + SS_error)`. Tukey-Kramer:
//! `q = |x̄_a − x̄_b| / √(MS_error / n)`, `p = P(Q_{k, df_error} > q)`.

use serde::Serialize;

pub use crate::eval::studentized_range::{
    StudentizedRange, studentized_range_cdf, studentized_range_survival,
};
use crate::fit::{Model, PerModel};
use statrs::distribution::{ContinuousCDF, FisherSnedecor};

/// Significance level of the paper.
pub const ALPHA: f64 = 0.05;

/// A table that cannot be analysed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StatsError {
    #[error("the ANOVA needs at least 2 subjects, got {subjects}")]
    TooSmall { subjects: usize },
    #[error("the table has a non-finite entry")]
    NonFinite,
}

/// One pairwise Tukey-Kramer comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TukeyPair {
    pub a: Model,
    pub b: Model,
    /// `mean_a − mean_b`, metres.
    pub diff_m: f64,
    pub q: f64,
    pub p: f64,
    pub significant: bool,
}

/// The ANOVA of one test.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Anova {
    #[serde(rename = "F")]
    pub f: f64,
    pub df_model: usize,
    pub df_error: usize,
    pub p: f64,
    pub eta_squared: f64,
    pub partial_eta_squared: f64,
    pub tukey: Vec<TukeyPair>,
    /// Model means over subjects, metres (not in the JSON: the table shows them).
    #[serde(skip)]
    pub model_means_m: PerModel<f64>,
    #[serde(skip)]
    pub ms_error: f64,
}

/// The ANOVA and Tukey-Kramer tests of `table[subject][model]`; the pairs
/// in the paper's model order (`traditional`–`similarity` first).
pub fn anova_two_way(table: &[PerModel<f64>]) -> Result<Anova, StatsError> {
    let n = table.len();
    let k = Model::ALL.len();
    if n < 2 {
        return Err(StatsError::TooSmall { subjects: n });
    }
    if table.iter().any(|row| row.values().any(|v| !v.is_finite())) {
        return Err(StatsError::NonFinite);
    }
    let (nf, kf) = (n as f64, k as f64);
    let grand = table.iter().flat_map(PerModel::values).sum::<f64>() / (nf * kf);
    let model_means = PerModel::from_fn(|m| table.iter().map(|row| row[m]).sum::<f64>() / nf);
    let subject_means: Vec<f64> = table
        .iter()
        .map(|row| row.values().sum::<f64>() / kf)
        .collect();
    let ss_model = nf
        * model_means
            .values()
            .map(|m| (m - grand).powi(2))
            .sum::<f64>();
    let ss_subject = kf
        * subject_means
            .iter()
            .map(|s| (s - grand).powi(2))
            .sum::<f64>();
    let ss_total = table
        .iter()
        .flat_map(PerModel::values)
        .map(|v| (v - grand).powi(2))
        .sum::<f64>();
    let ss_error = (ss_total - ss_model - ss_subject).max(0.0);
    let (df_model, df_error) = (k - 1, (k - 1) * (n - 1));
    let ms_model = ss_model / df_model as f64;
    let ms_error = ss_error / df_error as f64;
    let f = ms_model / ms_error;
    let p = f_survival(f, df_model as f64, df_error as f64);
    // The pairs' p-values: one distribution, its grids shared by the pairs.
    let range = StudentizedRange::new(k as f64, df_error as f64);
    let pairs: Vec<(Model, Model, f64, f64)> = Model::ALL
        .into_iter()
        .enumerate()
        .flat_map(|(i, a)| Model::ALL.into_iter().skip(i + 1).map(move |b| (a, b)))
        .map(|(a, b)| {
            let diff_m = model_means[a] - model_means[b];
            (a, b, diff_m, diff_m.abs() / (ms_error / nf).sqrt())
        })
        .collect();
    let p_values = range.sf_each(&pairs.iter().map(|pair| pair.3).collect::<Vec<_>>());
    let tukey = pairs
        .into_iter()
        .zip(p_values)
        .map(|((a, b, diff_m, q), p)| TukeyPair {
            a,
            b,
            diff_m,
            q,
            p,
            significant: p < ALPHA,
        })
        .collect();
    Ok(Anova {
        f,
        df_model,
        df_error,
        p,
        eta_squared: ss_model / ss_total,
        partial_eta_squared: ss_model / (ss_model + ss_error),
        tukey,
        model_means_m: model_means,
        ms_error,
    })
}

/// Student's t quantile `t(p, df)` (NaN for `df ≤ 0`).
pub fn t_quantile(p: f64, df: f64) -> f64 {
    use statrs::distribution::StudentsT;
    StudentsT::new(0.0, 1.0, df).map_or(f64::NAN, |t| t.inverse_cdf(p))
}

/// The mean of `values` and its `level` t-interval, `x̄ ± t(1 − (1 − level)/2, n − 1)·s/√n`
/// (`s` the sample standard deviation); `None` below two values or when one is not finite.
pub fn t_interval(values: &[f64], level: f64) -> Option<(f64, crate::fit::interval::Interval)> {
    let n = values.len();
    if n < 2 || values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let nf = n as f64;
    let mean = values.iter().sum::<f64>() / nf;
    let sd = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (nf - 1.0)).sqrt();
    let t = t_quantile(1.0 - (1.0 - level) / 2.0, nf - 1.0);
    let half = t * sd / nf.sqrt();
    Some((
        mean,
        crate::fit::interval::Interval {
            lo: mean - half,
            hi: mean + half,
        },
    ))
}

/// `P(F > f)` for the F distribution with `(d1, d2)` degrees of freedom.
pub fn f_survival(f: f64, d1: f64, d2: f64) -> f64 {
    if f.is_nan() {
        return f64::NAN;
    }
    if f == f64::INFINITY {
        return 0.0;
    }
    FisherSnedecor::new(d1, d2).map_or(f64::NAN, |dist| dist.sf(f.max(0.0)))
}
