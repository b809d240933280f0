//! What the logger needs of a dimension beyond its positions' archetypes
//! ([`super::rerun_position`]): the lattice the warps bend, the view's
//! axes and the layout; the study's stream is written once over it.

use rerun::RecordingStream;

use super::entities::ViewSelection;
use super::rerun::{self as rr, LogError};
use super::rerun_position::RerunPosition;
use super::rerun_spatial as rr3;
use crate::eval::EvalSpace;
use crate::eval::uncertainty::NodeSpread;
use crate::fit::grid::{Grid, GridSpec};
use crate::fit::spread::{Ellipse, Ellipsoid};
use crate::fit::{Planar, Point, Point3, Spatial};
use crate::study::Recording;

/// A dimension the viewer shows: its warp lattice, its view's axes and its layout.
pub trait ViewSpace:
    EvalSpace<Mapping: Clone + PartialEq + Send + Sync, Point: RerunPosition>
{
    /// The lines every subject's warps are drawn on: the workspace grid's
    /// in the plane, the 3-D lattice's in space.
    fn lattice() -> Result<Vec<Vec<Self::Point>>, LogError>;
    /// Once per study: the view's axes.
    fn log_view_frame(rec: &RecordingStream) -> Result<(), LogError>;
    /// The layout: 2-D or 3-D spatial views.
    fn blueprint(selection: &ViewSelection) -> super::blueprint::Layout {
        super::blueprint::blueprint(selection, Self::DIMENSION)
    }

    /// Once per study: the view's axes and each subject's unwarped lattice, faint.
    fn log_study_frame<'a>(
        rec: &RecordingStream,
        subjects: impl IntoIterator<Item = &'a str>,
        lattice: &[Vec<Self::Point>],
    ) -> Result<(), LogError> {
        Self::log_view_frame(rec)?;
        for subject in subjects {
            rr::log_original_lattice(rec, subject, lattice)?;
        }
        Ok(())
    }
    /// One recording's paths and per-pair errors under `mappings`.
    fn log_recording(
        rec: &RecordingStream,
        subject: &str,
        recording: &Recording<Self::Point>,
        mappings: &[Self::Mapping],
        step: usize,
        centred: bool,
    ) -> Result<(), LogError> {
        rr::log_recording::<Self>(rec, subject, recording, mappings, step, centred)
    }
    /// A lattice node's 95 % ellipse (2-D) or its ellipsoid's three
    /// principal ellipses (3-D), as closed polylines about its image.
    fn ellipse_outlines(spread: &NodeSpread<Self::Point>) -> Vec<Vec<Self::Point>>;
    /// One subject's node ellipses under `model`, at
    /// `subject/<id>/warp/ellipses/<model>`.
    fn log_ellipses(
        rec: &RecordingStream,
        subject: &str,
        model: crate::fit::Model,
        nodes: &[NodeSpread<Self::Point>],
    ) -> Result<(), LogError> {
        let strips: Vec<Vec<Self::Point>> = nodes.iter().flat_map(Self::ellipse_outlines).collect();
        rec.log_static(
            rr::ellipses_path(subject, model),
            &Self::Point::line_strips(
                strips,
                rr::colour(crate::viz::palette::ELLIPSE_INK_ON_DARK),
                rerun::Radius::new_ui_points(0.6),
                Some(10.0),
            ),
        )?;
        Ok(())
    }
    /// One subject's warp of the lattice under `mapping`.
    fn log_warp(
        rec: &RecordingStream,
        subject: &str,
        mapping: &Self::Mapping,
        lattice: &[Vec<Self::Point>],
    ) -> Result<(), LogError> {
        rr::log_subject_warps::<Self>(rec, subject, std::slice::from_ref(mapping), lattice)
    }
}

impl ViewSpace for Planar {
    fn ellipse_outlines(spread: &NodeSpread<Point>) -> Vec<Vec<Point>> {
        let ellipse = Ellipse::from_covariance(&spread.covariance_m2);
        vec![
            ellipse
                .outline([spread.image.x, spread.image.y], 32)
                .into_iter()
                .map(|[x, y]| Point::new(x, y))
                .collect(),
        ]
    }
    fn lattice() -> Result<Vec<Vec<Point>>, LogError> {
        Ok(Grid::regular(&GridSpec::default())?.lines)
    }
    fn log_view_frame(rec: &RecordingStream) -> Result<(), LogError> {
        rr::log_view_flip(rec)
    }
}

impl ViewSpace for Spatial {
    fn ellipse_outlines(spread: &NodeSpread<Point3>) -> Vec<Vec<Point3>> {
        let p = spread.image;
        Ellipsoid::from_covariance(&spread.covariance_m2)
            .outlines([p.x, p.y, p.z], 24)
            .into_iter()
            .map(|ring| ring.into_iter().map(Point3::from).collect())
            .collect()
    }
    fn lattice() -> Result<Vec<Vec<Point3>>, LogError> {
        Ok(rr3::lattice_lines())
    }
    fn log_view_frame(rec: &RecordingStream) -> Result<(), LogError> {
        rr3::log_view_coordinates(rec)
    }
}

/// `log --ci`: every subject's node ellipses under its four mappings
/// (subjects in parallel; a subject without mappings has none).
fn log_study_ellipses<S: ViewSpace>(
    rec: &RecordingStream,
    study: &crate::study::Study<S::Point>,
    stats: &crate::eval::StudyStats<S>,
    mappings: &[crate::eval::SubjectFit<S::Mapping>],
    segment_samples: usize,
    bootstrap: &crate::fit::bootstrap::BootstrapOptions,
) -> Result<(), LogError> {
    let spreads = crate::eval::uncertainty::every_subject_uncertainty::<S>(
        study,
        &stats.subjects,
        segment_samples,
        bootstrap,
        &S::ellipse_nodes(),
    )
    .map_err(|e| LogError::Uncertainty(e.to_string()))?;
    let spreads = study
        .subjects
        .iter()
        .zip(spreads)
        .zip(mappings)
        .filter(|(_, four)| four.is_ok())
        .filter_map(|((subject, u), _)| Some((subject.id.clone(), u?)));
    for (id, four) in spreads {
        for (model, u) in four.iter() {
            S::log_ellipses(rec, &id, model, &u.nodes)?;
        }
    }
    Ok(())
}

/// Logs a whole study to `rec` in its dimension: the view's axes and every
/// subject's unwarped lattice, its four warps, the recordings (all, or one
/// subject's) under the subject's own four mappings, and the validation
/// table; `progress` counts recordings. The blueprint is the caller's
/// ([`ViewSpace::blueprint`]), opened on the returned selection.
pub fn log_study_in<S: ViewSpace>(
    rec: &RecordingStream,
    study: &crate::study::Study<S::Point>,
    options: &rr::LogOptions,
    progress: &dyn crate::progress::Progress,
) -> Result<rr::LogSummary, LogError> {
    let step = options.step()?;
    let segment_samples =
        crate::fit::segment_samples(options.segment_s).map_err(LogError::Segment)?;
    let selected = rr::selected_subjects(study, options)?;
    let stats = crate::eval::StudyStats::<S>::of_study(study, segment_samples)?;
    let mappings = crate::eval::subject_mappings(study, &stats, options.allow_reflection)?;
    let lattice = S::lattice()?;

    S::log_study_frame(rec, study.subjects.iter().map(|s| s.id.as_str()), &lattice)?;
    // A subject whose recordings do not determine its mappings has no warps
    // and no mapped paths; the summary says why.
    let mut left_out = Vec::new();
    for (subject, four) in study.subjects.iter().zip(&mappings) {
        match four {
            Ok(four) => {
                for mapping in four.values() {
                    S::log_warp(rec, &subject.id, mapping, &lattice)?;
                }
            }
            Err(why) => left_out.push(why.to_string()),
        }
    }
    if let Some(bootstrap) = &options.uncertainty {
        log_study_ellipses::<S>(rec, study, &stats, &mappings, segment_samples, bootstrap)?;
    }
    let recordings = rr::log_each_recording(study, &selected, progress, |s, recording| {
        let Ok(four) = &mappings[s] else {
            return Ok(());
        };
        S::log_recording(rec, &study.subjects[s].id, recording, &four.0, step, true)
    })?;

    let validate_options = crate::eval::ValidateOptions {
        segment_s: options.segment_s,
        allow_reflection: options.allow_reflection,
        centred: true,
    };
    // The statistics above are this study's: the validation reuses them.
    let outcome = crate::eval::validate_in(study, &validate_options, Some(&stats), |_| Ok(None));
    let validation = rr::log_validation(rec, outcome)?;
    Ok(rr::LogSummary {
        left_out,
        recordings,
        subjects: study.subjects.len(),
        validation,
        selection: rr::default_selection(study, options)?,
    })
}
