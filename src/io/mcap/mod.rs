//! Sessions as ROS 2 compatible MCAP files (docs/design.md §3).
//!
//! Writing: profile `ros2`, zstd chunks, topics `/human/hand` and
//! `/robot/hand` (`geometry_msgs/msg/PointStamped`), optionally
//! `/robot/joint_states` (`sensor_msgs/msg/JointState`), schema encoding
//! `ros2msg`, message encoding `cdr`, and a metadata record `warpbench`.
//!
//! Reading accepts what other ROS 2 tools write: chunked or not, zstd, lz4
//! or uncompressed, with or without summary and indexes (the file is streamed
//! front to back), unknown topics ignored, `geometry_msgs/msg/PoseStamped`
//! on the hand topics (position used).
//!
//! The module's parts: [`error`] (what went wrong, and where), `framing`
//! (MCAP's records as the reader walks them), [`read`] (the streamed
//! session reader, and the task sessions' scan) and [`mod@write`] (the ROS 2
//! writer).

pub mod error;
mod framing;
pub mod read;
pub mod write;

pub use error::{SessionError, SessionProblem};
pub(crate) use read::{TaskScan, scan_task_bytes, scan_task_file};
pub use read::{parse_session, read_session};
pub use write::{Compression, session_bytes, write_session};
pub(crate) use write::{
    add_point_schema, encode_error, ros_time, ros2_writer, write_message, write_point_topic,
};

/// Name of the metadata record that carries [`crate::session::SessionMeta`].
pub const METADATA_NAME: &str = "warpbench";
/// Name of the metadata record of a task session (`io::task_session`).
pub const TASK_METADATA_NAME: &str = "warpbench_task";
/// The topic of a task session's events.
pub const EVENTS_TOPIC: &str = "/task/events";
