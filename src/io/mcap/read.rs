//! The streamed session reader: what other ROS 2 tools write, front to
//! back, and the scan of a task session's file.

use std::collections::{BTreeMap, HashMap};
use std::io::{Cursor, Read, Seek, SeekFrom};
use std::path::Path;

use mcap::records::Record;

use super::error::{SessionError, SessionProblem, fail};
use super::framing::*;
use super::{EVENTS_TOPIC, METADATA_NAME, TASK_METADATA_NAME};
use crate::fit::Point;
use crate::io::cdr::{self, JointState, Point3, PointStamped, PoseStamped, Time};
use crate::session::{
    HUMAN_TOPIC, JOINTS_TOPIC, JointStates, ROBOT_TOPIC, Session, SessionMeta, StampedPoint,
};

/// What a task session file holds, as the streamed reader collected it:
/// the hand topics (whichever were present), the events, the task's metadata.
pub(crate) struct TaskScan {
    pub has_human: bool,
    pub has_robot: bool,
    pub has_events: bool,
    pub human: Vec<StampedPoint>,
    pub robot: Vec<StampedPoint>,
    pub events: Vec<cdr::TaskEvent>,
    pub metadata: Option<BTreeMap<String, String>>,
}

/// Reads a task session file with the session reader ([`read_session`]'s
/// streaming, checks and hand-topic decoding), each hand stream checked as
/// a session's is when present.
pub(crate) fn scan_task_file(path: &Path) -> Result<TaskScan, SessionError> {
    let file = std::fs::File::open(path).map_err(|e| fail(path, SessionProblem::Read(e)))?;
    scan_task(path, std::io::BufReader::with_capacity(1 << 16, file))
}

/// [`scan_task_file`] of bytes already in memory; `path` only names the source.
pub(crate) fn scan_task_bytes(path: &Path, bytes: &[u8]) -> Result<TaskScan, SessionError> {
    scan_task(path, Cursor::new(bytes))
}

fn scan_task<R: Read + Seek>(path: &Path, reader: R) -> Result<TaskScan, SessionError> {
    let c = scan(path, reader)?;
    let has = |stream: Stream| {
        c.channels
            .iter()
            .map(|(_, d)| d)
            .any(|d| matches!(d, Decoder::Point(s) | Decoder::Pose(s) if *s == stream))
    };
    let (has_human, has_robot) = (has(Stream::Human), has(Stream::Robot));
    for (present, stream, topic) in [
        (has_human, &c.human, HUMAN_TOPIC),
        (has_robot, &c.robot, ROBOT_TOPIC),
    ] {
        if present {
            check_stream(stream, topic).map_err(|problem| fail(path, problem))?;
        }
    }
    Ok(TaskScan {
        has_human,
        has_robot,
        has_events: c
            .channels
            .iter()
            .map(|(_, d)| d)
            .any(|d| *d == Decoder::Events),
        human: c.human,
        robot: c.robot,
        events: c.events,
        metadata: c.task_metadata,
    })
}

/// Reads a session file, streamed front to back: memory holds the largest
/// record the reader uses (a chunk, a few MB in practice) and the session,
/// never the file; records it does not use (another topic's messages,
/// indexes) are skipped unread.
pub fn read_session(path: &Path) -> Result<Session, SessionError> {
    let file = std::fs::File::open(path).map_err(|e| fail(path, SessionProblem::Read(e)))?;
    read_session_from(path, std::io::BufReader::with_capacity(1 << 16, file))
}

/// How the messages of one channel are decoded, and which stream they feed.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Decoder {
    Point(Stream),
    Pose(Stream),
    Joints,
    /// A task session's events.
    Events,
    Ignore,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Stream {
    Human,
    Robot,
}

impl Stream {
    fn topic(self) -> &'static str {
        match self {
            Stream::Human => HUMAN_TOPIC,
            Stream::Robot => ROBOT_TOPIC,
        }
    }
}

/// The streams being collected while a file is scanned.
#[derive(Default)]
struct Collector {
    schemas: HashMap<u16, String>,
    /// Each channel's decoder, by id: a session has a handful, so a scan
    /// beats hashing the id of every message.
    channels: Vec<(u16, Decoder)>,
    human: Vec<StampedPoint>,
    robot: Vec<StampedPoint>,
    joints: JointStates,
    events: Vec<cdr::TaskEvent>,
    metadata: Option<BTreeMap<String, String>>,
    task_metadata: Option<BTreeMap<String, String>>,
}

impl Collector {
    fn record(&mut self, record: Record<'_>) -> Result<(), SessionProblem> {
        match record {
            Record::Schema { header, .. } => {
                self.schemas.insert(header.id, header.name);
            }
            Record::Channel(channel) => {
                let schema = self
                    .schemas
                    .get(&channel.schema_id)
                    .cloned()
                    .unwrap_or_default();
                let cdr = channel.message_encoding == "cdr";
                let stream = match channel.topic.as_str() {
                    HUMAN_TOPIC => Some(Stream::Human),
                    ROBOT_TOPIC => Some(Stream::Robot),
                    _ => None,
                };
                let decoder = match (stream, channel.topic.as_str(), schema.as_str()) {
                    (Some(stream), _, cdr::POINT_STAMPED) if cdr => Decoder::Point(stream),
                    (Some(stream), _, cdr::POSE_STAMPED) if cdr => Decoder::Pose(stream),
                    (Some(_), _, _) => {
                        return Err(SessionProblem::WrongType {
                            topic: channel.topic.clone(),
                            schema,
                            encoding: channel.message_encoding.clone(),
                        });
                    }
                    (None, JOINTS_TOPIC, cdr::JOINT_STATE) if cdr => Decoder::Joints,
                    (None, EVENTS_TOPIC, cdr::TASK_EVENT) if cdr => Decoder::Events,
                    _ => Decoder::Ignore,
                };
                match self.channels.iter_mut().find(|(id, _)| *id == channel.id) {
                    Some((_, known)) => *known = decoder,
                    None => self.channels.push((channel.id, decoder)),
                }
            }
            Record::Message { header, data } => self.message(header.channel_id, &data)?,
            Record::Chunk { header, data } => self.chunk(&header, &data)?,
            Record::Metadata(record) if record.name == METADATA_NAME => {
                self.metadata = Some(record.metadata)
            }
            Record::Metadata(record) if record.name == TASK_METADATA_NAME => {
                self.task_metadata = Some(record.metadata)
            }
            _ => {}
        }
        Ok(())
    }

    /// A record parsed by the mcap crate once its fields are known to fit.
    fn parsed(&mut self, op: u8, body: &[u8]) -> Result<(), SessionProblem> {
        if !fields_fit(op, body) {
            return Err(SessionProblem::Corrupt(format!(
                "record 0x{op:02x}: a field's length runs past the record"
            )));
        }
        let record = mcap::read::parse_record(op, body)
            .map_err(|e| SessionProblem::Corrupt(e.to_string()))?;
        self.record(record)
    }

    fn decoder(&self, channel_id: u16) -> Option<Decoder> {
        self.channels
            .iter()
            .find(|(id, _)| *id == channel_id)
            .map(|&(_, decoder)| decoder)
    }

    /// Whether the messages of channel `channel_id` feed a stream (the
    /// others are skipped unread).
    fn wants(&self, channel_id: u16) -> bool {
        matches!(self.decoder(channel_id), Some(d) if d != Decoder::Ignore)
    }

    fn message(&mut self, channel_id: u16, data: &[u8]) -> Result<(), SessionProblem> {
        let bad = |topic: &str, index: usize, e: ::cdr::Error| SessionProblem::BadMessage {
            topic: topic.to_owned(),
            index,
            reason: e.to_string(),
        };
        match self.decoder(channel_id) {
            Some(Decoder::Point(stream)) => {
                let target = if stream == Stream::Human {
                    &mut self.human
                } else {
                    &mut self.robot
                };
                if let Some((stamp, [x, y, z])) = cdr::decode_point_stamped_le(data) {
                    target.push(StampedPoint {
                        stamp_ns: stamp.to_ns(),
                        position_m: Point::new(x, y),
                        z_m: z,
                    });
                } else {
                    let msg: PointStamped =
                        cdr::decode(data).map_err(|e| bad(stream.topic(), target.len(), e))?;
                    target.push(stamped(msg.header.stamp, msg.point));
                }
            }
            Some(Decoder::Pose(stream)) => {
                let target = if stream == Stream::Human {
                    &mut self.human
                } else {
                    &mut self.robot
                };
                let msg: PoseStamped =
                    cdr::decode(data).map_err(|e| bad(stream.topic(), target.len(), e))?;
                target.push(stamped(msg.header.stamp, msg.pose.position));
            }
            Some(Decoder::Joints) => {
                let index = self.joints.stamps_ns.len();
                let first = self.joints.names.is_empty();
                let (stamp, names, positions) = match cdr::decode_joint_state_le(data, first) {
                    Some(read) => read,
                    None => {
                        let msg: JointState =
                            cdr::decode(data).map_err(|e| bad(JOINTS_TOPIC, index, e))?;
                        (msg.header.stamp, msg.name, msg.position)
                    }
                };
                if first {
                    self.joints.names = names;
                }
                self.joints.stamps_ns.push(stamp.to_ns());
                self.joints.positions_rad.push(positions);
            }
            Some(Decoder::Events) => {
                let index = self.events.len();
                let event: cdr::TaskEvent =
                    cdr::decode(data).map_err(|e| bad(EVENTS_TOPIC, index, e))?;
                self.events.push(event);
            }
            Some(Decoder::Ignore) | None => {}
        }
        Ok(())
    }

    /// A chunk: decompressed whole, its message records sliced out directly
    /// (opcode, u64 length, channel id, sequence, two times, data), any other
    /// record parsed by the mcap crate.
    fn chunk(
        &mut self,
        header: &mcap::records::ChunkHeader,
        data: &[u8],
    ) -> Result<(), SessionProblem> {
        let size = usize::try_from(header.uncompressed_size)
            .ok()
            .filter(|&n| n <= 1 << 32)
            .ok_or_else(|| {
                SessionProblem::Corrupt(format!("chunk of {} bytes", header.uncompressed_size))
            })?;
        // A size far past what the data could plausibly hold is not
        // reserved up front: the output grows as it actually decompresses.
        let reserve = size.min(data.len().saturating_mul(64).saturating_add(1 << 20));
        let decompressed;
        let records: &[u8] = match header.compression.as_str() {
            "" => data,
            "zstd" if reserve == size => {
                decompressed = zstd::bulk::decompress(data, size).map_err(corrupt("zstd"))?;
                &decompressed
            }
            "zstd" => {
                let decoder = zstd::stream::read::Decoder::new(data).map_err(corrupt("zstd"))?;
                decompressed = read_capped(decoder, size, reserve).map_err(corrupt("zstd"))?;
                &decompressed
            }
            "lz4" => {
                let decoder = lz4::Decoder::new(data).map_err(corrupt("lz4"))?;
                decompressed = read_capped(decoder, size, reserve).map_err(corrupt("lz4"))?;
                &decompressed
            }
            other => {
                return Err(SessionProblem::Corrupt(format!(
                    "unsupported chunk compression {other:?}"
                )));
            }
        };
        if records.len() != size {
            return Err(SessionProblem::Corrupt(format!(
                "chunk decompressed to {} bytes, its header says {size}",
                records.len()
            )));
        }
        for record in Records::new(records) {
            let (op, body) = record?;
            match op {
                MESSAGE_OPCODE if body.len() >= 22 => {
                    self.message(u16::from_le_bytes([body[0], body[1]]), &body[22..])?;
                }
                // The only other records a chunk may hold.
                SCHEMA_OPCODE | CHANNEL_OPCODE => self.parsed(op, body)?,
                _ => {}
            }
        }
        Ok(())
    }
}

/// Parses session bytes; `path` only names the source in errors.
pub fn parse_session(path: &Path, bytes: &[u8]) -> Result<Session, SessionError> {
    read_session_from(path, Cursor::new(bytes))
}

/// The session read from `reader` ([`scan`]); `path` only names the source in errors.
fn read_session_from<R: Read + Seek>(path: &Path, reader: R) -> Result<Session, SessionError> {
    session_of(path, scan(path, reader)?)
}

/// Every record of the input walked front to back into a [`Collector`]
/// (magic, records up to the footer, the magic again); `path` only names
/// the source in errors. Every record's length is checked against what is
/// left of the input before anything is read or allocated for it.
fn scan<R: Read + Seek>(path: &Path, mut reader: R) -> Result<Collector, SessionError> {
    let failed = |problem| fail(path, problem);
    // A read that comes up short means the file shrank while it was read.
    let io = |e: std::io::Error| {
        if e.kind() == std::io::ErrorKind::UnexpectedEof {
            failed(SessionProblem::Corrupt(
                "the file is cut short (did it change while it was read?)".to_owned(),
            ))
        } else {
            failed(SessionProblem::Read(e))
        }
    };
    let total = reader.seek(SeekFrom::End(0)).map_err(io)?;
    reader.seek(SeekFrom::Start(0)).map_err(io)?;
    if total == 0 {
        return Err(failed(SessionProblem::Empty));
    }
    let magic = mcap::MAGIC.len() as u64;
    let mut word = [0u8; 9];
    if total < magic {
        return Err(failed(SessionProblem::NotMcap));
    }
    reader.read_exact(&mut word[..8]).map_err(io)?;
    if word[..8] != *mcap::MAGIC {
        return Err(failed(SessionProblem::NotMcap));
    }
    let cut = || failed(SessionProblem::Corrupt("the file is cut short".to_owned()));
    if total == magic {
        return Err(cut());
    }
    let truncated = || {
        failed(SessionProblem::Corrupt(
            "truncated record in the file".to_owned(),
        ))
    };
    let mut collector = Collector::default();
    let mut body = Vec::new();
    let mut at = magic;
    let mut footer_end = None;
    while at < total {
        if total - at < 9 {
            return Err(truncated());
        }
        reader.read_exact(&mut word).map_err(io)?;
        at += 9;
        let [op, len @ ..] = word;
        let len = u64::from_le_bytes(len);
        if len > total - at {
            return Err(truncated());
        }
        match op {
            FOOTER_OPCODE => {
                reader.seek_relative(len as i64).map_err(io)?;
                footer_end = Some(at + len);
                break;
            }
            MESSAGE_OPCODE if len >= 22 => {
                let mut head = [0u8; 22];
                reader.read_exact(&mut head).map_err(io)?;
                let channel_id = u16::from_le_bytes([head[0], head[1]]);
                if collector.wants(channel_id) {
                    read_into(&mut reader, &mut body, len - 22).map_err(io)?;
                    collector.message(channel_id, &body).map_err(failed)?;
                } else {
                    reader.seek_relative(len as i64 - 22).map_err(io)?;
                }
            }
            SCHEMA_OPCODE | CHANNEL_OPCODE | CHUNK_OPCODE | METADATA_OPCODE => {
                read_into(&mut reader, &mut body, len).map_err(io)?;
                collector.parsed(op, &body).map_err(failed)?;
            }
            _ => reader.seek_relative(len as i64).map_err(io)?,
        }
        at += len;
    }
    let mut tail = [0u8; 8];
    match footer_end {
        Some(end) if total - end == magic => {
            reader.read_exact(&mut tail).map_err(io)?;
            if tail != *mcap::MAGIC {
                return Err(cut());
            }
        }
        _ => return Err(cut()),
    }
    Ok(collector)
}

/// The session of a scanned file: both hand topics, checked, and its metadata.
fn session_of(path: &Path, collector: Collector) -> Result<Session, SessionError> {
    let Collector {
        channels,
        human,
        robot,
        joints,
        metadata,
        ..
    } = collector;
    for stream in [Stream::Human, Stream::Robot] {
        if !channels
            .iter()
            .map(|(_, d)| d)
            .any(|d| matches!(d, Decoder::Point(s) | Decoder::Pose(s) if *s == stream))
        {
            return Err(fail(
                path,
                SessionProblem::MissingTopic {
                    topic: stream.topic(),
                },
            ));
        }
    }
    for (stream, topic) in [(&human, HUMAN_TOPIC), (&robot, ROBOT_TOPIC)] {
        check_stream(stream, topic).map_err(|problem| fail(path, problem))?;
    }
    let meta = parse_meta(metadata.as_ref()).map_err(|problem| fail(path, problem))?;
    let joints = (!joints.stamps_ns.is_empty()).then_some(joints);
    Ok(Session {
        meta,
        human,
        robot,
        joints,
    })
}

/// A chunk that did not decompress with `codec`.
fn corrupt(codec: &'static str) -> impl Fn(std::io::Error) -> SessionProblem {
    move |e| SessionProblem::Corrupt(format!("{codec} chunk: {e}"))
}

fn stamped(stamp: Time, point: Point3) -> StampedPoint {
    StampedPoint {
        stamp_ns: stamp.to_ns(),
        position_m: Point::new(point.x, point.y),
        z_m: point.z,
    }
}

/// A hand stream must be non-empty, finite, and never go back in time.
fn check_stream(stream: &[StampedPoint], topic: &'static str) -> Result<(), SessionProblem> {
    if stream.is_empty() {
        return Err(SessionProblem::EmptyTopic { topic });
    }
    if let Some(index) = stream
        .iter()
        .position(|s| !(s.position_m.x.is_finite() && s.position_m.y.is_finite()))
    {
        return Err(SessionProblem::NonFinite { topic, index });
    }
    if let Some(i) = stream
        .windows(2)
        .position(|w| w[1].stamp_ns < w[0].stamp_ns)
    {
        return Err(SessionProblem::StampsBackwards {
            topic,
            index: i + 1,
            stamp_ns: stream[i + 1].stamp_ns,
            previous_ns: stream[i].stamp_ns,
        });
    }
    Ok(())
}

fn parse_meta(metadata: Option<&BTreeMap<String, String>>) -> Result<SessionMeta, SessionProblem> {
    let metadata = metadata.ok_or(SessionProblem::MissingMetadata)?;
    let get = |key: &'static str| {
        metadata
            .get(key)
            .map(|v| v.trim().to_owned())
            .filter(|v| !v.is_empty())
            .ok_or(SessionProblem::MissingMetadataKey { key })
    };
    let length = |key: &'static str| -> Result<f64, SessionProblem> {
        let text = get(key)?;
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
            _ => Err(SessionProblem::BadMetadataValue { key, value: text }),
        }
    };
    Ok(SessionMeta {
        subject: get("subject")?,
        motion: get("motion")?,
        viewing: get("viewing")?,
        human_arm_m: length("human_arm_m")?,
        robot_arm_m: length("robot_arm_m")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::mcap::{Compression, session_bytes};

    /// Bytes that claim (to `seek`) to be longer than they are: a file that
    /// shrinks after it is opened, as one overwritten while it is read.
    struct Shrunk {
        bytes: Cursor<Vec<u8>>,
        claimed_len: u64,
    }

    impl Read for Shrunk {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            self.bytes.read(buf)
        }
    }

    impl Seek for Shrunk {
        fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
            match pos {
                SeekFrom::End(offset) => Ok(self.claimed_len.saturating_add_signed(offset)),
                other => self.bytes.seek(other),
            }
        }
    }

    #[test]
    fn a_file_that_shrinks_while_it_is_read_is_reported_cut_short()
    -> Result<(), Box<dyn std::error::Error>> {
        let session = crate::session::Session {
            meta: SessionMeta {
                subject: "01".into(),
                motion: "1".into(),
                viewing: "1".into(),
                human_arm_m: 0.6,
                robot_arm_m: 0.8,
            },
            human: (0..100)
                .map(|i| StampedPoint {
                    stamp_ns: i * 10_000_000,
                    position_m: Point::new(i as f64 * 1e-3, 0.0),
                    z_m: 0.0,
                })
                .collect(),
            robot: Vec::new(),
            joints: None,
        };
        let bytes = session_bytes(&session, Compression::None)?;
        let whole = bytes.len() as u64;
        let kept = bytes[..bytes.len() / 2].to_vec();
        let reader = Shrunk {
            bytes: Cursor::new(kept),
            claimed_len: whole,
        };
        let error = read_session_from(Path::new("s.mcap"), reader).unwrap_err();
        assert!(
            error.to_string().starts_with(
                "s.mcap: truncated or corrupt MCAP file: the file is cut short (did it change"
            ),
            "{error}"
        );
        Ok(())
    }
}
