//! The shared fitting core: the four human → robot mappings of Pierce &
//! Kuchenbecker (2012), §IV, in the paper's row-vector convention
//! `[x' y'] = [x y]·M + γ` (docs/design.md §2).
//!
//! Pure: arrays in, values out. No I/O, no threads, no UI, no rerun.
//!
//! Fits never look at points directly: [`FitStats::from_pairs`] reduces one
//! recording to sufficient statistics ([`Moments`] for the global models,
//! [`PlaneMoments`] for the variable similarity) which add and subtract, and
//! [`fit`] turns summed statistics into a [`Mapping`].

mod affine;
mod any_mapping;
pub mod bootstrap;
mod dims;
pub mod grid;
pub mod interval;
pub mod median;
mod moments;
mod pairs;
mod per_model;
mod position;
mod segments;
mod similarity;
mod small_turn;
mod space;
pub mod spatial;
pub mod spread;
mod traditional;
mod variable;

use std::fmt;
use std::ops::{Add, AddAssign, Sub, SubAssign};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

pub use affine::Affine;
pub use any_mapping::AnyMapping;
pub use dims::Dims;
pub use moments::{HX, HY, Moments, Moments3, RX, RY};
pub use pairs::{Pairs, PairsRef};
pub use per_model::PerModel;
pub use position::{Point, Point3, Position};
pub use segments::{PlaneMoments, SegmentCounts};
pub use similarity::Similarity;
pub use space::{Planar, Space, Spatial};
pub use traditional::{ArmLengths, Traditional};
pub use variable::{
    MIN_SEGMENT_SPREAD_M, MIN_SEGMENTS, Planes, SegmentFit, VariableSimilarity, segment_fits,
};

use crate::SAMPLE_RATE_HZ;

/// Fewest pairs any fit accepts.
pub const MIN_PAIRS: u64 = 3;

/// Point sets whose RMS spread is at most this are "all equal", metres.
pub const MIN_SPREAD_M: f64 = 1e-9;

/// Default variable-similarity segment length, seconds (the paper's half second).
pub const DEFAULT_SEGMENT_S: f64 = 0.5;

/// Default segment length in 3-D, seconds. The 3-D segment rule (docs/design.md
/// §2.1) needs a segment to bend by 5 mm (its second singular value over
/// √n); at the 3-D study's speeds half a second of a circle or an edge bends
/// by about 1 mm, so 0.5 s leaves almost no segment; 3 s spans the turns of
/// every recording's halves (2 s left a test-2 half with fewer than three).
pub const DEFAULT_SEGMENT_3D_S: f64 = 3.0;

/// Why a fit could not be made. Degenerate input never yields NaN.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error("too few pairs: {got} (a fit needs at least {needed})")]
    TooFewPairs { got: u64, needed: u64 },
    #[error("{}", non_finite_message(*.pair))]
    NonFinite { pair: Option<usize> },
    #[error("all human points are equal (no spread to fit)")]
    HumanPointsEqual,
    #[error("all robot points are equal (no spread to fit)")]
    RobotPointsEqual,
    #[error("the human points are collinear: an affine map is not determined")]
    Collinear,
    #[error("the human points lie on one line: the rotation about it is not determined")]
    RotationUndetermined,
    #[error(
        "no usable segment for the variable similarity: {usable} usable, at least {needed} needed \
         ({} skipped for a human spread below 5 mm — in 3-D, across the segment — {} for a gap)",
        counts.skipped_spread,
        counts.skipped_gap
    )]
    TooFewSegments {
        usable: u64,
        needed: u64,
        counts: SegmentCounts,
    },
    #[error(
        "the {segments} segment start points are collinear: the parameter planes are not determined"
    )]
    CollinearSegments { segments: u64 },
    #[error(
        "segment length {segment_s} s: must be in {}..={} s",
        SEGMENT_RANGE_S.start(),
        SEGMENT_RANGE_S.end()
    )]
    InvalidSegmentLength { segment_s: f64 },
    #[error("{what} arm length must be a positive finite number of metres, got {value}")]
    InvalidArmLength { what: &'static str, value: f64 },
    #[error("the traditional mapping needs the human and robot arm lengths")]
    MissingArmLengths,
    #[error(
        "pair arrays differ in length: {human} human, {robot} robot, {sample_index} sample indices"
    )]
    LengthMismatch {
        human: usize,
        robot: usize,
        sample_index: usize,
    },
    #[error("sample indices must strictly increase; pair {pair} does not")]
    UnorderedSamples { pair: usize },
    #[error("{0} pairs are more than one recording can index")]
    TooManyPairs(usize),
}

impl FitError {
    /// True when the pairs are too few, or move too little, to determine the
    /// model (a short or still recording), as opposed to bad input or options.
    pub fn is_undetermined_by_data(&self) -> bool {
        matches!(
            self,
            FitError::TooFewPairs { .. }
                | FitError::TooFewSegments { .. }
                | FitError::CollinearSegments { .. }
                | FitError::HumanPointsEqual
                | FitError::RobotPointsEqual
                | FitError::Collinear
                | FitError::RotationUndetermined
        )
    }
}

fn non_finite_message(pair: Option<usize>) -> String {
    match pair {
        Some(i) => format!("pair {i} has a non-finite coordinate (NaN or infinite)"),
        None => "the input has a non-finite coordinate (NaN or infinite)".to_owned(),
    }
}

/// Checks shared by the global fits (2-D and 3-D): enough pairs, finite, human spread.
pub(crate) fn check_fit_input<const C: usize>(moments: &Moments<C>) -> Result<(), FitError> {
    if moments.count() < MIN_PAIRS {
        return Err(FitError::TooFewPairs {
            got: moments.count(),
            needed: MIN_PAIRS,
        });
    }
    if !moments.is_finite() {
        return Err(FitError::NonFinite { pair: None });
    }
    if moments.human_spread_m2().max(0.0).sqrt() <= MIN_SPREAD_M {
        return Err(FitError::HumanPointsEqual);
    }
    Ok(())
}

/// The segment lengths a variable similarity accepts, seconds: from 6
/// samples at 120 Hz (a segment's similarity needs at least [`MIN_PAIRS`])
/// to 5 s (longer segments leave too few of them for the planes).
pub const SEGMENT_RANGE_S: std::ops::RangeInclusive<f64> = 0.05..=5.0;

/// Grid samples per variable-similarity segment: `n = round(segment_s · 120)`,
/// for `segment_s` in [`SEGMENT_RANGE_S`].
pub fn segment_samples(segment_s: f64) -> Result<usize, FitError> {
    if !SEGMENT_RANGE_S.contains(&segment_s) {
        return Err(FitError::InvalidSegmentLength { segment_s });
    }
    Ok((segment_s * SAMPLE_RATE_HZ).round() as usize)
}

/// The kind of a mapping.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Model {
    Traditional,
    Similarity,
    Affine,
    VariableSimilarity,
}

impl Model {
    /// The four models in the paper's order.
    pub const ALL: [Model; 4] = [
        Model::Traditional,
        Model::Similarity,
        Model::Affine,
        Model::VariableSimilarity,
    ];

    /// The position in [`Model::ALL`] (the paper's order): the index of
    /// this model in every `[_; 4]` of per-model values.
    pub fn index(self) -> usize {
        match self {
            Model::Traditional => 0,
            Model::Similarity => 1,
            Model::Affine => 2,
            Model::VariableSimilarity => 3,
        }
    }

    /// The name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Model::Traditional => "traditional",
            Model::Similarity => "similarity",
            Model::Affine => "affine",
            Model::VariableSimilarity => "variable_similarity",
        }
    }

    /// The name in prose, legends and panel labels ("variable similarity").
    pub fn label(self) -> &'static str {
        match self {
            Model::Traditional => "traditional",
            Model::Similarity => "similarity",
            Model::Affine => "affine",
            Model::VariableSimilarity => "variable similarity",
        }
    }

    /// A one-line description for help texts and the GUI.
    /// [`Self::description`] of the model in space (docs/design.md §2.1).
    pub fn description3(self) -> &'static str {
        match self {
            Model::Traditional => "fixed scale L_robot/L_human and an offset (3 fitted parameters)",
            Model::Similarity => {
                "uniform scale, 3-D rotation and offset, Umeyama least squares (7 parameters)"
            }
            Model::Affine => "general 3-D linear map and offset, least squares (12 parameters)",
            Model::VariableSimilarity => {
                "similarity whose rotation vector, c, γ vary as hyperplanes over space (28 parameters)"
            }
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            Model::Traditional => "fixed scale L_robot/L_human and an offset (2 fitted parameters)",
            Model::Similarity => "uniform scale, rotation and offset, least squares (4 parameters)",
            Model::Affine => "general linear map and offset, least squares (6 parameters)",
            Model::VariableSimilarity => {
                "similarity whose θ, c, γ vary as planes over the workspace (12 parameters)"
            }
        }
    }
}

impl fmt::Display for Model {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown model name.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown model {0:?}: expected one of traditional, similarity, affine, variable_similarity"
)]
pub struct UnknownModel(pub String);

impl FromStr for Model {
    type Err = UnknownModel;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Model::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownModel(s.to_owned()))
    }
}

/// Sufficient statistics of some training pairs, for every model of space
/// `S` ([`Planar`] by default, [`Spatial`] in 3-D).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FitStats<S: Space = Planar> {
    pub moments: S::Moments,
    pub planes: S::PlaneSums,
}

impl<S: Space> FitStats<S> {
    /// The statistics of one recording (segments never cross its ends).
    /// Checks the layout and rejects non-finite coordinates, naming the pair.
    pub fn from_pairs(
        pairs: PairsRef<'_, S::Point>,
        segment_samples: usize,
    ) -> Result<Self, FitError> {
        pairs.validate_layout()?;
        let scan = segments::scan_segments::<S>(pairs, segment_samples);
        Self::checked(
            pairs,
            scan.moments,
            &scan.fits,
            scan.counts,
            segment_samples,
        )
    }

    /// The statistics of one recording and of its first `prefix` pairs (test 2's
    /// training half), in one pass: equal, bit for bit, to two [`FitStats::from_pairs`].
    pub fn from_pairs_and_prefix(
        pairs: PairsRef<'_, S::Point>,
        prefix: usize,
        segment_samples: usize,
    ) -> Result<(Self, Self), FitError> {
        pairs.validate_layout()?;
        let prefix = prefix.min(pairs.len());
        let (scan, (moments, fits, counts)) =
            segments::scan_segments_with_prefix::<S>(pairs, segment_samples, prefix);
        let whole = Self::checked(
            pairs,
            scan.moments,
            &scan.fits,
            scan.counts,
            segment_samples,
        )?;
        let first = Self::checked(
            pairs.slice(0..prefix),
            moments,
            &scan.fits[..fits],
            counts,
            segment_samples,
        )?;
        Ok((whole, first))
    }

    fn checked(
        pairs: PairsRef<'_, S::Point>,
        moments: S::Moments,
        segments: &[S::Segment],
        counts: SegmentCounts,
        segment_samples: usize,
    ) -> Result<Self, FitError> {
        let planes = S::plane_sums(segments, counts, segment_samples);
        if !(S::moments_finite(&moments) && S::plane_sums_finite(&planes)) {
            return Err(FitError::NonFinite {
                pair: pairs.first_non_finite(),
            });
        }
        Ok(Self { moments, planes })
    }
}

impl<S: Space> AddAssign for FitStats<S> {
    fn add_assign(&mut self, other: Self) {
        self.moments += other.moments;
        self.planes += other.planes;
    }
}

impl<S: Space> SubAssign for FitStats<S> {
    fn sub_assign(&mut self, other: Self) {
        self.moments -= other.moments;
        self.planes -= other.planes;
    }
}

impl<S: Space> Add for FitStats<S> {
    type Output = Self;
    fn add(mut self, other: Self) -> Self {
        self += other;
        self
    }
}

impl<S: Space> Sub for FitStats<S> {
    type Output = Self;
    fn sub(mut self, other: Self) -> Self {
        self -= other;
        self
    }
}

impl<S: Space> std::iter::Sum for FitStats<S> {
    fn sum<I: Iterator<Item = Self>>(iter: I) -> Self {
        iter.fold(Self::default(), |acc, s| acc + s)
    }
}

/// Options of a fit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FitOptions {
    /// Let the similarity include a reflection (default: proper rotation only).
    pub allow_reflection: bool,
    /// Arm lengths for the traditional scale (required for that model).
    pub arms: Option<ArmLengths>,
}

/// Fits `model` to the summed statistics of the training pairs.
pub fn fit(model: Model, stats: &FitStats, options: &FitOptions) -> Result<Mapping, FitError> {
    Ok(match model {
        Model::Traditional => {
            let arms = options.arms.ok_or(FitError::MissingArmLengths)?;
            Mapping::Traditional(Traditional::fit(&stats.moments, arms)?)
        }
        Model::Similarity => {
            Mapping::Similarity(Similarity::fit(&stats.moments, options.allow_reflection)?)
        }
        Model::Affine => Mapping::Affine(Affine::fit(&stats.moments)?),
        Model::VariableSimilarity => {
            check_fit_input(&stats.moments)?;
            Mapping::VariableSimilarity(VariableSimilarity::fit(&stats.planes)?)
        }
    })
}

/// A named parameter of a fitted mapping, for tables and panels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parameter {
    pub name: &'static str,
    pub value: f64,
    /// SI unit, "" for dimensionless.
    pub unit: &'static str,
}

/// A fitted mapping robot ← human. Serializes to the mapping JSON of
/// docs/design.md §3 (`{"model": "similarity", …}`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum Mapping {
    Traditional(Traditional),
    Similarity(Similarity),
    Affine(Affine),
    VariableSimilarity(VariableSimilarity),
}

/// A mapping JSON that could not be read.
#[derive(Debug, thiserror::Error)]
pub enum MappingJsonError {
    #[error("not a mapping JSON: {0}")]
    Parse(#[from] serde_json::Error),
    #[error("mapping parameter {0} is not a finite number")]
    NonFinite(&'static str),
    #[error("\"dims\": {0}: a mapping is 2-D (no dims, or 2) or 3-D (3)")]
    Dims(String),
    /// The mapping sends a point of the default workspace to a non-finite
    /// position; `parameter` is its largest in magnitude.
    #[error(
        "the mapping sends the workspace point {at} m to a non-finite position \
         (its largest parameter: {parameter} = {value:e})"
    )]
    ImageNotFinite {
        at: String,
        parameter: &'static str,
        value: f64,
    },
}

impl Mapping {
    pub fn model(&self) -> Model {
        match self {
            Mapping::Traditional(_) => Model::Traditional,
            Mapping::Similarity(_) => Model::Similarity,
            Mapping::Affine(_) => Model::Affine,
            Mapping::VariableSimilarity(_) => Model::VariableSimilarity,
        }
    }

    /// The robot position this mapping commands for human position `p`.
    pub fn apply(&self, p: Point) -> Point {
        match self {
            Mapping::Traditional(m) => m.apply(p),
            Mapping::Similarity(m) => m.apply(p),
            Mapping::Affine(m) => m.apply(p),
            Mapping::VariableSimilarity(m) => m.apply(p),
        }
    }

    /// The matrix `M` of `[x' y'] = [x y]·M + γ` when the mapping is affine
    /// (all but the variable similarity).
    pub fn linear_part(&self) -> Option<[[f64; 2]; 2]> {
        match self {
            Mapping::Traditional(m) => Some([[m.scale, 0.0], [0.0, m.scale]]),
            Mapping::Similarity(m) => Some(m.matrix()),
            Mapping::Affine(m) => Some(m.matrix),
            Mapping::VariableSimilarity(_) => None,
        }
    }

    /// [`Mapping::apply`] to every point.
    pub fn apply_all(&self, points: &[Point]) -> Vec<Point> {
        let mut out = Vec::with_capacity(points.len());
        self.apply_path(points, &mut out);
        out
    }

    /// Each point of a path mapped, appended to `out` (the variable
    /// similarity's rotation carried along the path:
    /// [`VariableSimilarity::apply_path`]).
    pub fn apply_path(&self, points: &[Point], out: &mut Vec<Point>) {
        match self {
            Mapping::VariableSimilarity(m) => m.apply_path(points, out),
            other => out.extend(points.iter().map(|&p| other.apply(p))),
        }
    }

    /// The parameters, named, in a stable order.
    pub fn parameters(&self) -> Vec<Parameter> {
        let p = |name, value, unit| Parameter { name, value, unit };
        match self {
            Mapping::Traditional(m) => vec![
                p("scale", m.scale, ""),
                p("offset_x_m", m.offset_m[0], "m"),
                p("offset_y_m", m.offset_m[1], "m"),
            ],
            Mapping::Similarity(m) => vec![
                p("scale", m.scale, ""),
                p("theta_rad", m.theta_rad(), "rad"),
                p("offset_x_m", m.offset_m[0], "m"),
                p("offset_y_m", m.offset_m[1], "m"),
                p("reflection", if m.reflection { 1.0 } else { 0.0 }, ""),
            ],
            Mapping::Affine(m) => vec![
                p("a", m.matrix[0][0], ""),
                p("b", m.matrix[1][0], ""),
                p("c", m.matrix[0][1], ""),
                p("d", m.matrix[1][1], ""),
                p("offset_x_m", m.offset_m[0], "m"),
                p("offset_y_m", m.offset_m[1], "m"),
            ],
            Mapping::VariableSimilarity(m) => {
                let planes = [
                    (
                        "theta",
                        &m.planes.theta_rad,
                        ["theta_a_rad_per_m", "theta_b_rad_per_m", "theta_c_rad"],
                    ),
                    (
                        "scale",
                        &m.planes.scale,
                        ["scale_a_per_m", "scale_b_per_m", "scale_c"],
                    ),
                    (
                        "offset_x",
                        &m.planes.offset_x_m,
                        ["offset_x_a", "offset_x_b", "offset_x_c_m"],
                    ),
                    (
                        "offset_y",
                        &m.planes.offset_y_m,
                        ["offset_y_a", "offset_y_b", "offset_y_c_m"],
                    ),
                ];
                let units = [
                    ["rad/m", "rad/m", "rad"],
                    ["1/m", "1/m", ""],
                    ["", "", "m"],
                    ["", "", "m"],
                ];
                let mut out = vec![p("segments", m.segments as f64, "")];
                for ((_, plane, names), units) in planes.iter().zip(units) {
                    for i in 0..3 {
                        out.push(p(names[i], plane[i], units[i]));
                    }
                }
                out
            }
        }
    }

    /// The mapping JSON of docs/design.md §3 (compact, deterministic).
    pub fn to_json(&self) -> String {
        // A `Mapping` holds only numbers and strings: serialization cannot fail.
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Reads a mapping JSON; every parameter must be finite, and so must
    /// the image of every node of the default workspace's 5 cm lattice
    /// ([`grid::GridSpec::default`], what `fit` fits on): a controller is
    /// never handed a non-finite command there.
    pub fn from_json(text: &str) -> Result<Self, MappingJsonError> {
        let mapping: Mapping = serde_json::from_str(text)?;
        let parameters = mapping.parameters();
        if let Some(bad) = parameters.iter().find(|p| !p.value.is_finite()) {
            return Err(MappingJsonError::NonFinite(bad.name));
        }
        let nodes = grid::lattice_nodes(&grid::GridSpec {
            vertices_per_pitch: 1,
            ..grid::GridSpec::default()
        });
        if let Some(at) = nodes.iter().find(|&&h| {
            let r = mapping.apply(h);
            !(r.x.is_finite() && r.y.is_finite())
        }) {
            let largest = parameters
                .iter()
                .max_by(|a, b| a.value.abs().total_cmp(&b.value.abs()));
            return Err(MappingJsonError::ImageNotFinite {
                at: format!("({}, {})", at.x, at.y),
                parameter: largest.map_or("?", |p| p.name),
                value: largest.map_or(f64::NAN, |p| p.value),
            });
        }
        Ok(mapping)
    }
}

#[cfg(test)]
mod tests {
    use super::Model;

    #[test]
    fn a_models_index_is_its_place_in_all() {
        for (i, model) in Model::ALL.into_iter().enumerate() {
            assert_eq!(model.index(), i, "{model:?}");
        }
    }
}
