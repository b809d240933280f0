//! The four mappings in 3-D (docs/design.md §2.1), row vectors
//! `[x' y' z'] = [x y z]·A + γ` in the shoulder frames (Z up):
//! traditional `S·h + γ`; similarity `A = c·T`, `T ∈ SO(3)` (Umeyama);
//! affine, OLS on `[x y z 1]`; variable similarity, per-segment 3-D
//! similarities whose rotation vector, scale and offset vary as hyperplanes
//! `a·x + b·y + c·z + d` (28 parameters).
//!
//! A rank-deficient design (planar data) takes the minimum-norm solution of
//! the *centred* normal equations (no weight on the missing direction; the
//! intercept takes the means), so on planar data every model predicts what
//! its 2-D form does. Two exceptions, by geometry: a 2-D mirror is a 3-D
//! proper rotation (a half-turn about an in-plane axis), so when the best
//! planar fit is mirrored the 3-D similarity equals the 2-D one *with*
//! reflections allowed; and the 3-D segment rule also skips nearly straight
//! segments (their rotation about their line is undetermined in space),
//! which the 2-D rule keeps, so the variable similarities agree when their
//! segments do.

mod affine;
mod similarity;
mod variable;

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use serde::{Deserialize, Serialize};

pub use affine::Affine3;
pub use similarity::Similarity3;
pub use variable::{Planes3, SegmentFit3, VariableSimilarity3, segment_fit};

use super::moments::Moments3;
use super::space::Spatial;
use super::{
    ArmLengths, FitError, FitOptions, FitStats, Model, Parameter, Point3, check_fit_input,
};

/// Smallest accepted ratio of a scatter's second eigenvalue to its largest;
/// below it the points are collinear for all numerical purposes.
pub(crate) const MIN_EIGEN_RATIO: f64 = 1e-12;

/// The `"dims": 3` of a 3-D mapping JSON (serialised as the number 3, and
/// only 3 is read).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Dims3;

impl Serialize for Dims3 {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_u8(3)
    }
}

impl<'de> Deserialize<'de> for Dims3 {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        match u8::deserialize(deserializer)? {
            3 => Ok(Dims3),
            other => Err(serde::de::Error::custom(format!(
                "a 3-D mapping has \"dims\": 3, not {other}"
            ))),
        }
    }
}

/// The human scatter `Σ (h − h̄)(h − h̄)ᵀ` of 3-D moments.
pub(crate) fn human_scatter(moments: &Moments3) -> Matrix3<f64> {
    Matrix3::from_fn(|j, k| moments.human_scatter(j, k))
}

/// The cross scatter `C_hr = Σ (h − h̄)(r − r̄)ᵀ` (row `j`: human axis, column `k`: robot axis).
pub(crate) fn cross_scatter(moments: &Moments3) -> Matrix3<f64> {
    Matrix3::from_fn(|j, k| moments.cross(j, k))
}

/// The pseudo-inverse of a symmetric positive semi-definite 3×3 matrix
/// (eigenvalues below `MIN_EIGEN_RATIO·λ_max` dropped), and its rank.
pub(crate) fn pseudo_inverse(m: &Matrix3<f64>) -> (Matrix3<f64>, usize) {
    let eigen = SymmetricEigen::new(*m);
    let max = eigen.eigenvalues.max();
    let mut inverse = Matrix3::zeros();
    let mut rank = 0;
    if max.is_nan() || max <= 0.0 {
        return (inverse, 0);
    }
    for i in 0..3 {
        let lambda = eigen.eigenvalues[i];
        if lambda > MIN_EIGEN_RATIO * max {
            let q: Vector3<f64> = eigen.eigenvectors.column(i).into_owned();
            inverse += q * q.transpose() / lambda;
            rank += 1;
        }
    }
    (inverse, rank)
}

/// The traditional mapping in 3-D: `[x' y' z'] = S·[x y z] + γ`, `S = L_robot/L_human`,
/// `γ = r̄ − S·h̄`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Traditional3 {
    pub dims: Dims3,
    pub scale: f64,
    /// `γ`, metres.
    pub offset_m: [f64; 3],
}

impl Traditional3 {
    pub fn fit(moments: &Moments3, arms: ArmLengths) -> Result<Self, FitError> {
        check_fit_input(moments)?;
        let scale = arms.scale();
        let (h, r) = (moments.mean_human_m(), moments.mean_robot_m());
        Ok(Self {
            dims: Dims3,
            scale,
            offset_m: [r.x - scale * h.x, r.y - scale * h.y, r.z - scale * h.z],
        })
    }

    pub fn apply(&self, p: Point3) -> Point3 {
        Point3::new(
            self.scale * p.x + self.offset_m[0],
            self.scale * p.y + self.offset_m[1],
            self.scale * p.z + self.offset_m[2],
        )
    }
}

/// A fitted 3-D mapping robot ← human. Serialises to the mapping JSON of
/// docs/design.md §3 with `"dims": 3` after the model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum Mapping3 {
    Traditional(Traditional3),
    Similarity(Similarity3),
    Affine(Affine3),
    VariableSimilarity(VariableSimilarity3),
}

impl Mapping3 {
    pub fn model(&self) -> Model {
        match self {
            Mapping3::Traditional(_) => Model::Traditional,
            Mapping3::Similarity(_) => Model::Similarity,
            Mapping3::Affine(_) => Model::Affine,
            Mapping3::VariableSimilarity(_) => Model::VariableSimilarity,
        }
    }

    /// The robot position this mapping commands for human position `p`.
    pub fn apply(&self, p: Point3) -> Point3 {
        match self {
            Mapping3::Traditional(m) => m.apply(p),
            Mapping3::Similarity(m) => m.apply(p),
            Mapping3::Affine(m) => m.apply(p),
            Mapping3::VariableSimilarity(m) => m.apply(p),
        }
    }

    /// [`Self::apply`] of each point of a path, appended to `out` (the
    /// variable similarity without a sine and cosine a point:
    /// [`VariableSimilarity3::apply_path`]).
    pub fn apply_path(&self, points: &[Point3], out: &mut Vec<Point3>) {
        match self {
            Mapping3::VariableSimilarity(m) => m.apply_path(points, out),
            _ => out.extend(points.iter().map(|&p| self.apply(p))),
        }
    }

    /// The row-vector matrix `A` of `[x' y' z'] = [x y z]·A + γ` when the
    /// mapping is affine (all but the variable similarity).
    pub fn linear_part(&self) -> Option<Matrix3<f64>> {
        match self {
            Mapping3::Traditional(m) => Some(Matrix3::identity() * m.scale),
            Mapping3::Similarity(m) => Some(m.matrix()),
            Mapping3::Affine(m) => Some(Matrix3::from_fn(|j, k| m.matrix[j][k])),
            Mapping3::VariableSimilarity(_) => None,
        }
    }

    /// The column form `h ↦ M·h + t` when the mapping is affine (all but the
    /// variable similarity): `M = Aᵀ`, `t = γ`; computed once, applied cheaply.
    pub fn affine_form(&self) -> Option<(Matrix3<f64>, Vector3<f64>)> {
        let offset = match self {
            Mapping3::Traditional(m) => m.offset_m,
            Mapping3::Similarity(m) => m.offset_m,
            Mapping3::Affine(m) => m.offset_m,
            Mapping3::VariableSimilarity(_) => return None,
        };
        Some((self.linear_part()?.transpose(), Vector3::from(offset)))
    }

    /// The parameters, named, in a stable order (as [`crate::fit::Mapping::parameters`]).
    pub fn parameters(&self) -> Vec<Parameter> {
        let p = |name, value, unit| Parameter { name, value, unit };
        let offsets = |o: [f64; 3]| {
            [
                p("offset_x_m", o[0], "m"),
                p("offset_y_m", o[1], "m"),
                p("offset_z_m", o[2], "m"),
            ]
        };
        match self {
            Mapping3::Traditional(m) => [p("scale", m.scale, "")]
                .into_iter()
                .chain(offsets(m.offset_m))
                .collect(),
            Mapping3::Similarity(m) => {
                let [wx, wy, wz] = m.rotation_vector_rad;
                [
                    p("scale", m.scale, ""),
                    p("rotation_x_rad", wx, "rad"),
                    p("rotation_y_rad", wy, "rad"),
                    p("rotation_z_rad", wz, "rad"),
                ]
                .into_iter()
                .chain(offsets(m.offset_m))
                .chain([p("reflection", if m.reflection { 1.0 } else { 0.0 }, "")])
                .collect()
            }
            Mapping3::Affine(m) => AFFINE3_NAMES
                .iter()
                .zip(m.matrix.iter().flatten())
                .map(|(name, &v)| p(name, v, ""))
                .chain(offsets(m.offset_m))
                .collect(),
            Mapping3::VariableSimilarity(m) => {
                let mut out = vec![p("segments", m.segments as f64, "")];
                for (names, (row, unit)) in VARIABLE3_NAMES
                    .iter()
                    .zip(m.planes.rows().iter().zip(VARIABLE3_UNITS))
                {
                    for i in 0..4 {
                        out.push(p(names[i], row[i], unit[i]));
                    }
                }
                out
            }
        }
    }

    /// Every number of the mapping, for the finiteness check of a read JSON.
    fn numbers(&self) -> Vec<f64> {
        match self {
            Mapping3::Traditional(m) => [m.scale].into_iter().chain(m.offset_m).collect(),
            Mapping3::Similarity(m) => [m.scale]
                .into_iter()
                .chain(m.rotation_vector_rad)
                .chain(m.offset_m)
                .collect(),
            Mapping3::Affine(m) => m
                .matrix
                .iter()
                .flatten()
                .copied()
                .chain(m.offset_m)
                .collect(),
            Mapping3::VariableSimilarity(m) => m.planes.rows().into_iter().flatten().collect(),
        }
    }

    /// The mapping JSON (compact, deterministic).
    pub fn to_json(&self) -> String {
        // Only numbers and strings: serialization cannot fail.
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Reads a 3-D mapping JSON; every parameter must be finite, and so
    /// must the image of every node of the 3-D warp lattice
    /// ([`super::grid::spatial_ellipse_nodes`]).
    pub fn from_json(text: &str) -> Result<Self, super::MappingJsonError> {
        let mapping: Mapping3 = serde_json::from_str(text)?;
        let numbers = mapping.numbers();
        if numbers.iter().any(|v| !v.is_finite()) {
            return Err(super::MappingJsonError::NonFinite(
                "a 3-D mapping parameter",
            ));
        }
        if let Some(at) = super::grid::spatial_ellipse_nodes().iter().find(|&&h| {
            let r = mapping.apply(h);
            !(r.x.is_finite() && r.y.is_finite() && r.z.is_finite())
        }) {
            let largest = numbers
                .iter()
                .copied()
                .fold(0.0_f64, |m, v| if v.abs() > m.abs() { v } else { m });
            return Err(super::MappingJsonError::ImageNotFinite {
                at: format!("({}, {}, {})", at.x, at.y, at.z),
                parameter: "a 3-D mapping parameter",
                value: largest,
            });
        }
        Ok(mapping)
    }
}

/// Fits `model` in 3-D to the summed statistics of the training pairs.
pub fn fit3(
    model: Model,
    stats: &FitStats<Spatial>,
    options: &FitOptions,
) -> Result<Mapping3, FitError> {
    Ok(match model {
        Model::Traditional => {
            let arms = options.arms.ok_or(FitError::MissingArmLengths)?;
            Mapping3::Traditional(Traditional3::fit(&stats.moments, arms)?)
        }
        Model::Similarity => {
            Mapping3::Similarity(Similarity3::fit(&stats.moments, options.allow_reflection)?)
        }
        Model::Affine => Mapping3::Affine(Affine3::fit(&stats.moments)?),
        Model::VariableSimilarity => {
            check_fit_input(&stats.moments)?;
            Mapping3::VariableSimilarity(VariableSimilarity3::fit(&stats.planes)?)
        }
    })
}

/// The 3-D affine matrix's entries, row (human axis) by row: `a_jk` maps human axis `j` to robot axis `k`.
const AFFINE3_NAMES: [&str; 9] = [
    "a_xx", "a_xy", "a_xz", "a_yx", "a_yy", "a_yz", "a_zx", "a_zy", "a_zz",
];

/// The 3-D variable similarity's hyperplane coefficients `a·x + b·y + c·z + d`,
/// per parameter in [`variable::Planes3::rows`] order.
const VARIABLE3_NAMES: [[&str; 4]; 7] = [
    ["omega_x_a", "omega_x_b", "omega_x_c", "omega_x_d_rad"],
    ["omega_y_a", "omega_y_b", "omega_y_c", "omega_y_d_rad"],
    ["omega_z_a", "omega_z_b", "omega_z_c", "omega_z_d_rad"],
    ["scale_a", "scale_b", "scale_c", "scale_d"],
    ["offset_x_a", "offset_x_b", "offset_x_c", "offset_x_d_m"],
    ["offset_y_a", "offset_y_b", "offset_y_c", "offset_y_d_m"],
    ["offset_z_a", "offset_z_b", "offset_z_c", "offset_z_d_m"],
];

/// Units of [`VARIABLE3_NAMES`].
const VARIABLE3_UNITS: [[&str; 4]; 7] = [
    ["rad/m", "rad/m", "rad/m", "rad"],
    ["rad/m", "rad/m", "rad/m", "rad"],
    ["rad/m", "rad/m", "rad/m", "rad"],
    ["1/m", "1/m", "1/m", ""],
    ["", "", "", "m"],
    ["", "", "", "m"],
    ["", "", "", "m"],
];
