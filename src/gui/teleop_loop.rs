//! The window's teleoperation loop, on its own thread so the UI
//! never waits: the pure [`teleop::RobotArm`] (the built-in PR2 or an arm
//! from its URDF) stepped at its 1 kHz on the wall clock, commanded by the
//! pad's hand through the chosen mapping, or a recording's replay
//! ([`teleop::drive_robot`]) played back at real speed. The UI
//! sends [`LoopInput`]s and reads the latest [`LoopState`].

use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use crate::fit::{Mapping, Point};
use crate::robot::choice::Robot;
use crate::teleop::{self, CONTROL_RATE_HZ, DrivenArm, RobotArm, TeleopStep};

/// A recording's replay: its human stream driven through a mapping, and the
/// robot path the subject mimicked (one point a sample).
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayInput {
    pub recording: String,
    pub mapping: Mapping,
    pub human_m: Vec<Point>,
    pub robot_m: Vec<Point>,
}

/// What the UI tells the loop.
#[derive(Clone, Debug, PartialEq)]
pub enum LoopInput {
    /// The mapping from the pad's hand to commands (none: the arm holds).
    Mapping(Option<Mapping>),
    /// The pad's hand, metres, in the subject's shoulder frame.
    Hand(Point),
    /// Replay a recording at real speed (the pad's hand is ignored meanwhile).
    Replay(Box<ReplayInput>),
    StopReplay,
    /// Drive this robot from now on (a replay stops; the arm starts anew).
    Robot(Robot),
}

/// A replay in progress.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayProgress {
    pub recording: String,
    /// The sample shown and the recording's samples.
    pub sample: usize,
    pub samples: usize,
    /// The robot path the subject mimicked, where it was at this sample.
    pub mimicked_m: Point,
}

/// The arm as the loop last left it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoopState {
    /// The hand driving the arm (the pad's, or the replayed recording's), metres.
    pub hand_m: Option<Point>,
    /// The mapping's command `f(h)`, metres, robot shoulder frame; `None`
    /// until a hand and a mapping are both known.
    pub commanded_m: Option<Point>,
    pub reached_m: Option<Point>,
    /// The arm in the plane: its first moving joint, each joint, the hand.
    pub arm_m: Vec<Point>,
    pub joints_rad: Vec<f64>,
    /// The command was out of reach or past a joint limit.
    pub clamped: bool,
    pub replay: Option<ReplayProgress>,
    /// Controller ticks run since the loop started.
    pub ticks: u64,
    /// Counts the inputs the loop has taken (a reader sees its input arrived).
    pub inputs_taken: u64,
}

/// The loop's thread; stops when dropped.
pub struct TeleopLoop {
    inputs: Sender<LoopInput>,
    state: Arc<Mutex<LoopState>>,
}

/// The most controller ticks one wake-up runs; a longer stall (the machine
/// busy) is dropped rather than caught up in a burst.
const MAX_CATCH_UP_TICKS: u64 = 100;
/// While the arm moves the loop wakes this often (and the UI at most at
/// this rate after the first wake of an input).
const MOVING_WAKE: Duration = Duration::from_millis(4);

impl TeleopLoop {
    /// Starts the thread; `wake` is called when the state changed (a repaint request).
    pub fn spawn(wake: impl Fn() + Send + 'static) -> std::io::Result<Self> {
        let (inputs, receiver) = channel();
        let state = Arc::new(Mutex::new(LoopState::default()));
        let shared = state.clone();
        std::thread::Builder::new()
            .name("warpbench-teleop".to_owned())
            .spawn(move || run(&receiver, &shared, &wake))?;
        Ok(Self { inputs, state })
    }

    pub fn send(&self, input: LoopInput) {
        // The thread only ends when this handle is dropped.
        let _ = self.inputs.send(input);
    }

    /// The latest state.
    pub fn state(&self) -> LoopState {
        self.state
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }
}

/// A replay being played: its steps, computed when it arrived.
struct Playing {
    input: ReplayInput,
    steps: Vec<TeleopStep<Vec<f64>>>,
    started: Instant,
}

/// The loop's own state between wake-ups.
#[derive(Default)]
struct Looper {
    robot: Robot,
    mapping: Option<Mapping>,
    hand_m: Option<Point>,
    arm: Option<RobotArm>,
    playing: Option<Playing>,
    /// Wall time up to which the arm's ticks have run.
    clock: Option<Instant>,
    ticks: u64,
    inputs_taken: u64,
}

impl Looper {
    fn take(&mut self, input: LoopInput) {
        self.inputs_taken += 1;
        match input {
            LoopInput::Mapping(mapping) => {
                self.mapping = mapping;
                self.command();
            }
            LoopInput::Hand(hand_m) => {
                self.hand_m = Some(hand_m);
                if self.playing.is_none() {
                    self.command();
                }
            }
            LoopInput::Replay(input) => {
                let steps = teleop::drive_robot(
                    &self.robot,
                    &input.mapping,
                    &input.human_m,
                    crate::SAMPLE_RATE_HZ,
                );
                self.playing = (!steps.is_empty()).then(|| Playing {
                    input: *input,
                    steps,
                    started: Instant::now(),
                });
            }
            LoopInput::StopReplay => self.finish_replay(),
            LoopInput::Robot(robot) => {
                self.playing = None;
                self.arm = None;
                self.clock = None;
                self.robot = robot;
                self.command();
            }
        }
    }

    /// The hand through the mapping to the arm (started at rest there).
    fn command(&mut self) {
        let (Some(mapping), Some(hand_m)) = (&self.mapping, self.hand_m) else {
            return;
        };
        let commanded_m = mapping.apply(hand_m);
        match &mut self.arm {
            Some(arm) => arm.command(commanded_m, None),
            None => self.arm = Some(RobotArm::at_rest(&self.robot, commanded_m)),
        }
    }

    /// Ends a replay; the arm goes on from where it left off.
    fn finish_replay(&mut self) {
        if let Some(playing) = self.playing.take()
            && let Some(last) = playing.steps.last()
        {
            self.arm = Some(RobotArm::at_rest(&self.robot, last.commanded_m));
            self.hand_m = playing.input.human_m.last().copied();
            self.clock = None;
        }
    }

    /// Runs the arm's ticks up to `now` (none the first time after idling).
    fn advance(&mut self, now: Instant) {
        if let Some(playing) = &self.playing {
            let sample = (now - playing.started).as_secs_f64() * crate::SAMPLE_RATE_HZ;
            if sample as usize >= playing.steps.len() {
                self.finish_replay();
            }
            return;
        }
        let Some(arm) = &mut self.arm else {
            return;
        };
        let since = self.clock.get_or_insert(now);
        let due = ((now - *since).as_secs_f64() * CONTROL_RATE_HZ) as u64;
        if due > MAX_CATCH_UP_TICKS {
            arm.run_ticks(MAX_CATCH_UP_TICKS);
            self.ticks += MAX_CATCH_UP_TICKS;
            *since = now;
        } else {
            arm.run_ticks(due);
            self.ticks += due;
            *since += Duration::from_secs_f64(due as f64 / CONTROL_RATE_HZ);
        }
    }

    /// Something moves: the loop must wake on its own.
    fn busy(&self) -> bool {
        self.playing.is_some() || self.arm.as_ref().is_some_and(|arm| !arm.settled())
    }

    fn state(&self, now: Instant) -> LoopState {
        let mut state = LoopState {
            ticks: self.ticks,
            inputs_taken: self.inputs_taken,
            ..LoopState::default()
        };
        if let Some(playing) = &self.playing {
            let samples = playing.steps.len();
            let sample = (((now - playing.started).as_secs_f64() * crate::SAMPLE_RATE_HZ) as usize)
                .min(samples - 1);
            let step = &playing.steps[sample];
            state.hand_m = playing.input.human_m.get(sample).copied();
            state.commanded_m = Some(step.commanded_m);
            state.reached_m = Some(step.reached_m);
            state.arm_m = self.robot.polyline_m(&step.joints_rad);
            state.joints_rad = step.joints_rad.clone();
            state.clamped = step.clamped;
            state.replay = Some(ReplayProgress {
                recording: playing.input.recording.clone(),
                sample,
                samples,
                mimicked_m: playing
                    .input
                    .robot_m
                    .get(sample)
                    .copied()
                    .unwrap_or(step.commanded_m),
            });
        } else {
            state.hand_m = self.hand_m;
            if let Some(arm) = &self.arm {
                state.commanded_m = Some(arm.commanded_m());
                state.reached_m = Some(arm.reached_m());
                state.arm_m = arm.polyline_m();
                state.joints_rad = arm.joints_rad();
                state.clamped = arm.clamped();
            }
        }
        state
    }
}

fn run(inputs: &Receiver<LoopInput>, shared: &Mutex<LoopState>, wake: &dyn Fn()) {
    let mut looper = Looper::default();
    let mut last_wake = Instant::now();
    loop {
        let first = if looper.busy() {
            match inputs.recv_timeout(Duration::from_millis(1)) {
                Ok(input) => Some(input),
                Err(RecvTimeoutError::Timeout) => None,
                Err(RecvTimeoutError::Disconnected) => return,
            }
        } else {
            // At rest: sleep until told something, and start the clock anew.
            looper.clock = None;
            match inputs.recv() {
                Ok(input) => Some(input),
                Err(_) => return,
            }
        };
        let took_input = first.is_some();
        if let Some(input) = first {
            looper.take(input);
            while let Ok(input) = inputs.try_recv() {
                looper.take(input);
            }
        }
        let now = Instant::now();
        looper.advance(now);
        let state = looper.state(now);
        let changed = {
            let mut slot = shared.lock().unwrap_or_else(PoisonError::into_inner);
            let changed = *slot != state;
            *slot = state;
            changed
        };
        // An input's effect is shown on the next frame, motion at most every
        // 4 ms, and the state the arm comes to rest in.
        if took_input || (changed && (last_wake.elapsed() >= MOVING_WAKE || !looper.busy())) {
            wake();
            last_wake = now;
        }
    }
}
