//! What a capture or a bag holds (`warpbench markers FILE`), for choosing
//! the import's flags: a capture's labels, rate, frames, units, first frame
//! and each marker's valid fraction; a bag's topics with type, message
//! count and time span.

use std::path::Path;

use serde::Serialize;

use super::bag::{PositionType, TopicInfo};
use super::capture::{CaptureSource, Keep, LengthUnit};
use super::error::fail;
use super::robot_csv::{LogSummary, looks_like_text, summarize_log};
use super::{HumanData, ImportError, file_kind, file_start, read_human_file_from};

/// One marker of a capture.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MarkerSummary {
    pub label: String,
    /// Fraction of frames with a valid sample, 0–1.
    pub valid_fraction: f64,
}

/// One rigid body of a capture.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BodySummary {
    pub name: String,
    /// Fraction of frames at which the body was tracked, 0–1.
    pub valid_fraction: f64,
    /// Whether the file gives its orientation (a tool offset needs it).
    pub oriented: bool,
}

/// A capture file's summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CaptureSummary {
    #[serde(flatten)]
    pub source: CaptureSource,
    pub rate_hz: f64,
    pub frames: usize,
    pub first_frame: u32,
    pub units: LengthUnit,
    pub duration_s: f64,
    pub markers: Vec<MarkerSummary>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub bodies: Vec<BodySummary>,
}

/// One topic of a bag, with its time span.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TopicSummary {
    #[serde(flatten)]
    pub info: TopicInfo,
    pub span_s: f64,
    /// A TFMessage topic's links (`parent → child`), a JointState topic's
    /// joints: what `--robot-frame`/`--robot-base` and `--robot-joints` name.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub choices: Vec<String>,
}

/// What `markers` prints.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Summary {
    Capture(CaptureSummary),
    /// A robot's text log (the robot side of an import).
    RobotLog {
        format: &'static str,
        #[serde(flatten)]
        log: LogSummary,
    },
    Bag {
        format: &'static str,
        topics: Vec<TopicSummary>,
    },
}

/// Reads a file and summarises it.
pub fn summarize(path: &Path) -> Result<Summary, ImportError> {
    let start = file_start(path)?;
    if file_kind(path, &start).is_none() && looks_like_text(&start) {
        let file =
            std::fs::File::open(path).map_err(|e| fail(path, super::ImportProblem::Read(e)))?;
        let log = summarize_log(std::io::BufReader::new(file)).map_err(|e| fail(path, e))?;
        return Ok(Summary::RobotLog {
            format: "robot log",
            log,
        });
    }
    // TF and joint-state topics are decoded for their frames and joints.
    let keep = |_: &str, schema: &str| {
        matches!(
            PositionType::of_schema(schema),
            Some(PositionType::Tf | PositionType::Joints)
        )
    };
    Ok(
        match read_human_file_from(path, &start, &Keep::All, &keep)? {
            HumanData::Capture(c) => {
                let frames = c.frames();
                let duration_s = if frames > 1 {
                    c.time_s(frames - 1) - c.time_s(0)
                } else {
                    0.0
                };
                Summary::Capture(CaptureSummary {
                    markers: (0..c.labels.len())
                        .map(|i| MarkerSummary {
                            label: c.labels[i].clone(),
                            valid_fraction: c.valid_fraction(i),
                        })
                        .collect(),
                    bodies: c
                        .bodies
                        .iter()
                        .map(|b| BodySummary {
                            name: b.name.clone(),
                            valid_fraction: if frames == 0 {
                                0.0
                            } else {
                                b.poses.iter().filter(|p| p.is_some()).count() as f64
                                    / frames as f64
                            },
                            oriented: b.oriented,
                        })
                        .collect(),
                    source: c.source,
                    rate_hz: c.rate_hz,
                    frames,
                    first_frame: c.first_frame,
                    units: c.units,
                    duration_s,
                })
            }
            HumanData::Bag(bag) => Summary::Bag {
                format: "mcap",
                topics: bag
                    .topics
                    .iter()
                    .map(|info| TopicSummary {
                        span_s: match (info.first_ns, info.last_ns) {
                            (Some(a), Some(b)) => b.saturating_sub(a) as f64 / 1e9,
                            _ => 0.0,
                        },
                        choices: bag.choices(&info.topic),
                        info: info.clone(),
                    })
                    .collect(),
            },
        },
    )
}

/// What kind of capture a file is, in words: its format and what its
/// header says of it.
pub fn source_text(source: &CaptureSource) -> String {
    match source {
        CaptureSource::C3d {
            processor,
            integer,
            analog_per_frame,
        } => format!(
            "C3D ({processor:?}, {} data, {analog_per_frame} analog values per frame)",
            if *integer { "integer" } else { "float" }
        ),
        CaptureSource::Trc => "TRC".to_owned(),
        CaptureSource::Motive {
            version,
            rotation,
            coordinate_space,
            capture_rate_hz,
        } => format!(
            "Motive CSV (format {version}, rotation {rotation}, {coordinate_space} coordinates, captured at {capture_rate_hz} Hz)"
        ),
        CaptureSource::Qualisys { data } => format!("Qualisys TSV ({data} data)"),
        CaptureSource::Nexus { skipped_sections } if skipped_sections.is_empty() => {
            "Vicon Nexus CSV (Trajectories)".to_owned()
        }
        CaptureSource::Nexus { skipped_sections } => format!(
            "Vicon Nexus CSV (Trajectories; not read: {})",
            skipped_sections.join(", ")
        ),
    }
}

/// The summary as a readable table.
pub fn summary_text(path: &Path, summary: &Summary) -> String {
    let mut out = String::new();
    match summary {
        Summary::Capture(c) => {
            let format = source_text(&c.source);
            out.push_str(&format!(
                "{}: {format}\n{} markers, {} frames at {} Hz from frame {} ({:.3} s), units {}\n\n",
                path.display(),
                c.markers.len(),
                c.frames,
                c.rate_hz,
                c.first_frame,
                c.duration_s,
                c.units.symbol()
            ));
            let width = c
                .markers
                .iter()
                .map(|m| m.label.len())
                .max()
                .unwrap_or(5)
                .max(6);
            out.push_str(&format!("{:<width$}  valid\n", "marker"));
            for m in &c.markers {
                out.push_str(&format!(
                    "{:<width$}  {:>5.1} %\n",
                    m.label,
                    m.valid_fraction * 100.0
                ));
            }
            if !c.bodies.is_empty() {
                let width = c
                    .bodies
                    .iter()
                    .map(|b| b.name.len())
                    .max()
                    .unwrap_or(4)
                    .max(10);
                out.push_str(&format!(
                    "\n{:<width$}  valid    orientation\n",
                    "rigid body"
                ));
                for b in &c.bodies {
                    out.push_str(&format!(
                        "{:<width$}  {:>5.1} %  {}\n",
                        b.name,
                        b.valid_fraction * 100.0,
                        if b.oriented {
                            "yes"
                        } else {
                            "no (Euler angles are not read)"
                        }
                    ));
                }
            }
        }
        Summary::RobotLog { log, .. } => {
            out.push_str(&format!(
                "{}: a robot's text log ({}-separated{}), {} rows{}\n\ncolumns:\n",
                path.display(),
                log.delimiter.name(),
                if log.ur_rtde {
                    ", UR RTDE: read with no flags"
                } else {
                    ""
                },
                log.rows,
                match (&log.time_column, log.span_s) {
                    (Some(t), Some(span)) => format!(", {span:.3} s in {t}"),
                    _ => ", no time column found: name it (--time-column)".to_owned(),
                }
            ));
            for (i, c) in log.columns.iter().enumerate() {
                out.push_str(&format!("  {i:>3}  {c}\n"));
            }
        }
        Summary::Bag { topics, .. } => {
            out.push_str(&format!(
                "{}: ROS 2 bag (MCAP), {} topics\n\n",
                path.display(),
                topics.len()
            ));
            let width = topics
                .iter()
                .map(|t| t.info.topic.len())
                .max()
                .unwrap_or(5)
                .max(5);
            let type_width = topics
                .iter()
                .map(|t| t.info.schema.len())
                .max()
                .unwrap_or(4)
                .max(4);
            out.push_str(&format!(
                "{:<width$}  {:<type_width$}  {:>8}  {:>9}\n",
                "topic", "type", "messages", "span_s"
            ));
            for t in topics {
                out.push_str(&format!(
                    "{:<width$}  {:<type_width$}  {:>8}  {:>9.3}\n",
                    t.info.topic, t.info.schema, t.info.messages, t.span_s
                ));
            }
            for t in topics.iter().filter(|t| !t.choices.is_empty()) {
                out.push_str(&format!("\n{}:\n", t.info.topic));
                for choice in &t.choices {
                    out.push_str(&format!("  {choice}\n"));
                }
            }
        }
    }
    out
}
