//! The mappings compared across subjects: per measure the mean ± standard
//! error over subjects of each mapping, and the paper's two-way ANOVA
//! without replication (mapping fixed, subject random) with Tukey-Kramer
//! pairs ([`crate::eval::stats`]), in the measure's own unit.

use std::collections::BTreeMap;

use serde::Serialize;

use super::score::BlockScore;
use crate::eval::stats::{self, Anova, StatsError};
use crate::fit::{Model, PerModel};

/// A measure the mappings are compared on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Measure {
    Throughput,
    MovementTime,
    ErrorRate,
    PathEfficiency,
}

impl Measure {
    pub const ALL: [Measure; 4] = [
        Measure::Throughput,
        Measure::MovementTime,
        Measure::ErrorRate,
        Measure::PathEfficiency,
    ];

    /// The key in the JSON, as in [`BlockScore`].
    pub fn name(self) -> &'static str {
        match self {
            Measure::Throughput => "throughput_bps",
            Measure::MovementTime => "movement_time_s",
            Measure::ErrorRate => "error_rate",
            Measure::PathEfficiency => "path_efficiency",
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            Measure::Throughput => "bit/s",
            Measure::MovementTime => "s",
            Measure::ErrorRate | Measure::PathEfficiency => "",
        }
    }

    /// Whether more is better (throughput, path efficiency).
    pub fn higher_is_better(self) -> bool {
        matches!(self, Measure::Throughput | Measure::PathEfficiency)
    }

    pub fn of(self, score: &BlockScore) -> f64 {
        match self {
            Measure::Throughput => score.throughput_bps,
            Measure::MovementTime => score.movement_time_s,
            Measure::ErrorRate => score.error_rate,
            Measure::PathEfficiency => score.path_efficiency,
        }
    }
}

/// Mean and standard error (SD/√n, n − 1) over subjects.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MeanSe {
    pub mean: f64,
    pub se: f64,
}

impl MeanSe {
    pub fn of(values: &[f64]) -> Self {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let se = if values.len() < 2 {
            f64::NAN
        } else {
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() / n.sqrt()
        };
        Self { mean, se }
    }
}

/// The ANOVA of one measure, as `validate` reports it, in the measure's
/// unit (the pairs' `diff` is `mean_a − mean_b` in it).
#[derive(Clone, Debug, PartialEq)]
pub struct MeasureAnova {
    pub anova: Anova,
    pub unit: &'static str,
}

impl Serialize for MeasureAnova {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        /// A pair with its difference named by the measure's unit, not metres.
        #[derive(Serialize)]
        struct Pair {
            a: Model,
            b: Model,
            diff: f64,
            q: f64,
            p: f64,
            significant: bool,
        }
        let a = &self.anova;
        let pairs: Vec<Pair> = a
            .tukey
            .iter()
            .map(|t| Pair {
                a: t.a,
                b: t.b,
                diff: t.diff_m,
                q: t.q,
                p: t.p,
                significant: t.significant,
            })
            .collect();
        let mut out = serializer.serialize_struct("MeasureAnova", 8)?;
        out.serialize_field("F", &a.f)?;
        out.serialize_field("df_model", &a.df_model)?;
        out.serialize_field("df_error", &a.df_error)?;
        out.serialize_field("p", &a.p)?;
        out.serialize_field("eta_squared", &a.eta_squared)?;
        out.serialize_field("partial_eta_squared", &a.partial_eta_squared)?;
        out.serialize_field("unit", self.unit)?;
        out.serialize_field("tukey", &pairs)?;
        out.end()
    }
}

/// A measure's ANOVA, or why it cannot be run.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Comparison {
    Ran(MeasureAnova),
    Skipped { skipped: String },
}

/// The measure's ANOVA over `table[subject][model]`.
pub fn compare(measure: Measure, table: &[PerModel<f64>]) -> Comparison {
    let first = table.first().map(|row| row.0[0]);
    if table.len() >= 2
        && table
            .iter()
            .all(|row| row.values().all(|v| Some(*v) == first))
    {
        return Comparison::Skipped {
            skipped: format!("every {} is the same: nothing to compare", measure.name()),
        };
    }
    match stats::anova_two_way(table) {
        Ok(anova) => Comparison::Ran(MeasureAnova {
            anova,
            unit: measure.unit(),
        }),
        Err(StatsError::TooSmall { subjects }) => Comparison::Skipped {
            skipped: format!("the ANOVA needs at least 2 subjects, the task ran {subjects}"),
        },
        Err(StatsError::NonFinite) => Comparison::Skipped {
            skipped: format!("a subject's {} is not finite", measure.name()),
        },
    }
}

/// Every measure compared over `scores[subject][model]` (all four mappings
/// per subject); with fewer mappings each measure says why it was skipped.
pub fn compare_all(
    scores: &BTreeMap<String, BTreeMap<Model, BlockScore>>,
) -> BTreeMap<&'static str, Comparison> {
    let full: Option<Vec<PerModel<&BlockScore>>> = scores
        .values()
        .map(|per| {
            PerModel::from_fn(|m| per.get(&m).ok_or(()))
                .transpose()
                .ok()
        })
        .collect();
    Measure::ALL
        .into_iter()
        .map(|measure| {
            let comparison = match &full {
                Some(rows) => {
                    let table: Vec<PerModel<f64>> =
                        rows.iter().map(|r| r.map(|s| measure.of(s))).collect();
                    compare(measure, &table)
                }
                None => Comparison::Skipped {
                    skipped: "the ANOVA compares all four mappings: run with --model all"
                        .to_owned(),
                },
            };
            (measure.name(), comparison)
        })
        .collect()
}

/// Per measure and mapping, the mean ± s.e. over subjects.
pub fn summarise(
    scores: &BTreeMap<String, BTreeMap<Model, BlockScore>>,
) -> BTreeMap<&'static str, BTreeMap<&'static str, MeanSe>> {
    Measure::ALL
        .into_iter()
        .map(|measure| {
            let per_model = Model::ALL
                .into_iter()
                .filter_map(|model| {
                    let values: Vec<f64> = scores
                        .values()
                        .filter_map(|per| per.get(&model).map(|s| measure.of(s)))
                        .collect();
                    (!values.is_empty()).then(|| (model.name(), MeanSe::of(&values)))
                })
                .collect();
            (measure.name(), per_model)
        })
        .collect()
}
