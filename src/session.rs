//! One recording as it was captured (docs/design.md §3): the human and robot hand
//! streams on their own clocks, optional robot joint states, and metadata.
//! Pure data; `io::mcap` reads and writes it, `sim` makes it, `prep` pairs it.

use crate::fit::Point;

/// A position with its stamp (nanoseconds on the stream's own clock).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StampedPoint {
    pub stamp_ns: i64,
    /// x, y in metres: what the 2-D pipeline uses.
    pub position_m: Point,
    /// z in metres: carried through files (imported captures keep it), ignored in 2-D.
    pub z_m: f64,
}

/// Robot joint states (`sensor_msgs/msg/JointState`), positions only.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointStates {
    pub names: Vec<String>,
    pub stamps_ns: Vec<i64>,
    /// One row per stamp, one column per name, radians.
    pub positions_rad: Vec<Vec<f64>>,
}

/// The `warpbench` metadata record of a session.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionMeta {
    pub subject: String,
    pub motion: String,
    pub viewing: String,
    pub human_arm_m: f64,
    pub robot_arm_m: f64,
}

/// The metadata keys, in the order they are documented.
pub const META_KEYS: [&str; 5] = ["subject", "motion", "viewing", "human_arm_m", "robot_arm_m"];

/// One recording: two unsynchronized hand streams and their metadata.
#[derive(Clone, Debug, PartialEq)]
pub struct Session {
    pub meta: SessionMeta,
    /// Motion capture of the human wrist, ~120 Hz with dropouts.
    pub human: Vec<StampedPoint>,
    /// The robot's hand, irregular ~1 kHz.
    pub robot: Vec<StampedPoint>,
    pub joints: Option<JointStates>,
}

/// Frame ids of the two streams.
pub const HUMAN_FRAME: &str = "human_shoulder";
pub const ROBOT_FRAME: &str = "robot_shoulder";
/// Topics of the two streams and the joint states.
pub const HUMAN_TOPIC: &str = "/human/hand";
pub const ROBOT_TOPIC: &str = "/robot/hand";
pub const JOINTS_TOPIC: &str = "/robot/joint_states";
