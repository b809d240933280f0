//! Positions the fits take: [`Point`] in the plane (the paper) and
//! [`Point3`] in space (docs/design.md §2.1). The statistics and the pair
//! bookkeeping are written once over [`Position`]; only the solvers differ.

/// A 2-D position, metres.
pub type Point = nalgebra::Point2<f64>;

/// A 3-D position, metres (shoulder frame, Z up).
pub type Point3 = nalgebra::Point3<f64>;

/// A position with `DIMS` coordinates.
pub trait Position: Copy + PartialEq + std::fmt::Debug + Send + Sync + 'static {
    /// 2 or 3.
    const DIMS: usize;
    /// The coordinates as an array, `[x, y]` or `[x, y, z]` (how files hold them).
    type Array: Copy + PartialEq + std::fmt::Debug + serde::Serialize + serde::de::DeserializeOwned;
    fn from_array(coords: Self::Array) -> Self;
    /// The position of the first `DIMS` of `coords` (which has at least that many).
    fn from_coords(coords: &[f64]) -> Self;
    /// Coordinate `i` (`0 ≤ i < DIMS`), metres.
    fn coord(&self, i: usize) -> f64;
    /// True when every coordinate is finite.
    fn is_finite(&self) -> bool;
}

impl Position for Point {
    const DIMS: usize = 2;
    type Array = [f64; 2];
    fn from_array(coords: [f64; 2]) -> Self {
        Point::from(coords)
    }
    fn from_coords(coords: &[f64]) -> Self {
        Point::new(coords[0], coords[1])
    }
    #[inline(always)]
    fn coord(&self, i: usize) -> f64 {
        self.coords[i]
    }
    fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

impl Position for Point3 {
    const DIMS: usize = 3;
    type Array = [f64; 3];
    fn from_array(coords: [f64; 3]) -> Self {
        Point3::from(coords)
    }
    fn from_coords(coords: &[f64]) -> Self {
        Point3::new(coords[0], coords[1], coords[2])
    }
    #[inline(always)]
    fn coord(&self, i: usize) -> f64 {
        self.coords[i]
    }
    fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
}
