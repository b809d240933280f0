//! The pairs CSV of `warpbench fit --pairs` (DESIGN.md §4): header
//! `recording,human_x_m,human_y_m,robot_x_m,robot_y_m` (`recording`
//! optional, rows of one recording contiguous, 120 Hz implied, no gaps).

use std::path::{Path, PathBuf};

use crate::fit::{MIN_PAIRS, Pairs, Point};

/// The coordinate columns, in the order they are read.
pub const COORDINATE_COLUMNS: [&str; 4] = ["human_x_m", "human_y_m", "robot_x_m", "robot_y_m"];

/// A pairs CSV that could not be read; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum PairsCsvError {
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: line {line}: {message}", path.display())]
    Malformed {
        path: PathBuf,
        line: u64,
        message: String,
    },
    #[error("{}: missing column {column:?} in the header (expected recording,human_x_m,human_y_m,robot_x_m,robot_y_m)", path.display())]
    MissingColumn { path: PathBuf, column: &'static str },
    #[error("{}: line {line}, column {column}: {value:?} is not a number", path.display())]
    NotANumber {
        path: PathBuf,
        line: u64,
        column: &'static str,
        value: String,
    },
    #[error("{}: line {line}, column {column}: {value:?} is not finite", path.display())]
    NonFinite {
        path: PathBuf,
        line: u64,
        column: &'static str,
        value: String,
    },
    #[error("{}: line {line}: rows of recording {recording:?} are not contiguous (it appeared before)", path.display())]
    NotContiguous {
        path: PathBuf,
        line: u64,
        recording: String,
    },
    #[error("{}: {rows} data rows; a fit needs at least {needed}", path.display())]
    TooFewRows {
        path: PathBuf,
        rows: usize,
        needed: u64,
    },
}

/// One recording's pairs from the CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct CsvRecording {
    /// The `recording` column's value ("" when the file has no such column).
    pub name: String,
    pub pairs: Pairs,
}

/// Reads a pairs CSV file.
pub fn read_pairs_csv(path: &Path) -> Result<Vec<CsvRecording>, PairsCsvError> {
    let bytes = std::fs::read(path).map_err(|source| PairsCsvError::Read {
        path: path.to_owned(),
        source,
    })?;
    parse_pairs_csv(path, &bytes)
}

/// Parses pairs CSV text; `path` only names the source in errors.
pub fn parse_pairs_csv(path: &Path, bytes: &[u8]) -> Result<Vec<CsvRecording>, PairsCsvError> {
    let malformed = |line: u64, message: String| PairsCsvError::Malformed {
        path: path.to_owned(),
        line,
        message,
    };
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let headers = reader
        .headers()
        .map_err(|e| malformed(1, e.to_string()))?
        .clone();
    let find = |name: &str| headers.iter().position(|h| h == name);
    let mut columns = [0usize; 4];
    for (slot, name) in columns.iter_mut().zip(COORDINATE_COLUMNS) {
        *slot = find(name).ok_or(PairsCsvError::MissingColumn {
            path: path.to_owned(),
            column: name,
        })?;
    }
    let recording_column = find("recording");

    let mut recordings: Vec<(String, Vec<Point>, Vec<Point>)> = Vec::new();
    let mut rows = 0usize;
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            malformed(line, e.to_string())
        })?;
        let line = record.position().map_or(0, |p| p.line());
        let mut values = [0.0f64; 4];
        for ((value, &column), name) in values.iter_mut().zip(&columns).zip(COORDINATE_COLUMNS) {
            let text = record.get(column).unwrap_or("");
            let parsed: f64 = text.parse().map_err(|_| PairsCsvError::NotANumber {
                path: path.to_owned(),
                line,
                column: name,
                value: text.to_owned(),
            })?;
            if !parsed.is_finite() {
                return Err(PairsCsvError::NonFinite {
                    path: path.to_owned(),
                    line,
                    column: name,
                    value: text.to_owned(),
                });
            }
            *value = parsed;
        }
        let name = recording_column.and_then(|c| record.get(c)).unwrap_or("");
        if recordings.last().is_none_or(|(last, _, _)| last != name) {
            if recordings.iter().any(|(seen, _, _)| seen == name) {
                return Err(PairsCsvError::NotContiguous {
                    path: path.to_owned(),
                    line,
                    recording: name.to_owned(),
                });
            }
            recordings.push((name.to_owned(), Vec::new(), Vec::new()));
        }
        if let Some((_, human, robot)) = recordings.last_mut() {
            human.push(Point::new(values[0], values[1]));
            robot.push(Point::new(values[2], values[3]));
        }
        rows += 1;
    }
    if (rows as u64) < MIN_PAIRS {
        return Err(PairsCsvError::TooFewRows {
            path: path.to_owned(),
            rows,
            needed: MIN_PAIRS,
        });
    }
    recordings
        .into_iter()
        .map(|(name, human_m, robot_m)| {
            let pairs =
                Pairs::contiguous(human_m, robot_m).map_err(|e| malformed(0, e.to_string()))?;
            Ok(CsvRecording { name, pairs })
        })
        .collect()
}
