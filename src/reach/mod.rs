//! How much of what each subject did the robot can reach: for each subject
//! and model, the share of the subject's recorded hand positions whose
//! mapped target the arm reaches (inverse kinematics within 1 mm, inside
//! every joint limit), and how far outside the rest lie. Pure: a study, its
//! subjects' mappings and a robot's [`ReachCheck`] in, a table out.
//!
//! The hand positions are each recording's trimmed pairs at 10 Hz (every
//! 12th 120 Hz sample), mapped by the subject's own mapping (fitted to all
//! of its recordings, as the warps are), checked in order along each
//! recording so that each check is warm-started from the last. A target
//! past a hard bound of the reach ([`ReachCheck::beyond_bound_m`]: a chain's
//! link lengths) is out without a solve; of those only the one farthest past
//! the bound is solved, for the farthest distance outside.

pub mod region;
pub mod study_reach;
pub mod within;

use rayon::prelude::*;
use serde::ser::{SerializeMap, Serializer};

use crate::fit::{Model, PerModel, Space};
use crate::robot::reach_check::{Outside, ReachCheck};
use crate::study::Study;

/// Every how many 120 Hz samples a hand position is checked.
pub const STRIDE_SAMPLES: usize = 12;
/// The rate the positions are checked at, Hz.
pub const RATE_HZ: f64 = 120.0 / STRIDE_SAMPLES as f64;

/// The hand positions of a recording a reach check takes, in order: every
/// [`STRIDE_SAMPLES`]-th of its 120 Hz samples.
pub fn checked_positions<P: Copy>(human_m: &[P]) -> Vec<P> {
    human_m.iter().step_by(STRIDE_SAMPLES).copied().collect()
}

/// One subject under one model.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SubjectReach {
    /// Reached over checked, in [0, 1].
    pub share: f64,
    pub reached: usize,
    pub checked: usize,
    /// The largest distance of an unreached target from the nearest tip
    /// position found, metres (0 when every target is reached).
    pub farthest_outside_m: f64,
    /// The limit in the way of that farthest target.
    pub farthest_limit: Option<String>,
}

/// The reach table: the robot, and each model's subjects.
#[derive(Clone, Debug, PartialEq)]
pub struct ReachTable {
    pub robot: String,
    pub rate_hz: f64,
    /// Subject ids, in the study's order.
    pub subjects: Vec<String>,
    /// Per model, per subject (`None`: its recordings do not determine the model).
    pub by_model: PerModel<Vec<Option<SubjectReach>>>,
}

impl serde::Serialize for ReachTable {
    /// `{"robot": …, "rate_hz": 10, "by_model": {"<model>": {"<subject>": {…}}}}`,
    /// models and subjects in order.
    fn serialize<Z: Serializer>(&self, serializer: Z) -> Result<Z::Ok, Z::Error> {
        struct Subjects<'a>(&'a [String], &'a [Option<SubjectReach>]);
        impl serde::Serialize for Subjects<'_> {
            fn serialize<Z: Serializer>(&self, serializer: Z) -> Result<Z::Ok, Z::Error> {
                serializer.collect_map(self.0.iter().zip(self.1))
            }
        }
        struct Models<'a>(&'a ReachTable);
        impl serde::Serialize for Models<'_> {
            fn serialize<Z: Serializer>(&self, serializer: Z) -> Result<Z::Ok, Z::Error> {
                serializer.collect_map(
                    self.0
                        .by_model
                        .iter()
                        .map(|(model, rows)| (model.name(), Subjects(&self.0.subjects, rows))),
                )
            }
        }
        let mut map = serializer.serialize_map(Some(3))?;
        map.serialize_entry("robot", &self.robot)?;
        map.serialize_entry("rate_hz", &self.rate_hz)?;
        map.serialize_entry("by_model", &Models(self))?;
        map.end()
    }
}

/// The reach of each subject's own mappings (`mappings[s]`, `None` for a
/// subject without them) on `robot`; subjects × models in parallel.
pub fn reach_table<S: Space>(
    study: &Study<S::Point>,
    mappings: &[Option<PerModel<S::Mapping>>],
    robot: &dyn ReachCheck<S::Point>,
) -> ReachTable {
    reach_table_and_outside::<S>(study, mappings, robot).0
}

/// The mapped targets a subject's mapping of one model sends out of reach
/// (10 Hz, in recording order), study frame, metres.
#[derive(Clone, Debug, PartialEq)]
pub struct OutsideTargets<P> {
    pub subject: usize,
    pub model: Model,
    pub targets_m: Vec<P>,
}

/// [`reach_table`] and, per subject and model, the targets out of reach.
pub fn reach_table_and_outside<S: Space>(
    study: &Study<S::Point>,
    mappings: &[Option<PerModel<S::Mapping>>],
    robot: &dyn ReachCheck<S::Point>,
) -> (ReachTable, Vec<OutsideTargets<S::Point>>) {
    let cells: Vec<(usize, Model)> = (0..study.subjects.len())
        .flat_map(|s| Model::ALL.map(|m| (s, m)))
        .collect();
    let (results, outside): (Vec<_>, Vec<_>) = cells
        .par_iter()
        .map(|&(s, model)| {
            let Some(mapping) = mappings
                .get(s)
                .and_then(Option::as_ref)
                .and_then(|four| four.iter().find(|(m, _)| *m == model))
                .map(|(_, mapping)| mapping)
            else {
                return (None, None);
            };
            let (reach, targets_m) = subject_reach::<S>(study, s, mapping, robot);
            (
                Some(reach),
                Some(OutsideTargets {
                    subject: s,
                    model,
                    targets_m,
                }),
            )
        })
        .unzip();
    let by_model = PerModel::from_fn(|model| {
        cells
            .iter()
            .zip(&results)
            .filter(|((_, m), _)| *m == model)
            .map(|(_, r)| r.clone())
            .collect()
    });
    let table = ReachTable {
        robot: robot.robot_name(),
        rate_hz: RATE_HZ,
        subjects: study.subjects.iter().map(|s| s.id.clone()).collect(),
        by_model,
    };
    (table, outside.into_iter().flatten().collect())
}

/// One subject's positions through one mapping, checked along each
/// recording; and the targets out of reach.
fn subject_reach<S: Space>(
    study: &Study<S::Point>,
    s: usize,
    mapping: &S::Mapping,
    robot: &dyn ReachCheck<S::Point>,
) -> (SubjectReach, Vec<S::Point>) {
    let (mut reached, mut checked) = (0, 0);
    let mut outside_m = Vec::new();
    let mut farthest: Option<(f64, String)> = None;
    let mut keep = |outside: Outside| {
        if farthest
            .as_ref()
            .is_none_or(|(d, _)| outside.distance_m > *d)
        {
            farthest = Some((outside.distance_m, outside.limit));
        }
    };
    // The target farthest past the robot's hard bound, with the joints
    // its path had reached there: solved once, at the end.
    let mut beyond: Option<(f64, S::Point, Vec<f64>)> = None;
    for recording in &study.subjects[s].recordings {
        let pairs = recording.prepared.pairs.as_ref();
        let mut warm = robot.start();
        for human in checked_positions(pairs.human_m) {
            checked += 1;
            let target = S::apply(mapping, human);
            if let Some(excess_m) = robot.beyond_bound_m(target) {
                outside_m.push(target);
                if beyond.as_ref().is_none_or(|(e, _, _)| excess_m > *e) {
                    beyond = Some((excess_m, target, warm.clone()));
                }
                continue;
            }
            match robot.outside(target, &mut warm) {
                None => reached += 1,
                Some(outside) => {
                    outside_m.push(target);
                    keep(outside);
                }
            }
        }
    }
    if let Some((_, target, mut warm)) = beyond
        && let Some(outside) = robot.outside(target, &mut warm)
    {
        keep(outside);
    }
    let reach = SubjectReach {
        share: if checked == 0 {
            0.0
        } else {
            reached as f64 / checked as f64
        },
        reached,
        checked,
        farthest_outside_m: farthest.as_ref().map_or(0.0, |(d, _)| *d),
        farthest_limit: farthest.map(|(_, limit)| limit),
    };
    (reach, outside_m)
}

/// The table as text: a row a subject, a column a model: the share reached
/// and, where some is not, how far outside the farthest lies.
pub fn reach_text(table: &ReachTable) -> String {
    let mut out = format!(
        "Reach of {}: the share of each subject's hand positions ({:.0} Hz) whose mapped target the arm reaches, and the farthest outside\n",
        table.robot, table.rate_hz
    );
    out.push_str(&format!("{:<8}", "subject"));
    for model in Model::ALL {
        out.push_str(&format!(" {:>22}", model.name()));
    }
    out.push('\n');
    for (s, subject) in table.subjects.iter().enumerate() {
        out.push_str(&format!("{subject:<8}"));
        for (_, rows) in table.by_model.iter() {
            let cell = match rows.get(s).and_then(Option::as_ref) {
                None => "—".to_owned(),
                Some(r) if r.reached == r.checked => format!("{:.1} %", 100.0 * r.share),
                Some(r) => format!(
                    "{:.1} % ({:.0} mm)",
                    100.0 * r.share,
                    r.farthest_outside_m * 1e3
                ),
            };
            out.push_str(&format!(" {cell:>22}"));
        }
        out.push('\n');
    }
    out
}
