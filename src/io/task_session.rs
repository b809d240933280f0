//! Task sessions: one block of a task study (one subject, one mapping, every
//! condition) as a ROS 2 compatible MCAP file, read by the session reader.
//!
//! - `/human/hand`, `/robot/hand`: `geometry_msgs/msg/PointStamped` (cdr),
//!   the operator's hand (`human_shoulder`) and the robot's hand as reached
//!   (`robot_shoulder`), metres;
//! - `/task/events`: `warpbench_msgs/msg/TaskEvent` (cdr): each trial's
//!   onset and its selection or time-out, and clamp changes;
//! - a metadata record `warpbench_task`: `subject`, `model`, `mapping` (the
//!   mapping JSON), `operator` (`simulated`, `pointer`, `recorded`),
//!   `targets`, `amplitudes_m` and `widths_m` (comma-separated), `dwell_s`,
//!   `timeout_s`, `centre_m` (`x,y`), and optionally `seed`, `test` and
//!   `tlx` (the raw NASA-TLX as JSON).
//!
//! Times are the stamps' nanoseconds after the first `/robot/hand` stamp.
//! Written atomically; a block is checked to score before it is written.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::atomic::write_atomic;
use super::cdr::{self, Header, Point3};
use super::mcap::{
    Compression, EVENTS_TOPIC, SessionProblem, TASK_METADATA_NAME, TaskScan, add_point_schema,
    encode_error, ros_time, ros2_writer, scan_task_bytes, scan_task_file, write_message,
    write_point_topic,
};
use crate::fit::{Mapping, Point};
use crate::session::{HUMAN_FRAME, HUMAN_TOPIC, ROBOT_FRAME, ROBOT_TOPIC, StampedPoint};
use crate::task::{
    BlockMeta, EventKind, OperatorKind, TaskBlock, TaskError, TaskEvent, TaskSpec, TimedPoint, Tlx,
};

/// A task session that could not be read or written: the file and the problem.
#[derive(Debug, thiserror::Error)]
#[error("{}: {problem}", path.display())]
pub struct TaskSessionError {
    pub path: PathBuf,
    pub problem: TaskFileProblem,
}

/// What is wrong with a task session.
#[derive(Debug, thiserror::Error)]
pub enum TaskFileProblem {
    #[error(transparent)]
    File(#[from] SessionProblem),
    #[error(
        "no {topic} topic (a task session needs /human/hand, /robot/hand and /task/events of warpbench_msgs/msg/TaskEvent)"
    )]
    MissingTopic { topic: &'static str },
    #[error(
        "no metadata record named \"warpbench_task\" (not a task session? `warpbench task --out` writes them)"
    )]
    MissingMetadata,
    #[error("the \"warpbench_task\" metadata lacks {key:?}")]
    MissingKey { key: &'static str },
    #[error("metadata {key} = {value:?}: {reason}")]
    BadValue {
        key: &'static str,
        value: String,
        reason: String,
    },
    #[error("/task/events message {index}: {reason}")]
    BadEvent { index: usize, reason: String },
    #[error(transparent)]
    Task(#[from] TaskError),
}

fn fail(path: &Path, problem: impl Into<TaskFileProblem>) -> TaskSessionError {
    TaskSessionError {
        path: path.to_owned(),
        problem: problem.into(),
    }
}

/// Nanoseconds of `time_s` after the block's start.
fn stamp_ns(time_s: f64) -> i64 {
    (time_s * 1e9).round() as i64
}

fn join(values: &[f64]) -> String {
    values
        .iter()
        .map(f64::to_string)
        .collect::<Vec<_>>()
        .join(",")
}

/// The metadata record's map.
fn meta_map(meta: &BlockMeta) -> BTreeMap<String, String> {
    let mut map = BTreeMap::new();
    let mut put = |k: &str, v: String| {
        map.insert(k.to_owned(), v);
    };
    put("subject", meta.subject.clone());
    put("model", meta.model.clone());
    put("mapping", meta.mapping_json.clone());
    put("operator", meta.operator.name().to_owned());
    put("targets", meta.spec.targets.to_string());
    put("amplitudes_m", join(&meta.spec.amplitudes_m));
    put("widths_m", join(&meta.spec.widths_m));
    put("dwell_s", meta.spec.dwell_s.to_string());
    put("timeout_s", meta.spec.timeout_s.to_string());
    put("centre_m", join(&meta.centre_m));
    if let Some(seed) = meta.seed {
        put("seed", seed.to_string());
    }
    if let Some(test) = meta.test {
        put("test", test.to_string());
    }
    if let Some(tlx) = &meta.tlx {
        put("tlx", serde_json::to_string(tlx).unwrap_or_default());
    }
    map
}

/// The block as MCAP bytes (deterministic: same block, same bytes). The
/// block must score ([`crate::task::score::trials`]) first.
pub fn task_session_bytes(block: &TaskBlock) -> Result<Vec<u8>, TaskFileProblem> {
    crate::task::score::trials(block)?;
    let mut writer = ros2_writer(Compression::Zstd)?;
    let point_schema = add_point_schema(&mut writer)?;
    let no_metadata = BTreeMap::new();
    let mut sequence = 0u32;
    for (topic, frame, stream) in [
        (HUMAN_TOPIC, HUMAN_FRAME, &block.hand),
        (ROBOT_TOPIC, ROBOT_FRAME, &block.robot),
    ] {
        let samples = stream.iter().map(|s| {
            let p = s.position_m;
            (stamp_ns(s.time_s), [p.x, p.y, 0.0])
        });
        write_point_topic(
            &mut writer,
            point_schema,
            (topic, frame),
            samples,
            &mut sequence,
        )?;
    }
    let event_schema = writer
        .add_schema(
            cdr::TASK_EVENT,
            "ros2msg",
            cdr::task_event_schema().as_bytes(),
        )
        .map_err(encode_error)?;
    let channel = writer
        .add_channel(event_schema, EVENTS_TOPIC, "cdr", &no_metadata)
        .map_err(encode_error)?;
    let conditions = block.meta.spec.conditions();
    for event in &block.events {
        let ns = stamp_ns(event.time_s);
        let condition = conditions.get(event.condition).copied();
        let message = cdr::TaskEvent {
            header: Header {
                stamp: ros_time(ns)?,
                frame_id: ROBOT_FRAME.to_owned(),
            },
            kind: event.kind.name().to_owned(),
            condition: event.condition as u32,
            trial: event.trial as u32,
            amplitude_m: condition.map_or(f64::NAN, |c| c.amplitude_m),
            width_m: condition.map_or(f64::NAN, |c| c.width_m),
            target: Point3 {
                x: event.target_m.x,
                y: event.target_m.y,
                z: 0.0,
            },
        };
        let data = cdr::encode(&message).map_err(|e| SessionProblem::Encode(e.to_string()))?;
        write_message(&mut writer, channel, &mut sequence, ns, &data).map_err(encode_error)?;
    }
    writer
        .write_metadata(&mcap::records::Metadata {
            name: TASK_METADATA_NAME.to_owned(),
            metadata: meta_map(&block.meta),
        })
        .map_err(encode_error)?;
    writer.finish().map_err(encode_error)?;
    Ok(writer.into_inner().into_inner())
}

/// Writes a task session atomically (temp file + rename): a block that does
/// not score leaves nothing behind.
pub fn write_task_session(path: &Path, block: &TaskBlock) -> Result<(), TaskSessionError> {
    let bytes = task_session_bytes(block).map_err(|p| fail(path, p))?;
    write_atomic(path, &bytes).map_err(|e| fail(path, SessionProblem::Write(e)))
}

/// Reads a task session, streamed by the session reader, and checks that
/// its block scores.
pub fn read_task_session(path: &Path) -> Result<TaskBlock, TaskSessionError> {
    let scan = scan_task_file(path).map_err(|e| fail(path, e.problem))?;
    block_of(scan).map_err(|p| fail(path, p))
}

/// [`read_task_session`] of bytes in memory; `path` only names the source.
pub fn parse_task_session(path: &Path, bytes: &[u8]) -> Result<TaskBlock, TaskSessionError> {
    let scan = scan_task_bytes(path, bytes).map_err(|e| fail(path, e.problem))?;
    block_of(scan).map_err(|p| fail(path, p))
}

fn parse_meta(map: &BTreeMap<String, String>) -> Result<BlockMeta, TaskFileProblem> {
    let get = |key: &'static str| -> Result<&str, TaskFileProblem> {
        map.get(key)
            .map(|v| v.trim())
            .filter(|v| !v.is_empty())
            .ok_or(TaskFileProblem::MissingKey { key })
    };
    let bad = |key: &'static str, value: &str, reason: &str| TaskFileProblem::BadValue {
        key,
        value: value.to_owned(),
        reason: reason.to_owned(),
    };
    let number = |key: &'static str| -> Result<f64, TaskFileProblem> {
        let text = get(key)?;
        text.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(key, text, "not a finite number"))
    };
    let list = |key: &'static str| -> Result<Vec<f64>, TaskFileProblem> {
        let text = get(key)?;
        text.split(',')
            .map(|v| v.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect::<Option<Vec<f64>>>()
            .ok_or_else(|| bad(key, text, "not a comma-separated list of finite numbers"))
    };
    let mapping_json = get("mapping")?.to_owned();
    let mapping = Mapping::from_json(&mapping_json)
        .map_err(|e| bad("mapping", &mapping_json, &e.to_string()))?;
    let model = get("model")?.to_owned();
    if model != mapping.model().name() {
        return Err(bad(
            "model",
            &model,
            &format!("the mapping is a {} mapping", mapping.model().name()),
        ));
    }
    let operator_text = get("operator")?;
    let operator = OperatorKind::from_name(operator_text).ok_or_else(|| {
        bad(
            "operator",
            operator_text,
            "not simulated, pointer or recorded",
        )
    })?;
    let targets_text = get("targets")?;
    let targets = targets_text
        .parse::<usize>()
        .map_err(|_| bad("targets", targets_text, "not a whole number"))?;
    let centre = list("centre_m")?;
    let [cx, cy] = centre[..] else {
        return Err(bad("centre_m", get("centre_m")?, "not x,y"));
    };
    let optional = |key: &'static str| map.get(key).map(|v| v.trim().to_owned());
    let seed = match optional("seed") {
        Some(text) => Some(
            text.parse::<u64>()
                .map_err(|_| bad("seed", &text, "not a whole number"))?,
        ),
        None => None,
    };
    let test = match optional("test") {
        Some(text) => Some(
            text.parse::<u8>()
                .ok()
                .filter(|t| (1..=4).contains(t))
                .ok_or_else(|| bad("test", &text, "not a test 1–4"))?,
        ),
        None => None,
    };
    let tlx = match optional("tlx") {
        Some(text) => Some(
            serde_json::from_str::<Tlx>(&text).map_err(|e| bad("tlx", &text, &e.to_string()))?,
        ),
        None => None,
    };
    Ok(BlockMeta {
        subject: get("subject")?.to_owned(),
        mapping_json,
        model,
        operator,
        seed,
        test,
        spec: TaskSpec {
            targets,
            amplitudes_m: list("amplitudes_m")?,
            widths_m: list("widths_m")?,
            dwell_s: number("dwell_s")?,
            timeout_s: number("timeout_s")?,
        },
        centre_m: [cx, cy],
        tlx,
    })
}

fn block_of(scan: TaskScan) -> Result<TaskBlock, TaskFileProblem> {
    for (present, topic) in [
        (scan.has_human, HUMAN_TOPIC),
        (scan.has_robot, ROBOT_TOPIC),
        (scan.has_events, EVENTS_TOPIC),
    ] {
        if !present {
            return Err(TaskFileProblem::MissingTopic { topic });
        }
    }
    let meta = parse_meta(
        scan.metadata
            .as_ref()
            .ok_or(TaskFileProblem::MissingMetadata)?,
    )?;
    meta.spec.check()?;
    // Times after the first robot stamp (the stream is non-empty: checked).
    let origin_ns = scan.robot.first().map_or(0, |s| s.stamp_ns);
    let time_s = |ns: i64| (ns - origin_ns) as f64 / 1e9;
    let timed = |stream: &[StampedPoint]| -> Vec<TimedPoint> {
        stream
            .iter()
            .map(|s| TimedPoint {
                time_s: time_s(s.stamp_ns),
                position_m: s.position_m,
            })
            .collect()
    };
    let conditions = meta.spec.conditions().len();
    let mut previous_ns = i64::MIN;
    let events = scan
        .events
        .iter()
        .enumerate()
        .map(|(index, e)| {
            let bad = |reason: String| TaskFileProblem::BadEvent { index, reason };
            let kind = EventKind::from_name(&e.kind).ok_or_else(|| {
                bad(format!(
                    "kind {:?} is not onset, selection, timeout, clamp_on or clamp_off",
                    e.kind
                ))
            })?;
            let ns = e.header.stamp.to_ns();
            if ns < previous_ns {
                return Err(bad("stamp goes backwards".to_owned()));
            }
            previous_ns = ns;
            if !(e.target.x.is_finite() && e.target.y.is_finite()) {
                return Err(bad("non-finite target (NaN or infinite)".to_owned()));
            }
            if e.condition as usize >= conditions {
                return Err(bad(format!(
                    "condition {} outside the design's {conditions}",
                    e.condition
                )));
            }
            Ok(TaskEvent {
                time_s: time_s(ns),
                kind,
                condition: e.condition as usize,
                trial: e.trial as usize,
                target_m: Point::new(e.target.x, e.target.y),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let block = TaskBlock {
        meta,
        hand: timed(&scan.human),
        robot: timed(&scan.robot),
        events,
    };
    crate::task::score::trials(&block)?;
    Ok(block)
}
