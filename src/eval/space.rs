//! What the validation needs of a dimension ([`fit::Space`]) beyond the
//! fits: positions the pre-processing carries, and the error of a mapping
//! (docs/design.md §2: distances in the plane, or in space for §2.1).

use crate::fit::{self, PairsRef, Planar, Spatial};
use crate::prep::SamplePosition;

use super::metric::{self, Scratch};

/// A dimension the protocol runs in: [`Planar`] (the paper) or [`Spatial`].
pub trait EvalSpace: fit::Space<Point: SamplePosition> {
    /// The centred (or uncentred) median error of `mapping` on `pairs`, metres.
    fn median_error(
        mapping: &Self::Mapping,
        pairs: PairsRef<'_, Self::Point>,
        centred: bool,
        scratch: &mut Scratch<Self::Point>,
    ) -> f64;
}

impl EvalSpace for Planar {
    fn median_error(
        mapping: &fit::Mapping,
        pairs: PairsRef<'_>,
        centred: bool,
        scratch: &mut Scratch,
    ) -> f64 {
        metric::median_error(mapping, pairs, centred, scratch)
    }
}

impl EvalSpace for Spatial {
    fn median_error(
        mapping: &fit::spatial::Mapping3,
        pairs: PairsRef<'_, fit::Point3>,
        centred: bool,
        scratch: &mut Scratch<fit::Point3>,
    ) -> f64 {
        metric::median_error3(mapping, pairs, centred, scratch)
    }
}
