//! Test–retest across the two viewings (docs/uncertainty.md): each
//! subject's four mappings fitted separately on its viewing-1 and viewing-2
//! recordings, and per model parameter the ICC(2,1) and ICC(3,1) of the
//! subjects × viewings table ([`super::icc`]).

use std::collections::BTreeMap;

use serde::Serialize;
use serde::ser::{SerializeMap, Serializer};

use super::icc::{Icc, icc};
use super::protocol::options_for;
use super::space::EvalSpace;
use super::uncertainty::is_fitted_parameter;
use crate::fit::interval::unwrap_angle_rad;
use crate::fit::{FitError, FitStats, Model, PerModel};
use crate::study::{Recording, Study, Subject};

/// Why the test–retest cannot run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RetestError {
    #[error(
        "the test-retest compares two viewings; the study has {} ({})",
        viewings.len(),
        viewings.join(", ")
    )]
    Viewings { viewings: Vec<String> },
    #[error(
        "the test-retest needs at least 2 subjects with both viewings, got {got}{}",
        if left_out.is_empty() { String::new() } else { format!(" ({})", left_out.join("; ")) }
    )]
    TooFewSubjects { got: usize, left_out: Vec<String> },
    #[error("recording {recording}: {error}")]
    Fit { recording: String, error: FitError },
}

/// One parameter across subjects and viewings: its ICCs and each
/// subject's value in viewing 1 and viewing 2.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParameterRetest {
    #[serde(skip)]
    pub name: &'static str,
    #[serde(flatten)]
    pub icc: Icc,
    pub by_subject: BTreeMap<String, [f64; 2]>,
}

/// A model's parameters' retests, in the parameters' order; serialised as
/// `{"<parameter>": {…}, …}`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelRetest(pub Vec<ParameterRetest>);

impl Serialize for ModelRetest {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for p in &self.0 {
            map.serialize_entry(p.name, p)?;
        }
        map.end()
    }
}

/// The test–retest of a study.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Retest {
    /// The two viewings compared, as the sessions name them.
    pub viewings: [String; 2],
    /// `[model][parameter]`.
    pub retest: PerModel<ModelRetest>,
    /// Subjects (or a subject's model) left out, and why.
    pub left_out: Vec<String>,
}

/// A subject's statistics in each of the two viewings, or why it has none.
fn viewing_stats<S: EvalSpace>(
    subject: &Subject<S::Point>,
    viewings: &[String; 2],
    segment_samples: usize,
) -> Result<Result<[FitStats<S>; 2], String>, RetestError> {
    let mut stats = [FitStats::<S>::default(), FitStats::<S>::default()];
    let mut seen = [false, false];
    for recording in &subject.recordings {
        let Some(v) = viewings.iter().position(|v| *v == recording.meta.viewing) else {
            continue;
        };
        stats[v] += FitStats::<S>::from_pairs(recording.prepared.pairs.as_ref(), segment_samples)
            .map_err(|error| RetestError::Fit {
            recording: recording.name.clone(),
            error,
        })?;
        seen[v] = true;
    }
    if let Some(missing) = seen.iter().position(|s| !s) {
        return Ok(Err(format!(
            "subject {} has no recording of viewing {}",
            subject.id, viewings[missing]
        )));
    }
    Ok(Ok(stats))
}

/// Fits every subject's four models on each viewing and computes the ICCs
/// per model parameter over the subjects that have both viewings (and
/// whose model both viewings determine).
pub fn retest<S: EvalSpace>(
    study: &Study<S::Point>,
    segment_samples: usize,
    allow_reflection: bool,
) -> Result<Retest, RetestError> {
    let viewings: Vec<String> = study
        .recordings()
        .map(|r: &Recording<S::Point>| r.meta.viewing.clone())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let [first, second] = viewings.as_slice() else {
        return Err(RetestError::Viewings { viewings });
    };
    let viewings = [first.clone(), second.clone()];
    let mut left_out = Vec::new();
    // [model] → (subject, [viewing 1, viewing 2] mappings)
    let mut fitted: PerModel<Vec<(String, [S::Mapping; 2])>> = PerModel::default();
    let mut complete = 0;
    for subject in &study.subjects {
        let stats = match viewing_stats::<S>(subject, &viewings, segment_samples)? {
            Ok(stats) => stats,
            Err(why) => {
                left_out.push(why);
                continue;
            }
        };
        complete += 1;
        let Some(options) = subject
            .recordings
            .first()
            .and_then(|r| options_for(r, allow_reflection).ok())
        else {
            left_out.push(format!("subject {}: no arm lengths", subject.id));
            continue;
        };
        for model in Model::ALL {
            let fit = |v: usize| S::fit(model, &stats[v], &options);
            match (fit(0), fit(1)) {
                (Ok(a), Ok(b)) => fitted[model].push((subject.id.clone(), [a, b])),
                (Err(e), _) | (_, Err(e)) => left_out.push(format!(
                    "subject {}, {} mapping: {e}",
                    subject.id,
                    model.label()
                )),
            }
        }
    }
    if complete < 2 {
        return Err(RetestError::TooFewSubjects {
            got: complete,
            left_out,
        });
    }
    let retest = PerModel::from_fn(|model| {
        let pairs = &fitted[model];
        let Some((_, [reference, _])) = pairs.first() else {
            return ModelRetest::default();
        };
        let names = S::parameters(reference);
        let values: Vec<[Vec<crate::fit::Parameter>; 2]> = pairs
            .iter()
            .map(|(_, [a, b])| [S::parameters(a), S::parameters(b)])
            .collect();
        ModelRetest(
            names
                .iter()
                .enumerate()
                .filter(|(_, p)| is_fitted_parameter(model, p.name))
                .filter_map(|(i, p)| {
                    let rows: Vec<[f64; 2]> = values
                        .iter()
                        .map(|[a, b]| {
                            let (v1, v2) = (a[i].value, b[i].value);
                            if p.name.starts_with("theta") && p.unit == "rad" {
                                (v1, unwrap_angle_rad(v2, v1))
                            } else {
                                (v1, v2)
                            }
                        })
                        .map(|(v1, v2)| [v1, v2])
                        .collect();
                    let table: Vec<Vec<f64>> = rows.iter().map(|r| r.to_vec()).collect();
                    let icc = icc(&table).ok()?;
                    Some(ParameterRetest {
                        name: p.name,
                        icc,
                        by_subject: pairs.iter().map(|(id, _)| id.clone()).zip(rows).collect(),
                    })
                })
                .collect(),
        )
    });
    Ok(Retest {
        viewings,
        retest,
        left_out,
    })
}

/// The retest as a table: per model, a row per parameter with both ICCs and their intervals.
pub fn retest_text(retest: &Retest) -> String {
    let mut out = format!(
        "Test-retest: each subject's mappings fitted on viewing {} and on viewing {} alone; \
         ICC over subjects, 95 % intervals in brackets.\n",
        retest.viewings[0], retest.viewings[1]
    );
    for (model, parameters) in retest.retest.iter() {
        if parameters.0.is_empty() {
            continue;
        }
        let subjects = parameters.0.first().map_or(0, |p| p.by_subject.len());
        out.push_str(&format!("\n{} ({subjects} subjects)\n", model.label()));
        out.push_str(&format!(
            "  {:<22} {:>8} {:<16} {:>8} {:<16}\n",
            "parameter", "ICC(2,1)", "95 % interval", "ICC(3,1)", "95 % interval"
        ));
        for p in &parameters.0 {
            let i = &p.icc;
            out.push_str(&format!(
                "  {:<22} {:>8.3} [{:>6.3}, {:>6.3}] {:>8.3} [{:>6.3}, {:>6.3}]\n",
                p.name,
                i.icc_2_1,
                i.ci95_2_1.lo,
                i.ci95_2_1.hi,
                i.icc_3_1,
                i.ci95_3_1.lo,
                i.ci95_3_1.hi
            ));
        }
    }
    for why in &retest.left_out {
        out.push_str(&format!("\nLeft out: {why}."));
    }
    if !retest.left_out.is_empty() {
        out.push('\n');
    }
    out
}
