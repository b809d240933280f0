//! A simulated recording the way a lab would have it (`simulate --raw`):
//! the person as motion-capture markers in a lab frame (y up, millimetres,
//! rotated and offset from the shoulder frame, the simulator's dropouts as
//! invalid hand samples), the robot as a ROS base frame (REP 103) pose and
//! its joint states. Importing these gives back the session. Pure.

use nalgebra::Vector3;

use crate::SAMPLE_RATE_HZ;
use crate::prep::capture_rate::frames_on_grid;
use crate::prep::shoulder::{ShoulderFrame, UpAxis};
use crate::session::Session;

/// Marker labels of the raw capture: right shoulder, left shoulder (medial), hand.
pub const MARKERS: [&str; 3] = ["RSHO", "LSHO", "RFIN"];
/// The lab's up axis in the raw capture (as OptiTrack and many labs use).
pub const LAB_UP: &str = "+y";
/// Shoulder width (right to left shoulder marker), metres.
const SHOULDER_WIDTH_M: f64 = 0.36;
/// The robot's shoulder (r_shoulder_pan_link) in its base_link, metres (PR2 URDF).
pub const ROBOT_ORIGIN_M: [f64; 3] = [-0.05, -0.188, 0.959];
/// Frame of the raw robot pose.
pub const ROBOT_BASE_FRAME: &str = "base_link";
/// Extra joints of the raw joint states, written around the arm's two.
pub const EXTRA_JOINTS: [(&str, f64); 2] =
    [("torso_lift_joint", 0.15), ("r_upper_arm_roll_joint", 0.0)];

/// A capture in millimetres: frames × [`MARKERS`], `None` = invalid.
#[derive(Clone, Debug, PartialEq)]
pub struct RawCapture {
    pub rate_hz: f64,
    pub points_mm: Vec<Option<[f64; 3]>>,
}

/// The subject's lab placement: shoulder frame in lab coordinates (y up).
pub fn lab_frame(subject_index: usize) -> ShoulderFrame {
    let yaw = (20.0 + 7.0 * subject_index as f64).to_radians();
    let up: UpAxis = LAB_UP.parse().unwrap_or_default();
    let shoulder = Vector3::new(0.8 + 0.05 * subject_index as f64, 1.42, -0.3);
    let right = Vector3::new(yaw.cos(), 0.0, yaw.sin());
    let medial = shoulder - right * SHOULDER_WIDTH_M;
    // The lab geometry is fixed above: width 0.36 m across the up axis.
    ShoulderFrame::new(shoulder, medial, up).unwrap_or(ShoulderFrame {
        origin_m: shoulder,
        x: right,
        y: up.vector().cross(&right),
        z: up.vector(),
    })
}

/// The session's human stream as a capture at `rate_hz`, frame 0 at the
/// first recorded sample. At 120 Hz each frame is a sample (or a dropout);
/// at other rates a frame interpolates the two 120 Hz samples around it
/// (invalid when either is missing) — the importer's resampling run the
/// other way ([`frames_on_grid`]).
pub fn raw_capture(session: &Session, frame: &ShoulderFrame, rate_hz: f64) -> RawCapture {
    let Some(first) = session.human.first() else {
        return RawCapture {
            rate_hz,
            points_mm: Vec::new(),
        };
    };
    // Sample ticks on the 120 Hz motion-capture clock.
    let tick = |stamp_ns: i64| {
        ((stamp_ns - first.stamp_ns) as f64 * SAMPLE_RATE_HZ / 1e9).round() as usize
    };
    let ticks = session.human.last().map_or(0, |l| tick(l.stamp_ns)) + 1;
    let mut at_tick: Vec<Option<[f64; 3]>> = vec![None; ticks];
    for s in &session.human {
        at_tick[tick(s.stamp_ns)] = Some([s.position_m.x, s.position_m.y, s.z_m]);
    }
    // Frame 0 is tick 0 (a sample): the capture's frames from the 120 Hz ticks.
    let (_, hand) = frames_on_grid(&at_tick, SAMPLE_RATE_HZ, rate_hz);
    let to_mm = |p: [f64; 3]| p.map(|c| c * 1e3);
    let shoulder = to_mm(frame.to_lab([0.0; 3]));
    let medial = to_mm(frame.to_lab([-SHOULDER_WIDTH_M, 0.0, 0.0]));
    let mut points_mm = Vec::with_capacity(hand.len() * MARKERS.len());
    for h in hand {
        points_mm.push(Some(shoulder));
        points_mm.push(Some(medial));
        points_mm.push(h.map(|h| to_mm(frame.to_lab(h))));
    }
    RawCapture { rate_hz, points_mm }
}

/// The robot hand in the base frame (REP 103: x forward, y left), metres:
/// `x = Y + o_x`, `y = −X + o_y`, `z = z + o_z`.
pub fn robot_base_position(x_m: f64, y_m: f64, z_m: f64) -> [f64; 3] {
    [
        y_m + ROBOT_ORIGIN_M[0],
        -x_m + ROBOT_ORIGIN_M[1],
        z_m + ROBOT_ORIGIN_M[2],
    ]
}
