//! The PR2's right arm in its horizontal plane: a two-link arm (shoulder pan
//! → elbow 0.1 + 0.4 m, elbow → wrist 0.321 m, from the PR2 URDF), its
//! forward and inverse kinematics, the URDF's joint limits in the planar
//! convention, and what a commanded hand position becomes inside them.

use std::f64::consts::{FRAC_PI_2, TAU};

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

/// Shoulder angle limits of the planar arm, radians: the URDF's
/// `r_shoulder_pan_joint` limits (`shoulder_v0/shoulder.urdf.xacro`, right
/// arm: −π/4 ∓ 1.5, 0 facing forward, positive to the left) in the planar
/// convention of [`forward_kinematics`] (from +x counter-clockwise, so
/// forward is π/2): `q1 = π/2 + pan`.
pub const SHOULDER_LIMITS_RAD: [f64; 2] = [
    FRAC_PI_2 + super::spatial::LIMITS_RAD[0][0],
    FRAC_PI_2 + super::spatial::LIMITS_RAD[0][1],
];
/// Elbow angle limits of the planar arm, radians: the URDF's
/// `r_elbow_flex_joint` −2.3213…0 (`upper_arm_v0/upper_arm.urdf.xacro`),
/// flexing in the horizontal plane (upper-arm roll turned a quarter), in the
/// planar convention where the elbow-out solution is `q2 ≥ 0`: `q2 = −flex`.
pub const ELBOW_LIMITS_RAD: [f64; 2] = [
    -super::spatial::LIMITS_RAD[2][1],
    -super::spatial::LIMITS_RAD[2][0],
];

/// `angle` clamped into `[lower, upper]` on the circle: an angle outside
/// goes to the nearer limit, measured the short way round.
fn clamp_angle(angle: f64, [lower, upper]: [f64; 2]) -> f64 {
    let angle = lower + (angle - lower).rem_euclid(TAU);
    if angle <= upper {
        return angle;
    }
    let (to_upper, to_lower) = (angle - upper, lower + TAU - angle);
    if to_upper <= to_lower { upper } else { lower }
}

/// The joints the arm is sent to for a commanded hand position, and whether
/// the command had to be changed: out of reach, its distance is brought
/// into the arm's annulus `[|L1 − L2|, L1 + L2]` along the same direction;
/// past a joint limit, that joint is clamped to its nearer limit (the elbow
/// first, then the shoulder, which keeps the reach the elbow gives).
pub fn reachable_joints(command_m: Point) -> (Joints, bool) {
    let (l1, l2) = (UPPER_ARM_M, FOREARM_M);
    let distance = command_m.coords.norm();
    let (inner, outer) = ((l1 - l2).abs(), l1 + l2);
    let reach = distance.clamp(inner * (1.0 + 1e-12), outer * (1.0 - 1e-12));
    let mut clamped = reach != distance || !distance.is_finite();
    let direction = if distance > 0.0 && distance.is_finite() {
        command_m.coords / distance
    } else {
        nalgebra::Vector2::new(0.0, 1.0)
    };
    let target = Point::from(direction * reach);
    let [mut q1, mut q2] = inverse_kinematics(target).unwrap_or([FRAC_PI_2, 0.0]);
    let elbow = q2.clamp(ELBOW_LIMITS_RAD[0], ELBOW_LIMITS_RAD[1]);
    if elbow != q2 {
        // The elbow's reach kept, the shoulder turned to face the command.
        clamped = true;
        q2 = elbow;
        let hand = forward_kinematics([0.0, q2]);
        q1 = target.y.atan2(target.x) - hand.y.atan2(hand.x);
    }
    let shoulder = clamp_angle(q1, SHOULDER_LIMITS_RAD);
    if (shoulder - q1)
        .rem_euclid(TAU)
        .min((q1 - shoulder).rem_euclid(TAU))
        > 1e-12
    {
        clamped = true;
    }
    (
        [shoulder, q2.clamp(ELBOW_LIMITS_RAD[0], ELBOW_LIMITS_RAD[1])],
        clamped,
    )
}

/// The elbow of the planar arm at joints `q`, metres: the upper arm's end,
/// `L1·(cos q1, sin q1)`.
pub fn elbow_m(q: Joints) -> Point {
    Point::new(UPPER_ARM_M * q[0].cos(), UPPER_ARM_M * q[0].sin())
}

/// The limit a hand position lies past, the first found in the order the
/// arm meets them: its reach, then the elbow, then the shoulder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ReachLimit {
    /// Farther from the shoulder than `L1 + L2`.
    BeyondReach { distance_m: f64 },
    /// Nearer to the shoulder than `|L1 − L2|`.
    InsideInnerReach { distance_m: f64 },
    /// The elbow would have to bend past its limit.
    Elbow { elbow_rad: f64 },
    /// The shoulder would have to turn past its limit.
    Shoulder { shoulder_rad: f64 },
    /// A coordinate is not finite.
    NotFinite,
}

impl std::fmt::Display for ReachLimit {
    /// "it lies 0.900 m from the shoulder, beyond the arm's reach of 0.821 m", …
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // `+ 0.0`: the elbow's lower limit is −0.0 and prints as 0.000.
        let [s_lo, s_hi] = SHOULDER_LIMITS_RAD.map(|a| a + 0.0);
        let [e_lo, e_hi] = ELBOW_LIMITS_RAD.map(|a| a + 0.0);
        match *self {
            Self::BeyondReach { distance_m } => write!(
                f,
                "it lies {distance_m:.3} m from the shoulder, beyond the arm's reach of {ARM_M:.3} m"
            ),
            Self::InsideInnerReach { distance_m } => write!(
                f,
                "it lies {distance_m:.3} m from the shoulder, inside the arm's inner reach of {:.3} m",
                (UPPER_ARM_M - FOREARM_M).abs()
            ),
            Self::Elbow { elbow_rad } => write!(
                f,
                "it needs the elbow at {elbow_rad:.3} rad, past its limits {e_lo:.3}…{e_hi:.4} rad \
                 (the arm cannot reach nearer than {:.3} m to the shoulder)",
                forward_kinematics([0.0, e_hi]).coords.norm()
            ),
            Self::Shoulder { shoulder_rad } => write!(
                f,
                "it needs the shoulder at {shoulder_rad:.3} rad, past its limits {s_lo:.3}…{s_hi:.3} rad"
            ),
            Self::NotFinite => write!(f, "its position is not finite"),
        }
    }
}

/// The limit `p` (metres, robot shoulder frame) lies past, or `None` when
/// the arm reaches it with every joint inside its limits (then
/// [`reachable_joints`] sends it there unchanged).
pub fn reach_limit(p: Point) -> Option<ReachLimit> {
    let distance_m = p.coords.norm();
    if !distance_m.is_finite() {
        return Some(ReachLimit::NotFinite);
    }
    if distance_m >= ARM_M {
        return Some(ReachLimit::BeyondReach { distance_m });
    }
    if distance_m <= (UPPER_ARM_M - FOREARM_M).abs() {
        return Some(ReachLimit::InsideInnerReach { distance_m });
    }
    let [q1, q2] = inverse_kinematics(p)?;
    if !(ELBOW_LIMITS_RAD[0]..=ELBOW_LIMITS_RAD[1]).contains(&q2) {
        return Some(ReachLimit::Elbow { elbow_rad: q2 });
    }
    let shoulder = clamp_angle(q1, SHOULDER_LIMITS_RAD);
    let off = (shoulder - q1)
        .rem_euclid(TAU)
        .min((q1 - shoulder).rem_euclid(TAU));
    (off > 1e-12).then_some(ReachLimit::Shoulder { shoulder_rad: q1 })
}
