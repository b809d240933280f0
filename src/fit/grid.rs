//! Space-warp grids (paper Table I, Figs. 9–11): a regular grid of polylines
//! over the human workspace and its image under a [`Mapping`].

use super::{Mapping, Point};

/// The workspace rectangle and grid spacing, metres (human shoulder frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridSpec {
    pub x_min_m: f64,
    pub x_max_m: f64,
    pub y_min_m: f64,
    pub y_max_m: f64,
    /// Distance between neighbouring grid lines.
    pub pitch_m: f64,
    /// Straight pieces per pitch along every line, so warped lines look smooth.
    pub vertices_per_pitch: usize,
}

impl Default for GridSpec {
    /// x ∈ [−0.4, 0.6] m, y ∈ [0.0, 0.8] m, 5 cm pitch, 8 pieces per pitch.
    fn default() -> Self {
        Self {
            x_min_m: -0.4,
            x_max_m: 0.6,
            y_min_m: 0.0,
            y_max_m: 0.8,
            pitch_m: 0.05,
            vertices_per_pitch: 8,
        }
    }
}

/// A grid specification that describes no grid.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("invalid grid: {0}")]
pub struct GridError(&'static str);

/// Polylines: the lines `x = const` first (left to right), then `y = const`
/// (near to far).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Grid {
    pub lines: Vec<Vec<Point>>,
}

/// Heights of the 3-D warp lattice's horizontal slices, human frame, metres.
pub const LATTICE3_SLICES_Z_M: [f64; 3] = [-0.15, -0.05, 0.05];
/// The 3-D lattice's extent in x and y, human frame, metres.
pub const LATTICE3_X_M: (f64, f64) = (-0.2, 0.4);
pub const LATTICE3_Y_M: (f64, f64) = (0.2, 0.7);
/// The 3-D lattice's pitch, metres.
pub const LATTICE3_PITCH_M: f64 = 0.05;

/// Pitch of the nodes the workbench draws uncertainty ellipses at, metres:
/// every other line of the warp lattices (fewer, larger marks).
pub const ELLIPSE_NODE_PITCH_M: f64 = 0.1;

/// The nodes of the workbench's planar warp grid ([`GridSpec::default`]) at
/// [`ELLIPSE_NODE_PITCH_M`].
pub fn planar_ellipse_nodes() -> Vec<Point> {
    lattice_nodes(&GridSpec {
        pitch_m: ELLIPSE_NODE_PITCH_M,
        vertices_per_pitch: 1,
        ..GridSpec::default()
    })
}

/// The nodes of the 3-D warp lattice at [`ELLIPSE_NODE_PITCH_M`]: on each
/// slice, x by y.
pub fn spatial_ellipse_nodes() -> Vec<crate::fit::Point3> {
    let steps = |(lo, hi): (f64, f64)| {
        let n = ((hi - lo) / ELLIPSE_NODE_PITCH_M).round() as usize;
        (0..=n).map(move |i| lo + ELLIPSE_NODE_PITCH_M * i as f64)
    };
    LATTICE3_SLICES_Z_M
        .iter()
        .flat_map(|&z| {
            steps(LATTICE3_X_M).flat_map(move |x| {
                steps(LATTICE3_Y_M).map(move |y| crate::fit::Point3::new(x, y, z))
            })
        })
        .collect()
}

/// The lattice nodes of [`Grid::regular`]`(spec)`: where its lines cross,
/// column by column (bit for bit the lines' own vertices there).
pub fn lattice_nodes(spec: &GridSpec) -> Vec<Point> {
    let cells = |span: f64| ((span / spec.pitch_m).round() as usize).max(1);
    let (nx, ny) = (
        cells(spec.x_max_m - spec.x_min_m),
        cells(spec.y_max_m - spec.y_min_m),
    );
    let along = ny * spec.vertices_per_pitch.max(1);
    let ys: Vec<f64> = ticks(spec.y_min_m, spec.y_max_m, along)
        .step_by(spec.vertices_per_pitch.max(1))
        .collect();
    ticks(spec.x_min_m, spec.x_max_m, nx)
        .flat_map(|x| ys.iter().map(move |&y| Point::new(x, y)))
        .collect()
}

/// `count + 1` evenly spaced values from `min` to `max` inclusive.
fn ticks(min: f64, max: f64, count: usize) -> impl Iterator<Item = f64> {
    (0..=count).map(move |i| min + (max - min) * i as f64 / count as f64)
}

impl Grid {
    /// The regular grid of `spec`. A side that is not a whole number of pitches
    /// gets lines at the nearest whole division (both edges always included).
    pub fn regular(spec: &GridSpec) -> Result<Self, GridError> {
        let values = [
            spec.x_min_m,
            spec.x_max_m,
            spec.y_min_m,
            spec.y_max_m,
            spec.pitch_m,
        ];
        if !values.iter().all(|v| v.is_finite()) {
            return Err(GridError("bounds and pitch must be finite"));
        }
        if !(spec.x_max_m > spec.x_min_m && spec.y_max_m > spec.y_min_m) {
            return Err(GridError("the rectangle is empty"));
        }
        if spec.pitch_m <= 0.0 || spec.vertices_per_pitch == 0 {
            return Err(GridError("pitch and vertices per pitch must be positive"));
        }
        let cells = |span: f64| ((span / spec.pitch_m).round() as usize).max(1);
        let (nx, ny) = (
            cells(spec.x_max_m - spec.x_min_m),
            cells(spec.y_max_m - spec.y_min_m),
        );
        if nx
            .saturating_mul(ny)
            .saturating_mul(spec.vertices_per_pitch)
            > 10_000_000
        {
            return Err(GridError("too many vertices"));
        }
        let along = |cells: usize| cells * spec.vertices_per_pitch;
        let mut lines = Vec::with_capacity(nx + ny + 2);
        for x in ticks(spec.x_min_m, spec.x_max_m, nx) {
            lines.push(
                ticks(spec.y_min_m, spec.y_max_m, along(ny))
                    .map(|y| Point::new(x, y))
                    .collect(),
            );
        }
        for y in ticks(spec.y_min_m, spec.y_max_m, ny) {
            lines.push(
                ticks(spec.x_min_m, spec.x_max_m, along(nx))
                    .map(|x| Point::new(x, y))
                    .collect(),
            );
        }
        Ok(Self { lines })
    }

    /// The image of every vertex under `mapping`.
    pub fn warped(&self, mapping: &Mapping) -> Self {
        Self {
            lines: self
                .lines
                .iter()
                .map(|line| mapping.apply_all(line))
                .collect(),
        }
    }

    pub fn vertex_count(&self) -> usize {
        self.lines.iter().map(Vec::len).sum()
    }
}
