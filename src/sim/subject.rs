//! Synthetic subjects who mimic the robot: each sees the robot's
//! hand at `r` and puts their own hand at `h = D(r)`, where `D` undoes a
//! similarity (scale near the arm-length ratio) and adds a Ghez-style
//! position-dependent directional error and an extent error. Their true
//! human → robot mapping is `W = D⁻¹` ([`SubjectParams::true_mapping`]).

use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::fit::{Point, Similarity};
use crate::robot::planar;

/// Robot workspace centre the subjects' distortions turn about, robot frame, metres.
pub const ROBOT_WORKSPACE_CENTRE_M: [f64; 2] = [0.15, 0.52];

/// Lateral distance from the zero line at which the directional error
/// reaches `ghez_edge_deg` (the workspace edge), metres.
pub const GHEZ_EDGE_DISTANCE_M: f64 = 0.3;

/// One synthetic subject's true parameters (written to `truth.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SubjectParams {
    pub id: String,
    /// Arm length `L_human`, metres.
    pub arm_m: f64,
    /// The similarity part of the true mapping, human → robot.
    pub similarity: Similarity,
    /// Directional error at the workspace edge, degrees: clockwise to the
    /// right of `ghez_zero_x_m`, counter-clockwise to its left.
    pub ghez_edge_deg: f64,
    /// Lateral position (human frame) where the directional error changes sign, metres.
    pub ghez_zero_x_m: f64,
    /// Extent error: the subject's motions are this many times the intended size.
    pub extent: f64,
    /// Centre of the distortion, human frame, metres.
    pub centre_human_m: [f64; 2],
    /// Reaction lag behind the robot, seconds.
    pub lag_s: f64,
    /// Marker noise (standard deviation per axis), metres.
    pub noise_m: f64,
    /// Proprioceptive drift: random-walk intensity, metres per √second.
    pub drift_m_per_sqrt_s: f64,
}

fn gaussian(rng: &mut impl Rng) -> f64 {
    rng.sample(StandardNormal)
}

fn rotate(v: nalgebra::Vector2<f64>, angle_rad: f64) -> nalgebra::Vector2<f64> {
    let (s, c) = angle_rad.sin_cos();
    nalgebra::Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

impl SubjectParams {
    /// A random right-handed subject with arm length in 0.55–0.70 m.
    pub fn random(id: String, rng: &mut impl Rng) -> Self {
        let arm_m = rng.random_range(0.55..0.70);
        let similarity = Similarity::new(
            planar::ARM_M / arm_m * (1.0 + 0.05 * gaussian(rng)),
            0.05 * gaussian(rng),
            [0.015 * gaussian(rng), 0.015 * gaussian(rng)],
            false,
        );
        let mut params = Self {
            id,
            arm_m,
            similarity,
            ghez_edge_deg: rng.random_range(15.0..25.0),
            ghez_zero_x_m: rng.random_range(-0.12..0.02),
            extent: rng.random_range(0.9..1.1),
            centre_human_m: [0.0, 0.0],
            lag_s: rng.random_range(0.2..0.5),
            noise_m: rng.random_range(0.001..0.002),
            drift_m_per_sqrt_s: rng.random_range(0.002..0.005),
        };
        let centre = params.undo_similarity(Point::new(
            ROBOT_WORKSPACE_CENTRE_M[0],
            ROBOT_WORKSPACE_CENTRE_M[1],
        ));
        params.centre_human_m = [centre.x, centre.y];
        params
    }

    /// `S⁻¹(r) = (r − γ)·T(−θ) / c`.
    pub(crate) fn undo_similarity(&self, r: Point) -> Point {
        let s = &self.similarity;
        let v = rotate(
            nalgebra::Vector2::new(r.x - s.offset_m[0], r.y - s.offset_m[1]),
            -s.theta_rad(),
        ) / s.scale;
        Point::from(v)
    }

    /// Directional error at lateral position `x_m` (human frame), radians:
    /// negative (clockwise) to the right, growing to `ghez_edge_deg` at the edge.
    pub fn directional_error_rad(&self, x_m: f64) -> f64 {
        let edge = self.ghez_edge_deg.to_radians();
        (-edge * (x_m - self.ghez_zero_x_m) / GHEZ_EDGE_DISTANCE_M).clamp(-1.3 * edge, 1.3 * edge)
    }

    pub(crate) fn centre(&self) -> Point {
        Point::new(self.centre_human_m[0], self.centre_human_m[1])
    }

    /// Where the subject puts their hand when the robot's is at `r`:
    /// `h = c + e·R(φ(x))·(S⁻¹(r) − c)`.
    pub fn perceive(&self, r: Point) -> Point {
        let intended = self.undo_similarity(r);
        let c = self.centre();
        c + rotate(intended - c, self.directional_error_rad(intended.x)) * self.extent
    }

    /// The true mapping human → robot, `W = D⁻¹`: the distortion inverted by
    /// fixed-point iteration (a contraction over the workspace), then `S`.
    pub fn true_mapping(&self, h: Point) -> Point {
        let c = self.centre();
        let mut intended = c + (h - c) / self.extent;
        for _ in 0..60 {
            intended = c + rotate(h - c, -self.directional_error_rad(intended.x)) / self.extent;
        }
        self.similarity.apply(intended)
    }
}
