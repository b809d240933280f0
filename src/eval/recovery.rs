//! Ground-truth recovery (issue 4): how far each fitted mapping is from a
//! simulated subject's true warp — the RMS distance, in mm, over the 5 cm
//! workspace lattice points of `truth.json` that lie within the bounding box
//! of the subject's human data (outside it every model only extrapolates).

use std::collections::BTreeMap;

use crate::fit::{self, Model, Point};
use crate::sim::Truth;
use crate::study::Study;

use super::tests::{StudyStats, ValidationError, options_for};

/// `recovery_mm[subject][model]`, for the subjects the truth knows.
pub fn recovery_mm(
    study: &Study,
    stats: &StudyStats,
    truth: &Truth,
    allow_reflection: bool,
) -> Result<BTreeMap<String, BTreeMap<&'static str, f64>>, ValidationError> {
    let mut out = BTreeMap::new();
    for (s, subject) in study.subjects.iter().enumerate() {
        let (Some(true_warp), Some(first)) =
            (truth.subjects.get(&subject.id), subject.recordings.first())
        else {
            continue;
        };
        let (mut lo, mut hi) = (
            Point::new(f64::INFINITY, f64::INFINITY),
            Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for p in subject
            .recordings
            .iter()
            .flat_map(|r| r.prepared.pairs.human_m.iter())
        {
            lo = Point::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Point::new(hi.x.max(p.x), hi.y.max(p.y));
        }
        let inside: Vec<(Point, Point)> = true_warp
            .human_m
            .iter()
            .zip(&true_warp.robot_m)
            .map(|(h, r)| (Point::new(h[0], h[1]), Point::new(r[0], r[1])))
            .filter(|(h, _)| (lo.x..=hi.x).contains(&h.x) && (lo.y..=hi.y).contains(&h.y))
            .collect();
        if inside.is_empty() {
            continue;
        }
        let options = options_for(first, allow_reflection).map_err(|error| ValidationError {
            test: 0,
            recording: first.name.clone(),
            model: Model::Traditional,
            error,
        })?;
        let mut per_model = BTreeMap::new();
        for model in Model::ALL {
            let mapping =
                fit::fit(model, &stats.subjects[s], &options).map_err(|error| ValidationError {
                    test: 0,
                    recording: subject.id.clone(),
                    model,
                    error,
                })?;
            let mean_square = inside
                .iter()
                .map(|(h, r)| (mapping.apply(*h) - r).norm_squared())
                .sum::<f64>()
                / inside.len() as f64;
            per_model.insert(model.name(), mean_square.sqrt() * 1000.0);
        }
        out.insert(subject.id.clone(), per_model);
    }
    Ok(out)
}
