//! What the window (and `bench`) draws of a dimension: the one interface
//! over the 2-D logger ([`super::rerun`]) and the 3-D one
//! ([`super::rerun_spatial`]), so the refit views are written once.

use rerun::RecordingStream;
use rerun::blueprint::Blueprint;

use super::entities::ViewSelection;
use super::rerun::{self as rr, LogError};
use super::rerun_spatial as rr3;
use crate::eval::EvalSpace;
use crate::fit::grid::{Grid, GridSpec};
use crate::fit::{Planar, Point3, Spatial};
use crate::study::Recording;

/// A dimension the viewer shows: its warp lattice, paths, warps and layout.
pub trait ViewSpace: EvalSpace<Mapping: Clone + PartialEq + Send + Sync> {
    /// What a warp is drawn on: the 2-D workspace grid, or the 3-D lattice's lines.
    type Lattice: Send + Sync;
    /// The lattice every subject's warps are drawn on.
    fn lattice() -> Result<Self::Lattice, LogError>;
    /// Once per study: the view's axes and each subject's unwarped lattice, faint.
    fn log_study_frame<'a>(
        rec: &RecordingStream,
        subjects: impl IntoIterator<Item = &'a str>,
        lattice: &Self::Lattice,
    ) -> Result<(), LogError>;
    /// One recording's paths and per-pair errors under `mappings`.
    fn log_recording(
        rec: &RecordingStream,
        subject: &str,
        recording: &Recording<Self::Point>,
        mappings: &[Self::Mapping],
        step: usize,
        centred: bool,
    ) -> Result<(), LogError>;
    /// One subject's warp of the lattice under `mapping`.
    fn log_warp(
        rec: &RecordingStream,
        subject: &str,
        mapping: &Self::Mapping,
        lattice: &Self::Lattice,
    ) -> Result<(), LogError>;
    /// The layout: 2-D or 3-D spatial views.
    fn blueprint(selection: &ViewSelection) -> Blueprint;
}

impl ViewSpace for Planar {
    type Lattice = Grid;
    fn lattice() -> Result<Grid, LogError> {
        Ok(Grid::regular(&GridSpec::default())?)
    }
    fn log_study_frame<'a>(
        rec: &RecordingStream,
        subjects: impl IntoIterator<Item = &'a str>,
        grid: &Grid,
    ) -> Result<(), LogError> {
        rr::log_view_flip(rec)?;
        for subject in subjects {
            rr::log_original_grid(rec, subject, grid)?;
        }
        Ok(())
    }
    fn log_recording(
        rec: &RecordingStream,
        subject: &str,
        recording: &Recording,
        mappings: &[crate::fit::Mapping],
        step: usize,
        centred: bool,
    ) -> Result<(), LogError> {
        rr::log_recording(rec, subject, recording, mappings, step, centred)
    }
    fn log_warp(
        rec: &RecordingStream,
        subject: &str,
        mapping: &crate::fit::Mapping,
        grid: &Grid,
    ) -> Result<(), LogError> {
        rr::log_subject_warps(rec, subject, std::slice::from_ref(mapping), grid)
    }
    fn blueprint(selection: &ViewSelection) -> Blueprint {
        super::blueprint::blueprint(selection)
    }
}

impl ViewSpace for Spatial {
    type Lattice = Vec<Vec<Point3>>;
    fn lattice() -> Result<Self::Lattice, LogError> {
        Ok(rr3::lattice_lines())
    }
    fn log_study_frame<'a>(
        rec: &RecordingStream,
        subjects: impl IntoIterator<Item = &'a str>,
        lines: &Self::Lattice,
    ) -> Result<(), LogError> {
        rr3::log_view_coordinates3(rec)?;
        for subject in subjects {
            rr3::log_original_lattice3(rec, subject, lines)?;
        }
        Ok(())
    }
    fn log_recording(
        rec: &RecordingStream,
        subject: &str,
        recording: &Recording<Point3>,
        mappings: &[crate::fit::spatial::Mapping3],
        step: usize,
        centred: bool,
    ) -> Result<(), LogError> {
        rr3::log_recording3(rec, subject, recording, mappings, step, centred)
    }
    fn log_warp(
        rec: &RecordingStream,
        subject: &str,
        mapping: &crate::fit::spatial::Mapping3,
        lines: &Self::Lattice,
    ) -> Result<(), LogError> {
        rr3::log_subject_warps3(rec, subject, std::slice::from_ref(mapping), lines)
    }
    fn blueprint(selection: &ViewSelection) -> Blueprint {
        super::blueprint::blueprint3(selection)
    }
}
