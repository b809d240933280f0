//! The PR2's right arm in space: shoulder pan, shoulder lift and elbow flex,
//! from the PR2 URDF (pr2_description, `arm.urdf.xacro`): the lift axis
//! 0.1 m out from the pan axis, a 0.4 m upper arm, a 0.321 m forearm (to
//! the wrist). Frame: the robot's shoulder frame, X right, Y forward, Z up,
//! origin on the pan axis at the lift axis' height.
//!
//! Joint conventions are the URDF's: pan about +Z, 0 facing forward,
//! positive to the left; lift and elbow flex about the arm's pitch axis,
//! positive *down* (lift) and negative to bend (elbow).

use crate::fit::Point3;

/// Pan axis to lift axis, metres (`r_shoulder_lift_link` origin).
pub const PAN_TO_LIFT_M: f64 = 0.1;
/// Lift axis to elbow flex axis, metres (upper arm roll + upper arm).
pub const UPPER_ARM_M: f64 = 0.4;
/// Elbow flex axis to the wrist, metres.
pub const FOREARM_M: f64 = 0.321;
/// The robot's arm length `L_robot`, metres (as the planar arm's).
pub const ARM_M: f64 = PAN_TO_LIFT_M + UPPER_ARM_M + FOREARM_M;
/// Joint names as in the PR2 URDF.
pub const JOINT_NAMES: [&str; 3] = [
    "r_shoulder_pan_joint",
    "r_shoulder_lift_joint",
    "r_elbow_flex_joint",
];
/// Joint limits `[lower, upper]`, radians, from the URDF (right arm,
/// `reflect = −1`): pan `−π/4 ∓ 1.5` (`shoulder_v0/shoulder.urdf.xacro`),
/// lift −0.5236…1.3963 (same file), elbow flex −2.3213…0
/// (`upper_arm_v0/upper_arm.urdf.xacro`).
#[allow(clippy::approx_constant)] // −0.5236 is the URDF's number, not −π/6
pub const LIMITS_RAD: [[f64; 2]; 3] = [
    [
        -std::f64::consts::FRAC_PI_4 - 1.5,
        -std::f64::consts::FRAC_PI_4 + 1.5,
    ],
    [-0.5236, 1.3963],
    [-2.3213, 0.0],
];

/// Pan, lift and elbow flex, radians.
pub type Joints3 = [f64; 3];

/// Hand position for joint angles: in the arm's vertical plane the distance
/// from the pan axis is `ρ = 0.1 + L1·cos a + L2·cos b` and the height
/// `z = −(L1·sin a + L2·sin b)` (`a = q_lift`, `b = q_lift + q_elbow`); the
/// plane faces `(−sin q_pan, cos q_pan)`.
pub fn forward_kinematics(q: Joints3) -> Point3 {
    let (a, b) = (q[1], q[1] + q[2]);
    let rho = PAN_TO_LIFT_M + UPPER_ARM_M * a.cos() + FOREARM_M * b.cos();
    let z = -(UPPER_ARM_M * a.sin() + FOREARM_M * b.sin());
    let (s, c) = q[0].sin_cos();
    Point3::new(-rho * s, rho * c, z)
}

/// Joint angles that put the hand at `p`, elbow below the shoulder–hand
/// line (elbow flex negative), each clamped to its URDF limits; the flag is
/// true when `p` is out of reach or a joint was clamped (the hand then goes
/// to the nearest configuration this gives).
pub fn inverse_kinematics(p: Point3) -> (Joints3, bool) {
    let pan = (-p.x).atan2(p.y);
    let u = p.x.hypot(p.y) - PAN_TO_LIFT_M;
    let w = -p.z;
    let cos_elbow =
        (u * u + w * w - UPPER_ARM_M.powi(2) - FOREARM_M.powi(2)) / (2.0 * UPPER_ARM_M * FOREARM_M);
    let mut clamped = !(-1.0..=1.0).contains(&cos_elbow);
    let elbow = -cos_elbow.clamp(-1.0, 1.0).acos();
    let lift = w.atan2(u) - (FOREARM_M * elbow.sin()).atan2(UPPER_ARM_M + FOREARM_M * elbow.cos());
    let mut q = [pan, lift, elbow];
    for (angle, [lower, upper]) in q.iter_mut().zip(LIMITS_RAD) {
        if *angle < lower || *angle > upper {
            clamped = true;
            *angle = angle.clamp(lower, upper);
        }
    }
    (q, clamped)
}
