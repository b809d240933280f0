//! The largest scale that keeps a share of a person's workspace in the
//! robot's reach. A similarity `f(h) = c·R·h + γ` (or the traditional
//! `S·h + γ`) is shrunk about the image of the mean hand position `h̄`,
//!
//! `f_k(h) = f(h̄) + k·(f(h) − f(h̄))`, i.e. scale `k·c`, offset `k·γ + (1 − k)·f(h̄)`,
//!
//! so the mapped workspace keeps its centre and its shape. The share of the
//! hand positions whose `f_k(h)` the arm reaches is 1 at `k = 0` when it
//! reaches `f(h̄)`; `k ∈ (0, 1]` is found by bisection on that share (17
//! halvings: `k` to 1e-5), the largest found whose share holds. The share
//! need not fall monotonically with `k` (a ring of unreachable space near
//! the shoulder can be crossed), so the bisection's answer is a scale at
//! which the share holds, on the boundary it brackets, not always the
//! largest such scale.

use crate::fit::{Mapping, Point};
use crate::robot::reach_check::ReachCheck;

/// Halvings of the bisection on `k`.
pub const HALVINGS: usize = 17;

/// A mapping shrunk into reach.
#[derive(Clone, Debug, PartialEq)]
pub struct WithinReach {
    /// The shrunk mapping.
    pub mapping: Mapping,
    /// `k`, the shrunk scale over the fitted one, in [0, 1].
    pub scale_ratio: f64,
    /// The fitted mapping's scale, and the shrunk one's.
    pub fitted_scale: f64,
    pub scale: f64,
    /// The share the fitted mapping keeps in reach, and the shrunk one's.
    pub fitted_share: f64,
    pub share: f64,
    /// `f(h̄)`, the point the mapping is shrunk about, metres.
    pub anchor_m: Point,
    /// Hand positions checked per share.
    pub checked: usize,
}

/// Why no scale keeps the share.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum WithinReachError {
    #[error("the reach share must lie in (0, 1], not {0}")]
    BadShare(f64),
    #[error("no hand positions to check")]
    NoPositions,
    #[error(
        "only the similarity and the traditional mapping keep their shape when shrunk, not the {0}"
    )]
    Model(&'static str),
    #[error(
        "the mapped mean hand position ({:.3}, {:.3}) m is out of reach, so no scale keeps the workspace in reach: {limit}",
        anchor_m.x,
        anchor_m.y
    )]
    AnchorOutside { anchor_m: Point, limit: String },
}

/// `mapping` scaled by `k` about `anchor_m` (its image of the mean hand).
fn shrunk(mapping: &Mapping, k: f64, anchor_m: Point) -> Mapping {
    let offset = |offset_m: [f64; 2]| {
        [
            k * offset_m[0] + (1.0 - k) * anchor_m.x,
            k * offset_m[1] + (1.0 - k) * anchor_m.y,
        ]
    };
    match *mapping {
        Mapping::Similarity(mut s) => {
            s.scale *= k;
            s.offset_m = offset(s.offset_m);
            Mapping::Similarity(s)
        }
        Mapping::Traditional(mut t) => {
            t.scale *= k;
            t.offset_m = offset(t.offset_m);
            Mapping::Traditional(t)
        }
        other => other,
    }
}

fn scale_of(mapping: &Mapping) -> f64 {
    match mapping {
        Mapping::Similarity(s) => s.scale,
        Mapping::Traditional(t) => t.scale,
        _ => f64::NAN,
    }
}

/// The share of `paths` (each a run of hand positions, checked in order
/// and warm-started) whose image under `mapping` `robot` reaches.
pub fn share_in_reach(
    mapping: &Mapping,
    paths: &[Vec<Point>],
    robot: &dyn ReachCheck<Point>,
) -> f64 {
    let (mut reached, mut checked) = (0usize, 0usize);
    for path in paths {
        let mut warm = robot.start();
        for &h in path {
            checked += 1;
            let target = mapping.apply(h);
            reached += usize::from(
                robot.beyond_bound_m(target).is_none()
                    && robot.outside(target, &mut warm).is_none(),
            );
        }
    }
    if checked == 0 {
        f64::NAN
    } else {
        reached as f64 / checked as f64
    }
}

/// The mapping with the largest scale not above `mapping`'s (found as the
/// module says) that keeps `share` of the hand positions of `paths` in
/// `robot`'s reach.
pub fn within_reach(
    mapping: &Mapping,
    paths: &[Vec<Point>],
    robot: &dyn ReachCheck<Point>,
    share: f64,
) -> Result<WithinReach, WithinReachError> {
    if !(share > 0.0 && share <= 1.0) {
        return Err(WithinReachError::BadShare(share));
    }
    if !matches!(mapping, Mapping::Similarity(_) | Mapping::Traditional(_)) {
        return Err(WithinReachError::Model(mapping.model().name()));
    }
    let checked: usize = paths.iter().map(Vec::len).sum();
    if checked == 0 {
        return Err(WithinReachError::NoPositions);
    }
    let mean = paths
        .iter()
        .flatten()
        .fold(nalgebra::Vector2::zeros(), |sum, p| sum + p.coords)
        / checked as f64;
    let anchor_m = mapping.apply(Point::from(mean));
    if let Some(outside) = robot.outside(anchor_m, &mut robot.start()) {
        return Err(WithinReachError::AnchorOutside {
            anchor_m,
            limit: outside.limit,
        });
    }
    let share_at = |k: f64| share_in_reach(&shrunk(mapping, k, anchor_m), paths, robot);
    let fitted_share = share_at(1.0);
    let (k, reached_share) = if fitted_share >= share {
        (1.0, fitted_share)
    } else {
        // `lo` keeps the share (k = 0 maps everything to the reached anchor).
        let (mut lo, mut lo_share, mut hi) = (0.0, 1.0, 1.0);
        for _ in 0..HALVINGS {
            let mid = 0.5 * (lo + hi);
            let mid_share = share_at(mid);
            if mid_share >= share {
                (lo, lo_share) = (mid, mid_share);
            } else {
                hi = mid;
            }
        }
        (lo, lo_share)
    };
    let shrunk_mapping = shrunk(mapping, k, anchor_m);
    Ok(WithinReach {
        scale: scale_of(&shrunk_mapping),
        mapping: shrunk_mapping,
        scale_ratio: k,
        fitted_scale: scale_of(mapping),
        fitted_share,
        share: reached_share,
        anchor_m,
        checked,
    })
}
