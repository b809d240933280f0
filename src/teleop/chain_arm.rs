//! An arm from its description in the teleoperation loop: each command
//! `f(h)` (study frame, on the planar study's plane `z = 0`) goes through
//! the chain's damped-least-squares inverse kinematics, warm-started from
//! the last desired joints and kept inside the limits; a command it does
//! not reach within 1 mm is flagged and the nearest configuration found is
//! held. The same computed-torque PD law as the built-in arm's
//! ([`crate::robot::controller::computed_torque_step`]) tracks the desired
//! joints at 1 kHz; the hand is the chain's forward kinematics projected
//! onto the plane.

use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use super::{CONTROL_RATE_HZ, DrivenArm};
use crate::fit::{Point, Point3};
use crate::robot::controller::{computed_torque_step, default_gains};
use crate::robot::urdf::{Chain, IkOptions, JointKind};

/// The solver's settings in the loop: the defaults, with two restarts
/// (home, the limits' middle) when the warm start fails inside the reach.
const TELEOP_IK: IkOptions = IkOptions {
    tolerance_m: 1e-4,
    reached_m: 1e-3,
    damping_m: 0.02,
    max_iterations: 100,
    max_step: 0.5,
    restarts: 2,
    stalled_steps: 8,
};

/// A chain in the loop: its joints, the desired ones of the last command.
#[derive(Clone, Debug)]
pub struct ChainArm {
    chain: Arc<Chain>,
    q_rad: Vec<f64>,
    qd_rad_s: Vec<f64>,
    gains: (f64, f64),
    desired_rad: Vec<f64>,
    desired_speed_rad_s: Vec<f64>,
    desired_acceleration_rad_s2: Vec<f64>,
    commanded_m: Point,
    clamped: bool,
}

impl ChainArm {
    /// At rest at the joints of `commanded_m`, solved from home.
    pub fn at_rest(chain: Arc<Chain>, commanded_m: Point) -> Self {
        let home = chain.home();
        let (desired_rad, clamped) = desired_joints(&chain, commanded_m, &home);
        let n = desired_rad.len();
        Self {
            chain,
            q_rad: desired_rad.clone(),
            qd_rad_s: vec![0.0; n],
            gains: default_gains(),
            desired_rad,
            desired_speed_rad_s: vec![0.0; n],
            desired_acceleration_rad_s2: vec![0.0; n],
            commanded_m,
            clamped,
        }
    }

    /// The chain driven.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }
}

/// The joints for `commanded_m` from `warm` and whether it was out of
/// reach. Inside the reach bound the restarts run whenever the warm start
/// fails: an arm stretched straight at a limit (a singular configuration)
/// cannot bend back from there by the Jacobian alone.
fn desired_joints(chain: &Chain, commanded_m: Point, warm: &[f64]) -> (Vec<f64>, bool) {
    let target = Point3::new(commanded_m.x, commanded_m.y, 0.0);
    if !(target.x.is_finite() && target.y.is_finite()) {
        return (warm.to_vec(), true);
    }
    if target.coords.norm() > chain.reach_bound_m() {
        // Certainly out of reach: the tip stretched towards it from where
        // it is, no restarts (no jump to another branch).
        let short = IkOptions {
            restarts: 0,
            max_iterations: 15,
            ..TELEOP_IK
        };
        return (chain.ik_study(target, warm, &short).q, true);
    }
    let solution = chain.ik_study(target, warm, &TELEOP_IK);
    let clamped = !solution.reached(&TELEOP_IK);
    (solution.q, clamped)
}

impl DrivenArm for ChainArm {
    type Joints = Vec<f64>;

    /// As [`super::Arm::command`]: the desired speed and acceleration by
    /// finite differences at `rate_hz` (a continuous joint's the short way
    /// round), none across a clamped command; a command that is not finite
    /// is held as the last one and flagged.
    fn command(&mut self, commanded_m: Point, rate_hz: Option<f64>) {
        if !(commanded_m.x.is_finite() && commanded_m.y.is_finite()) {
            // No motion to follow: the arm holds its last desired joints, flagged.
            self.desired_speed_rad_s.fill(0.0);
            self.desired_acceleration_rad_s2.fill(0.0);
            self.clamped = true;
            return;
        }
        let (desired, clamped) = desired_joints(&self.chain, commanded_m, &self.desired_rad);
        let wraps: Vec<bool> = self
            .chain
            .dofs
            .iter()
            .map(|d| d.kind == JointKind::Continuous)
            .collect();
        let change = |j: usize| {
            let d = desired[j] - self.desired_rad[j];
            if wraps[j] {
                (d + PI).rem_euclid(TAU) - PI
            } else {
                d
            }
        };
        let n = desired.len();
        let speed: Vec<f64> = match rate_hz {
            Some(rate_hz) => (0..n).map(|j| change(j) * rate_hz).collect(),
            None => vec![0.0; n],
        };
        self.desired_acceleration_rad_s2 = match rate_hz {
            Some(rate_hz) if !clamped && !self.clamped => (0..n)
                .map(|j| (speed[j] - self.desired_speed_rad_s[j]) * rate_hz)
                .collect(),
            _ => vec![0.0; n],
        };
        self.desired_speed_rad_s = speed;
        self.desired_rad = desired;
        self.commanded_m = commanded_m;
        self.clamped = clamped;
    }

    fn run_ticks(&mut self, ticks: u64) {
        let dt_s = 1.0 / CONTROL_RATE_HZ;
        for _ in 0..ticks {
            computed_torque_step(
                (&mut self.q_rad, &mut self.qd_rad_s),
                (
                    &self.desired_rad,
                    &self.desired_speed_rad_s,
                    &self.desired_acceleration_rad_s2,
                ),
                self.gains,
                dt_s,
            );
            // The joints' hard stops: an overshoot past a limit stops there.
            for ((q, qd), dof) in self
                .q_rad
                .iter_mut()
                .zip(&mut self.qd_rad_s)
                .zip(&self.chain.dofs)
            {
                let stopped = dof.clamp(*q);
                if stopped != *q {
                    *q = stopped;
                    *qd = 0.0;
                }
            }
        }
    }

    fn reached_m(&self) -> Point {
        self.chain
            .study_frame
            .to_planar(self.chain.tip_position_base(&self.q_rad))
    }

    fn commanded_m(&self) -> Point {
        self.commanded_m
    }

    fn clamped(&self) -> bool {
        self.clamped
    }

    fn joints_rad(&self) -> Vec<f64> {
        self.q_rad.clone()
    }

    fn joint_speeds_rad_s(&self) -> Vec<f64> {
        self.qd_rad_s.clone()
    }

    fn settled(&self) -> bool {
        self.q_rad
            .iter()
            .zip(&self.desired_rad)
            .zip(&self.qd_rad_s)
            .all(|((q, d), qd)| (q - d).abs() < 1e-9 && qd.abs() < 1e-9)
    }
}
