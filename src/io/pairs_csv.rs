//! The pairs CSV of `warpbench fit --pairs` (docs/design.md §4): header
//! `recording,human_x_m,human_y_m,robot_x_m,robot_y_m` (`recording`
//! optional, rows of one recording contiguous, 120 Hz implied, no gaps);
//! in 3-D (`--dims 3`) `recording,human_x_m,human_y_m,human_z_m,robot_x_m,
//! robot_y_m,robot_z_m`.

use std::path::{Path, PathBuf};

use crate::fit::{MIN_PAIRS, Pairs, Point, Point3, Position};

/// The coordinate columns of a 2-D pairs CSV, in the order they are read.
pub const COORDINATE_COLUMNS: [&str; 4] = ["human_x_m", "human_y_m", "robot_x_m", "robot_y_m"];

/// The coordinate columns of a 3-D pairs CSV.
pub const COORDINATE_COLUMNS_3D: [&str; 6] = [
    "human_x_m",
    "human_y_m",
    "human_z_m",
    "robot_x_m",
    "robot_y_m",
    "robot_z_m",
];

/// A position a pairs CSV can hold: its columns (a row becomes one by
/// [`Position::from_coords`]).
pub trait CsvPosition: Position {
    /// Human columns then robot columns.
    const COLUMNS: &'static [&'static str];
}

impl CsvPosition for Point {
    const COLUMNS: &'static [&'static str] = &COORDINATE_COLUMNS;
}

impl CsvPosition for Point3 {
    const COLUMNS: &'static [&'static str] = &COORDINATE_COLUMNS_3D;
}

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
    #[error("{}: missing column {column:?} in the header (expected recording,{})", path.display(), expected.join(","))]
    MissingColumn {
        path: PathBuf,
        column: &'static str,
        expected: &'static [&'static str],
    },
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
pub struct CsvRecording<P = Point> {
    /// The `recording` column's value ("" when the file has no such column).
    pub name: String,
    pub pairs: Pairs<P>,
}

/// Reads a 2-D pairs CSV file.
pub fn read_pairs_csv(path: &Path) -> Result<Vec<CsvRecording>, PairsCsvError> {
    read_pairs_csv_of(path)
}

/// Reads a pairs CSV file of `P`s ([`Point`] or [`Point3`]).
pub fn read_pairs_csv_of<P: CsvPosition>(
    path: &Path,
) -> Result<Vec<CsvRecording<P>>, PairsCsvError> {
    let bytes = std::fs::read(path).map_err(|source| PairsCsvError::Read {
        path: path.to_owned(),
        source,
    })?;
    parse_pairs_csv_of(path, &bytes)
}

/// Parses 2-D pairs CSV text; `path` only names the source in errors.
pub fn parse_pairs_csv(path: &Path, bytes: &[u8]) -> Result<Vec<CsvRecording>, PairsCsvError> {
    parse_pairs_csv_of(path, bytes)
}

/// Parses pairs CSV text of `P`s; `path` only names the source in errors.
pub fn parse_pairs_csv_of<P: CsvPosition>(
    path: &Path,
    bytes: &[u8],
) -> Result<Vec<CsvRecording<P>>, PairsCsvError> {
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
    let names = P::COLUMNS;
    let columns = names
        .iter()
        .map(|&name| {
            find(name).ok_or(PairsCsvError::MissingColumn {
                path: path.to_owned(),
                column: name,
                expected: names,
            })
        })
        .collect::<Result<Vec<usize>, _>>()?;
    let recording_column = find("recording");

    let mut recordings: Vec<(String, Vec<P>, Vec<P>)> = Vec::new();
    let mut values = vec![0.0f64; names.len()];
    let mut rows = 0usize;
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            malformed(line, e.to_string())
        })?;
        let line = record.position().map_or(0, |p| p.line());
        for ((value, &column), &name) in values.iter_mut().zip(&columns).zip(names) {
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
            let (h, r) = values.split_at(P::DIMS);
            human.push(P::from_coords(h));
            robot.push(P::from_coords(r));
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
