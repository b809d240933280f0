//! What of the live refits a Rerun stream holds, so a refit re-logs only
//! what changed: the window ([`crate::gui::app`]) and the served workbench
//! ([`crate::web`]) log through it.

use std::collections::HashMap;

use rerun::RecordingStream;

use crate::fit::Dims;
use crate::fit::Model;
use crate::fit::{Planar, Spatial};
use crate::live::dims::{AnyRefit, AnyStudyWarps, AnyUncertainty};
use crate::live::refit::{LiveUncertainty, Refit, StudyWarps};
use crate::viz::entities::{self, FrontTab, ViewSelection};
use crate::viz::rerun as rr;
use crate::viz::views::ViewSpace;

/// Pairs per logged sample of a live refit: 60 Hz paths, cursors and error series.
pub const LIVE_STEP: usize = 2;

/// What of the refits is in the viewer: the lattice warps are drawn on and
/// the warp each (subject, model) shows, so a refit re-logs only the warps
/// that changed (a split, centring or recording change changes none of them).
pub struct LoggedViews<S: ViewSpace = Planar> {
    lattice: Vec<Vec<S::Point>>,
    warps: HashMap<(String, Model), S::Mapping>,
    /// A stream that cannot drop entities (the served one): each distinct
    /// fit of a recording is logged once, under its own
    /// `…/<recording>/fit<N>` path, so series never pile up on one entity.
    fits: Option<HashMap<FitKey, String>>,
    /// The subjects whose node ellipses are shown, with the trim and
    /// segment length they were bootstrapped at.
    ellipses: HashMap<String, crate::live::refit::BootstrapKey>,
}

/// What a recording's four mappings depend on: the recording, the training
/// split, the segment length, the trim and the centring of the error series.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct FitKey {
    subject: String,
    recording: String,
    test: u8,
    segment_s_bits: u64,
    trim: crate::live::refit::TrimKey,
    centred: bool,
}

impl<S: ViewSpace> LoggedViews<S> {
    /// Nothing logged yet; the caller drops a recording's entities before
    /// its next refit is logged (the window's viewer can).
    pub fn new() -> Result<Self, rr::LogError> {
        Ok(Self {
            lattice: S::lattice()?,
            warps: HashMap::new(),
            fits: None,
            ellipses: HashMap::new(),
        })
    }

    /// Nothing logged yet, for a stream that cannot drop entities: each
    /// distinct fit of a recording is logged once, under its own path.
    pub fn keyed() -> Result<Self, rr::LogError> {
        Ok(Self {
            fits: Some(HashMap::new()),
            ..Self::new()?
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
    ) -> Result<(String, (Dims, ViewSelection)), rr::LogError> {
        if study_changed {
            S::log_study_frame(
                rec,
                refit.study.subjects.iter().map(|s| s.id.as_str()),
                &self.lattice,
            )?;
        }
        let (path, shown_as) = self.log_refit(rec, refit)?;
        let selection = ViewSelection {
            subject: refit.subject_id().to_owned(),
            recording: shown_as,
            model: refit.request.model,
            subjects: refit.study.subjects.iter().map(|s| s.id.clone()).collect(),
            front,
        };
        Ok((path, (S::DIMENSION, selection)))
    }

    /// Logs what a refit changes in the views first: the selected
    /// recording's paths and error series under its four mappings, and the
    /// subject's four warps (those that differ from what is shown). Returns the recording's entity path (its
    /// time series are dropped before the next refit's) and the name it is
    /// shown under (the recording's, or `<recording>/fit<N>` when keyed).
    pub fn log_refit(
        &mut self,
        rec: &RecordingStream,
        refit: &Refit<S>,
    ) -> Result<(String, String), rr::LogError> {
        let subject = refit.subject_id();
        let recording = &refit.study.subjects[refit.subject].recordings[refit.recording];
        let request = &refit.request;
        let (shown_as, fresh) = match &mut self.fits {
            None => (recording.name.clone(), true),
            Some(fits) => {
                let key = FitKey {
                    subject: subject.to_owned(),
                    recording: recording.name.clone(),
                    test: request.test.number(),
                    segment_s_bits: request.segment_s.to_bits(),
                    trim: request.trim_key(),
                    centred: request.centred,
                };
                let next = fits.len() + 1;
                match fits.entry(key) {
                    std::collections::hash_map::Entry::Occupied(e) => (e.get().clone(), false),
                    std::collections::hash_map::Entry::Vacant(e) => (
                        e.insert(format!("{}/fit{next}", recording.name)).clone(),
                        true,
                    ),
                }
            }
        };
        if fresh {
            let renamed;
            let shown = if shown_as == recording.name {
                recording
            } else {
                renamed = crate::study::Recording {
                    name: shown_as.clone(),
                    ..recording.clone()
                };
                &renamed
            };
            S::log_recording(
                rec,
                subject,
                shown,
                &refit.recording_mappings.0,
                LIVE_STEP,
                request.centred,
            )?;
        }
        let warps = refit
            .subject_mappings
            .iter()
            .map(|(model, m)| (subject, model, m));
        self.log_warps(rec, warps)?;
        self.clear_stale_ellipses(rec, request)?;
        Ok((entities::recording_path(subject, &shown_as), shown_as))
    }
}

impl<S: ViewSpace> LoggedViews<S> {
    /// Logs a subject's node ellipses under its four mappings.
    pub fn log_uncertainty(
        &mut self,
        rec: &RecordingStream,
        uncertainty: &LiveUncertainty<S>,
    ) -> Result<(), rr::LogError> {
        let Ok(key) = crate::live::refit::bootstrap_key(&uncertainty.request) else {
            return Ok(());
        };
        for (model, u) in uncertainty.models.iter() {
            S::log_ellipses(rec, &uncertainty.subject, model, &u.nodes)?;
        }
        self.ellipses.insert(uncertainty.subject.clone(), key);
        Ok(())
    }

    /// Clears the ellipses that no longer hold for `request`: all of them
    /// with the toggle off, those of another trim or segment length with it on.
    fn clear_stale_ellipses(
        &mut self,
        rec: &RecordingStream,
        request: &crate::live::refit::RefitRequest,
    ) -> Result<(), rr::LogError> {
        // A subject's ellipses hold while its bootstrap's key is the request's.
        let holds = |subject: &str, key: &crate::live::refit::BootstrapKey| {
            let theirs = crate::live::refit::RefitRequest {
                subject: subject.to_owned(),
                ..request.clone()
            };
            request.uncertainty
                && crate::live::refit::bootstrap_key(&theirs).is_ok_and(|k| k == *key)
        };
        let stale: Vec<String> = self
            .ellipses
            .iter()
            .filter(|(subject, key)| !holds(subject, key))
            .map(|(subject, _)| subject.clone())
            .collect();
        for subject in stale {
            rec.log_static(
                format!("{}/ellipses", entities::warp_path(&subject)),
                &rerun::Clear::recursive(),
            )?;
            self.ellipses.remove(&subject);
        }
        Ok(())
    }

    /// Logs the selected model's warp of every other subject (Figs. 9–11),
    /// those that differ from what is shown.
    pub fn log_study_warps(
        &mut self,
        rec: &RecordingStream,
        warps: &StudyWarps<S>,
    ) -> Result<(), rr::LogError> {
        let model = warps.request.model;
        let others = warps
            .study
            .subjects
            .iter()
            .zip(&warps.model_mappings)
            .filter(|(other, _)| other.id != warps.request.subject)
            .filter_map(|(other, m)| Some((other.id.as_str(), model, m.as_ref()?)));
        self.log_warps(rec, others)
    }

    /// Logs each `(subject, model, mapping)` warp that differs from the one shown.
    fn log_warps<'a>(
        &mut self,
        rec: &RecordingStream,
        warps: impl Iterator<Item = (&'a str, Model, &'a S::Mapping)>,
    ) -> Result<(), rr::LogError>
    where
        S::Mapping: 'a,
    {
        for (id, model, mapping) in warps {
            let key = (id.to_owned(), model);
            if self.warps.get(&key) != Some(mapping) {
                S::log_warp(rec, id, mapping, &self.lattice)?;
                self.warps.insert(key, mapping.clone());
            }
        }
        Ok(())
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

    /// [`LoggedViews::keyed`] in `refit`'s dimension.
    pub fn keyed(refit: &AnyRefit) -> Result<Self, rr::LogError> {
        Ok(match refit {
            AnyRefit::Planar(_) => AnyLoggedViews::Planar(LoggedViews::keyed()?),
            AnyRefit::Spatial(_) => AnyLoggedViews::Spatial(LoggedViews::keyed()?),
        })
    }

    /// [`LoggedViews::log`] in the refit's dimension (these views were made for it).
    pub fn log(
        &mut self,
        rec: &RecordingStream,
        refit: &AnyRefit,
        study_changed: bool,
        front: FrontTab,
    ) -> Result<(String, (Dims, ViewSelection)), rr::LogError> {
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

impl AnyLoggedViews {
    /// [`LoggedViews::log_uncertainty`]; nothing for another dimension's (a stale study's).
    pub fn log_uncertainty(
        &mut self,
        rec: &RecordingStream,
        uncertainty: &AnyUncertainty,
    ) -> Result<(), rr::LogError> {
        match (uncertainty, self) {
            (AnyUncertainty::Planar(u), AnyLoggedViews::Planar(views)) => {
                views.log_uncertainty(rec, u)
            }
            (AnyUncertainty::Spatial(u), AnyLoggedViews::Spatial(views)) => {
                views.log_uncertainty(rec, u)
            }
            _ => Ok(()),
        }
    }

    /// [`LoggedViews::log_study_warps`]; nothing for warps of the other dimension (a stale study's).
    pub fn log_study_warps(
        &mut self,
        rec: &RecordingStream,
        warps: &AnyStudyWarps,
    ) -> Result<(), rr::LogError> {
        match (warps, self) {
            (AnyStudyWarps::Planar(warps), AnyLoggedViews::Planar(views)) => {
                views.log_study_warps(rec, warps)
            }
            (AnyStudyWarps::Spatial(warps), AnyLoggedViews::Spatial(views)) => {
                views.log_study_warps(rec, warps)
            }
            _ => Ok(()),
        }
    }
}

/// What `warpbench log` writes for a live refit's study (trimmed as it is,
/// with its segment length): the window's "Save session as .rrd" and the
/// served page's download.
pub fn study_rrd_of(refit: &AnyRefit) -> Result<Vec<u8>, rr::LogError> {
    let options = rr::LogOptions {
        segment_s: refit.request().segment_s,
        ..rr::LogOptions::default()
    };
    let progress = crate::progress::NoProgress;
    let (bytes, _) = match refit {
        AnyRefit::Planar(r) => rr::study_rrd::<Planar>(&r.study, &options, &progress)?,
        AnyRefit::Spatial(r) => rr::study_rrd::<Spatial>(&r.study, &options, &progress)?,
    };
    Ok(bytes)
}
