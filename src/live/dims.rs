//! The window's two dimensions at run time: a study, a refit and a refitter
//! are each 2-D ([`Planar`], the paper) or 3-D ([`Spatial`], docs/design.md
//! §2.1). Everything behind them is written once over the dimension.

use std::sync::Arc;

use crate::fit::Dims;
use crate::fit::{Planar, Point3, Spatial};
use crate::live::refit::{LiveUncertainty, Refit, RefitError, RefitRequest, Refitter, StudyWarps};
use crate::study::Study;

/// A loaded study in its dimension.
#[derive(Clone, Debug)]
pub enum AnyStudy {
    Planar(Arc<Study>),
    Spatial(Arc<Study<Point3>>),
}

impl AnyStudy {
    pub fn dims(&self) -> Dims {
        match self {
            AnyStudy::Planar(_) => Dims::Planar,
            AnyStudy::Spatial(_) => Dims::Spatial,
        }
    }

    /// `(subjects, recordings)`.
    pub fn counts(&self) -> (usize, usize) {
        match self {
            AnyStudy::Planar(s) => (s.subjects.len(), s.recordings().count()),
            AnyStudy::Spatial(s) => (s.subjects.len(), s.recordings().count()),
        }
    }

    /// The 2-D study, when it is one.
    pub fn planar(&self) -> Option<&Arc<Study>> {
        match self {
            AnyStudy::Planar(s) => Some(s),
            AnyStudy::Spatial(_) => None,
        }
    }

    /// The 3-D study, when it is one.
    pub fn spatial(&self) -> Option<&Arc<Study<Point3>>> {
        match self {
            AnyStudy::Spatial(s) => Some(s),
            AnyStudy::Planar(_) => None,
        }
    }
}

/// Stage 1's result in its dimension.
#[derive(Clone, Debug)]
pub enum AnyRefit {
    Planar(Arc<Refit>),
    Spatial(Arc<Refit<Spatial>>),
}

impl AnyRefit {
    pub fn request(&self) -> &RefitRequest {
        match self {
            AnyRefit::Planar(r) => &r.request,
            AnyRefit::Spatial(r) => &r.request,
        }
    }

    pub fn planar(&self) -> Option<&Arc<Refit>> {
        match self {
            AnyRefit::Planar(r) => Some(r),
            AnyRefit::Spatial(_) => None,
        }
    }

    pub fn spatial(&self) -> Option<&Arc<Refit<Spatial>>> {
        match self {
            AnyRefit::Spatial(r) => Some(r),
            AnyRefit::Planar(_) => None,
        }
    }
}

/// Stage 2's result (every subject's warp) in its dimension.
#[derive(Clone, Debug)]
pub enum AnyStudyWarps {
    Planar(Arc<StudyWarps>),
    Spatial(Arc<StudyWarps<Spatial>>),
}

impl AnyStudyWarps {
    pub fn request(&self) -> &RefitRequest {
        match self {
            AnyStudyWarps::Planar(w) => &w.request,
            AnyStudyWarps::Spatial(w) => &w.request,
        }
    }
}

/// The uncertainty stage's result in its dimension.
#[derive(Clone, Debug)]
pub enum AnyUncertainty {
    Planar(Arc<LiveUncertainty>),
    Spatial(Arc<LiveUncertainty<Spatial>>),
}

impl AnyUncertainty {
    pub fn request(&self) -> &RefitRequest {
        match self {
            AnyUncertainty::Planar(u) => &u.request,
            AnyUncertainty::Spatial(u) => &u.request,
        }
    }

    /// The `model`'s parameters with their intervals, and its resamples that did not fit.
    pub fn parameters(
        &self,
        model: crate::fit::Model,
    ) -> (&[crate::eval::uncertainty::ParameterInterval], usize) {
        match self {
            AnyUncertainty::Planar(u) => (
                &u.models[model].parameters,
                u.models[model].failed_resamples,
            ),
            AnyUncertainty::Spatial(u) => (
                &u.models[model].parameters,
                u.models[model].failed_resamples,
            ),
        }
    }
}

/// The refitter of the loaded study, in its dimension.
pub enum AnyRefitter {
    Planar(Refitter<Planar>),
    Spatial(Refitter<Spatial>),
}

impl AnyRefitter {
    pub fn new(study: &AnyStudy) -> Self {
        match study {
            AnyStudy::Planar(s) => AnyRefitter::Planar(Refitter::new(s.clone())),
            AnyStudy::Spatial(s) => AnyRefitter::Spatial(Refitter::new(s.clone())),
        }
    }

    /// Stage 1 (see [`Refitter::refit`]).
    pub fn refit(&mut self, request: &RefitRequest) -> Result<AnyRefit, RefitError> {
        Ok(match self {
            AnyRefitter::Planar(r) => AnyRefit::Planar(Arc::new(r.refit(request)?)),
            AnyRefitter::Spatial(r) => AnyRefit::Spatial(Arc::new(r.refit(request)?)),
        })
    }

    /// The loaded study's subjects, in order.
    pub fn subject_ids(&self) -> Vec<String> {
        match self {
            AnyRefitter::Planar(r) => r.study().subjects.iter().map(|s| s.id.clone()).collect(),
            AnyRefitter::Spatial(r) => r.study().subjects.iter().map(|s| s.id.clone()).collect(),
        }
    }

    /// The uncertainty stage (see [`Refitter::uncertainty`]).
    pub fn uncertainty(&mut self, request: &RefitRequest) -> Result<AnyUncertainty, RefitError> {
        Ok(match self {
            AnyRefitter::Planar(r) => AnyUncertainty::Planar(Arc::new(r.uncertainty(request)?)),
            AnyRefitter::Spatial(r) => AnyUncertainty::Spatial(Arc::new(r.uncertainty(request)?)),
        })
    }

    /// Stage 2 (see [`Refitter::study_warps`]).
    pub fn study_warps(&mut self, request: &RefitRequest) -> Result<AnyStudyWarps, RefitError> {
        Ok(match self {
            AnyRefitter::Planar(r) => AnyStudyWarps::Planar(Arc::new(r.study_warps(request)?)),
            AnyRefitter::Spatial(r) => AnyStudyWarps::Spatial(Arc::new(r.study_warps(request)?)),
        })
    }

    /// The cached stage 3, if computed.
    pub fn cached_validation(
        &self,
        request: &RefitRequest,
    ) -> Option<Arc<crate::eval::Validation>> {
        match self {
            AnyRefitter::Planar(r) => r.cached_validation(request),
            AnyRefitter::Spatial(r) => r.cached_validation(request),
        }
    }

    /// Stage 3 (see [`Refitter::validation`]).
    pub fn validation(
        &mut self,
        request: &RefitRequest,
    ) -> Result<Arc<crate::eval::Validation>, RefitError> {
        match self {
            AnyRefitter::Planar(r) => r.validation(request),
            AnyRefitter::Spatial(r) => r.validation(request),
        }
    }
}
