//! The ISO 9241-9 multidirectional tapping task in the robot's workspace
//! (ISO 9241-9:2000, Annex B; Soukoreff & MacKenzie 2004): for each
//! amplitude `A` a ring of `N` (odd) targets on a circle of diameter `A`,
//! visited across the ring, for each target width `W`.

use std::f64::consts::{FRAC_PI_2, TAU};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::TaskError;
use crate::fit::Point;
use crate::robot::reach_check::ReachCheck;

/// Targets on each ring (odd, so that stepping `(N + 1) / 2` visits all).
pub const DEFAULT_TARGETS: usize = 13;
/// Ring diameters, metres.
pub const DEFAULT_AMPLITUDES_M: [f64; 2] = [0.10, 0.20];
/// Target diameters, metres.
pub const DEFAULT_WIDTHS_M: [f64; 3] = [0.01, 0.02, 0.04];
/// How long the reached hand must stay inside a target to select it, seconds.
pub const DEFAULT_DWELL_S: f64 = 0.3;
/// A trial not selected within this time is an error trial, seconds.
pub const DEFAULT_TIMEOUT_S: f64 = 6.0;

/// The task's design: ring size, the conditions and the selection rule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskSpec {
    /// Targets per ring, `N` (odd, ≥ 3).
    pub targets: usize,
    /// Ring diameters `A`, metres.
    pub amplitudes_m: Vec<f64>,
    /// Target diameters `W`, metres.
    pub widths_m: Vec<f64>,
    /// Dwell time that selects a target, seconds.
    pub dwell_s: f64,
    /// Time-out of a trial, seconds.
    pub timeout_s: f64,
}

impl Default for TaskSpec {
    fn default() -> Self {
        Self {
            targets: DEFAULT_TARGETS,
            amplitudes_m: DEFAULT_AMPLITUDES_M.to_vec(),
            widths_m: DEFAULT_WIDTHS_M.to_vec(),
            dwell_s: DEFAULT_DWELL_S,
            timeout_s: DEFAULT_TIMEOUT_S,
        }
    }
}

/// One amplitude × width of the task.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Condition {
    pub amplitude_m: f64,
    pub width_m: f64,
}

impl Condition {
    /// Fitts' index of difficulty, Shannon form: `ID = log2(A/W + 1)`, bits.
    pub fn nominal_id_bits(&self) -> f64 {
        (self.amplitude_m / self.width_m + 1.0).log2()
    }
}

impl TaskSpec {
    /// Checks the design: an odd target count of at least 3, finite
    /// positive amplitudes and widths with every width under every
    /// amplitude, a positive dwell shorter than the time-out.
    pub fn check(&self) -> Result<(), TaskError> {
        let bad = |what: String| Err(TaskError::BadSpec(what));
        if self.targets < 3 || self.targets.is_multiple_of(2) {
            return bad(format!(
                "{} targets: a ring needs an odd number, at least 3 (the standard order steps across it)",
                self.targets
            ));
        }
        if self.amplitudes_m.is_empty() || self.widths_m.is_empty() {
            return bad("the task needs at least one amplitude and one width".to_owned());
        }
        for &a in &self.amplitudes_m {
            if !(a.is_finite() && a > 0.0) {
                return bad(format!("amplitude {a} m: give a positive length in metres"));
            }
        }
        for &w in &self.widths_m {
            if !(w.is_finite() && w > 0.0) {
                return bad(format!("width {w} m: give a positive length in metres"));
            }
            if let Some(&a) = self.amplitudes_m.iter().find(|&&a| w >= a) {
                return bad(format!(
                    "width {w} m is not smaller than amplitude {a} m: the targets would cover the ring's centre"
                ));
            }
        }
        if !(self.dwell_s.is_finite() && self.dwell_s > 0.0) {
            return bad(format!("dwell {} s: give a positive time", self.dwell_s));
        }
        if !(self.timeout_s.is_finite() && self.timeout_s > self.dwell_s) {
            return bad(format!(
                "time-out {} s: give a time longer than the dwell ({} s)",
                self.timeout_s, self.dwell_s
            ));
        }
        Ok(())
    }

    /// The conditions, amplitudes outer and widths inner, in the order given.
    pub fn conditions(&self) -> Vec<Condition> {
        self.amplitudes_m
            .iter()
            .flat_map(|&amplitude_m| {
                self.widths_m.iter().map(move |&width_m| Condition {
                    amplitude_m,
                    width_m,
                })
            })
            .collect()
    }
}

/// The standard order across a ring of `n` (odd) targets: target
/// `i·(n + 1)/2 mod n` at step `i = 0 … n`, so each step crosses the ring
/// and the last returns to target 0. Step 0 starts the sequence; steps
/// `1 … n` are its trials.
pub fn visit_order(n: usize) -> Vec<usize> {
    let step = n.div_ceil(2);
    (0..=n).map(|i| (i * step) % n.max(1)).collect()
}

/// The centres of a ring of `n` targets on a circle of diameter
/// `amplitude_m` about `centre_m`: target `j` at angle `π/2 − 2πj/n` (the
/// first straight ahead of the centre, then clockwise seen from above).
pub fn ring_targets(centre_m: Point, amplitude_m: f64, n: usize) -> Vec<Point> {
    (0..n)
        .map(|j| {
            let angle = FRAC_PI_2 - TAU * j as f64 / n as f64;
            centre_m + nalgebra::Vector2::new(angle.cos(), angle.sin()) * (amplitude_m / 2.0)
        })
        .collect()
}

/// Checks that `robot` reaches every target centre of every ring about
/// `centre_m` with every joint inside its limits (each ring's targets in
/// turn, each check warm-started from the last); the first that it does
/// not is an error naming the target, its ring and the limit.
pub fn check_reachable(
    spec: &TaskSpec,
    centre_m: Point,
    robot: &dyn ReachCheck<Point>,
) -> Result<(), TaskError> {
    let mut warm = robot.start();
    for &amplitude_m in &spec.amplitudes_m {
        for (target, p) in ring_targets(centre_m, amplitude_m, spec.targets)
            .into_iter()
            .enumerate()
        {
            if let Some(outside) = robot.outside(p, &mut warm) {
                return Err(TaskError::Unreachable {
                    target,
                    amplitude_m,
                    position_m: [p.x, p.y],
                    limit: outside.limit,
                });
            }
        }
    }
    Ok(())
}

/// How far [`place_rings`] looks from the preferred centre, metres.
pub const PLACEMENT_RADIUS_M: f64 = 0.5;
/// The spacing of the centres [`place_rings`] tries, metres.
pub const PLACEMENT_STEP_M: f64 = 0.01;

/// The rings' centre: `preferred_m` when `robot` reaches every target
/// there, else the nearest centre on a [`PLACEMENT_STEP_M`] grid about it
/// (within [`PLACEMENT_RADIUS_M`]) where it does. Nearest first; among
/// centres equally near, the one at the smaller angle from +x
/// anticlockwise. When none fits, the error is the preferred centre's.
pub fn place_rings(
    spec: &TaskSpec,
    preferred_m: Point,
    robot: &dyn ReachCheck<Point>,
) -> Result<Point, TaskError> {
    let first = match check_reachable(spec, preferred_m, robot) {
        Ok(()) => return Ok(preferred_m),
        Err(error) => error,
    };
    let steps = (PLACEMENT_RADIUS_M / PLACEMENT_STEP_M).round() as i64;
    let mut offsets: Vec<(i64, f64, i64, i64)> = (-steps..=steps)
        .flat_map(|i| (-steps..=steps).map(move |j| (i, j)))
        .filter(|&(i, j)| (i, j) != (0, 0) && i * i + j * j <= steps * steps)
        .map(|(i, j)| {
            let angle = (j as f64).atan2(i as f64).rem_euclid(TAU);
            (i * i + j * j, angle, i, j)
        })
        .collect();
    offsets.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    // The first in order that fits, checked in parallel (the same answer
    // as one by one).
    offsets
        .into_par_iter()
        .map(|(_, _, i, j)| {
            preferred_m + nalgebra::Vector2::new(i as f64, j as f64) * PLACEMENT_STEP_M
        })
        .find_first(|&centre| {
            let surely_out = spec.amplitudes_m.iter().any(|&a| {
                ring_targets(centre, a, spec.targets)
                    .into_iter()
                    .any(|p| robot.beyond_bound_m(p).is_some())
            });
            !surely_out && check_reachable(spec, centre, robot).is_ok()
        })
        .ok_or(first)
}
