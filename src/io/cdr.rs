//! The ROS 2 messages of a session, in CDR (little-endian, 4-byte
//! encapsulation header) via the `cdr` crate, and their `ros2msg` schema texts.

use serde::{Deserialize, Deserializer, Serialize};

/// A CDR string read as the sequence of bytes it is on the wire (a `u32`
/// length with the terminating NUL, then the bytes), so a length the input
/// cannot hold fails at the end of the input instead of allocating it
/// first: the `cdr` crate's own string reader allocates the claimed length
/// before it checks it (found by the fuzz tests: 1.8 GB for a 1.3 MB file).
fn cdr_string<'de, D: Deserializer<'de>>(deserializer: D) -> Result<String, D::Error> {
    struct Bytes;
    impl<'de> serde::de::Visitor<'de> for Bytes {
        type Value = Vec<u8>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a CDR string")
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<u8>, A::Error> {
            // Grown as bytes arrive, whatever the length says.
            let mut bytes = Vec::new();
            while let Some(b) = seq.next_element::<u8>()? {
                bytes.push(b);
            }
            Ok(bytes)
        }
    }
    let mut bytes = deserializer.deserialize_seq(Bytes)?;
    if bytes.last() == Some(&0) {
        bytes.pop();
    }
    String::from_utf8(bytes).map_err(serde::de::Error::custom)
}

/// A sequence of CDR strings, each read by [`cdr_string`].
fn cdr_strings<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Vec<String>, D::Error> {
    struct Text(String);
    impl<'de> Deserialize<'de> for Text {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            cdr_string(d).map(Text)
        }
    }
    let texts: Vec<Text> = Vec::deserialize(deserializer)?;
    Ok(texts.into_iter().map(|t| t.0).collect())
}

/// `builtin_interfaces/msg/Time`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// Nanoseconds since the clock's epoch.
    pub fn to_ns(self) -> i64 {
        i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
    }

    /// From nanoseconds; `None` outside the i32 seconds range of ROS 2 time.
    pub fn from_ns(ns: i64) -> Option<Self> {
        let sec = i32::try_from(ns.div_euclid(1_000_000_000)).ok()?;
        let nanosec = ns.rem_euclid(1_000_000_000) as u32;
        Some(Self { sec, nanosec })
    }
}

/// `std_msgs/msg/Header`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    #[serde(deserialize_with = "cdr_string")]
    pub frame_id: String,
}

/// `geometry_msgs/msg/Point`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

/// `geometry_msgs/msg/PointStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PointStamped {
    pub header: Header,
    pub point: Point3,
}

/// `geometry_msgs/msg/Pose`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub position: Point3,
    pub orientation: Quaternion,
}

/// `geometry_msgs/msg/PoseStamped` (accepted on the hand topics; position used).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    pub header: Header,
    pub pose: Pose,
}

/// `sensor_msgs/msg/JointState`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    pub header: Header,
    #[serde(deserialize_with = "cdr_strings")]
    pub name: Vec<String>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
}

/// `geometry_msgs/msg/Vector3`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `geometry_msgs/msg/Transform`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    pub translation: Vector3,
    pub rotation: Quaternion,
}

/// `geometry_msgs/msg/TransformStamped`: `header.frame_id` is the parent,
/// `child_frame_id` the child; the transform maps child coordinates into the parent.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TransformStamped {
    pub header: Header,
    #[serde(deserialize_with = "cdr_string")]
    pub child_frame_id: String,
    pub transform: Transform,
}

/// `tf2_msgs/msg/TFMessage` (`/tf`, `/tf_static`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TfMessage {
    pub transforms: Vec<TransformStamped>,
}

/// `warpbench_msgs/msg/TaskEvent`: a task's target onset, selection,
/// time-out or clamp change (the task session format).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TaskEvent {
    pub header: Header,
    /// `onset`, `selection`, `timeout`, `clamp_on` or `clamp_off`.
    #[serde(deserialize_with = "cdr_string")]
    pub kind: String,
    /// Index of the condition in the block's design.
    pub condition: u32,
    /// 0 starts the condition's sequence; 1 … N are its trials.
    pub trial: u32,
    pub amplitude_m: f64,
    pub width_m: f64,
    /// The trial's target centre, robot shoulder frame, metres (z 0).
    pub target: Point3,
}

pub const POINT_STAMPED: &str = "geometry_msgs/msg/PointStamped";
pub const TASK_EVENT: &str = "warpbench_msgs/msg/TaskEvent";
pub const TRANSFORM_STAMPED: &str = "geometry_msgs/msg/TransformStamped";
pub const TF_MESSAGE: &str = "tf2_msgs/msg/TFMessage";
pub const POSE_STAMPED: &str = "geometry_msgs/msg/PoseStamped";
pub const JOINT_STATE: &str = "sensor_msgs/msg/JointState";

const SEPARATOR: &str =
    "================================================================================\n";
const HEADER_DEF: &str = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n";
const TIME_DEF: &str = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
const POINT_DEF: &str = "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n";
const POSE_DEF: &str = "MSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation\n";
const QUATERNION_DEF: &str =
    "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n";
const TRANSFORM_DEF: &str =
    "MSG: geometry_msgs/Transform\nVector3 translation\nQuaternion rotation\n";
const VECTOR3_DEF: &str = "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";
const TRANSFORM_STAMPED_DEF: &str = "MSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\nTransform transform\n";

/// The full concatenated `ros2msg` definition of `geometry_msgs/msg/PointStamped`.
pub fn point_stamped_schema() -> String {
    format!(
        "std_msgs/Header header\nPoint point\n{SEPARATOR}{HEADER_DEF}{SEPARATOR}{TIME_DEF}{SEPARATOR}{POINT_DEF}"
    )
}

/// The full concatenated `ros2msg` definition of `geometry_msgs/msg/PoseStamped`.
pub fn pose_stamped_schema() -> String {
    format!(
        "std_msgs/Header header\nPose pose\n{SEPARATOR}{HEADER_DEF}{SEPARATOR}{TIME_DEF}{SEPARATOR}{POSE_DEF}\
         {SEPARATOR}{POINT_DEF}{SEPARATOR}{QUATERNION_DEF}"
    )
}

/// The full concatenated `ros2msg` definition of `geometry_msgs/msg/TransformStamped`.
pub fn transform_stamped_schema() -> String {
    format!(
        "std_msgs/Header header\nstring child_frame_id\nTransform transform\n{}",
        transform_dependencies()
    )
}

/// The full concatenated `ros2msg` definition of `tf2_msgs/msg/TFMessage`.
pub fn tf_message_schema() -> String {
    format!(
        "geometry_msgs/TransformStamped[] transforms\n{SEPARATOR}{TRANSFORM_STAMPED_DEF}{}",
        transform_dependencies()
    )
}

fn transform_dependencies() -> String {
    format!(
        "{SEPARATOR}{HEADER_DEF}{SEPARATOR}{TIME_DEF}{SEPARATOR}{TRANSFORM_DEF}{SEPARATOR}{VECTOR3_DEF}\
         {SEPARATOR}{QUATERNION_DEF}"
    )
}

/// The full concatenated `ros2msg` definition of `sensor_msgs/msg/JointState`.
pub fn joint_state_schema() -> String {
    format!(
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n\
         {SEPARATOR}{HEADER_DEF}{SEPARATOR}{TIME_DEF}"
    )
}

/// The full concatenated `ros2msg` definition of `warpbench_msgs/msg/TaskEvent`.
pub fn task_event_schema() -> String {
    format!(
        "std_msgs/Header header\nstring kind\nuint32 condition\nuint32 trial\nfloat64 amplitude_m\n\
         float64 width_m\ngeometry_msgs/Point target\n{SEPARATOR}{HEADER_DEF}{SEPARATOR}{TIME_DEF}{SEPARATOR}{POINT_DEF}"
    )
}

/// Encodes a message as CDR little-endian with its encapsulation header.
pub fn encode<T: Serialize>(message: &T) -> Result<Vec<u8>, cdr::Error> {
    cdr::serialize::<_, _, cdr::CdrLe>(message, cdr::Infinite)
}

/// Decodes a CDR message (either byte order, as its encapsulation header says).
pub fn decode<'de, T: Deserialize<'de>>(bytes: &[u8]) -> Result<T, cdr::Error> {
    cdr::deserialize(bytes)
}

/// Fast path for the hot loop of writing: `geometry_msgs/msg/PointStamped`
/// encoded into `out` (cleared first) — the bytes [`encode`] gives, without
/// serde or a fresh allocation per message. Layout as in
/// [`decode_point_stamped_le`].
pub fn encode_point_stamped_le(out: &mut Vec<u8>, stamp: Time, frame_id: &str, point: [f64; 3]) {
    out.clear();
    out.extend_from_slice(&[0x00, 0x01, 0x00, 0x00]);
    out.extend_from_slice(&stamp.sec.to_le_bytes());
    out.extend_from_slice(&stamp.nanosec.to_le_bytes());
    // A CDR string: u32 length counting the terminating NUL, the bytes, NUL.
    out.extend_from_slice(&(frame_id.len() as u32 + 1).to_le_bytes());
    out.extend_from_slice(frame_id.as_bytes());
    out.push(0);
    // float64 aligned to 8 within the body (after the 4-byte header).
    out.resize(4 + (out.len() - 4).next_multiple_of(8), 0);
    for c in point {
        out.extend_from_slice(&c.to_le_bytes());
    }
}

/// Fast path for the hot loop of reading: a little-endian
/// `geometry_msgs/msg/PointStamped` decoded in place, as `(stamp, x, y)`.
/// `None` when the bytes are not exactly that layout — callers then fall
/// back to [`decode`], which reports the problem. Layout after the 4-byte
/// encapsulation header: `sec: i32, nanosec: u32, frame_id: u32 length + bytes`,
/// padding to 8, then `x, y, z: f64`.
pub fn decode_point_stamped_le(bytes: &[u8]) -> Option<(Time, [f64; 3])> {
    let body = bytes.strip_prefix(&[0x00, 0x01, 0x00, 0x00])?;
    let u32_at = |at: usize| -> Option<u32> {
        Some(u32::from_le_bytes(body.get(at..at + 4)?.try_into().ok()?))
    };
    let f64_at = |at: usize| -> Option<f64> {
        Some(f64::from_le_bytes(body.get(at..at + 8)?.try_into().ok()?))
    };
    let sec = u32_at(0)? as i32;
    let nanosec = u32_at(4)?;
    let frame_len = u32_at(8)? as usize;
    // A CDR string holds its terminating NUL; its length counts it.
    if frame_len == 0 || body.get(12 + frame_len - 1) != Some(&0) {
        return None;
    }
    let point_at = (12 + frame_len).next_multiple_of(8);
    if body.len() < point_at + 24 {
        return None;
    }
    Some((
        Time { sec, nanosec },
        [
            f64_at(point_at)?,
            f64_at(point_at + 8)?,
            f64_at(point_at + 16)?,
        ],
    ))
}

/// A little-endian `sensor_msgs/msg/JointState` read directly: its stamp,
/// its joint names (only when `with_names`: a session's names are read
/// once) and positions; `None` when it is not exactly that layout (the
/// caller then decodes it through serde, which reports what is wrong).
/// Every length is checked against the bytes before anything is reserved.
pub fn decode_joint_state_le(
    bytes: &[u8],
    with_names: bool,
) -> Option<(Time, Vec<String>, Vec<f64>)> {
    let body = bytes.strip_prefix(&[0x00, 0x01, 0x00, 0x00])?;
    let u32_at = |at: usize| -> Option<u32> {
        Some(u32::from_le_bytes(
            body.get(at..at.checked_add(4)?)?.try_into().ok()?,
        ))
    };
    let string_at = |at: usize| -> Option<(&[u8], usize)> {
        let at = at.next_multiple_of(4);
        let len = u32_at(at)? as usize;
        let text = body.get(at + 4..(at + 4).checked_add(len)?)?;
        let (&nul, text) = text.split_last()?;
        (nul == 0).then_some((text, at + 4 + len))
    };
    let stamp = Time {
        sec: u32_at(0)? as i32,
        nanosec: u32_at(4)?,
    };
    let (_, mut at) = string_at(8)?;
    let at_count = at.next_multiple_of(4);
    let names = u32_at(at_count)? as usize;
    // Each name takes at least 5 bytes: no more names than the bytes hold.
    if names > body.len() / 5 {
        return None;
    }
    at = at_count + 4;
    let mut out_names = Vec::new();
    for _ in 0..names {
        let (text, next) = string_at(at)?;
        if with_names {
            out_names.push(String::from_utf8(text.to_vec()).ok()?);
        }
        at = next;
    }
    let at_count = at.next_multiple_of(4);
    let positions = u32_at(at_count)? as usize;
    if positions == 0 {
        return Some((stamp, out_names, Vec::new()));
    }
    let first = (at_count + 4).next_multiple_of(8);
    let values = body.get(first..first.checked_add(positions.checked_mul(8)?)?)?;
    let out_positions = values
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
        .collect();
    Some((stamp, out_names, out_positions))
}
