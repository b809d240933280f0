//! OptiTrack Motive's CSV export (format versions 1.2x and 3.x), read from
//! its own header:
//!
//! ```text
//! Format Version,1.23,Take Name,T1,Capture Frame Rate,120.0,Export Frame Rate,120.0,…,Rotation Type,Quaternion,Length Units,Meters,Coordinate Space,Global
//!
//! ,Type,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Marker,Marker,Marker
//! ,Name,Hand,Hand,Hand,Hand,Hand,Hand,Hand,RSHO,RSHO,RSHO
//! ,ID,1,1,1,1,1,1,1,2,2,2
//! ,,Rotation,Rotation,Rotation,Rotation,Position,Position,Position,Position,Position,Position
//! Frame,Time (Seconds),X,Y,Z,W,X,Y,Z,X,Y,Z
//! 0,0.000000,0.0,0.0,0.0,1.0,0.10,0.20,0.30,0.11,0.21,0.31
//! ```
//!
//! Each column is named by the five header rows (type, name, ID, property,
//! axis). Rigid bodies (`Rigid Body`, skeleton `Bone`) give a position and a
//! quaternion or Euler rotation; every other type with a position (`Marker`,
//! `Rigid Body Marker`, `Bone Marker`, unlabelled markers) is a marker. A
//! measured `Marker` keeps its name; a solved marker of another type shares
//! it in Motive, so it is labelled `NAME (TYPE)`. Empty cells are gaps.
//! Frames and times come from the file, at the export rate.

use std::collections::HashMap;
use std::io::BufRead;

use super::capture::{
    BodyPose, BodySeries, Capture, CaptureSource, Keep, LengthUnit, Timing, quaternion_matrix,
};
use super::text_table::{Delimiter, Row, TextLines, TextProblem, check_time, check_unique};

/// The versions read.
const SUPPORTED: &str = "1.2x and 3.x";

/// Whether `start` (a file's first bytes) is a Motive CSV export.
pub fn is_motive(start: &[u8]) -> bool {
    let start = start.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(start);
    start.starts_with(b"Format Version,")
}

/// A rigid body's columns.
#[derive(Clone, Debug, Default)]
struct BodyColumns {
    position: Option<[usize; 3]>,
    /// X, Y, Z, W.
    quaternion: Option<[usize; 4]>,
}

/// The header: the first line's keys, then the five rows naming the columns.
struct Layout {
    version: String,
    export_rate_hz: f64,
    capture_rate_hz: f64,
    rotation: String,
    units: LengthUnit,
    coordinate_space: String,
    frames_expected: Option<usize>,
    labels: Vec<String>,
    marker_columns: Vec<[usize; 3]>,
    body_names: Vec<String>,
    body_columns: Vec<BodyColumns>,
    /// Cells in the column-header row: every data row has as many.
    width: usize,
}

fn header_keys(row: &Row<'_>) -> HashMap<String, String> {
    let cells: Vec<&str> = row.cells().collect();
    cells
        .chunks(2)
        .map(|pair| {
            (
                pair[0].to_owned(),
                pair.get(1).copied().unwrap_or("").to_owned(),
            )
        })
        .collect()
}

fn rate(keys: &HashMap<String, String>, key: &'static str) -> Result<Option<f64>, TextProblem> {
    let Some(text) = keys.get(key) else {
        return Ok(None);
    };
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(Some(v)),
        _ => Err(TextProblem::HeaderValue {
            key,
            text: text.clone(),
            expected: "a rate above 0 frames a second",
        }),
    }
}

fn read_layout<R: BufRead>(lines: &mut TextLines<R>) -> Result<Layout, TextProblem> {
    let first = lines
        .next_row(Delimiter::Comma)?
        .ok_or(TextProblem::HeaderCutShort {
            expected: "first line",
        })?;
    let keys = header_keys(&first);
    let version = keys
        .get("Format Version")
        .cloned()
        .ok_or(TextProblem::MissingKey {
            key: "Format Version",
        })?;
    if !(version.starts_with("1.2") || version.starts_with("3.")) {
        return Err(TextProblem::UnknownVersion {
            found: version,
            supported: SUPPORTED,
        });
    }
    let capture_rate_hz = rate(&keys, "Capture Frame Rate")?;
    let export_rate_hz = rate(&keys, "Export Frame Rate")?
        .or(capture_rate_hz)
        .ok_or(TextProblem::MissingKey {
            key: "Export Frame Rate",
        })?;
    let units_text = keys.get("Length Units").ok_or(TextProblem::MissingKey {
        key: "Length Units",
    })?;
    let units = LengthUnit::parse(units_text).ok_or(TextProblem::Units(units_text.clone()))?;
    let frames_expected = match keys.get("Total Exported Frames") {
        None => None,
        Some(text) => Some(
            text.parse::<usize>()
                .map_err(|_| TextProblem::HeaderValue {
                    key: "Total Exported Frames",
                    text: text.clone(),
                    expected: "a whole number",
                })?,
        ),
    };
    let rotation = keys.get("Rotation Type").cloned().unwrap_or_default();
    let coordinate_space = keys
        .get("Coordinate Space")
        .cloned()
        .unwrap_or_else(|| "Global".to_owned());

    // The rows naming the columns, up to the one starting with `Frame`.
    let mut named: HashMap<&'static str, Vec<String>> = HashMap::new();
    let axes: Vec<String>;
    let axes_line;
    loop {
        let row = lines
            .next_row(Delimiter::Comma)?
            .ok_or(TextProblem::HeaderCutShort {
                expected: "column header (the Frame, Time row)",
            })?;
        if row.is_blank() {
            continue;
        }
        let cells = || row.cells().map(str::to_owned).collect::<Vec<_>>();
        match (row.cell(0), row.cell(1)) {
            ("Frame", _) => {
                axes = cells();
                axes_line = row.number;
                break;
            }
            ("", "Type") => drop(named.insert("type", cells())),
            ("", "Name") => drop(named.insert("name", cells())),
            ("", "ID") => drop(named.insert("id", cells())),
            ("", "") => drop(named.insert("property", cells())),
            _ => {
                return Err(TextProblem::HeaderCutShort {
                    expected: "column header (the Frame, Time row)",
                });
            }
        }
    }
    let (Some(types), Some(names)) = (named.get("type"), named.get("name")) else {
        return Err(TextProblem::HeaderCutShort {
            expected: "Type and Name rows",
        });
    };
    let empty = Vec::new();
    let properties = named.get("property").unwrap_or(&empty);
    fn at(row: &[String], j: usize) -> &str {
        row.get(j).map_or("", String::as_str)
    }

    // Each (type, name) entity's columns by (property, axis).
    let mut order: Vec<(String, String)> = Vec::new();
    let mut columns: HashMap<(String, String), HashMap<(String, String), usize>> = HashMap::new();
    let mut keys_seen = Vec::new();
    for j in 2..axes.len() {
        let (kind, name, property, axis) =
            (at(types, j), at(names, j), at(properties, j), at(&axes, j));
        if name.is_empty() || axis.is_empty() {
            // A quality or error column (no axis), or a column of nothing.
            continue;
        }
        keys_seen.push(format!("{kind} {name} {property} {axis}"));
        let entity = (kind.to_owned(), name.to_owned());
        if !columns.contains_key(&entity) {
            order.push(entity.clone());
        }
        columns
            .entry(entity)
            .or_default()
            .insert((property.to_owned(), axis.to_owned()), j);
    }
    check_unique(axes_line, keys_seen.iter().map(String::as_str))?;

    let mut layout = Layout {
        version,
        export_rate_hz,
        capture_rate_hz: capture_rate_hz.unwrap_or(export_rate_hz),
        rotation,
        units,
        coordinate_space,
        frames_expected,
        labels: Vec::new(),
        marker_columns: Vec::new(),
        body_names: Vec::new(),
        body_columns: Vec::new(),
        width: axes.len(),
    };
    for entity in order {
        let cols = &columns[&entity];
        let (kind, name) = entity;
        let find = |property: &str, axis: &str| cols.get(&(property.to_owned(), axis.to_owned()));
        let position = match (
            find("Position", "X"),
            find("Position", "Y"),
            find("Position", "Z"),
        ) {
            (Some(&x), Some(&y), Some(&z)) => Some([x, y, z]),
            _ => None,
        };
        if kind == "Rigid Body" || kind == "Bone" {
            let quaternion = match (
                find("Rotation", "X"),
                find("Rotation", "Y"),
                find("Rotation", "Z"),
                find("Rotation", "W"),
            ) {
                (Some(&x), Some(&y), Some(&z), Some(&w)) => Some([x, y, z, w]),
                _ => None,
            };
            if position.is_some() {
                layout.body_names.push(name);
                layout.body_columns.push(BodyColumns {
                    position,
                    quaternion,
                });
            }
        } else if let Some(position) = position {
            let label = if kind == "Marker" || kind.is_empty() {
                name
            } else {
                format!("{name} ({kind})")
            };
            layout.labels.push(label);
            layout.marker_columns.push(position);
        }
    }
    check_unique(axes_line, layout.labels.iter().map(String::as_str))?;
    check_unique(axes_line, layout.body_names.iter().map(String::as_str))?;
    Ok(layout)
}

/// A body's pose from its origin (metres, `None` when untracked) and its
/// quaternion (x, y, z, w; NaN a gap): `None` when untracked, which for a
/// body with a quaternion means either is empty (Motive leaves the whole
/// pose empty).
fn body_pose(origin_m: Option<[f64; 3]>, quaternion: [f64; 4], oriented: bool) -> Option<BodyPose> {
    let rotation = if quaternion.iter().any(|c| c.is_nan()) {
        None
    } else {
        quaternion_matrix(quaternion)
    };
    let tracked = !oriented || rotation.is_some();
    origin_m
        .filter(|_| tracked)
        .map(|origin_m| BodyPose { origin_m, rotation })
}

/// Reads a Motive CSV export, its header a line at a time and its data a
/// block of lines at a time on every core, keeping the markers and bodies
/// `keep` names (points in metres).
pub fn read_motive(reader: impl BufRead, keep: &Keep) -> Result<Capture, TextProblem> {
    let mut lines = TextLines::new(reader);
    let layout = read_layout(&mut lines)?;
    let markers = keep.markers(&layout.labels)?;
    let bodies = keep
        .bodies(&layout.body_names)
        .map_err(|wanted| TextProblem::UnknownBody {
            wanted,
            bodies: layout.body_names.clone(),
        })?;
    let factor = layout.units.metres();
    let mut times = Vec::new();
    let mut first_frame = None;
    let mut points_m = Vec::new();
    let mut poses: Vec<Vec<Option<BodyPose>>> = vec![Vec::new(); bodies.len()];
    // A row's numbers: frame, time, then x, y, z of each kept marker, then
    // x, y, z and the quaternion's x, y, z, w of each kept body (NaN a gap).
    let columns: Vec<Option<usize>> = markers
        .iter()
        .flat_map(|&m| layout.marker_columns[m].map(Some))
        .chain(bodies.iter().flat_map(|&b| {
            let c = &layout.body_columns[b];
            let p = c.position.map_or([None; 3], |p| p.map(Some));
            let q = c.quaternion.map_or([None; 4], |q| q.map(Some));
            p.into_iter().chain(q)
        }))
        .collect();
    let width = 2 + columns.len();
    let parse = |row: &Row<'_>, out: &mut [f64]| -> Result<bool, TextProblem> {
        if row.is_blank() {
            return Ok(false);
        }
        if row.len() < layout.width {
            return Err(TextProblem::ShortRow {
                line: row.number,
                cells: row.len(),
                needed: layout.width,
            });
        }
        out[0] = row.required(0, "the frame number")?;
        out[1] = row.required(1, "the time")?;
        for (slot, column) in out[2..].iter_mut().zip(&columns) {
            *slot = match *column {
                Some(j) => row.number(j)?.unwrap_or(f64::NAN),
                None => f64::NAN,
            };
        }
        Ok(true)
    };
    lines.parse_rest(Delimiter::Comma, width, parse, |line, row| {
        let time_s = row[1];
        check_time(line, time_s, times.last().copied())?;
        first_frame.get_or_insert(row[0]);
        times.push(time_s);
        let point = |at: usize| {
            let p = [row[at], row[at + 1], row[at + 2]];
            p.iter().all(|c| !c.is_nan()).then(|| p.map(|c| c * factor))
        };
        points_m.extend((0..markers.len()).map(|m| point(2 + 3 * m)));
        for (k, (series, &b)) in poses.iter_mut().zip(&bodies).enumerate() {
            let at = 2 + 3 * markers.len() + 7 * k;
            let q = [row[at + 3], row[at + 4], row[at + 5], row[at + 6]];
            series.push(body_pose(
                point(at),
                q,
                layout.body_columns[b].quaternion.is_some(),
            ));
        }
        Ok(())
    })?;
    if times.is_empty() {
        return Err(TextProblem::NoRows);
    }
    if let Some(expected) = layout.frames_expected
        && times.len() < expected
    {
        return Err(TextProblem::FrameCount {
            expected,
            found: times.len(),
        });
    }
    Ok(Capture {
        source: CaptureSource::Motive {
            version: layout.version,
            rotation: layout.rotation,
            coordinate_space: layout.coordinate_space,
            capture_rate_hz: layout.capture_rate_hz,
        },
        labels: markers.iter().map(|&m| layout.labels[m].clone()).collect(),
        rate_hz: layout.export_rate_hz,
        first_frame: first_frame.map_or(0, |f| f.max(0.0) as u32),
        units: layout.units,
        timing: Timing::Seconds(times),
        points_m,
        bodies: bodies
            .iter()
            .zip(poses)
            .map(|(&b, poses)| BodySeries {
                name: layout.body_names[b].clone(),
                poses,
                oriented: layout.body_columns[b].quaternion.is_some(),
            })
            .collect(),
    })
}

/// A Motive CSV export (format 1.23, millimetres, markers only) of
/// `points_mm` (frames × labels, `None` a gap): frame `first_frame + i` at
/// its time over `rate_hz`, coordinates to 6 decimals, gaps as empty cells.
pub fn motive_text(
    labels: &[String],
    rate_hz: f64,
    first_frame: usize,
    points_mm: &[Option<[f64; 3]>],
) -> String {
    use std::fmt::Write as _;
    let n = labels.len().max(1);
    let frames = points_mm.len() / n;
    let each = |cell: &dyn Fn(usize) -> String| {
        (0..3 * labels.len())
            .map(|j| cell(j / 3))
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut out = format!(
        "Format Version,1.23,Take Name,warpbench,Capture Frame Rate,{rate_hz:.6},\
         Export Frame Rate,{rate_hz:.6},Total Exported Frames,{frames},Rotation Type,Quaternion,\
         Length Units,Millimeters,Coordinate Space,Global\n\n"
    );
    let _ = writeln!(out, ",Type,{}", each(&|_| "Marker".to_owned()));
    let _ = writeln!(out, ",Name,{}", each(&|m| labels[m].clone()));
    let _ = writeln!(out, ",ID,{}", each(&|m| (m + 1).to_string()));
    let _ = writeln!(out, ",,{}", each(&|_| "Position".to_owned()));
    let _ = writeln!(
        out,
        "Frame,Time (Seconds),{}",
        ["X", "Y", "Z"].repeat(labels.len()).join(",")
    );
    for f in 0..frames {
        let frame = first_frame + f;
        let _ = write!(out, "{frame},{:.9}", frame as f64 / rate_hz);
        for p in &points_mm[f * n..(f + 1) * n] {
            match p {
                Some([x, y, z]) => {
                    let _ = write!(out, ",{x:.6},{y:.6},{z:.6}");
                }
                None => out.push_str(",,,"),
            }
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::{is_motive, read_motive};
    use crate::io::import::capture::{Keep, LengthUnit};
    use crate::io::import::text_table::TextProblem;

    const TAKE: &str = "Format Version,1.23,Take Name,T1,Capture Frame Rate,240.000000,\
Export Frame Rate,120.000000,Total Exported Frames,2,Rotation Type,Quaternion,\
Length Units,Millimeters,Coordinate Space,Global\n\
\n\
,Type,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body Marker,Rigid Body Marker,Rigid Body Marker,Marker,Marker,Marker,Marker,Marker,Marker\n\
,Name,Hand,Hand,Hand,Hand,Hand,Hand,Hand,Hand,Hand:M1,Hand:M1,Hand:M1,Hand:M1,Hand:M1,Hand:M1,RSHO,RSHO,RSHO\n\
,ID,1,1,1,1,1,1,1,1,1:1,1:1,1:1,1:1,1:1,1:1,2,2,2\n\
,,Rotation,Rotation,Rotation,Rotation,Position,Position,Position,Mean Marker Error,Position,Position,Position,Position,Position,Position,Position,Position,Position\n\
Frame,Time (Seconds),X,Y,Z,W,X,Y,Z,,X,Y,Z,X,Y,Z,X,Y,Z\n\
0,0.000000,0,0,0.7071067811865476,0.7071067811865476,100,200,300,0.1,1,2,3,4,5,6,7,8,9\n\
1,0.008333,,,,,,,,,1,2,3,,,,7.5,8,9\n";

    #[test]
    fn a_take_reads_its_header_markers_and_bodies() {
        assert!(is_motive(TAKE.as_bytes()));
        let capture = read_motive(TAKE.as_bytes(), &Keep::All).expect("reads");
        assert_eq!(capture.rate_hz, 120.0);
        assert_eq!(capture.units, LengthUnit::Millimetre);
        assert_eq!(
            capture.labels,
            ["Hand:M1 (Rigid Body Marker)", "Hand:M1", "RSHO"]
        );
        let rsho = capture.points_m[2].expect("RSHO at frame 0");
        assert!(
            rsho.iter()
                .zip([0.007, 0.008, 0.009])
                .all(|(a, b)| (a - b).abs() < 1e-15)
        );
        assert_eq!(capture.points_m[4], None, "an empty cell is a gap");
        let hand = capture.body("Hand").expect("the body");
        let pose = hand.poses[0].expect("tracked");
        assert_eq!(pose.origin_m, [0.1, 0.2, 0.3]);
        // 90° about z: the body's x axis is the lab's y.
        let p = pose.point([0.01, 0.0, 0.0]).unwrap();
        assert!((p[0] - 0.1).abs() < 1e-15 && (p[1] - 0.21).abs() < 1e-15);
        assert_eq!(hand.poses[1], None);
    }

    #[test]
    fn only_the_kept_series_are_read() {
        let keep = Keep::Named {
            markers: vec!["RSHO".into()],
            bodies: vec![],
        };
        let capture = read_motive(TAKE.as_bytes(), &keep).unwrap();
        assert_eq!(capture.labels, ["RSHO"]);
        assert_eq!(capture.points_m.len(), 2);
        assert!(capture.bodies.is_empty());
        let missing = Keep::Named {
            markers: vec!["LSHO".into()],
            bodies: vec![],
        };
        let error = read_motive(TAKE.as_bytes(), &missing)
            .unwrap_err()
            .to_string();
        assert!(error.contains("LSHO") && error.contains("RSHO"), "{error}");
    }

    #[test]
    fn bad_takes_say_what_is_wrong() {
        let old = TAKE.replacen("1.23", "1.1", 1);
        assert!(matches!(
            read_motive(old.as_bytes(), &Keep::All),
            Err(TextProblem::UnknownVersion { .. })
        ));
        let cut = &TAKE[..TAKE.find("Frame,Time").unwrap()];
        assert!(matches!(
            read_motive(cut.as_bytes(), &Keep::All),
            Err(TextProblem::HeaderCutShort { .. })
        ));
        let short = TAKE.replace("7.5,8,9\n", "7.5\n");
        assert!(matches!(
            read_motive(short.as_bytes(), &Keep::All),
            Err(TextProblem::ShortRow { line: 9, .. })
        ));
        let backwards = TAKE.replace("1,0.008333", "1,0.000000");
        assert!(matches!(
            read_motive(backwards.as_bytes(), &Keep::All),
            Err(TextProblem::TimeNotIncreasing { line: 9, .. })
        ));
        let cells = TAKE.replace("7.5,8,9", "7.5,x,9");
        assert!(matches!(
            read_motive(cells.as_bytes(), &Keep::All),
            Err(TextProblem::NotANumber {
                line: 9,
                column: 18,
                ..
            })
        ));
        let zero_rate = TAKE.replace("Export Frame Rate,120.000000", "Export Frame Rate,0");
        assert!(matches!(
            read_motive(zero_rate.as_bytes(), &Keep::All),
            Err(TextProblem::HeaderValue { .. })
        ));
        let units = TAKE.replace("Millimeters", "Inches");
        assert!(matches!(
            read_motive(units.as_bytes(), &Keep::All),
            Err(TextProblem::Units(_))
        ));
        let truncated = TAKE.replace("Total Exported Frames,2", "Total Exported Frames,3");
        assert!(matches!(
            read_motive(truncated.as_bytes(), &Keep::All),
            Err(TextProblem::FrameCount {
                expected: 3,
                found: 2
            })
        ));
        let twice = TAKE.replace(
            "Frame,Time (Seconds),X,Y,Z,W,X,Y,Z,,X,Y,Z,X,Y,Z,X,Y,Z",
            "Frame,Time (Seconds),X,Y,Z,W,X,Y,Z,,X,Y,Z,X,Y,Z,X,X,Z",
        );
        assert!(matches!(
            read_motive(twice.as_bytes(), &Keep::All),
            Err(TextProblem::DuplicateColumn { line: 7, .. })
        ));
    }
}
