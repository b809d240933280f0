//! What a 3-D study (docs/design.md §2.1) is drawn in: the shoulder frame
//! (X right, Y forward, Z up: `ViewCoordinates::RIGHT_HAND_Z_UP` on the
//! root), and the 3-D lattice each subject's warps bend — lines along x and
//! y on a few horizontal slices, plus vertical lines. The logging itself is
//! [`super::rerun`]'s, the same in both dimensions.

use rerun::{RecordingStream, ViewCoordinates};

use super::rerun::LogError;
use crate::fit::Point3;

pub use crate::fit::grid::LATTICE3_SLICES_Z_M as SLICES_Z_M;
use crate::fit::grid::{
    LATTICE3_PITCH_M as PITCH_M, LATTICE3_X_M as LATTICE_X_M, LATTICE3_Y_M as LATTICE_Y_M,
};
/// Points per lattice line segment of one pitch (the warped lines bend).
const SAMPLES_PER_PITCH: usize = 5;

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

/// The shoulder frame's axes on the root: X right, Y forward, Z up.
pub fn log_view_coordinates(rec: &RecordingStream) -> Result<(), LogError> {
    rec.log_static("/", &ViewCoordinates::RIGHT_HAND_Z_UP())?;
    Ok(())
}
