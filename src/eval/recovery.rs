//! Ground-truth recovery: how far each fitted mapping is from a
//! subject's true warp — the RMS distance, in mm, over the lattice points of
//! the [`TrueWarp`] that lie within the bounding box of the subject's human
//! data (outside it every model only extrapolates).

use std::collections::BTreeMap;

use crate::fit::spatial::Mapping3;
use crate::fit::{Mapping, PerModel, Point, Point3, Spatial};
use crate::study::{Study, Subject};
use crate::truth::{TrueWarp, TrueWarp3, TrueWarps, TrueWarps3};

use super::protocol::{StudyStats, ValidationError};
use super::space::EvalSpace;
use super::warps::fit_subject;

/// `recovery_mm[subject][model]`, for the subjects `truth` knows.
pub fn recovery_mm(
    study: &Study,
    stats: &StudyStats,
    truth: &TrueWarps,
    allow_reflection: bool,
) -> Result<BTreeMap<String, PerModel<f64>>, ValidationError> {
    recovery_with(study, stats, truth, allow_reflection, |subject, warp| {
        let inside = lattice_inside(subject, warp);
        (!inside.is_empty()).then_some(move |m: &Mapping| rms_mm(|h| m.apply(h), &inside))
    })
}

/// The recovery of every subject `truth` knows: `measure(subject, warp)` gives
/// the RMS of one fitted mapping, or `None` when no lattice point lies
/// within the subject's data (the subject is left out).
fn recovery_with<S: EvalSpace, W, F: Fn(&S::Mapping) -> f64>(
    study: &Study<S::Point>,
    stats: &StudyStats<S>,
    truth: &BTreeMap<String, W>,
    allow_reflection: bool,
    measure: impl Fn(&Subject<S::Point>, &W) -> Option<F>,
) -> Result<BTreeMap<String, PerModel<f64>>, ValidationError> {
    let mut out = BTreeMap::new();
    for (s, subject) in study.subjects.iter().enumerate() {
        let Some(true_warp) = truth.get(&subject.id) else {
            continue;
        };
        let Some(rms) = measure(subject, true_warp) else {
            continue;
        };
        let mappings =
            PerModel::from_fn(|model| fit_subject(study, stats, s, model, allow_reflection))
                .transpose()?;
        out.insert(subject.id.clone(), mappings.map(|m| rms(&m)));
    }
    Ok(out)
}

/// The lattice points (and their true images) inside the bounding box of the
/// subject's human data.
fn lattice_inside(subject: &Subject, true_warp: &TrueWarp) -> Vec<(Point, Point)> {
    let (mut lo, mut hi) = (
        Point::new(f64::INFINITY, f64::INFINITY),
        Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for p in subject
        .recordings
        .iter()
        .flat_map(|r| r.prepared.pairs.as_ref().human_m.iter())
    {
        lo = Point::new(lo.x.min(p.x), lo.y.min(p.y));
        hi = Point::new(hi.x.max(p.x), hi.y.max(p.y));
    }
    true_warp
        .human_m
        .iter()
        .zip(&true_warp.robot_m)
        .map(|(h, r)| (Point::new(h[0], h[1]), Point::new(r[0], r[1])))
        .filter(|(h, _)| (lo.x..=hi.x).contains(&h.x) && (lo.y..=hi.y).contains(&h.y))
        .collect()
}

/// `√(mean ‖f(h) − r‖²)` over the lattice points `inside`, mm (2-D or 3-D).
fn rms_mm<const D: usize>(
    apply: impl Fn(nalgebra::Point<f64, D>) -> nalgebra::Point<f64, D>,
    inside: &[(nalgebra::Point<f64, D>, nalgebra::Point<f64, D>)],
) -> f64 {
    let mean_square = inside
        .iter()
        .map(|(h, r)| (apply(*h) - r).norm_squared())
        .sum::<f64>()
        / inside.len() as f64;
    mean_square.sqrt() * 1000.0
}

/// [`recovery_mm`] in 3-D: the lattice points near the subject's human data
/// (within 5 cm of a sample, every 12th), distances in space.
pub fn recovery3_mm(
    study: &Study<Point3>,
    stats: &StudyStats<Spatial>,
    truth: &TrueWarps3,
    allow_reflection: bool,
) -> Result<BTreeMap<String, PerModel<f64>>, ValidationError> {
    recovery_with(study, stats, truth, allow_reflection, |subject, warp| {
        let inside = lattice_inside3(subject, warp);
        (!inside.is_empty()).then_some(move |m: &Mapping3| rms_mm(|h| m.apply(h), &inside))
    })
}

/// Lattice points this close to a human sample count as the subject's
/// workspace in 3-D, metres (the lattice pitch).
const NEAR_DATA_3D_M: f64 = 0.05;

/// The lattice points (and their true images) within [`NEAR_DATA_3D_M`] of
/// the subject's human data. In space a bounding box is mostly empty — the
/// 3-D study moves in three planes — so the box's rule would measure
/// extrapolation far from any sample.
fn lattice_inside3(subject: &Subject<Point3>, true_warp: &TrueWarp3) -> Vec<(Point3, Point3)> {
    // The samples on a grid of cells one radius wide: a point's neighbours
    // are in its cell's 27-cell block.
    let cell = |p: &Point3| p.coords.map(|v| (v / NEAR_DATA_3D_M).floor() as i64);
    let mut occupied: std::collections::HashMap<nalgebra::Vector3<i64>, Vec<Point3>> =
        std::collections::HashMap::new();
    for p in subject
        .recordings
        .iter()
        .flat_map(|r| r.prepared.pairs.as_ref().human_m.iter().step_by(12))
    {
        occupied.entry(cell(p)).or_default().push(*p);
    }
    let near = |h: &Point3| {
        let c = cell(h);
        (-1..=1).any(|dx| {
            (-1..=1).any(|dy| {
                (-1..=1).any(|dz| {
                    occupied
                        .get(&(c + nalgebra::Vector3::new(dx, dy, dz)))
                        .is_some_and(|ps| ps.iter().any(|p| (p - h).norm() <= NEAR_DATA_3D_M))
                })
            })
        })
    };
    true_warp
        .human_m
        .iter()
        .zip(&true_warp.robot_m)
        .map(|(h, r)| (Point3::from(*h), Point3::from(*r)))
        .filter(|(h, _)| near(h))
        .collect()
}
