//! A batch of recordings (`import --manifest FILE.csv`): one row per
//! recording with columns `subject,motion,viewing,human,robot` and an
//! optional `human_arm_m`; paths are relative to the manifest's folder.
//! Every row is read and checked here, before anything is imported.

use std::path::{Path, PathBuf};

use super::MetaSpec;

/// One row of a manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct ManifestRow {
    /// The row's line in the file (the header is line 1).
    pub line: u64,
    pub meta: MetaSpec,
    pub human: PathBuf,
    pub robot: PathBuf,
}

/// A manifest that cannot be used: the file, the line (if one), the problem.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}: {}{problem}", path.display(), line.map(|l| format!("line {l}: ")).unwrap_or_default())]
pub struct ManifestError {
    pub path: PathBuf,
    pub line: Option<u64>,
    pub problem: String,
}

/// The columns a manifest must have.
pub const COLUMNS: [&str; 5] = ["subject", "motion", "viewing", "human", "robot"];

/// Reads and checks a manifest: columns present, no empty field, arm
/// lengths positive, both files of each row exist.
pub fn read_manifest(path: &Path) -> Result<Vec<ManifestRow>, ManifestError> {
    let fail = |line: Option<u64>, problem: String| ManifestError {
        path: path.to_owned(),
        line,
        problem,
    };
    let text = std::fs::read(path).map_err(|e| fail(None, format!("cannot read: {e}")))?;
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .flexible(false)
        .from_reader(text.as_slice());
    let headers = reader
        .headers()
        .map_err(|e| fail(Some(1), e.to_string()))?
        .clone();
    let column = |name: &str| headers.iter().position(|h| h == name);
    let mut at = [0usize; 5];
    for (slot, name) in at.iter_mut().zip(COLUMNS) {
        *slot = column(name).ok_or_else(|| {
            fail(
                Some(1),
                format!(
                    "no column {name:?}; a manifest has the columns {} (and optionally human_arm_m)",
                    COLUMNS.join(",")
                ),
            )
        })?;
    }
    let arm_column = column("human_arm_m");
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map(|p| p.line());
            fail(line, e.to_string())
        })?;
        let line = record.position().map_or(0, |p| p.line());
        let field = |i: usize, name: &str| -> Result<String, ManifestError> {
            let value = record.get(i).unwrap_or("").to_owned();
            if value.is_empty() {
                return Err(fail(Some(line), format!("empty {name}")));
            }
            Ok(value)
        };
        let human_arm_m = match arm_column.map(|i| record.get(i).unwrap_or("")) {
            None | Some("") => None,
            Some(text) => match text.parse::<f64>() {
                Ok(v) if v.is_finite() && v > 0.0 => Some(v),
                _ => {
                    return Err(fail(
                        Some(line),
                        format!("human_arm_m {text:?} is not a positive length in metres"),
                    ));
                }
            },
        };
        let file = |i: usize, name: &str| -> Result<PathBuf, ManifestError> {
            let relative = field(i, name)?;
            let full = dir.join(&relative);
            if !full.is_file() {
                return Err(fail(
                    Some(line),
                    format!("the {name} file {} does not exist", full.display()),
                ));
            }
            Ok(full)
        };
        rows.push(ManifestRow {
            line,
            meta: MetaSpec {
                subject: field(at[0], "subject")?,
                motion: field(at[1], "motion")?,
                viewing: field(at[2], "viewing")?,
                human_arm_m,
                robot_arm_m: None,
            },
            human: file(at[3], "human")?,
            robot: file(at[4], "robot")?,
        });
    }
    if rows.is_empty() {
        return Err(fail(None, "no rows".to_owned()));
    }
    for (i, row) in rows.iter().enumerate() {
        let name = super::session_file_name(&row.meta);
        if let Some(other) = rows[..i]
            .iter()
            .find(|o| super::session_file_name(&o.meta) == name)
        {
            return Err(fail(
                Some(row.line),
                format!(
                    "subject {}, motion {}, viewing {} again (line {} has them): both would be {name}",
                    row.meta.subject, row.meta.motion, row.meta.viewing, other.line
                ),
            ));
        }
    }
    Ok(rows)
}

/// Manifest text of rows (their paths as given, relative to the manifest).
pub fn manifest_text(rows: &[ManifestRow]) -> String {
    let mut out = String::from("subject,motion,viewing,human,robot,human_arm_m\n");
    for row in rows {
        let m = &row.meta;
        let arm = m.human_arm_m.map(|a| a.to_string()).unwrap_or_default();
        out.push_str(&format!(
            "{},{},{},{},{},{arm}\n",
            m.subject,
            m.motion,
            m.viewing,
            row.human.display(),
            row.robot.display()
        ));
    }
    out
}
