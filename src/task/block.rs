//! One block of a task study as recorded: one subject driving the robot
//! through one mapping over every condition. The same data whatever the
//! operator (simulated, the window's pointer, a lab's own rig) and what a
//! task session file holds; [`super::score`] measures it.

use serde::{Deserialize, Serialize};

use super::ring::TaskSpec;
use crate::fit::Point;

/// A position at a time, seconds from the start of the block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimedPoint {
    pub time_s: f64,
    pub position_m: Point,
}

/// What happened in a trial, at [`TaskEvent::time_s`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// The target is shown (for trials after the first: the previous
    /// selection, or time-out).
    Onset,
    /// The reached hand has dwelt in the target: selected.
    Selection,
    /// Not selected within the time-out: an error trial.
    Timeout,
    /// From here the command is out of reach or past a joint limit.
    ClampOn,
    /// From here the command is reached again.
    ClampOff,
}

impl EventKind {
    /// The name in task session files.
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Onset => "onset",
            EventKind::Selection => "selection",
            EventKind::Timeout => "timeout",
            EventKind::ClampOn => "clamp_on",
            EventKind::ClampOff => "clamp_off",
        }
    }

    /// The kind named `name` in a task session file.
    pub fn from_name(name: &str) -> Option<Self> {
        [
            EventKind::Onset,
            EventKind::Selection,
            EventKind::Timeout,
            EventKind::ClampOn,
            EventKind::ClampOff,
        ]
        .into_iter()
        .find(|k| k.name() == name)
    }
}

/// A target onset, selection or time-out of trial `trial` (0 starts the
/// condition's sequence and is not scored; 1 … N are its trials) of
/// condition `condition` (an index into [`TaskSpec::conditions`]), or a
/// change of the clamp state (condition and trial of the trial under way).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskEvent {
    pub time_s: f64,
    pub kind: EventKind,
    pub condition: usize,
    pub trial: usize,
    /// The trial's target centre, metres, robot shoulder frame.
    pub target_m: Point,
}

/// Raw NASA-TLX (Hart & Staveland 1988; raw form, Hart 2006): six scales
/// 0–100, the workload their mean.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tlx {
    pub mental: f64,
    pub physical: f64,
    pub temporal: f64,
    pub performance: f64,
    pub effort: f64,
    pub frustration: f64,
}

impl Tlx {
    /// Raw TLX workload: the mean of the six scales.
    pub fn raw_workload(&self) -> f64 {
        (self.mental
            + self.physical
            + self.temporal
            + self.performance
            + self.effort
            + self.frustration)
            / 6.0
    }
}

/// Who drove the robot in a block.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OperatorKind {
    /// The simulated operator of [`super::operator`].
    Simulated,
    /// A person at the window's pointer.
    Pointer,
    /// A lab's own rig.
    Recorded,
}

impl OperatorKind {
    pub fn name(self) -> &'static str {
        match self {
            OperatorKind::Simulated => "simulated",
            OperatorKind::Pointer => "pointer",
            OperatorKind::Recorded => "recorded",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        [
            OperatorKind::Simulated,
            OperatorKind::Pointer,
            OperatorKind::Recorded,
        ]
        .into_iter()
        .find(|k| k.name() == name)
    }
}

/// A block's metadata: who, through what, under which design.
#[derive(Clone, Debug, PartialEq)]
pub struct BlockMeta {
    pub subject: String,
    /// The mapping JSON the block drove through (its `"model"` names the mapping).
    pub mapping_json: String,
    /// The mapping's model name (`similarity`, …).
    pub model: String,
    pub operator: OperatorKind,
    /// The simulated operator's seed.
    pub seed: Option<u64>,
    /// The validation test whose training gave the mapping.
    pub test: Option<u8>,
    pub spec: TaskSpec,
    /// The rings' centre, metres, robot shoulder frame.
    pub centre_m: [f64; 2],
    /// The workload form, when the operator filled it in.
    pub tlx: Option<Tlx>,
}

/// One block: the hand and the reached robot hand over time, and the task's events.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskBlock {
    pub meta: BlockMeta,
    /// The operator's hand, metres, human shoulder frame.
    pub hand: Vec<TimedPoint>,
    /// The robot's hand as reached, metres, robot shoulder frame.
    pub robot: Vec<TimedPoint>,
    /// In time order.
    pub events: Vec<TaskEvent>,
}
