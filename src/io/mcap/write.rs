//! The ROS 2 session writer: profile `ros2`, the chosen chunk compression,
//! the hand topics, the optional joint states and the metadata record.

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;

use super::METADATA_NAME;
use super::error::{SessionError, SessionProblem, fail};
use crate::io::atomic::write_atomic;
use crate::io::cdr::{self, Header, JointState, Time};
use crate::session::{
    HUMAN_FRAME, HUMAN_TOPIC, JOINTS_TOPIC, META_KEYS, ROBOT_FRAME, ROBOT_TOPIC, Session,
    SessionMeta,
};

/// The metadata record's map, keys as documented.
fn meta_map(meta: &SessionMeta) -> BTreeMap<String, String> {
    let values = [
        meta.subject.clone(),
        meta.motion.clone(),
        meta.viewing.clone(),
        meta.human_arm_m.to_string(),
        meta.robot_arm_m.to_string(),
    ];
    META_KEYS
        .iter()
        .map(|k| k.to_string())
        .zip(values)
        .collect()
}

/// Chunk compression of written sessions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Compression {
    #[default]
    Zstd,
    Lz4,
    None,
}

/// A ROS 2 profile MCAP writer into memory, chunks compressed as asked.
pub(crate) fn ros2_writer(
    compression: Compression,
) -> Result<mcap::Writer<Cursor<Vec<u8>>>, SessionProblem> {
    mcap::WriteOptions::new()
        .profile("ros2")
        .library(concat!("warpbench ", env!("CARGO_PKG_VERSION")))
        .compression(match compression {
            Compression::Zstd => Some(mcap::Compression::Zstd),
            Compression::Lz4 => Some(mcap::Compression::Lz4),
            Compression::None => None,
        })
        .create(Cursor::new(Vec::new()))
        .map_err(encode_error)
}

pub(crate) fn encode_error(e: mcap::McapError) -> SessionProblem {
    SessionProblem::Encode(e.to_string())
}

/// The `geometry_msgs/msg/PointStamped` schema, added to `writer`.
pub(crate) fn add_point_schema<W: std::io::Write + std::io::Seek>(
    writer: &mut mcap::Writer<W>,
) -> Result<u16, SessionProblem> {
    writer
        .add_schema(
            cdr::POINT_STAMPED,
            "ros2msg",
            cdr::point_stamped_schema().as_bytes(),
        )
        .map_err(encode_error)
}

/// A `PointStamped` topic in `frame` of `(stamp_ns, [x, y, z])` samples.
pub(crate) fn write_point_topic<W: std::io::Write + std::io::Seek>(
    writer: &mut mcap::Writer<W>,
    point_schema: u16,
    (topic, frame): (&str, &str),
    samples: impl Iterator<Item = (i64, [f64; 3])>,
    sequence: &mut u32,
) -> Result<(), SessionProblem> {
    let channel = writer
        .add_channel(point_schema, topic, "cdr", &BTreeMap::new())
        .map_err(encode_error)?;
    let mut data = Vec::with_capacity(64);
    for (stamp_ns, point) in samples {
        cdr::encode_point_stamped_le(&mut data, ros_time(stamp_ns)?, frame, point);
        write_message(writer, channel, sequence, stamp_ns, &data).map_err(encode_error)?;
    }
    Ok(())
}

/// The session as MCAP bytes (deterministic: same session, same bytes).
pub fn session_bytes(
    session: &Session,
    compression: Compression,
) -> Result<Vec<u8>, SessionProblem> {
    let mut writer = ros2_writer(compression)?;
    let point_schema = add_point_schema(&mut writer)?;
    let no_metadata = BTreeMap::new();
    let mut sequence = 0u32;
    for (topic, frame, stream) in [
        (HUMAN_TOPIC, HUMAN_FRAME, &session.human),
        (ROBOT_TOPIC, ROBOT_FRAME, &session.robot),
    ] {
        let samples = stream
            .iter()
            .map(|s| (s.stamp_ns, [s.position_m.x, s.position_m.y, s.z_m]));
        write_point_topic(
            &mut writer,
            point_schema,
            (topic, frame),
            samples,
            &mut sequence,
        )?;
    }
    if let Some(joints) = &session.joints {
        let schema = writer
            .add_schema(
                cdr::JOINT_STATE,
                "ros2msg",
                cdr::joint_state_schema().as_bytes(),
            )
            .map_err(encode_error)?;
        let channel = writer
            .add_channel(schema, JOINTS_TOPIC, "cdr", &no_metadata)
            .map_err(encode_error)?;
        for (&stamp_ns, positions) in joints.stamps_ns.iter().zip(&joints.positions_rad) {
            let message = JointState {
                header: Header {
                    stamp: ros_time(stamp_ns)?,
                    frame_id: String::new(),
                },
                name: joints.names.clone(),
                position: positions.clone(),
                velocity: Vec::new(),
                effort: Vec::new(),
            };
            let data = cdr::encode(&message).map_err(|e| SessionProblem::Encode(e.to_string()))?;
            write_message(&mut writer, channel, &mut sequence, stamp_ns, &data)
                .map_err(encode_error)?;
        }
    }
    writer
        .write_metadata(&mcap::records::Metadata {
            name: METADATA_NAME.to_owned(),
            metadata: meta_map(&session.meta),
        })
        .map_err(encode_error)?;
    writer.finish().map_err(encode_error)?;
    Ok(writer.into_inner().into_inner())
}

pub(crate) fn ros_time(stamp_ns: i64) -> Result<Time, SessionProblem> {
    if stamp_ns < 0 {
        return Err(SessionProblem::Encode(format!(
            "negative stamp {stamp_ns} ns"
        )));
    }
    Time::from_ns(stamp_ns)
        .ok_or_else(|| SessionProblem::Encode(format!("stamp {stamp_ns} ns out of range")))
}

pub(crate) fn write_message<W: std::io::Write + std::io::Seek>(
    writer: &mut mcap::Writer<W>,
    channel_id: u16,
    sequence: &mut u32,
    stamp_ns: i64,
    data: &[u8],
) -> Result<(), mcap::McapError> {
    *sequence = sequence.wrapping_add(1);
    let time = stamp_ns as u64;
    let header = mcap::records::MessageHeader {
        channel_id,
        sequence: *sequence,
        log_time: time,
        publish_time: time,
    };
    writer.write_to_known_channel(&header, data)
}

/// Writes a session file atomically (temp file + rename).
pub fn write_session(
    path: &Path,
    session: &Session,
    compression: Compression,
) -> Result<(), SessionError> {
    let bytes = session_bytes(session, compression).map_err(|problem| fail(path, problem))?;
    write_atomic(path, &bytes).map_err(|e| fail(path, SessionProblem::Write(e)))
}
