//! The measures of a task block, after ISO 9241-9 and Soukoreff & MacKenzie
//! (2004, "Towards a standard for pointing device evaluation").
//!
//! A trial runs from the previous trial's end (selection or time-out) to
//! its own; on the reached robot hand over that interval:
//! - movement time `MT` = its duration;
//! - `dx` = `(endpoint − target)·u`, `u` the unit vector from the trial's
//!   start (the previous endpoint) to the target; actual amplitude
//!   `‖target − start‖ + dx`;
//! - path length, and path efficiency = `‖endpoint − start‖ / path length`;
//! - target entries: runs of samples inside the target (`‖r − T‖ ≤ W/2`);
//! - corrections: times the hand's speed, having exceeded 20 % of the
//!   trial's peak, falls below it and rises above it again;
//! - clamped fraction: the share of the trial's time the command was out of
//!   reach or past a joint limit.
//!
//! Per condition: `We = 4.133·SD(dx)` (sample SD, n − 1), `Ae` = mean
//! actual amplitude, `IDe = log2(Ae/We + 1)`, `TP = IDe / mean MT`, the
//! error rate (time-outs, which count with their time and endpoint). Per
//! block: the means over conditions, and Fitts' regression
//! `MT = a + b·log2(A/W + 1)` of the conditions' mean times (least squares, R²).

use serde::Serialize;

use super::TaskError;
use super::block::{EventKind, TaskBlock, TimedPoint};
use super::ring::Condition;
use crate::fit::Point;

/// `We = EFFECTIVE_WIDTH_PER_SD · SD(dx)`: the width that holds 96 % of a
/// normal distribution of endpoints (±2.066 SD).
pub const EFFECTIVE_WIDTH_PER_SD: f64 = 4.133;
/// A correction is a return above this fraction of the trial's peak speed.
pub const CORRECTION_SPEED_FRACTION: f64 = 0.2;

/// One scored trial.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Trial {
    /// Index into the spec's conditions (not in the JSON: trials are listed per condition).
    #[serde(skip)]
    pub condition: usize,
    /// 1 … N in the condition's sequence.
    #[serde(skip)]
    pub index: usize,
    #[serde(serialize_with = "as_xy")]
    pub target_m: Point,
    #[serde(serialize_with = "as_xy")]
    pub start_m: Point,
    #[serde(serialize_with = "as_xy")]
    pub endpoint_m: Point,
    pub movement_time_s: f64,
    pub selected: bool,
    pub path_length_m: f64,
    pub entries: usize,
    pub corrections: usize,
    #[serde(skip)]
    pub dx_m: f64,
    #[serde(skip)]
    pub actual_amplitude_m: f64,
    #[serde(skip)]
    pub path_efficiency: f64,
    #[serde(skip)]
    pub clamped_fraction: f64,
}

fn as_xy<S: serde::Serializer>(p: &Point, serializer: S) -> Result<S::Ok, S::Error> {
    [p.x, p.y].serialize(serializer)
}

/// One condition's measures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConditionScore {
    pub amplitude_m: f64,
    pub width_m: f64,
    pub effective_width_m: f64,
    pub effective_amplitude_m: f64,
    pub effective_id_bits: f64,
    pub throughput_bps: f64,
    pub movement_time_s: f64,
    pub error_rate: f64,
    /// With `--trials` only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trials: Option<Vec<Trial>>,
}

/// Fitts' regression `MT = a + b·ID` over the conditions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FittsFit {
    pub a_s: f64,
    pub b_s_per_bit: f64,
    pub r2: f64,
}

/// A block's measures: one subject through one mapping.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BlockScore {
    /// Mean over conditions of each condition's `TP`, bits/s.
    pub throughput_bps: f64,
    /// Mean over conditions of each condition's mean `MT`, seconds.
    pub movement_time_s: f64,
    /// Mean over conditions of each condition's error rate.
    pub error_rate: f64,
    /// Mean over trials.
    pub path_efficiency: f64,
    pub corrections_per_trial: f64,
    pub clamped_fraction: f64,
    pub fitts: FittsFit,
    pub conditions: Vec<ConditionScore>,
}

/// The robot hand at `time_s`, linearly interpolated between samples.
fn robot_at(robot: &[TimedPoint], time_s: f64) -> Option<Point> {
    let first = robot.first()?;
    let last = robot.last()?;
    if time_s < first.time_s || time_s > last.time_s {
        return None;
    }
    let i = robot.partition_point(|s| s.time_s <= time_s);
    if i == 0 {
        return Some(first.position_m);
    }
    let a = robot[i - 1];
    let Some(&b) = robot.get(i) else {
        return Some(a.position_m);
    };
    let span = b.time_s - a.time_s;
    if span <= 0.0 {
        return Some(a.position_m);
    }
    Some(a.position_m + (b.position_m - a.position_m) * ((time_s - a.time_s) / span))
}

/// The robot path over `[t0, t1]`: the interpolated hand at both ends and
/// every sample strictly between.
fn path_between(robot: &[TimedPoint], t0: f64, t1: f64) -> Option<Vec<TimedPoint>> {
    let start = robot_at(robot, t0)?;
    let end = robot_at(robot, t1)?;
    let from = robot.partition_point(|s| s.time_s <= t0);
    let to = robot.partition_point(|s| s.time_s < t1);
    let mut path = Vec::with_capacity(to.saturating_sub(from) + 2);
    path.push(TimedPoint {
        time_s: t0,
        position_m: start,
    });
    path.extend_from_slice(robot.get(from..to).unwrap_or(&[]));
    path.push(TimedPoint {
        time_s: t1,
        position_m: end,
    });
    Some(path)
}

/// Rising returns above `fraction` of the peak speed after a dip below it.
fn count_corrections(path: &[TimedPoint], fraction: f64) -> usize {
    let speeds: Vec<f64> = path
        .windows(2)
        .filter(|w| w[1].time_s > w[0].time_s)
        .map(|w| (w[1].position_m - w[0].position_m).norm() / (w[1].time_s - w[0].time_s))
        .collect();
    let peak = speeds.iter().copied().fold(0.0, f64::max);
    let threshold = fraction * peak;
    let (mut above_once, mut dipped, mut corrections) = (false, false, 0);
    for v in speeds {
        if v > threshold {
            if dipped {
                corrections += 1;
                dipped = false;
            }
            above_once = true;
        } else if v < threshold && above_once {
            dipped = true;
        }
    }
    corrections
}

/// The share of `[t0, t1]` inside the clamped intervals `(on, off)`.
fn clamped_share(clamped: &[(f64, f64)], t0: f64, t1: f64) -> f64 {
    if t1 <= t0 {
        return 0.0;
    }
    let inside: f64 = clamped
        .iter()
        .map(|&(on, off)| (off.min(t1) - on.max(t0)).max(0.0))
        .sum();
    inside / (t1 - t0)
}

/// The block's clamped intervals from its clamp events (open at the end of
/// the robot stream when a `clamp_on` is never closed).
fn clamped_intervals(block: &TaskBlock) -> Vec<(f64, f64)> {
    let end = block.robot.last().map_or(0.0, |s| s.time_s);
    let mut out = Vec::new();
    let mut on: Option<f64> = None;
    for e in &block.events {
        match e.kind {
            EventKind::ClampOn if on.is_none() => on = Some(e.time_s),
            EventKind::ClampOff => {
                if let Some(t) = on.take() {
                    out.push((t, e.time_s));
                }
            }
            _ => {}
        }
    }
    if let Some(t) = on {
        out.push((t, end));
    }
    out
}

/// The end (selection or time-out) of every trial `0 … N` of every condition,
/// `[condition][trial]`: `(time, selected, target)`.
type TrialEnds = Vec<Vec<(f64, bool, Point)>>;

fn trial_ends(block: &TaskBlock) -> Result<TrialEnds, TaskError> {
    let conditions = block.meta.spec.conditions().len();
    let n = block.meta.spec.targets;
    let mut ends: Vec<Vec<Option<(f64, bool, Point)>>> = vec![vec![None; n + 1]; conditions];
    let mut any = false;
    for e in &block.events {
        let selected = match e.kind {
            EventKind::Selection => true,
            EventKind::Timeout => false,
            _ => continue,
        };
        any = true;
        let slot = ends
            .get_mut(e.condition)
            .and_then(|c| c.get_mut(e.trial))
            .ok_or(TaskError::BadEvent {
                condition: e.condition,
                trial: e.trial,
                problem: format!("outside the design ({conditions} conditions of trials 0…{n})"),
            })?;
        if slot.is_some() {
            return Err(TaskError::BadEvent {
                condition: e.condition,
                trial: e.trial,
                problem: "ends twice".to_owned(),
            });
        }
        *slot = Some((e.time_s, selected, e.target_m));
    }
    if !any {
        return Err(TaskError::EmptyBlock);
    }
    ends.into_iter()
        .enumerate()
        .map(|(c, trials)| {
            let missing = trials.iter().filter(|t| t.is_none()).count();
            if missing > 0 {
                return Err(TaskError::IncompleteCondition {
                    condition: c,
                    ended: n + 1 - missing,
                    expected: n + 1,
                });
            }
            let trials: Vec<(f64, bool, Point)> = trials.into_iter().flatten().collect();
            if let Some(t) = trials.windows(2).position(|w| w[1].0 <= w[0].0) {
                return Err(TaskError::BadEvent {
                    condition: c,
                    trial: t + 1,
                    problem: "ends before the trial before it".to_owned(),
                });
            }
            Ok(trials)
        })
        .collect()
}

/// A stream must be non-empty, finite, and never go back in time.
fn check_stream(stream: &[TimedPoint], name: &'static str) -> Result<(), TaskError> {
    let bad = |index, problem| TaskError::BadStream {
        stream: name,
        index,
        problem,
    };
    if stream.is_empty() {
        return Err(bad(0, "no samples"));
    }
    for (index, s) in stream.iter().enumerate() {
        if !(s.time_s.is_finite() && s.position_m.x.is_finite() && s.position_m.y.is_finite()) {
            return Err(bad(index, "not finite (NaN or infinite)"));
        }
        if index > 0 && s.time_s < stream[index - 1].time_s {
            return Err(bad(index, "goes back in time"));
        }
    }
    Ok(())
}

/// Every scored trial of the block, condition by condition.
pub fn trials(block: &TaskBlock) -> Result<Vec<Trial>, TaskError> {
    Ok(measure(block, false)?.into_iter().map(|(t, _)| t).collect())
}

/// Every scored trial with the robot path it measured (the interpolated
/// hand at both ends and the samples between), condition by condition.
pub fn trial_paths(block: &TaskBlock) -> Result<Vec<(Trial, Vec<TimedPoint>)>, TaskError> {
    measure(block, true)
}

/// The trials, and their paths when `keep_paths` (else empty).
fn measure(
    block: &TaskBlock,
    keep_paths: bool,
) -> Result<Vec<(Trial, Vec<TimedPoint>)>, TaskError> {
    let spec = &block.meta.spec;
    spec.check()?;
    check_stream(&block.hand, "hand")?;
    check_stream(&block.robot, "robot")?;
    let conditions = spec.conditions();
    let ends = trial_ends(block)?;
    let clamped = clamped_intervals(block);
    let mut out = Vec::with_capacity(conditions.len() * spec.targets);
    for (c, condition) in conditions.iter().enumerate() {
        for t in 1..=spec.targets {
            let (t0, _, _) = ends[c][t - 1];
            let (t1, selected, target_m) = ends[c][t];
            let outside = |time_s| TaskError::OutsideStream {
                condition: c,
                trial: t,
                time_s,
            };
            let path = path_between(&block.robot, t0, t1).ok_or(outside(t1))?;
            let start_m = path[0].position_m;
            let endpoint_m = path[path.len() - 1].position_m;
            let axis = target_m - start_m;
            let distance = axis.norm();
            let dx_m = if distance > 0.0 {
                (endpoint_m - target_m).dot(&(axis / distance))
            } else {
                0.0
            };
            let path_length_m: f64 = path
                .windows(2)
                .map(|w| (w[1].position_m - w[0].position_m).norm())
                .sum();
            let radius = condition.width_m / 2.0;
            let inside: Vec<bool> = path
                .iter()
                .map(|s| (s.position_m - target_m).norm() <= radius)
                .collect();
            let entries = inside
                .iter()
                .enumerate()
                .filter(|&(i, &now)| now && (i == 0 || !inside[i - 1]))
                .count();
            let straight = (endpoint_m - start_m).norm();
            let trial = Trial {
                condition: c,
                index: t,
                target_m,
                start_m,
                endpoint_m,
                movement_time_s: t1 - t0,
                selected,
                path_length_m,
                entries,
                corrections: count_corrections(&path, CORRECTION_SPEED_FRACTION),
                dx_m,
                actual_amplitude_m: distance + dx_m,
                path_efficiency: if path_length_m > 0.0 {
                    straight / path_length_m
                } else {
                    1.0
                },
                clamped_fraction: clamped_share(&clamped, t0, t1),
            };
            out.push((trial, if keep_paths { path } else { Vec::new() }));
        }
    }
    Ok(out)
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    sum / n as f64
}

/// Sample standard deviation (n − 1); NaN under two values.
fn sample_sd(values: &[f64]) -> f64 {
    let n = values.len();
    if n < 2 {
        return f64::NAN;
    }
    let m = mean(values.iter().copied());
    (values.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
}

/// One condition's measures from its trials.
pub fn score_condition(condition: Condition, trials: &[Trial]) -> ConditionScore {
    let dx: Vec<f64> = trials.iter().map(|t| t.dx_m).collect();
    let effective_width_m = EFFECTIVE_WIDTH_PER_SD * sample_sd(&dx);
    let effective_amplitude_m = mean(trials.iter().map(|t| t.actual_amplitude_m));
    let effective_id_bits = (effective_amplitude_m / effective_width_m + 1.0).log2();
    let movement_time_s = mean(trials.iter().map(|t| t.movement_time_s));
    ConditionScore {
        amplitude_m: condition.amplitude_m,
        width_m: condition.width_m,
        effective_width_m,
        effective_amplitude_m,
        effective_id_bits,
        throughput_bps: effective_id_bits / movement_time_s,
        movement_time_s,
        error_rate: trials.iter().filter(|t| !t.selected).count() as f64 / trials.len() as f64,
        trials: None,
    }
}

/// Least squares `y = a + b·x` and its R² (NaN when `x` does not vary).
pub fn fitts_regression(id_bits: &[f64], movement_time_s: &[f64]) -> FittsFit {
    let mx = mean(id_bits.iter().copied());
    let my = mean(movement_time_s.iter().copied());
    let sxx: f64 = id_bits.iter().map(|x| (x - mx).powi(2)).sum();
    let sxy: f64 = id_bits
        .iter()
        .zip(movement_time_s)
        .map(|(x, y)| (x - mx) * (y - my))
        .sum();
    let syy: f64 = movement_time_s.iter().map(|y| (y - my).powi(2)).sum();
    let b = sxy / sxx;
    let a = my - b * mx;
    FittsFit {
        a_s: a,
        b_s_per_bit: b,
        r2: sxy * sxy / (sxx * syy),
    }
}

/// The block's measures; with `keep_trials`, each condition lists its trials.
pub fn score_block(block: &TaskBlock, keep_trials: bool) -> Result<BlockScore, TaskError> {
    let all = trials(block)?;
    Ok(score_trials(
        &block.meta.spec.conditions(),
        &all,
        keep_trials,
    ))
}

/// The measures of scored `trials` under `conditions`.
pub fn score_trials(conditions: &[Condition], trials: &[Trial], keep_trials: bool) -> BlockScore {
    let scores: Vec<ConditionScore> = conditions
        .iter()
        .enumerate()
        .map(|(c, &condition)| {
            let of: Vec<Trial> = trials
                .iter()
                .filter(|t| t.condition == c)
                .copied()
                .collect();
            let mut score = score_condition(condition, &of);
            if keep_trials {
                score.trials = Some(of);
            }
            score
        })
        .collect();
    let ids: Vec<f64> = conditions.iter().map(Condition::nominal_id_bits).collect();
    let times: Vec<f64> = scores.iter().map(|s| s.movement_time_s).collect();
    BlockScore {
        throughput_bps: mean(scores.iter().map(|s| s.throughput_bps)),
        movement_time_s: mean(times.iter().copied()),
        error_rate: mean(scores.iter().map(|s| s.error_rate)),
        path_efficiency: mean(trials.iter().map(|t| t.path_efficiency)),
        corrections_per_trial: mean(trials.iter().map(|t| t.corrections as f64)),
        clamped_fraction: mean(trials.iter().map(|t| t.clamped_fraction)),
        fitts: fitts_regression(&ids, &times),
        conditions: scores,
    }
}
