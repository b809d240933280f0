//! A block as it runs: the task's sequence, selection by dwell and
//! time-outs, fed one sample at a time by whoever drives the arm (the
//! simulated operator, the window's pointer), recording the streams and the
//! events a task session holds. Pure: the caller owns the clock.

use super::TaskError;
use super::block::{BlockMeta, EventKind, TaskBlock, TaskEvent, TimedPoint};
use super::ring::{self, Condition, check_reachable};
use crate::fit::Point;
use crate::robot::reach_check::ReachCheck;

/// Slack of the time comparisons, seconds: sample times are whole
/// nanoseconds, so a dwell of 0.3 s at 120 Hz is 36 samples, not 35.
const TIME_SLACK_S: f64 = 1e-6;

/// One sample of the arm in a block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub time_s: f64,
    /// The operator's hand, metres, human shoulder frame.
    pub hand_m: Point,
    /// The robot's hand as reached, metres, robot shoulder frame.
    pub reached_m: Point,
    /// The command was out of reach or past a joint limit.
    pub clamped: bool,
}

/// The running block.
#[derive(Clone, Debug)]
pub struct LiveBlock {
    block: TaskBlock,
    conditions: Vec<Condition>,
    order: Vec<usize>,
    /// The current condition's ring.
    ring: Vec<Point>,
    condition: usize,
    /// The step of the condition's sequence (0 … N); past the last condition when done.
    step: usize,
    onset_s: f64,
    inside_since_s: Option<f64>,
    clamped: bool,
}

impl LiveBlock {
    /// Starts a block at `first` (its design checked, every target
    /// reachable by `robot`): the first target is shown at once.
    pub fn start(
        meta: BlockMeta,
        first: Sample,
        robot: &dyn ReachCheck<Point>,
    ) -> Result<Self, TaskError> {
        meta.spec.check()?;
        let centre = Point::new(meta.centre_m[0], meta.centre_m[1]);
        check_reachable(&meta.spec, centre, robot)?;
        let conditions = meta.spec.conditions();
        let order = ring::visit_order(meta.spec.targets);
        let ring = ring::ring_targets(centre, conditions[0].amplitude_m, meta.spec.targets);
        let mut live = Self {
            block: TaskBlock {
                meta,
                hand: Vec::new(),
                robot: Vec::new(),
                events: Vec::new(),
            },
            conditions,
            order,
            ring,
            condition: 0,
            step: 0,
            onset_s: first.time_s,
            inside_since_s: None,
            clamped: false,
        };
        live.record(first);
        live.event(EventKind::Onset, first.time_s);
        Ok(live)
    }

    /// The block's design and who runs it.
    pub fn meta(&self) -> &BlockMeta {
        &self.block.meta
    }

    /// The target shown now and its width, metres; `None` once the block is done.
    pub fn target(&self) -> Option<(Point, f64)> {
        let condition = self.conditions.get(self.condition)?;
        Some((self.ring[self.order[self.step]], condition.width_m))
    }

    /// The current condition and step (0 starts its sequence; 1 … N are trials).
    pub fn position(&self) -> (usize, usize) {
        (self.condition, self.step)
    }

    /// Every trial of every condition has ended.
    pub fn is_done(&self) -> bool {
        self.condition >= self.conditions.len()
    }

    /// The block so far (its streams and events).
    pub fn block(&self) -> &TaskBlock {
        &self.block
    }

    fn event(&mut self, kind: EventKind, time_s: f64) {
        let (condition, trial) = (
            self.condition.min(self.conditions.len() - 1),
            self.step.min(self.order.len() - 1),
        );
        let target_m = self.ring[self.order[trial]];
        self.block.events.push(TaskEvent {
            time_s,
            kind,
            condition,
            trial,
            target_m,
        });
    }

    /// The streams and the clamp changes of one sample.
    fn record(&mut self, s: Sample) {
        self.block.hand.push(TimedPoint {
            time_s: s.time_s,
            position_m: s.hand_m,
        });
        self.block.robot.push(TimedPoint {
            time_s: s.time_s,
            position_m: s.reached_m,
        });
        if s.clamped != self.clamped {
            self.clamped = s.clamped;
            let kind = if s.clamped {
                EventKind::ClampOn
            } else {
                EventKind::ClampOff
            };
            self.event(kind, s.time_s);
        }
    }

    /// One sample: recorded, then the current trial selected (the reached
    /// hand inside the target for the dwell) or timed out; the end of a
    /// trial shows the next target at once. Returns how a trial ended, if
    /// one did. Samples after the block is done are ignored.
    pub fn sample(&mut self, s: Sample) -> Option<EventKind> {
        let (target, width) = self.target()?;
        self.record(s);
        let spec = &self.block.meta.spec;
        let (dwell_s, timeout_s) = (spec.dwell_s, spec.timeout_s);
        let ended = if (s.reached_m - target).norm() <= width / 2.0 {
            let since = *self.inside_since_s.get_or_insert(s.time_s);
            (s.time_s - since >= dwell_s - TIME_SLACK_S).then_some(EventKind::Selection)
        } else {
            self.inside_since_s = None;
            None
        };
        let ended = ended.or_else(|| {
            (s.time_s - self.onset_s >= timeout_s - TIME_SLACK_S).then_some(EventKind::Timeout)
        })?;
        self.event(ended, s.time_s);
        self.next(s.time_s);
        Some(ended)
    }

    /// The next step of the sequence, or the next condition's first.
    fn next(&mut self, time_s: f64) {
        self.inside_since_s = None;
        self.onset_s = time_s;
        self.step += 1;
        if self.step == self.order.len() {
            self.step = 0;
            self.condition += 1;
            let Some(condition) = self.conditions.get(self.condition) else {
                return;
            };
            let centre = Point::new(self.block.meta.centre_m[0], self.block.meta.centre_m[1]);
            self.ring =
                ring::ring_targets(centre, condition.amplitude_m, self.block.meta.spec.targets);
        }
        self.event(EventKind::Onset, time_s);
    }

    /// The finished block, checked to score; an unfinished one is an error
    /// (an interrupted block is not a block).
    pub fn finish(self) -> Result<TaskBlock, TaskError> {
        super::score::trials(&self.block)?;
        Ok(self.block)
    }
}
