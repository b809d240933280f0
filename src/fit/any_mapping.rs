//! A mapping JSON of either dimension (docs/design.md §3 and §2.1): the file
//! `fit --out` writes, as a controller embeds it.
//!
//! ```
//! use warpbench::fit::{AnyMapping, Point};
//! let json = r#"{"model":"similarity","scale":2.0,"theta_rad":0.0,"offset_m":[0.1,0.0]}"#;
//! let AnyMapping::Planar(mapping) = AnyMapping::from_json(json).unwrap() else { panic!() };
//! assert_eq!(mapping.apply(Point::new(1.0, 2.0)), Point::new(2.1, 4.0));
//! // "dims": 2 names the same mapping.
//! let two = json.replacen('{', r#"{"dims":2,"#, 1);
//! assert_eq!(AnyMapping::from_json(&two).unwrap(), AnyMapping::Planar(mapping));
//! ```

use super::spatial::Mapping3;
use super::{Mapping, MappingJsonError};

/// A 2-D mapping (no `dims` key, or `"dims": 2`) or a 3-D one (`"dims": 3`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AnyMapping {
    Planar(Mapping),
    Spatial(Mapping3),
}

impl AnyMapping {
    /// Reads a mapping JSON of either dimension; every parameter must be finite.
    pub fn from_json(text: &str) -> Result<Self, MappingJsonError> {
        let value: serde_json::Value = serde_json::from_str(text)?;
        // The 2-D mapping's fields are read by name, so a `"dims": 2` beside them is ignored.
        match value.get("dims").map(|d| (d, d.as_u64())) {
            None | Some((_, Some(2))) => Ok(Self::Planar(Mapping::from_json(text)?)),
            Some((_, Some(3))) => Ok(Self::Spatial(Mapping3::from_json(text)?)),
            Some((d, _)) => Err(MappingJsonError::Dims(d.to_string())),
        }
    }

    /// Coordinates a point has: 2 or 3.
    pub fn dims(&self) -> usize {
        match self {
            Self::Planar(_) => 2,
            Self::Spatial(_) => 3,
        }
    }
}
