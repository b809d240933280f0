//! What of the live refits a Rerun stream holds, so a refit re-logs only
//! what changed: the window ([`crate::gui::app`]) and the served workbench
//! ([`crate::web`]) log through it.

use std::collections::HashMap;

use rerun::RecordingStream;

use crate::fit::Model;
use crate::fit::{Planar, Spatial};
use crate::live::dims::AnyRefit;
use crate::live::refit::Refit;
use crate::live::source::StudyDims;
use crate::viz::entities::{self, FrontTab, ViewSelection};
use crate::viz::rerun as rr;
use crate::viz::views::ViewSpace;

/// Pairs per logged sample of a live refit: 60 Hz paths, cursors and error series.
pub const LIVE_STEP: usize = 2;

/// What of the refits is in the viewer: the lattice warps are drawn on and
/// the warp each (subject, model) shows, so a refit re-logs only the warps
/// that changed (a split, centring or recording change changes none of them).
pub struct LoggedViews<S: ViewSpace = Planar> {
    lattice: S::Lattice,
    warps: HashMap<(String, Model), S::Mapping>,
}

impl<S: ViewSpace> LoggedViews<S> {
    /// Nothing logged yet.
    pub fn new() -> Result<Self, rr::LogError> {
        Ok(Self {
            lattice: S::lattice()?,
            warps: HashMap::new(),
        })
    }

    /// [`Self::log_refit`], after the study's frame when the study is new;
    /// also returns the selection the blueprint shows.
    pub fn log(
        &mut self,
        rec: &RecordingStream,
        refit: &Refit<S>,
        study_changed: bool,
        front: FrontTab,
    ) -> Result<(String, (StudyDims, ViewSelection)), rr::LogError> {
        if study_changed {
            S::log_study_frame(
                rec,
                refit.study.subjects.iter().map(|s| s.id.as_str()),
                &self.lattice,
            )?;
        }
        let path = self.log_refit(rec, refit)?;
        let recording = &refit.study.subjects[refit.subject].recordings[refit.recording];
        let selection = ViewSelection {
            subject: refit.subject_id().to_owned(),
            recording: recording.name.clone(),
            model: refit.request.model,
            subjects: refit.study.subjects.iter().map(|s| s.id.clone()).collect(),
            front,
        };
        let dims = if <S::Point as crate::fit::Position>::DIMS == 3 {
            StudyDims::Spatial
        } else {
            StudyDims::Planar
        };
        Ok((path, (dims, selection)))
    }

    /// Logs what a refit changes in the views: the selected recording's
    /// paths and error series under its four mappings, the subject's four
    /// warps, the selected model's warp of every other subject (those that
    /// differ from what is shown). Returns the recording's entity path (its
    /// time series are dropped before the next refit's).
    pub fn log_refit(
        &mut self,
        rec: &RecordingStream,
        refit: &Refit<S>,
    ) -> Result<String, rr::LogError> {
        let subject = refit.subject_id();
        let recording = &refit.study.subjects[refit.subject].recordings[refit.recording];
        S::log_recording(
            rec,
            subject,
            recording,
            &refit.recording_mappings.0,
            LIVE_STEP,
            refit.request.centred,
        )?;
        let others = refit
            .study
            .subjects
            .iter()
            .zip(&refit.model_mappings)
            .filter(|(other, _)| other.id != subject);
        let warps = refit
            .subject_mappings
            .iter()
            .map(|(model, m)| (subject, model, m))
            .chain(others.map(|(other, m)| (other.id.as_str(), refit.request.model, m)));
        for (id, model, mapping) in warps {
            let key = (id.to_owned(), model);
            if self.warps.get(&key) != Some(mapping) {
                S::log_warp(rec, id, mapping, &self.lattice)?;
                self.warps.insert(key, mapping.clone());
            }
        }
        Ok(entities::recording_path(subject, &recording.name))
    }
}

/// The refit views in the study's dimension.
pub enum AnyLoggedViews {
    Planar(LoggedViews<Planar>),
    Spatial(LoggedViews<Spatial>),
}

impl AnyLoggedViews {
    /// Nothing logged yet, in `refit`'s dimension.
    pub fn new(refit: &AnyRefit) -> Result<Self, rr::LogError> {
        Ok(match refit {
            AnyRefit::Planar(_) => AnyLoggedViews::Planar(LoggedViews::new()?),
            AnyRefit::Spatial(_) => AnyLoggedViews::Spatial(LoggedViews::new()?),
        })
    }

    /// [`LoggedViews::log`] in the refit's dimension (these views were made for it).
    pub fn log(
        &mut self,
        rec: &RecordingStream,
        refit: &AnyRefit,
        study_changed: bool,
        front: FrontTab,
    ) -> Result<(String, (StudyDims, ViewSelection)), rr::LogError> {
        match (refit, self) {
            (AnyRefit::Planar(refit), AnyLoggedViews::Planar(views)) => {
                views.log(rec, refit, study_changed, front)
            }
            (AnyRefit::Spatial(refit), AnyLoggedViews::Spatial(views)) => {
                views.log(rec, refit, study_changed, front)
            }
            (refit, views) => {
                *views = AnyLoggedViews::new(refit)?;
                views.log(rec, refit, true, front)
            }
        }
    }
}
