//! The PR2's right arm in its horizontal plane: a two-link arm (shoulder pan
//! → elbow 0.1 + 0.4 m, elbow → wrist 0.321 m, from the PR2 URDF) whose
//! shoulder and elbow follow pre-set joint trajectories under a joint-space
//! PD controller; the recorded hand is its forward kinematics.

use crate::fit::Point;

/// Shoulder pan axis to elbow flex axis, metres (0.1 m offset + 0.4 m upper arm).
pub const UPPER_ARM_M: f64 = 0.5;
/// Elbow flex axis to wrist, metres.
pub const FOREARM_M: f64 = 0.321;
/// The robot's arm length `L_robot`, metres.
pub const ARM_M: f64 = UPPER_ARM_M + FOREARM_M;
/// Joint names as in the PR2 URDF.
pub const JOINT_NAMES: [&str; 2] = ["r_shoulder_pan_joint", "r_elbow_flex_joint"];

/// Shoulder and elbow angles, radians; the shoulder from +x counter-clockwise,
/// the elbow relative to the upper arm.
pub type Joints = [f64; 2];

/// The PR2's link lengths `[L1, L2]`, metres.
pub const LINKS_M: [f64; 2] = [UPPER_ARM_M, FOREARM_M];

/// Hand position for joint angles: `p = L1·u(q1) + L2·u(q1 + q2)`, the PR2's links.
pub fn forward_kinematics(q: Joints) -> Point {
    forward_kinematics_links(q, LINKS_M)
}

/// The planar two-link forward kinematics with links `[L1, L2]` (metres):
/// `p = L1·u(q1) + L2·u(q1 + q2)`, `u(a) = (cos a, sin a)`; the importer's
/// joint-state robots use it with `--robot-links-m`.
pub fn forward_kinematics_links(q: Joints, links_m: [f64; 2]) -> Point {
    let (s1, c1) = q[0].sin_cos();
    let (s12, c12) = (q[0] + q[1]).sin_cos();
    Point::new(
        links_m[0] * c1 + links_m[1] * c12,
        links_m[0] * s1 + links_m[1] * s12,
    )
}

/// Joint angles that put the hand at `p`, elbow out to the right (q2 ≥ 0);
/// `None` when `p` is out of reach.
pub fn inverse_kinematics(p: Point) -> Option<Joints> {
    let d2 = p.x * p.x + p.y * p.y;
    let cos_q2 = (d2 - UPPER_ARM_M.powi(2) - FOREARM_M.powi(2)) / (2.0 * UPPER_ARM_M * FOREARM_M);
    if !(-1.0..=1.0).contains(&cos_q2) {
        return None;
    }
    let q2 = cos_q2.acos();
    let q1 = p.y.atan2(p.x) - (FOREARM_M * q2.sin()).atan2(UPPER_ARM_M + FOREARM_M * q2.cos());
    Some([q1, q2])
}

/// A joint-space PD controller with velocity feed-forward on a unit-inertia
/// arm (computed-torque style): `q̈ = Kp·(q_d − q) + Kd·(q̇_d − q̇)`.
/// `N` joints: 2 for the planar arm, 3 for the arm in space ([`super::pr2_spatial`]).
#[derive(Clone, Copy, Debug)]
pub struct JointController<const N: usize = 2> {
    pub q: [f64; N],
    pub qd: [f64; N],
    /// Proportional gain, 1/s² (natural frequency ω = √Kp).
    pub kp: f64,
    /// Derivative gain, 1/s.
    pub kd: f64,
}

impl<const N: usize> JointController<N> {
    /// At rest at `q`, with a ~6 Hz, well-damped loop.
    pub fn at_rest(q: [f64; N]) -> Self {
        let omega = 2.0 * std::f64::consts::PI * 6.0;
        Self {
            q,
            qd: [0.0; N],
            kp: omega * omega,
            kd: 2.0 * 0.9 * omega,
        }
    }

    /// One semi-implicit Euler step of `dt_s` towards the desired state.
    pub fn step(&mut self, desired: [f64; N], desired_velocity: [f64; N], dt_s: f64) {
        for i in 0..N {
            let acceleration =
                self.kp * (desired[i] - self.q[i]) + self.kd * (desired_velocity[i] - self.qd[i]);
            self.qd[i] += acceleration * dt_s;
            self.q[i] += self.qd[i] * dt_s;
        }
    }
}
