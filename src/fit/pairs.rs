//! Paired samples `h_i → r_i` of one recording, the input of every fit.

use super::{FitError, Point, Position};

/// The paired samples of one recording, owned.
///
/// `sample_index[i]` is the 120 Hz grid index of pair `i` (the robot sample
/// index `k` of docs/design.md §2); indices strictly increase, and a jump of more
/// than one is a gap (a dropped human sample). Variable-similarity segments
/// never span a gap.
///
/// `P` is the position type: [`Point`] (2-D, the paper) or [`super::Point3`].
#[derive(Clone, Debug, PartialEq)]
pub struct Pairs<P = Point> {
    pub human_m: Vec<P>,
    pub robot_m: Vec<P>,
    pub sample_index: Vec<u32>,
}

impl<P> Default for Pairs<P> {
    fn default() -> Self {
        Self {
            human_m: Vec::new(),
            robot_m: Vec::new(),
            sample_index: Vec::new(),
        }
    }
}

/// A borrowed view of [`Pairs`] (a whole recording or a contiguous part of it).
#[derive(Debug)]
pub struct PairsRef<'a, P = Point> {
    pub human_m: &'a [P],
    pub robot_m: &'a [P],
    pub sample_index: &'a [u32],
}

impl<P> Clone for PairsRef<'_, P> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<P> Copy for PairsRef<'_, P> {}

impl<P> Pairs<P> {
    pub fn len(&self) -> usize {
        self.human_m.len()
    }

    pub fn is_empty(&self) -> bool {
        self.human_m.is_empty()
    }

    pub fn as_ref(&self) -> PairsRef<'_, P> {
        PairsRef {
            human_m: &self.human_m,
            robot_m: &self.robot_m,
            sample_index: &self.sample_index,
        }
    }
}

impl<P: Position> Pairs<P> {
    /// Pairs without gaps, sampled at consecutive indices `0, 1, 2, …`
    /// (a pairs CSV: 120 Hz implied).
    pub fn contiguous(human_m: Vec<P>, robot_m: Vec<P>) -> Result<Self, FitError> {
        if human_m.len() != robot_m.len() {
            return Err(FitError::LengthMismatch {
                human: human_m.len(),
                robot: robot_m.len(),
                sample_index: human_m.len(),
            });
        }
        let n = u32::try_from(human_m.len()).map_err(|_| FitError::TooManyPairs(human_m.len()))?;
        Ok(Self {
            human_m,
            robot_m,
            sample_index: (0..n).collect(),
        })
    }

    /// Pairs with explicit grid indices; checks lengths and strict increase.
    pub fn new(human_m: Vec<P>, robot_m: Vec<P>, sample_index: Vec<u32>) -> Result<Self, FitError> {
        PairsRef {
            human_m: &human_m,
            robot_m: &robot_m,
            sample_index: &sample_index,
        }
        .validate_layout()?;
        Ok(Self {
            human_m,
            robot_m,
            sample_index,
        })
    }
}

impl<'a, P> PairsRef<'a, P> {
    pub fn len(&self) -> usize {
        self.human_m.len()
    }

    pub fn is_empty(&self) -> bool {
        self.human_m.is_empty()
    }

    /// Pairs `range` of this view (e.g. the two halves of test 2).
    pub fn slice(&self, range: std::ops::Range<usize>) -> PairsRef<'a, P> {
        PairsRef {
            human_m: &self.human_m[range.clone()],
            robot_m: &self.robot_m[range.clone()],
            sample_index: &self.sample_index[range],
        }
    }

    /// The view split at pair `mid`: `[0, mid)` and `[mid, len)`.
    pub fn split_at(&self, mid: usize) -> (PairsRef<'a, P>, PairsRef<'a, P>) {
        (self.slice(0..mid), self.slice(mid..self.len()))
    }
}

impl<P: Position> PairsRef<'_, P> {
    /// Equal lengths and strictly increasing sample indices.
    pub fn validate_layout(&self) -> Result<(), FitError> {
        if self.human_m.len() != self.robot_m.len() || self.human_m.len() != self.sample_index.len()
        {
            return Err(FitError::LengthMismatch {
                human: self.human_m.len(),
                robot: self.robot_m.len(),
                sample_index: self.sample_index.len(),
            });
        }
        if let Some(i) = self.sample_index.windows(2).position(|w| w[1] <= w[0]) {
            return Err(FitError::UnorderedSamples { pair: i + 1 });
        }
        Ok(())
    }

    /// Index of the first pair with a non-finite coordinate, if any.
    pub fn first_non_finite(&self) -> Option<usize> {
        self.human_m
            .iter()
            .zip(self.robot_m)
            .position(|(h, r)| !(h.is_finite() && r.is_finite()))
    }
}
