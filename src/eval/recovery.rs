//! Ground-truth recovery: how far each fitted mapping is from a
//! subject's true warp — the RMS distance, in mm, over the lattice points of
//! the [`TrueWarp`] in the subject's workspace (outside it every model only
//! extrapolates).

use std::collections::BTreeMap;

use crate::fit::{PerModel, Point, Point3};
use crate::study::{Study, Subject};
use crate::truth::{TrueWarp, TrueWarps};

use super::protocol::{StudyStats, ValidationError};
use super::space::EvalSpace;
use super::warps::fit_subject;

/// `recovery_mm[subject][model]`, for the subjects `truth` knows: the RMS
/// distance of each fitted mapping from the true warp over the lattice points
/// in the subject's workspace ([`EvalSpace::lattice_inside`]); a subject
/// with no lattice point there is left out.
pub fn recovery_mm<S: EvalSpace>(
    study: &Study<S::Point>,
    stats: &StudyStats<S>,
    truth: &TrueWarps<S::Point>,
    allow_reflection: bool,
) -> Result<BTreeMap<String, PerModel<f64>>, ValidationError> {
    let mut out = BTreeMap::new();
    for (s, subject) in study.subjects.iter().enumerate() {
        let Some(true_warp) = truth.get(&subject.id) else {
            continue;
        };
        let inside = S::lattice_inside(subject, true_warp);
        if inside.is_empty() {
            continue;
        }
        let mappings =
            PerModel::from_fn(|model| fit_subject(study, stats, s, model, allow_reflection))
                .transpose()?;
        out.insert(
            subject.id.clone(),
            mappings.map(|m| rms_mm::<S>(&m, &inside)),
        );
    }
    Ok(out)
}

/// The lattice points (and their true images) inside the bounding box of the
/// subject's human data: the planar workspace.
pub(super) fn lattice_inside(subject: &Subject, true_warp: &TrueWarp) -> Vec<(Point, Point)> {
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
        .point_pairs()
        .filter(|(h, _)| (lo.x..=hi.x).contains(&h.x) && (lo.y..=hi.y).contains(&h.y))
        .collect()
}

/// `√(mean ‖f(h) − r‖²)` over the lattice points `inside`, mm.
fn rms_mm<S: EvalSpace>(mapping: &S::Mapping, inside: &[(S::Point, S::Point)]) -> f64 {
    let mean_square = inside
        .iter()
        .map(|&(h, r)| S::squared_error_m2(mapping, h, r))
        .sum::<f64>()
        / inside.len() as f64;
    mean_square.sqrt() * 1000.0
}

/// Lattice points this close to a human sample count as the subject's
/// workspace in 3-D, metres (the lattice pitch).
const NEAR_DATA_3D_M: f64 = 0.05;

/// The lattice points (and their true images) within [`NEAR_DATA_3D_M`] of
/// the subject's human data. In space a bounding box is mostly empty — the
/// 3-D study moves in three planes — so the box's rule would measure
/// extrapolation far from any sample.
pub(super) fn lattice_inside3(
    subject: &Subject<Point3>,
    true_warp: &TrueWarp<Point3>,
) -> Vec<(Point3, Point3)> {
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
    true_warp.point_pairs().filter(|(h, _)| near(h)).collect()
}
