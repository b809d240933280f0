//! Rerun logging of a 3-D study (docs/design.md §2.1): the entities of
//! [`super::entities`] with `LineStrips3D`/`Points3D`, in the shoulder frame
//! (X right, Y forward, Z up: `ViewCoordinates::RIGHT_HAND_Z_UP` on the
//! root), and each subject's warps as a 3-D lattice: lines along x and y on
//! a few horizontal slices, plus vertical lines, warped by each mapping.

use rerun::components::Radius;
use rerun::{Color, LineStrips3D, Points3D, RecordingStream, TimeColumn, ViewCoordinates};

use super::rerun::{
    LogError, LogOptions, LogSummary, colour, default_selection, log_error_series, rrd_bytes,
};
use crate::eval;
use crate::fit::spatial::Mapping3;
use crate::fit::{Point3, Spatial};
use crate::progress::Progress;
use crate::study::{Recording, Study};
use crate::viz::entities::{ORIGINAL_GRID, TIMELINE, recording_path, warp_path};
use crate::viz::palette::{self, Rgb};

/// Heights of the lattice's horizontal slices, human frame, metres.
pub const SLICES_Z_M: [f64; 3] = [-0.15, -0.05, 0.05];
/// The lattice's extent in x and y, human frame, metres, and its pitch.
const LATTICE_X_M: (f64, f64) = (-0.2, 0.4);
const LATTICE_Y_M: (f64, f64) = (0.2, 0.7);
const PITCH_M: f64 = 0.05;
/// Points per lattice line segment of one pitch (the warped lines bend).
const SAMPLES_PER_PITCH: usize = 5;

fn xyz(points: impl IntoIterator<Item = Point3>) -> Vec<[f32; 3]> {
    points
        .into_iter()
        .map(|p| [p.x as f32, p.y as f32, p.z as f32])
        .collect()
}

fn steps(range: (f64, f64)) -> Vec<f64> {
    let n = ((range.1 - range.0) / PITCH_M).round() as usize;
    (0..=n).map(|i| range.0 + PITCH_M * i as f64).collect()
}

/// A polyline from `a` to `b`, sampled [`SAMPLES_PER_PITCH`] times a pitch.
fn line(a: Point3, b: Point3) -> Vec<Point3> {
    let n = (((b - a).norm() / PITCH_M).round() as usize).max(1) * SAMPLES_PER_PITCH;
    (0..=n)
        .map(|i| a + (b - a) * (i as f64 / n as f64))
        .collect()
}

/// The 3-D lattice: on each slice the x = const and y = const lines, and the
/// vertical lines through the slices' corners and centre.
pub fn lattice_lines() -> Vec<Vec<Point3>> {
    let (xs, ys) = (steps(LATTICE_X_M), steps(LATTICE_Y_M));
    let mut lines = Vec::new();
    for &z in &SLICES_Z_M {
        for &x in &xs {
            lines.push(line(
                Point3::new(x, LATTICE_Y_M.0, z),
                Point3::new(x, LATTICE_Y_M.1, z),
            ));
        }
        for &y in &ys {
            lines.push(line(
                Point3::new(LATTICE_X_M.0, y, z),
                Point3::new(LATTICE_X_M.1, y, z),
            ));
        }
    }
    let (z0, z1) = (SLICES_Z_M[0], SLICES_Z_M[SLICES_Z_M.len() - 1]);
    let mid = |r: (f64, f64)| 0.5 * (r.0 + r.1);
    for x in [LATTICE_X_M.0, mid(LATTICE_X_M), LATTICE_X_M.1] {
        for y in [LATTICE_Y_M.0, mid(LATTICE_Y_M), LATTICE_Y_M.1] {
            lines.push(line(Point3::new(x, y, z0), Point3::new(x, y, z1)));
        }
    }
    lines
}

fn strips(lines: &[Vec<Point3>], map: impl Fn(Point3) -> Point3) -> Vec<Vec<[f32; 3]>> {
    lines
        .iter()
        .map(|line| xyz(line.iter().map(|&p| map(p))))
        .collect()
}

/// The shoulder frame's axes on the root: X right, Y forward, Z up.
pub fn log_view_coordinates3(rec: &RecordingStream) -> Result<(), LogError> {
    rec.log_static("/", &ViewCoordinates::RIGHT_HAND_Z_UP())?;
    Ok(())
}

/// A path: the whole of it static, a cursor moving along it on [`TIMELINE`].
fn log_path3(
    rec: &RecordingStream,
    path: &str,
    points: Vec<[f32; 3]>,
    rgb: Rgb,
    time: TimeColumn,
) -> Result<(), LogError> {
    rec.log_static(
        path,
        &LineStrips3D::new([points.clone()])
            .with_colors([colour(rgb)])
            .with_radii([Radius::new_ui_points(0.75)]),
    )?;
    rec.log_static(
        path,
        &Points3D::update_fields()
            .with_colors([colour(rgb)])
            .with_radii([Radius::new_ui_points(4.0)]),
    )?;
    rec.send_columns(
        path,
        [time],
        Points3D::update_fields()
            .with_positions(points)
            .columns_of_unit_batches()?,
    )?;
    Ok(())
}

/// One recording in 3-D: robot, raw human, the human mapped by each of
/// `mappings`, and each mapping's per-pair error (after centring when
/// `centred`) over time.
pub fn log_recording3(
    rec: &RecordingStream,
    subject: &str,
    recording: &Recording<Point3>,
    mappings: &[Mapping3],
    step: usize,
    centred: bool,
) -> Result<(), LogError> {
    let base = recording_path(subject, &recording.name);
    let pairs = recording.prepared.pairs.as_ref();
    let kept: Vec<usize> = (0..pairs.len()).step_by(step.max(1)).collect();
    let times_s: Vec<f64> = kept
        .iter()
        .map(|&i| f64::from(pairs.sample_index[i]) / crate::SAMPLE_RATE_HZ)
        .collect();
    let time = || TimeColumn::new_duration_secs(TIMELINE, times_s.iter().copied());
    let pick = |points: &[Point3]| xyz(kept.iter().map(|&i| points[i]));
    log_path3(
        rec,
        &format!("{base}/robot"),
        pick(pairs.robot_m),
        palette::ROBOT,
        time(),
    )?;
    log_path3(
        rec,
        &format!("{base}/human_raw"),
        pick(pairs.human_m),
        palette::HUMAN_RAW,
        time(),
    )?;
    for mapping in mappings {
        let model = mapping.model();
        let mapped = xyz(kept.iter().map(|&i| mapping.apply(pairs.human_m[i])));
        log_path3(
            rec,
            &format!("{base}/human_mapped/{}", model.name()),
            mapped,
            palette::model_colour(model),
            time(),
        )?;
        let distances_m = eval::metric::distances3(mapping, pairs, centred);
        log_error_series(
            rec,
            &base,
            model,
            time(),
            kept.iter().map(|&i| distances_m[i]),
        )?;
    }
    Ok(())
}

/// The unwarped lattice under a subject's 3-D warps, faint (static, once per study).
pub fn log_original_lattice3(
    rec: &RecordingStream,
    subject: &str,
    lines: &[Vec<Point3>],
) -> Result<(), LogError> {
    let [r, g, b] = palette::GRID;
    rec.log_static(
        format!("{}/{ORIGINAL_GRID}", warp_path(subject)),
        &LineStrips3D::new(strips(lines, |p| p))
            .with_colors([Color::from_unmultiplied_rgba(r, g, b, 110)])
            .with_radii([Radius::new_ui_points(0.5)]),
    )?;
    Ok(())
}

/// A subject's 3-D warps: the lattice `lines` warped by each mapping.
pub fn log_subject_warps3(
    rec: &RecordingStream,
    subject: &str,
    mappings: &[Mapping3],
    lines: &[Vec<Point3>],
) -> Result<(), LogError> {
    let base = warp_path(subject);
    for mapping in mappings {
        let model = mapping.model();
        rec.log_static(
            format!("{base}/{}", model.name()),
            &LineStrips3D::new(strips(lines, |p| mapping.apply(p)))
                .with_colors([colour(palette::model_colour(model))])
                .with_radii([Radius::new_ui_points(0.75)]),
        )?;
    }
    Ok(())
}

/// Logs a whole 3-D study to `rec`, as [`super::rerun::log_study`] does a 2-D one.
pub fn log_study3(
    rec: &RecordingStream,
    study: &Study<Point3>,
    options: &LogOptions,
    progress: &dyn Progress,
) -> Result<LogSummary, LogError> {
    super::views::log_study_in::<Spatial>(rec, study, options, progress)
}

/// The whole `.rrd` of a 3-D study, in memory: its 3-D blueprint first, then
/// the stream of [`log_study3`].
pub fn study3_rrd(
    study: &Study<Point3>,
    options: &LogOptions,
    progress: &dyn Progress,
) -> Result<(Vec<u8>, LogSummary), LogError> {
    let selection = default_selection(study, options)?;
    rrd_bytes(super::blueprint::blueprint3(&selection), |rec| {
        log_study3(rec, study, options, progress)
    })
}
