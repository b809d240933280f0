//! Similarity mapping (paper eq. 2–3): `[x' y'] = [x y]·c·T(θ) + γ`, with
//! `T(θ) = [[cos θ, sin θ], [−sin θ, cos θ]]` (a counter-clockwise rotation).
//!
//! Least squares after Schönemann (1966) / Umeyama (1991). In 2-D the optimum
//! has a closed form in the centred cross moments `S_jk = Σ (h_j − h̄_j)(r_k − r̄_k)`:
//! `θ = atan2(S_xy − S_yx, S_xx + S_yy)`,
//! `c = √((S_xx + S_yy)² + (S_xy − S_yx)²) / Σ‖h − h̄‖²`, `γ = r̄ − c·h̄·T`.
//! With reflections allowed the mirrored fit `[x −y]·c·T(θ) + γ` uses
//! `θ = atan2(S_xy + S_yx, S_xx − S_yy)` and wins when it explains more
//! (Umeyama's `det Σ < 0` case).

use serde::{Deserialize, Serialize};

use super::moments::{HX, HY, Moments, RX, RY};
use super::{FitError, Point, check_fit_input};

/// A fitted similarity in the row-vector convention. Its rotation is
/// computed once, with `θ` ([`Similarity::new`]), not per applied point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "SimilarityParameters", into = "SimilarityParameters")]
pub struct Similarity {
    /// Uniform scale `c` (robot metres per human metre).
    pub scale: f64,
    /// Counter-clockwise rotation `θ`, radians in (−π, π] (read with
    /// [`Similarity::theta_rad`]; set only with `θ`'s sine and cosine).
    theta_rad: f64,
    /// `(sin θ, cos θ)`.
    sin_cos_theta: (f64, f64),
    /// Translation `γ = [γ1 γ2]`, metres.
    pub offset_m: [f64; 2],
    /// True when the human's `y` is mirrored before the rotation
    /// (only fitted with `allow_reflection`).
    pub reflection: bool,
}

/// A similarity as the mapping JSON holds it: its parameters, no rotation matrix.
#[derive(Clone, Copy, Serialize, Deserialize)]
struct SimilarityParameters {
    scale: f64,
    theta_rad: f64,
    offset_m: [f64; 2],
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    reflection: bool,
}

impl From<SimilarityParameters> for Similarity {
    fn from(p: SimilarityParameters) -> Self {
        Self::new(p.scale, p.theta_rad, p.offset_m, p.reflection)
    }
}

impl From<Similarity> for SimilarityParameters {
    fn from(s: Similarity) -> Self {
        Self {
            scale: s.scale,
            theta_rad: s.theta_rad,
            offset_m: s.offset_m,
            reflection: s.reflection,
        }
    }
}

impl Similarity {
    /// `c`, `θ`, `γ` and the mirror; `sin θ` and `cos θ` are taken here.
    pub fn new(scale: f64, theta_rad: f64, offset_m: [f64; 2], reflection: bool) -> Self {
        Self {
            scale,
            theta_rad,
            sin_cos_theta: theta_rad.sin_cos(),
            offset_m,
            reflection,
        }
    }

    /// The rotation `θ`, radians in (−π, π].
    pub fn theta_rad(&self) -> f64 {
        self.theta_rad
    }

    /// This similarity rotated by `theta_rad` instead.
    pub fn with_theta_rad(self, theta_rad: f64) -> Self {
        Self::new(self.scale, theta_rad, self.offset_m, self.reflection)
    }

    /// Least-squares similarity from the moments of the training pairs.
    pub fn fit(moments: &Moments, allow_reflection: bool) -> Result<Self, FitError> {
        check_fit_input(moments)?;
        if moments.robot_spread_m2().sqrt() <= super::MIN_SPREAD_M {
            return Err(FitError::RobotPointsEqual);
        }
        Ok(Self::fit_unchecked(moments, allow_reflection))
    }

    /// The closed form without the degeneracy checks (used per segment by the
    /// variable similarity, whose segments are screened by their own rule).
    pub(crate) fn fit_unchecked(moments: &Moments, allow_reflection: bool) -> Self {
        let s = |j, k| moments.comoment(j, k);
        let (a, b) = (s(HX, RX) + s(HY, RY), s(HX, RY) - s(HY, RX));
        let (a_mirror, b_mirror) = (s(HX, RX) - s(HY, RY), s(HX, RY) + s(HY, RX));
        let reflection = allow_reflection && a_mirror.hypot(b_mirror) > a.hypot(b);
        let (a, b) = if reflection {
            (a_mirror, b_mirror)
        } else {
            (a, b)
        };
        let scale = a.hypot(b) / moments.human_spread_m2();
        let theta_rad = b.atan2(a);
        let mut fitted = Self::new(scale, theta_rad, [0.0, 0.0], reflection);
        let mapped_mean = fitted.apply(moments.mean_human_m());
        let robot_mean = moments.mean_robot_m();
        fitted.offset_m = [robot_mean.x - mapped_mean.x, robot_mean.y - mapped_mean.y];
        fitted
    }

    /// `[x' y'] = [x (±y)]·c·T(θ) + γ`.
    pub fn apply(&self, p: Point) -> Point {
        let (sin, cos) = self.sin_cos_theta;
        let y = if self.reflection { -p.y } else { p.y };
        Point::new(
            self.scale * (p.x * cos - y * sin) + self.offset_m[0],
            self.scale * (p.x * sin + y * cos) + self.offset_m[1],
        )
    }

    /// The linear part as the row-vector matrix `M` of `[x' y'] = [x y]·M + γ`.
    pub fn matrix(&self) -> [[f64; 2]; 2] {
        let (sin, cos) = self.sin_cos_theta;
        let c = self.scale;
        let mirror = if self.reflection { -1.0 } else { 1.0 };
        [[c * cos, c * sin], [-mirror * c * sin, mirror * c * cos]]
    }
}
