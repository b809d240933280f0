//! A motion capture as the readers return it: labelled markers on common
//! frames, in metres, invalid samples as `None` (docs/design.md §3 "Import").

use serde::Serialize;

use super::c3d::Processor;

/// The length unit of a capture file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum LengthUnit {
    #[serde(rename = "mm")]
    Millimetre,
    #[serde(rename = "cm")]
    Centimetre,
    #[serde(rename = "m")]
    Metre,
}

impl LengthUnit {
    /// `mm`, `cm` or `m` (any case; blanks and NULs around it ignored).
    pub fn parse(text: &str) -> Option<Self> {
        match text
            .trim_matches(|c: char| c == '\0' || c.is_whitespace())
            .to_ascii_lowercase()
            .as_str()
        {
            "mm" | "millimeters" | "millimetres" => Some(Self::Millimetre),
            "cm" | "centimeters" | "centimetres" => Some(Self::Centimetre),
            "m" | "meters" | "metres" => Some(Self::Metre),
            _ => None,
        }
    }

    /// Metres per unit.
    pub fn metres(self) -> f64 {
        match self {
            Self::Millimetre => 1e-3,
            Self::Centimetre => 1e-2,
            Self::Metre => 1.0,
        }
    }

    pub fn symbol(self) -> &'static str {
        match self {
            Self::Millimetre => "mm",
            Self::Centimetre => "cm",
            Self::Metre => "m",
        }
    }
}

/// Where a frame lies in time.
#[derive(Clone, Debug, PartialEq)]
pub enum Timing {
    /// C3D: frame `i` (0-based) at `(F − 1 + i)/rate`, `F` the first frame.
    Frames,
    /// TRC: each frame's own time, seconds.
    Seconds(Vec<f64>),
}

/// The file a capture came from, for `markers`.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "format", rename_all = "lowercase")]
pub enum CaptureSource {
    C3d {
        processor: Processor,
        /// Integer data (`POINT:SCALE > 0`) rather than float.
        integer: bool,
        /// Analog values per point frame.
        analog_per_frame: usize,
    },
    Trc,
}

/// Labelled markers sampled on common frames.
#[derive(Clone, Debug, PartialEq)]
pub struct Capture {
    pub source: CaptureSource,
    /// Marker labels as in the file, blanks trimmed.
    pub labels: Vec<String>,
    /// Frames per second.
    pub rate_hz: f64,
    /// The file's number of its first frame (1-based in C3D).
    pub first_frame: u32,
    /// The file's unit (points are converted to metres already).
    pub units: LengthUnit,
    pub timing: Timing,
    /// Frames × labels, row-major, metres; `None` is an invalid sample.
    pub points_m: Vec<Option<[f64; 3]>>,
}

/// A marker name that matches no label, or more than one.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LabelError {
    #[error("no marker {wanted:?}; the file's labels: {}", labels.join(", "))]
    Unknown { wanted: String, labels: Vec<String> },
    #[error("marker {wanted:?} is ambiguous: it matches {}", matches.join(", "))]
    Ambiguous {
        wanted: String,
        matches: Vec<String>,
    },
}

/// Resolves a marker name among `labels`: an exact match after trimming
/// blanks, else the one label whose part after its last `:` matches
/// (Vicon's `Subject:Marker`).
pub fn find_label(labels: &[String], wanted: &str) -> Result<usize, LabelError> {
    let wanted = wanted.trim();
    if let Some(i) = labels.iter().position(|l| l.trim() == wanted) {
        return Ok(i);
    }
    let matches: Vec<usize> = (0..labels.len())
        .filter(|&i| {
            let label = labels[i].trim();
            label.rsplit_once(':').map(|(_, tail)| tail.trim()) == Some(wanted)
        })
        .collect();
    match matches.as_slice() {
        [i] => Ok(*i),
        [] => Err(LabelError::Unknown {
            wanted: wanted.to_owned(),
            labels: labels.to_vec(),
        }),
        many => Err(LabelError::Ambiguous {
            wanted: wanted.to_owned(),
            matches: many.iter().map(|&i| labels[i].clone()).collect(),
        }),
    }
}

impl Capture {
    pub fn frames(&self) -> usize {
        self.points_m
            .len()
            .checked_div(self.labels.len())
            .unwrap_or(0)
    }

    /// Marker `index` at every frame.
    pub fn marker(&self, index: usize) -> impl Iterator<Item = Option<[f64; 3]>> + '_ {
        self.points_m
            .iter()
            .skip(index)
            .step_by(self.labels.len().max(1))
            .copied()
    }

    /// The fraction of frames at which marker `index` is valid.
    pub fn valid_fraction(&self, index: usize) -> f64 {
        let frames = self.frames();
        if frames == 0 {
            return 0.0;
        }
        self.marker(index).filter(Option::is_some).count() as f64 / frames as f64
    }

    /// Frame `i`'s time, seconds.
    pub fn time_s(&self, frame: usize) -> f64 {
        match &self.timing {
            Timing::Frames => (f64::from(self.first_frame) - 1.0 + frame as f64) / self.rate_hz,
            Timing::Seconds(times) => times.get(frame).copied().unwrap_or(f64::NAN),
        }
    }
}
