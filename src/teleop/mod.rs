//! Teleoperation preview: a subject's mapping drives the simulated planar
//! PR2 arm ([`crate::robot::planar`]). For each human sample `h` (120 Hz)
//! the command is `r* = f(h)` (the mapping's full form, offsets included);
//! inverse kinematics gives the joints (the elbow-out solution); a command
//! out of reach or past a joint limit goes to the nearest reachable
//! configuration and is flagged ([`planar::reachable_joints`]); the joint
//! PD controller of [`crate::robot::controller`] tracks it at 1 kHz; the
//! hand is its forward kinematics. An arm from its description drives the
//! same way through its own inverse kinematics ([`chain_arm::ChainArm`]);
//! both are a [`DrivenArm`]. Pure: no I/O, no clock.

pub mod chain_arm;

use std::f64::consts::{PI, TAU};

use crate::fit::{Mapping, Point};
use crate::robot::choice::Robot;
use crate::robot::controller::JointController;
use crate::robot::planar::{self, Joints, reachable_joints};

/// The controller's rate, Hz.
pub const CONTROL_RATE_HZ: f64 = 1000.0;

/// One human sample's step of the loop; `J` holds the joints (two for the
/// built-in PR2, as many as a chain drives for an arm from its URDF).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeleopStep<J = Joints> {
    /// Time of the human sample, seconds from the first.
    pub time_s: f64,
    /// The mapping's command `f(h)`, metres, robot shoulder frame.
    pub commanded_m: Point,
    /// The hand after the controller's ticks of this sample, metres.
    pub reached_m: Point,
    /// The command was out of reach or past a joint limit.
    pub clamped: bool,
    /// The arm's joints and joint speeds at the end of the sample.
    pub joints_rad: J,
    pub joint_speeds_rad_s: J,
}

/// An arm the loop drives: a command each human sample, the controller's
/// ticks between them, the hand its forward kinematics in the study's plane.
pub trait DrivenArm {
    /// The joints as a step keeps them.
    type Joints: AsRef<[f64]>;
    /// A new command, `rate_hz` as [`Arm::command`]'s.
    fn command(&mut self, commanded_m: Point, rate_hz: Option<f64>);
    /// `ticks` controller steps of `1 / CONTROL_RATE_HZ`.
    fn run_ticks(&mut self, ticks: u64);
    /// The hand, metres, study frame.
    fn reached_m(&self) -> Point;
    /// The last command, metres.
    fn commanded_m(&self) -> Point;
    /// The last command was out of reach or past a joint limit.
    fn clamped(&self) -> bool;
    fn joints_rad(&self) -> Self::Joints;
    fn joint_speeds_rad_s(&self) -> Self::Joints;
    /// At rest on its command (joints within 1e-9 of the desired ones,
    /// speeds under 1e-9 per second).
    fn settled(&self) -> bool;

    /// The step the loop records after a sample at `time_s`.
    fn step(&self, time_s: f64) -> TeleopStep<Self::Joints> {
        TeleopStep {
            time_s,
            commanded_m: self.commanded_m(),
            reached_m: self.reached_m(),
            clamped: self.clamped(),
            joints_rad: self.joints_rad(),
            joint_speeds_rad_s: self.joint_speeds_rad_s(),
        }
    }
}

/// The arm in the loop: the desired joints of the last command, held while
/// the PD controller of [`crate::robot::controller`] runs one tick at a time at
/// [`CONTROL_RATE_HZ`]. What [`drive`] steps through a recording, and the
/// window's live pad steps in real time.
#[derive(Clone, Copy, Debug)]
pub struct Arm {
    controller: JointController,
    desired_rad: Joints,
    desired_speed_rad_s: Joints,
    desired_acceleration_rad_s2: Joints,
    /// The last command `f(h)`, metres, robot shoulder frame.
    pub commanded_m: Point,
    /// The last command was out of reach or past a joint limit.
    pub clamped: bool,
}

impl Arm {
    /// At rest at the joints of `commanded_m` (clamped as any command).
    pub fn at_rest(commanded_m: Point) -> Self {
        let (desired_rad, clamped) = reachable_joints(commanded_m);
        Self {
            controller: JointController::at_rest(desired_rad),
            desired_rad,
            desired_speed_rad_s: [0.0; 2],
            desired_acceleration_rad_s2: [0.0; 2],
            commanded_m,
            clamped,
        }
    }

    /// A new command. With `rate_hz` (commands at a fixed rate) the desired
    /// joint speed is the change of the desired joints times the rate (the
    /// shoulder's the short way round) and the desired acceleration the
    /// change of that speed times the rate, both fed forward (none across a
    /// clamped command, whose jump is no motion to follow); without it, both
    /// zero (commands at no fixed rate, as a pointer's). A command that is
    /// not finite is held as the last one and flagged.
    pub fn command(&mut self, commanded_m: Point, rate_hz: Option<f64>) {
        if !(commanded_m.x.is_finite() && commanded_m.y.is_finite()) {
            // No motion to follow: the arm holds its last desired joints, flagged.
            self.desired_speed_rad_s = [0.0; 2];
            self.desired_acceleration_rad_s2 = [0.0; 2];
            self.clamped = true;
            return;
        }
        let (desired, clamped) = reachable_joints(commanded_m);
        let step = |a: f64, b: f64| (a - b + PI).rem_euclid(TAU) - PI;
        let speed = match rate_hz {
            Some(rate_hz) => [
                step(desired[0], self.desired_rad[0]) * rate_hz,
                (desired[1] - self.desired_rad[1]) * rate_hz,
            ],
            None => [0.0; 2],
        };
        self.desired_acceleration_rad_s2 = match rate_hz {
            Some(rate_hz) if !clamped && !self.clamped => {
                std::array::from_fn(|j| (speed[j] - self.desired_speed_rad_s[j]) * rate_hz)
            }
            _ => [0.0; 2],
        };
        self.desired_speed_rad_s = speed;
        self.desired_rad = desired;
        self.commanded_m = commanded_m;
        self.clamped = clamped;
    }

    /// `ticks` controller steps of `1 / CONTROL_RATE_HZ`.
    pub fn run_ticks(&mut self, ticks: u64) {
        let dt_s = 1.0 / CONTROL_RATE_HZ;
        for _ in 0..ticks {
            self.controller.step_with_acceleration(
                self.desired_rad,
                self.desired_speed_rad_s,
                self.desired_acceleration_rad_s2,
                dt_s,
            );
        }
    }

    /// The hand: the joints' forward kinematics, metres.
    pub fn reached_m(&self) -> Point {
        planar::forward_kinematics(self.controller.q)
    }

    pub fn joints_rad(&self) -> Joints {
        self.controller.q
    }

    pub fn joint_speeds_rad_s(&self) -> Joints {
        self.controller.qd
    }

    /// The elbow, metres.
    pub fn elbow_m(&self) -> Point {
        planar::elbow_m(self.controller.q)
    }

    /// At rest on its command: joints within `1e-9` rad of the desired
    /// ones, speeds under `1e-9` rad/s.
    pub fn settled(&self) -> bool {
        let c = &self.controller;
        (0..2).all(|j| (c.q[j] - self.desired_rad[j]).abs() < 1e-9 && c.qd[j].abs() < 1e-9)
    }
}

impl DrivenArm for Arm {
    type Joints = Joints;

    fn command(&mut self, commanded_m: Point, rate_hz: Option<f64>) {
        Arm::command(self, commanded_m, rate_hz);
    }

    fn run_ticks(&mut self, ticks: u64) {
        Arm::run_ticks(self, ticks);
    }

    fn reached_m(&self) -> Point {
        Arm::reached_m(self)
    }

    fn commanded_m(&self) -> Point {
        self.commanded_m
    }

    fn clamped(&self) -> bool {
        self.clamped
    }

    fn joints_rad(&self) -> Joints {
        Arm::joints_rad(self)
    }

    fn joint_speeds_rad_s(&self) -> Joints {
        Arm::joint_speeds_rad_s(self)
    }

    fn settled(&self) -> bool {
        Arm::settled(self)
    }
}

/// The arm of either robot in the loop.
#[derive(Clone, Debug)]
pub enum RobotArm {
    BuiltinPr2(Arm),
    Chain(chain_arm::ChainArm),
}

impl RobotArm {
    /// `robot`'s arm at rest at the joints of `commanded_m`.
    pub fn at_rest(robot: &Robot, commanded_m: Point) -> Self {
        match robot {
            Robot::BuiltinPr2 => Self::BuiltinPr2(Arm::at_rest(commanded_m)),
            Robot::Chain(chain) => {
                Self::Chain(chain_arm::ChainArm::at_rest(chain.clone(), commanded_m))
            }
        }
    }

    /// The arm drawn in the plane: its first moving joint, each joint, the hand.
    pub fn polyline_m(&self) -> Vec<Point> {
        match self {
            Self::BuiltinPr2(arm) => vec![Point::origin(), arm.elbow_m(), arm.reached_m()],
            Self::Chain(arm) => arm.chain().polyline_planar_m(&DrivenArm::joints_rad(arm)),
        }
    }
}

impl DrivenArm for RobotArm {
    type Joints = Vec<f64>;

    fn command(&mut self, commanded_m: Point, rate_hz: Option<f64>) {
        match self {
            Self::BuiltinPr2(arm) => arm.command(commanded_m, rate_hz),
            Self::Chain(arm) => arm.command(commanded_m, rate_hz),
        }
    }

    fn run_ticks(&mut self, ticks: u64) {
        match self {
            Self::BuiltinPr2(arm) => arm.run_ticks(ticks),
            Self::Chain(arm) => arm.run_ticks(ticks),
        }
    }

    fn reached_m(&self) -> Point {
        match self {
            Self::BuiltinPr2(arm) => arm.reached_m(),
            Self::Chain(arm) => arm.reached_m(),
        }
    }

    fn commanded_m(&self) -> Point {
        match self {
            Self::BuiltinPr2(arm) => arm.commanded_m,
            Self::Chain(arm) => arm.commanded_m(),
        }
    }

    fn clamped(&self) -> bool {
        match self {
            Self::BuiltinPr2(arm) => arm.clamped,
            Self::Chain(arm) => arm.clamped(),
        }
    }

    fn joints_rad(&self) -> Vec<f64> {
        match self {
            Self::BuiltinPr2(arm) => arm.joints_rad().to_vec(),
            Self::Chain(arm) => arm.joints_rad(),
        }
    }

    fn joint_speeds_rad_s(&self) -> Vec<f64> {
        match self {
            Self::BuiltinPr2(arm) => arm.joint_speeds_rad_s().to_vec(),
            Self::Chain(arm) => arm.joint_speeds_rad_s(),
        }
    }

    fn settled(&self) -> bool {
        match self {
            Self::BuiltinPr2(arm) => arm.settled(),
            Self::Chain(arm) => DrivenArm::settled(arm),
        }
    }
}

/// [`drive`] for `robot`: the built-in PR2's steps exactly as [`drive`]
/// gives them, each with its joints as a vector.
pub fn drive_robot(
    robot: &Robot,
    mapping: &Mapping,
    human_m: &[Point],
    rate_hz: f64,
) -> Vec<TeleopStep<Vec<f64>>> {
    match robot {
        Robot::BuiltinPr2 => drive(mapping, human_m, rate_hz)
            .into_iter()
            .map(|s| TeleopStep {
                time_s: s.time_s,
                commanded_m: s.commanded_m,
                reached_m: s.reached_m,
                clamped: s.clamped,
                joints_rad: s.joints_rad.to_vec(),
                joint_speeds_rad_s: s.joint_speeds_rad_s.to_vec(),
            })
            .collect(),
        Robot::Chain(chain) => drive_arm(
            |first| chain_arm::ChainArm::at_rest(chain.clone(), first),
            mapping,
            human_m,
            rate_hz,
        ),
    }
}

/// Drives the arm with `mapping` through `human_m`, samples at `rate_hz`:
/// the desired joints (and their finite-difference velocity) are held over
/// each sample while the PD controller runs at [`CONTROL_RATE_HZ`]. The arm
/// starts at rest at the first command's joints.
pub fn drive(mapping: &Mapping, human_m: &[Point], rate_hz: f64) -> Vec<TeleopStep> {
    drive_arm(Arm::at_rest, mapping, human_m, rate_hz)
}

/// [`drive`] for any arm: `at_rest` puts it at rest on the first command.
pub fn drive_arm<A: DrivenArm>(
    at_rest: impl FnOnce(Point) -> A,
    mapping: &Mapping,
    human_m: &[Point],
    rate_hz: f64,
) -> Vec<TeleopStep<A::Joints>> {
    let Some(&first) = human_m.first() else {
        return Vec::new();
    };
    let mut arm = at_rest(mapping.apply(first));
    let mut ticks_done = 0u64;
    human_m
        .iter()
        .enumerate()
        .map(|(i, &h)| {
            arm.command(mapping.apply(h), Some(rate_hz));
            // Ticks up to the end of this sample, on the 1 kHz clock.
            let ticks_end = (((i + 1) as f64 / rate_hz) * CONTROL_RATE_HZ).round() as u64;
            arm.run_ticks(ticks_end - ticks_done);
            ticks_done = ticks_end;
            arm.step(i as f64 / rate_hz)
        })
        .collect()
}

/// A median (as `validate`'s, [`crate::fit::median::median_by_selection`])
/// and a 95th percentile (nearest rank), metres.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Spread {
    pub median: f64,
    pub p95: f64,
}

impl Spread {
    /// Of `values` (reordered); NaN when empty.
    pub fn of(values: &mut [f64]) -> Self {
        let median = crate::fit::median::median_by_selection(values);
        let n = values.len();
        let p95 = if n == 0 {
            f64::NAN
        } else {
            let rank = ((0.95 * n as f64).ceil() as usize).clamp(1, n) - 1;
            *values.select_nth_unstable_by(rank, f64::total_cmp).1
        };
        Self { median, p95 }
    }
}

/// How a drive tracked the robot path the subject mimicked.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Tracking {
    /// `‖reached_i − r_i‖`.
    pub tracking_error_m: Spread,
    /// The same after both paths' means are moved together.
    pub centred_tracking_error_m: Spread,
    /// Fraction of the samples whose command was out of reach or past a limit.
    pub clamped_fraction: f64,
    /// Each joint's peak speed (the PR2's shoulder and elbow), rad/s
    /// (m/s for a prismatic joint).
    pub peak_joint_speed_rad_s: Vec<f64>,
}

impl Tracking {
    /// Of `steps` against `robot_m`, the robot path paired with their human samples.
    pub fn of<J: AsRef<[f64]>>(steps: &[TeleopStep<J>], robot_m: &[Point]) -> Self {
        let n = steps.len().min(robot_m.len()).max(1) as f64;
        let mean = |points: &mut dyn Iterator<Item = Point>| {
            points.map(|p| p.coords).sum::<nalgebra::Vector2<f64>>() / n
        };
        let reached_mean = mean(&mut steps.iter().map(|s| s.reached_m));
        let robot_mean = mean(&mut robot_m.iter().take(steps.len()).copied());
        let mut raw: Vec<f64> = steps
            .iter()
            .zip(robot_m)
            .map(|(s, r)| (s.reached_m - r).norm())
            .collect();
        let mut centred: Vec<f64> = steps
            .iter()
            .zip(robot_m)
            .map(|(s, r)| ((s.reached_m.coords - reached_mean) - (r.coords - robot_mean)).norm())
            .collect();
        let joints = steps
            .first()
            .map_or(0, |s| s.joint_speeds_rad_s.as_ref().len());
        let peak = |j: usize| {
            steps
                .iter()
                .map(|s| s.joint_speeds_rad_s.as_ref()[j].abs())
                .fold(0.0, f64::max)
        };
        Self {
            tracking_error_m: Spread::of(&mut raw),
            centred_tracking_error_m: Spread::of(&mut centred),
            clamped_fraction: steps.iter().filter(|s| s.clamped).count() as f64 / n,
            peak_joint_speed_rad_s: (0..joints).map(peak).collect(),
        }
    }
}
