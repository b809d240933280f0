//! The paper's shoulder frame, fixed for a recording (docs/design.md §3
//! "Import"): origin `o` at the shoulder marker, `Z = u` the lab's up axis,
//! `X = normalize(d − (d·u)u)` with `d = o − m` (`m` a marker medial on the
//! shoulder line), `Y = Z × X` (out of the chest). A lab point `h` becomes
//! `[X·(h − o), Y·(h − o), Z·(h − o)]`. Pure.

use nalgebra::Vector3;

/// A lab coordinate axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    /// The coordinate's index in a lab point `[x, y, z]`.
    pub fn index(self) -> usize {
        self as usize
    }

    pub fn name(self) -> &'static str {
        ["x", "y", "z"][self.index()]
    }
}

/// The lab's up axis: `±x`, `±y` or `±z`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UpAxis {
    pub axis: Axis,
    pub positive: bool,
}

impl Default for UpAxis {
    fn default() -> Self {
        Self {
            axis: Axis::Z,
            positive: true,
        }
    }
}

/// A text that names no axis (`--up`).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0:?} is not an axis (+x, -x, +y, -y, +z or -z)")]
pub struct UnknownAxis(pub String);

impl std::str::FromStr for UpAxis {
    type Err = UnknownAxis;

    fn from_str(text: &str) -> Result<Self, UnknownAxis> {
        let t = text.trim().to_ascii_lowercase();
        let (positive, name) = match t.strip_prefix('-') {
            Some(rest) => (false, rest),
            None => (true, t.strip_prefix('+').unwrap_or(&t)),
        };
        let axis = match name {
            "x" => Axis::X,
            "y" => Axis::Y,
            "z" => Axis::Z,
            _ => {
                return Err(UnknownAxis(text.to_owned()));
            }
        };
        Ok(Self { axis, positive })
    }
}

impl std::fmt::Display for UpAxis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let sign = if self.positive { '+' } else { '-' };
        write!(f, "{sign}{}", self.axis.name())
    }
}

impl UpAxis {
    pub fn vector(self) -> Vector3<f64> {
        let mut v = Vector3::zeros();
        v[self.axis.index()] = if self.positive { 1.0 } else { -1.0 };
        v
    }
}

/// The shoulder and medial markers are (nearly) on one vertical line: no
/// left-to-right direction to take X from.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error(
    "the shoulder and medial markers are {horizontal_m:.4} m apart across the up axis: \
     no left-to-right direction (are they the right markers, and is the up axis right?)"
)]
pub struct DegenerateShoulder {
    pub horizontal_m: f64,
}

/// The shoulder frame: origin and axes in lab coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShoulderFrame {
    pub origin_m: Vector3<f64>,
    pub x: Vector3<f64>,
    pub y: Vector3<f64>,
    pub z: Vector3<f64>,
}

/// Shoulder and medial markers less than this apart across the up axis
/// give no direction, metres.
const MIN_SHOULDER_WIDTH_M: f64 = 1e-3;

impl ShoulderFrame {
    pub fn new(
        shoulder_m: Vector3<f64>,
        medial_m: Vector3<f64>,
        up: UpAxis,
    ) -> Result<Self, DegenerateShoulder> {
        let u = up.vector();
        let d = shoulder_m - medial_m;
        let across = d - u * d.dot(&u);
        let horizontal_m = across.norm();
        if horizontal_m.is_nan() || horizontal_m < MIN_SHOULDER_WIDTH_M {
            return Err(DegenerateShoulder { horizontal_m });
        }
        let x = across / horizontal_m;
        Ok(Self {
            origin_m: shoulder_m,
            x,
            y: u.cross(&x),
            z: u,
        })
    }

    /// A lab point in the shoulder frame.
    pub fn to_shoulder(&self, lab_m: [f64; 3]) -> [f64; 3] {
        let v = Vector3::from(lab_m) - self.origin_m;
        [self.x.dot(&v), self.y.dot(&v), self.z.dot(&v)]
    }

    /// A shoulder-frame point in the lab (the inverse of [`Self::to_shoulder`]).
    pub fn to_lab(&self, shoulder_m: [f64; 3]) -> [f64; 3] {
        let p = self.origin_m
            + self.x * shoulder_m[0]
            + self.y * shoulder_m[1]
            + self.z * shoulder_m[2];
        [p.x, p.y, p.z]
    }
}
