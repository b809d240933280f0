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

use crate::fit::{Model, PerModel};
use statrs::distribution::{ContinuousCDF, FisherSnedecor};
use statrs::function::erf::erfc;
use statrs::function::gamma::ln_gamma;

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
    // The pairs' p-values (a quadrature each, the slow part) in parallel.
    let pairs: Vec<(Model, Model)> = Model::ALL
        .into_iter()
        .enumerate()
        .flat_map(|(i, a)| Model::ALL.into_iter().skip(i + 1).map(move |b| (a, b)))
        .collect();
    let tukey = {
        use rayon::prelude::*;
        pairs
            .par_iter()
            .map(|&(a, b)| {
                let diff_m = model_means[a] - model_means[b];
                let q = diff_m.abs() / (ms_error / nf).sqrt();
                let p = studentized_range_survival(q, k as f64, df_error as f64);
                TukeyPair {
                    a,
                    b,
                    diff_m,
                    q,
                    p,
                    significant: p < ALPHA,
                }
            })
            .collect()
    };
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

/// `P(Q > q)` for the studentized range of `k` means with `df` degrees of freedom.
pub fn studentized_range_survival(q: f64, k: f64, df: f64) -> f64 {
    (1.0 - studentized_range_cdf(q, k, df)).clamp(0.0, 1.0)
}

/// Standard normal distribution function.
fn pnorm(x: f64) -> f64 {
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

/// Probability that the range of `cc` standard normals is below `w`
/// (Copenhaver & Holland 1988; the `wprob` of R's `ptukey`), one range.
/// The Gauss-Legendre nodes and weights are kept to the digits published.
#[allow(clippy::excessive_precision)]
fn wprob(w: f64, cc: f64) -> f64 {
    const NLEG: usize = 12;
    const IHALF: usize = 6;
    const C1: f64 = -30.0;
    const C3: f64 = 60.0;
    const BB: f64 = 8.0;
    const WLAR: f64 = 3.0;
    const WINCR1: f64 = 2.0;
    const WINCR2: f64 = 3.0;
    const XLEG: [f64; IHALF] = [
        0.981560634246719250690549090149,
        0.904117256370474856678465866119,
        0.769902674194304687036893833213,
        0.587317954286617447296702418941,
        0.367831498998180193752691536644,
        0.125233408511468915472441369464,
    ];
    const ALEG: [f64; IHALF] = [
        0.047175336386511827194615961485,
        0.106939325995318430960254718194,
        0.160078328543346226334652529543,
        0.203167426723065921749064455810,
        0.233492536538354808760849898925,
        0.249147045813402785000562436043,
    ];
    let qsqz = w * 0.5;
    if qsqz >= BB {
        return 1.0;
    }
    // (2Φ(w/2) − 1)^cc: the first term of Hartley's form of the integral.
    let mut pr_w = 2.0 * pnorm(qsqz) - 1.0;
    pr_w = if pr_w >= 1.0 { 1.0 } else { pr_w.powf(cc) };
    let wincr = if w > WLAR { WINCR1 } else { WINCR2 };
    let mut blb = qsqz;
    let binc = (BB - qsqz) / wincr;
    let mut bub = blb + binc;
    let mut einsum = 0.0;
    let cc1 = cc - 1.0;
    let mut wi = 1.0;
    while wi <= wincr {
        let mut elsum = 0.0;
        let a = 0.5 * (bub + blb);
        let b = 0.5 * (bub - blb);
        for jj in 1..=NLEG {
            let (j, xx) = if IHALF < jj {
                (NLEG - jj + 1, XLEG[NLEG - jj])
            } else {
                (jj, -XLEG[jj - 1])
            };
            let ac = a + b * xx;
            let qexpo = ac * ac;
            if qexpo > C3 {
                break;
            }
            let pplus = 2.0 * pnorm(ac);
            let pminus = 2.0 * pnorm(ac - w);
            let rinsum = pplus * 0.5 - pminus * 0.5;
            if rinsum >= (C1 / cc1).exp() {
                elsum += ALEG[j - 1] * (-(0.5 * qexpo)).exp() * rinsum.powf(cc1);
            }
        }
        elsum *= 2.0 * b * cc / (2.0 * std::f64::consts::PI).sqrt();
        einsum += elsum;
        blb = bub;
        bub += binc;
        wi += 1.0;
    }
    pr_w += einsum;
    if pr_w <= C1.exp() {
        return 0.0;
    }
    pr_w.min(1.0)
}

/// Distribution function of the studentized range `Q_{k, df}` at `q`
/// (Copenhaver & Holland 1988, as in R's `ptukey` with one range):
/// Gauss-Legendre quadrature of `wprob(q·√(x/2))` against the density of
/// the scale `√(χ²_df/df)`.
#[allow(clippy::excessive_precision)]
pub fn studentized_range_cdf(q: f64, k: f64, df: f64) -> f64 {
    const NLEGQ: usize = 16;
    const IHALFQ: usize = 8;
    const EPS1: f64 = -30.0;
    const EPS2: f64 = 1.0e-14;
    const DHAF: f64 = 100.0;
    const DQUAR: f64 = 800.0;
    const DEIGH: f64 = 5000.0;
    const DLARG: f64 = 25000.0;
    const XLEGQ: [f64; IHALFQ] = [
        0.989400934991649932596154173450,
        0.944575023073232576077988415535,
        0.865631202387831743880467897712,
        0.755404408355003033895101194847,
        0.617876244402643748446671764049,
        0.458016777657227386342419442984,
        0.281603550779258913230460501460,
        0.950125098376374401853193354250e-1,
    ];
    const ALEGQ: [f64; IHALFQ] = [
        0.271524594117540948517805724560e-1,
        0.622535239386478928628438369944e-1,
        0.951585116824927848099251076022e-1,
        0.124628971255533872052476282192,
        0.149595988816576732081501730547,
        0.169156519395002538189312079030,
        0.182603415044923588866763667969,
        0.189450610455068496285396723208,
    ];
    if q.is_nan() || df.is_nan() || k.is_nan() || df < 2.0 || k < 2.0 {
        return f64::NAN;
    }
    if q <= 0.0 {
        return 0.0;
    }
    if q.is_infinite() {
        return 1.0;
    }
    if df > DLARG {
        return wprob(q, k);
    }
    let f2 = df * 0.5;
    let mut f2lf = f2 * df.ln() - df * std::f64::consts::LN_2 - ln_gamma(f2);
    let f21 = f2 - 1.0;
    let ff4 = df * 0.25;
    // R uses intervals of 1, 0.5, 0.25, 0.125; a quarter of those keeps
    // small-df, large-q tails (p ~ 1e-4) accurate to ~1e-9 relative.
    let ulen: f64 = 0.25
        * if df <= DHAF {
            1.0
        } else if df <= DQUAR {
            0.5
        } else if df <= DEIGH {
            0.25
        } else {
            0.125
        };
    f2lf += ulen.ln();
    let mut ans = 0.0;
    for i in 1..=800 {
        let mut otsum = 0.0;
        let twa1 = (2 * i - 1) as f64 * ulen;
        for jj in 1..=NLEGQ {
            let (j, upper) = if IHALFQ < jj {
                (jj - IHALFQ - 1, true)
            } else {
                (jj - 1, false)
            };
            let x = XLEGQ[j] * ulen;
            let t1 = if upper {
                f2lf + f21 * (twa1 + x).ln() - (x + twa1) * ff4
            } else {
                f2lf + f21 * (twa1 - x).ln() + (x - twa1) * ff4
            };
            // exp(t1) < 9e-14: no contribution.
            if t1 >= EPS1 {
                let qsqz = if upper {
                    q * ((x + twa1) * 0.5).sqrt()
                } else {
                    q * ((twa1 - x) * 0.5).sqrt()
                };
                otsum += wprob(qsqz, k) * ALEGQ[j] * t1.exp();
            }
        }
        // Stop once an interval adds < 1e-14, after at least 1/ulen intervals.
        if i as f64 * ulen >= 1.0 && otsum <= EPS2 {
            break;
        }
        ans += otsum;
    }
    ans.min(1.0)
}
