//! What a capture or a bag holds (`warpbench markers FILE`), for choosing
//! the import's flags: a capture's labels, rate, frames, units, first frame
//! and each marker's valid fraction; a bag's topics with type, message
//! count and time span.

use std::path::Path;

use serde::Serialize;

use super::bag::{PositionType, TopicInfo};
use super::capture::{CaptureSource, LengthUnit};
use super::{HumanData, ImportError, read_human_file};

/// One marker of a capture.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MarkerSummary {
    pub label: String,
    /// Fraction of frames with a valid sample, 0–1.
    pub valid_fraction: f64,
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
    Bag {
        format: &'static str,
        topics: Vec<TopicSummary>,
    },
}

/// Reads a file and summarises it.
pub fn summarize(path: &Path) -> Result<Summary, ImportError> {
    // TF and joint-state topics are decoded for their frames and joints.
    let keep = |_: &str, schema: &str| {
        matches!(
            PositionType::of_schema(schema),
            Some(PositionType::Tf | PositionType::Joints)
        )
    };
    Ok(match read_human_file(path, &keep)? {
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
    })
}

/// The summary as a readable table.
pub fn summary_text(path: &Path, summary: &Summary) -> String {
    let mut out = String::new();
    match summary {
        Summary::Capture(c) => {
            let format = match &c.source {
                CaptureSource::C3d {
                    processor,
                    integer,
                    analog_per_frame,
                } => format!(
                    "C3D ({processor:?}, {} data, {analog_per_frame} analog values per frame)",
                    if *integer { "integer" } else { "float" }
                ),
                CaptureSource::Trc => "TRC".to_owned(),
            };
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
