//! Import (docs/design.md §3 "Import"): a lab's raw recordings — a motion
//! capture of the person (C3D, TRC, or a ROS 2 bag topic) and a ROS 2 bag of
//! the robot — become one session in the format every other part reads.
//!
//! - [`capture`]: labelled markers (and rigid bodies) on common frames;
//!   [`c3d`], [`trc`], [`motive`], [`qualisys`] and [`nexus`] read them, the
//!   text exports a line at a time through [`text_table`].
//! - [`bag`]: a ROS 2 bag's topics and positions decoded from one of them;
//!   [`robot_csv`]: a robot's log as delimited text.
//! - the shoulder frame and the 120 Hz stream: pure, in [`crate::prep::shoulder`]
//!   and [`crate::prep::capture_rate`].
//! - [`manifest`]: many recordings at once.
//!
//! [`import_session`] puts them together; every error names its file.

pub mod bag;
pub mod c3d;
pub mod capture;
mod error;
pub mod manifest;
pub mod markers;
pub mod motive;
pub mod nexus;
pub mod qualisys;
mod request;
pub mod robot_csv;
pub mod text_table;
pub mod trc;

use error::fail;
pub use error::{ImportError, ImportProblem};
pub use request::{
    EmptyMarkerName, HumanSpec, ImportRequest, MarkerRef, MetaSpec, RobotAxes, RobotSpec,
    UnknownRobotAxes,
};

use std::io::{BufReader, Read};
use std::path::Path;

use nalgebra::Vector3;

use crate::fit::Point;
use crate::prep::capture_rate as resample;
use crate::prep::shoulder::ShoulderFrame;
use crate::session::{Session, SessionMeta, StampedPoint};
use bag::{Bag, PositionQuery, PositionType};
use capture::{Capture, Keep, Timing, find_label};

/// What a human-side file holds.
#[derive(Clone, Debug)]
pub enum HumanData {
    Capture(Capture),
    Bag(Bag),
}

/// The kind of a file, by its first bytes, else by its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    C3d,
    Trc,
    Motive,
    Qualisys,
    Nexus,
    Bag,
}

impl FileKind {
    /// As `markers` and the import form show it.
    pub fn name(self) -> &'static str {
        match self {
            Self::C3d => "C3D",
            Self::Trc => "TRC",
            Self::Motive => "Motive CSV",
            Self::Qualisys => "Qualisys TSV",
            Self::Nexus => "Vicon Nexus CSV",
            Self::Bag => "ROS 2 bag (MCAP)",
        }
    }
}

/// Bytes [`file_kind`] looks at.
pub const SNIFF_BYTES: usize = 4096;

/// What a file is, from its first bytes (the text exports' and a bag's
/// own marks), else its extension (`.c3d`, whose first bytes say little).
pub fn file_kind(path: &Path, start: &[u8]) -> Option<FileKind> {
    if start.starts_with(mcap::MAGIC) {
        return Some(FileKind::Bag);
    }
    if start.starts_with(b"PathFileType") {
        return Some(FileKind::Trc);
    }
    if motive::is_motive(start) {
        return Some(FileKind::Motive);
    }
    if qualisys::is_qualisys(start) {
        return Some(FileKind::Qualisys);
    }
    if nexus::is_nexus(start) {
        return Some(FileKind::Nexus);
    }
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("c3d") => Some(FileKind::C3d),
        Some("trc") => Some(FileKind::Trc),
        Some("mcap") => Some(FileKind::Bag),
        _ if start.len() >= 512 && start[1] == 0x50 => Some(FileKind::C3d),
        _ => None,
    }
}

fn read_bytes(path: &Path) -> Result<Vec<u8>, ImportError> {
    std::fs::read(path).map_err(|e| fail(path, ImportProblem::Read(e)))
}

/// A file's first [`SNIFF_BYTES`] bytes.
pub fn file_start(path: &Path) -> Result<Vec<u8>, ImportError> {
    let file = std::fs::File::open(path).map_err(|e| fail(path, ImportProblem::Read(e)))?;
    let mut start = Vec::with_capacity(SNIFF_BYTES);
    file.take(SNIFF_BYTES as u64)
        .read_to_end(&mut start)
        .map_err(|e| fail(path, ImportProblem::Read(e)))?;
    Ok(start)
}

/// A text export, streamed through a buffer (never read whole).
fn text_reader(path: &Path) -> Result<BufReader<std::fs::File>, ImportError> {
    let file = std::fs::File::open(path).map_err(|e| fail(path, ImportProblem::Read(e)))?;
    Ok(BufReader::with_capacity(1 << 16, file))
}

/// Reads a capture (C3D, TRC, Motive, Qualisys, Nexus) or a bag; a text
/// export keeps the series `series` names, a bag the messages of the
/// topics `keep(topic, schema name)` accepts.
pub fn read_human_file(
    path: &Path,
    series: &Keep,
    keep: &dyn Fn(&str, &str) -> bool,
) -> Result<HumanData, ImportError> {
    read_human_file_from(path, &file_start(path)?, series, keep)
}

/// [`read_human_file`] with the file's first bytes read already.
pub(super) fn read_human_file_from(
    path: &Path,
    start: &[u8],
    series: &Keep,
    keep: &dyn Fn(&str, &str) -> bool,
) -> Result<HumanData, ImportError> {
    let capture = |read: Result<Capture, text_table::TextProblem>| {
        read.map(HumanData::Capture).map_err(|e| fail(path, e))
    };
    match file_kind(path, start) {
        Some(FileKind::C3d) => c3d::parse_c3d(&read_bytes(path)?)
            .map(HumanData::Capture)
            .map_err(|e| fail(path, e)),
        Some(FileKind::Trc) => {
            let bytes = read_bytes(path)?;
            let text = String::from_utf8_lossy(&bytes);
            trc::parse_trc(&text)
                .map(HumanData::Capture)
                .map_err(|e| fail(path, e))
        }
        Some(FileKind::Motive) => capture(motive::read_motive(text_reader(path)?, series)),
        Some(FileKind::Qualisys) => capture(qualisys::read_qualisys(text_reader(path)?, series)),
        Some(FileKind::Nexus) => capture(nexus::read_nexus(text_reader(path)?, series)),
        Some(FileKind::Bag) => bag::read_bag(&read_bytes(path)?, keep)
            .map(HumanData::Bag)
            .map_err(|e| fail(path, e)),
        None => Err(fail(path, ImportProblem::UnknownFormat)),
    }
}

/// The mean of a series' valid samples.
fn mean_of(samples: impl Iterator<Item = Option<[f64; 3]>>) -> Option<Vector3<f64>> {
    let (sum, n) = samples
        .flatten()
        .fold((Vector3::zeros(), 0usize), |(s, n), p| {
            (s + Vector3::from(p), n + 1)
        });
    (n > 0).then(|| sum / n as f64)
}

/// The person's hand, resampled at 120 Hz in the shoulder frame, and the
/// measured arm length (when an elbow is named).
struct HumanStream {
    samples: Vec<resample::Resampled>,
    arm_m: Option<f64>,
}

fn capture_stream(
    path: &Path,
    capture: &Capture,
    spec: &HumanSpec,
) -> Result<HumanStream, ImportError> {
    let labels = &capture.labels;
    let index = |name: &str| find_label(labels, name).map_err(|e| fail(path, e));
    let factor = capture.units.metres();
    let marker_point = |marker: &MarkerRef| -> Result<(Vector3<f64>, Option<usize>), ImportError> {
        match marker {
            MarkerRef::Fixed(p) => Ok((Vector3::from(*p) * factor, None)),
            MarkerRef::Label(label) => {
                let i = index(label)?;
                let mean = mean_of(capture.marker(i))
                    .ok_or_else(|| fail(path, ImportProblem::NoValidSample(labels[i].clone())))?;
                Ok((mean, Some(i)))
            }
        }
    };
    let (o, shoulder_index) = marker_point(&spec.shoulder)?;
    let (m, _) = marker_point(&spec.medial)?;
    let frame = ShoulderFrame::new(o, m, spec.up).map_err(|e| fail(path, e))?;
    let hand_lab = hand_in_lab(path, capture, spec)?;
    let n = labels.len();
    let row = |f: usize| &capture.points_m[f * n..(f + 1) * n];
    let hand_shoulder: Vec<Option<[f64; 3]>> = hand_lab
        .iter()
        .map(|p| p.map(|p| frame.to_shoulder([p.x, p.y, p.z])))
        .collect();
    let first = hand_shoulder.iter().position(Option::is_some);
    let last = hand_shoulder.iter().rposition(Option::is_some);
    if let (Some(a), Some(b)) = (first, last) {
        check_span(path, capture.time_s(b) - capture.time_s(a))?;
    }
    let samples = match &capture.timing {
        Timing::Frames => {
            resample::resample_frames(&hand_shoulder, capture.first_frame, capture.rate_hz)
        }
        Timing::Seconds(times) => {
            let stamped: Vec<(i64, Option<[f64; 3]>)> = times
                .iter()
                .zip(&hand_shoulder)
                .map(|(&t, &p)| ((t * 1e9).round() as i64, p))
                .collect();
            resample::resample_stamped(&stamped, resample::Spacing::of(&stamped))
        }
    };
    let arm_m = match &spec.elbow {
        None => None,
        Some(elbow) => {
            let e = index(elbow)?;
            let mut lengths: Vec<f64> = (0..capture.frames())
                .filter_map(|f| {
                    let r = row(f);
                    let s = match shoulder_index {
                        Some(i) => Vector3::from(r[i]?),
                        None => o,
                    };
                    let elbow = Vector3::from(r[e]?);
                    let hand = hand_lab[f]?;
                    Some((s - elbow).norm() + (elbow - hand).norm())
                })
                .collect();
            if lengths.is_empty() {
                return Err(fail(path, ImportProblem::NoArmSample(labels[e].clone())));
            }
            // The median as numpy has it (the mean of the two middle values).
            Some(crate::fit::median::median_by_selection(&mut lengths))
        }
    };
    Ok(HumanStream { samples, arm_m })
}

/// The hand in the lab at every frame: the mean of the hand markers, or the
/// rigid body's point at its offset (`o + R·d`).
fn hand_in_lab(
    path: &Path,
    capture: &Capture,
    spec: &HumanSpec,
) -> Result<Vec<Option<Vector3<f64>>>, ImportError> {
    let labels = &capture.labels;
    match (&spec.rigid_body, spec.hand.as_slice()) {
        (Some(_), [_, ..]) => Err(fail(path, ImportProblem::HandTwice)),
        (None, []) => Err(fail(path, ImportProblem::NoHand)),
        (Some(name), []) => {
            let body = capture.body(name).ok_or_else(|| {
                fail(
                    path,
                    text_table::TextProblem::UnknownBody {
                        wanted: name.clone(),
                        bodies: capture.bodies.iter().map(|b| b.name.clone()).collect(),
                    },
                )
            })?;
            let offset = spec.rigid_body_offset_m;
            if offset != [0.0; 3] && !body.oriented {
                let hint = match &capture.source {
                    capture::CaptureSource::Motive { .. } => {
                        " (export it from Motive with Rotation Type Quaternion)"
                    }
                    _ => "",
                };
                return Err(fail(
                    path,
                    text_table::TextProblem::NoOrientation {
                        body: body.name.clone(),
                        hint,
                    },
                ));
            }
            let points: Vec<Option<Vector3<f64>>> = body
                .poses
                .iter()
                .map(|pose| pose.and_then(|p| p.point(offset)).map(Vector3::from))
                .collect();
            if points.iter().all(Option::is_none) {
                return Err(fail(path, ImportProblem::NoValidSample(body.name.clone())));
            }
            Ok(points)
        }
        (None, hand) => {
            let hand: Vec<usize> = hand
                .iter()
                .map(|h| find_label(labels, h).map_err(|e| fail(path, e)))
                .collect::<Result<_, _>>()?;
            for &h in &hand {
                if mean_of(capture.marker(h)).is_none() {
                    return Err(fail(path, ImportProblem::NoValidSample(labels[h].clone())));
                }
            }
            let n = labels.len();
            Ok((0..capture.frames())
                .map(|f| {
                    let r = &capture.points_m[f * n..(f + 1) * n];
                    let mut sum = Vector3::zeros();
                    for &h in &hand {
                        sum += Vector3::from(r[h]?);
                    }
                    Some(sum / hand.len() as f64)
                })
                .collect())
        }
    }
}

fn bag_stream(path: &Path, bag: &Bag, spec: &HumanSpec) -> Result<HumanStream, ImportError> {
    let topic = match (&spec.topic, spec.hand.as_slice()) {
        (Some(topic), _) => topic.clone(),
        (None, [one]) => one.clone(),
        (None, []) => return Err(fail(path, ImportProblem::NoHandTopic)),
        (None, many) => return Err(fail(path, ImportProblem::ManyHandTopics(many.len()))),
    };
    if spec.elbow.is_some() {
        return Err(fail(path, ImportProblem::ArmFromBag));
    }
    let positions = |topic: &str, frame: Option<String>| {
        bag.positions(&PositionQuery {
            topic: topic.to_owned(),
            frame,
            ..PositionQuery::default()
        })
        .map_err(|e| fail(path, e))
    };
    let marker_point = |marker: &MarkerRef| -> Result<Vector3<f64>, ImportError> {
        match marker {
            MarkerRef::Fixed(p) => Ok(Vector3::from(*p)),
            MarkerRef::Label(label) => {
                let series = positions(label, None)?;
                mean_of(series.iter().map(|p| Some(p.position_m)))
                    .ok_or_else(|| fail(path, ImportProblem::NoValidSample(label.clone())))
            }
        }
    };
    let frame = ShoulderFrame::new(
        marker_point(&spec.shoulder)?,
        marker_point(&spec.medial)?,
        spec.up,
    )
    .map_err(|e| fail(path, e))?;
    let hand = positions(&topic, spec.frame.clone())?;
    let stamped: Vec<(i64, Option<[f64; 3]>)> = hand
        .iter()
        .map(|p| {
            let valid = p.position_m.iter().all(|c| c.is_finite());
            (p.stamp_ns, valid.then(|| frame.to_shoulder(p.position_m)))
        })
        .collect();
    if let (Some(a), Some(b)) = (
        stamped.iter().find(|s| s.1.is_some()),
        stamped.iter().rev().find(|s| s.1.is_some()),
    ) {
        check_span(path, (b.0 as f64 - a.0 as f64) / 1e9)?;
    }
    Ok(HumanStream {
        samples: resample::resample_stamped(&stamped, resample::Spacing::of(&stamped)),
        arm_m: None,
    })
}

/// Longest hand stream accepted, seconds (a day: far beyond any recording).
const MAX_SPAN_S: f64 = 86_400.0;

/// The 120 Hz stream of a span longer than a day is refused before it is allocated.
fn check_span(path: &Path, span_s: f64) -> Result<(), ImportError> {
    if span_s.is_finite() && span_s <= MAX_SPAN_S {
        Ok(())
    } else {
        Err(fail(path, ImportProblem::TooLong { span_s }))
    }
}

/// The topics of a bag that a query reads (`/tf_static` too for a TF chain).
fn wanted_topics(query: &PositionQuery) -> Vec<String> {
    let mut topics = vec![query.topic.clone()];
    if query.base.is_some() {
        topics.push("/tf_static".to_owned());
    }
    topics
}

/// The robot's hand in its shoulder frame, and its type: from a bag's
/// topic, or from a text log's columns.
pub fn robot_stream(spec: &RobotSpec) -> Result<(Vec<StampedPoint>, PositionType), ImportError> {
    let path = &spec.path;
    let start = file_start(path)?;
    // A bag by its magic, its name or a ROS 1 bag's header (refused as not
    // MCAP by the bag reader); else a text log by its first line.
    let named_bag = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap") || e.eq_ignore_ascii_case("bag"));
    let (positions, kind): (Vec<(i64, [f64; 3])>, PositionType) =
        if start.starts_with(mcap::MAGIC) || named_bag || start.starts_with(b"#ROSBAG") {
            if spec.query.topic.is_empty() {
                return Err(fail(path, ImportProblem::NoRobotTopic));
            }
            let bytes = read_bytes(path)?;
            let wanted = wanted_topics(&spec.query);
            let bag = bag::read_bag(&bytes, &|t, _| wanted.iter().any(|w| w == t))
                .map_err(|e| fail(path, e))?;
            let kind = bag
                .position_type(&spec.query.topic)
                .map_err(|e| fail(path, e))?;
            let positions = bag.positions(&spec.query).map_err(|e| fail(path, e))?;
            (
                positions
                    .iter()
                    .map(|p| (p.stamp_ns, p.position_m))
                    .collect(),
                kind,
            )
        } else if robot_csv::looks_like_text(&start) {
            let chain = spec.query.chain.as_ref().map(|c| c.0.as_ref());
            let bytes = std::fs::metadata(path).map_or(0, |m| m.len());
            let log = robot_csv::read_robot_csv_sized(text_reader(path)?, bytes, &spec.csv, chain)
                .map_err(|e| fail(path, e))?;
            let kind = if chain.is_some() {
                PositionType::Joints
            } else {
                PositionType::Point
            };
            (log.stamps_ns.into_iter().zip(log.points_m).collect(), kind)
        } else {
            return Err(fail(path, ImportProblem::UnknownRobotFormat));
        };
    let mut out = Vec::with_capacity(positions.len());
    for (index, (stamp_ns, position_m)) in positions.into_iter().enumerate() {
        let shifted = [
            position_m[0] - spec.origin_m[0],
            position_m[1] - spec.origin_m[1],
            position_m[2] - spec.origin_m[2],
        ];
        let [x, y, z] = spec.axes.apply(shifted);
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            return Err(fail(path, ImportProblem::NonFinite { index }));
        }
        out.push(StampedPoint {
            stamp_ns,
            position_m: Point::new(x, y),
            z_m: z,
        });
    }
    Ok((out, kind))
}

/// Keys that become file names (`s<subject>_m<motion>_v<viewing>.mcap`).
fn check_name(path: &Path, what: &'static str, value: &str) -> Result<(), ImportError> {
    let ok = !value.is_empty()
        && value
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.')
        && value != "."
        && value != "..";
    if ok {
        Ok(())
    } else {
        Err(fail(
            path,
            ImportProblem::BadName {
                what,
                value: value.to_owned(),
            },
        ))
    }
}

fn check_length(path: &Path, what: &'static str, value: f64) -> Result<f64, ImportError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(fail(path, ImportProblem::BadLength { what, value }))
    }
}

/// Imports one recording: reads both files, builds the session.
pub fn import_session(request: &ImportRequest) -> Result<Session, ImportError> {
    let ImportRequest { human, robot, meta } = request;
    let hp = &human.path;
    check_name(hp, "subject", &meta.subject)?;
    check_name(hp, "motion", &meta.motion)?;
    check_name(hp, "viewing", &meta.viewing)?;
    let mut keep_topics: Vec<String> = human.topic.iter().cloned().collect();
    keep_topics.extend(human.hand.iter().cloned());
    let mut markers = human.hand.clone();
    for marker in [&human.shoulder, &human.medial] {
        if let MarkerRef::Label(label) = marker {
            keep_topics.push(label.clone());
            markers.push(label.clone());
        }
    }
    markers.extend(human.elbow.iter().cloned());
    let series = Keep::Named {
        markers,
        bodies: human.rigid_body.iter().cloned().collect(),
    };
    let data = read_human_file(hp, &series, &|t, _| keep_topics.iter().any(|k| k == t))?;
    let stream = match &data {
        HumanData::Capture(capture) => capture_stream(hp, capture, human)?,
        HumanData::Bag(bag) => bag_stream(hp, bag, human)?,
    };
    if stream.samples.len() < 2 {
        return Err(fail(
            hp,
            ImportProblem::TooShort {
                got: stream.samples.len(),
            },
        ));
    }
    let human_arm_m = match (meta.human_arm_m, stream.arm_m) {
        (Some(given), _) => check_length(hp, "the human arm length", given)?,
        (None, Some(measured)) => check_length(hp, "the measured human arm length", measured)?,
        (None, None) => return Err(fail(hp, ImportProblem::UnknownHumanArm)),
    };
    let (robot_points, kind) = robot_stream(robot)?;
    let rp = &robot.path;
    let robot_arm_m = match (meta.robot_arm_m, kind) {
        (Some(given), _) => check_length(rp, "the robot arm length", given)?,
        (None, PositionType::Joints) if robot.query.chain.is_some() => check_length(
            rp,
            "the robot's reach",
            robot
                .query
                .chain
                .as_ref()
                .map_or(0.0, |c| c.0.workspace().reach_m),
        )?,
        (None, PositionType::Joints) => check_length(
            rp,
            "the robot arm length L1 + L2",
            robot.query.links_m[0] + robot.query.links_m[1],
        )?,
        (None, _) => return Err(fail(rp, ImportProblem::UnknownRobotArm)),
    };
    if robot_points.len() < 2 {
        return Err(fail(
            rp,
            ImportProblem::TooFewRobotSamples {
                got: robot_points.len(),
            },
        ));
    }
    let human_points = stream
        .samples
        .iter()
        .map(|&(stamp_ns, [x, y, z])| StampedPoint {
            stamp_ns,
            position_m: Point::new(x, y),
            z_m: z,
        })
        .collect();
    Ok(Session {
        meta: SessionMeta {
            subject: meta.subject.clone(),
            motion: meta.motion.clone(),
            viewing: meta.viewing.clone(),
            human_arm_m,
            robot_arm_m,
        },
        human: human_points,
        robot: robot_points,
        joints: None,
    })
}

/// The file name of a session: `s<subject>_m<motion>_v<viewing>.mcap`.
pub fn session_file_name(meta: &MetaSpec) -> String {
    format!("s{}_m{}_v{}.mcap", meta.subject, meta.motion, meta.viewing)
}
