//! The figure of what a live refit shows, as the window's "Export figure…"
//! and the served page's download make it, through [`crate::viz::figures`].

use crate::live::dims::AnyRefit;
use crate::viz::figures::{
    Figure, FigureData, FigureData3, FigureError, FigureName, FigureOptions, FigureSource,
};

/// `figure` of what a live refit shows (its trimmed study, subject,
/// recording, segment length and centring), as the window's "Export
/// figure…" and the served page's download make it: the file stem
/// ([`FigureSource::file_stem`], `-3d` for a 3-D study) and the drawing. A 3-D study has
/// Table I and Figs. 9–11 only.
pub fn draw_for_refit(
    refit: &AnyRefit,
    figure: FigureName,
) -> Result<(String, Figure), FigureError> {
    match refit {
        AnyRefit::Planar(refit) => {
            let request = &refit.request;
            let options = FigureOptions {
                subject: Some(request.subject.clone()),
                recording: Some(request.recording.clone()),
                model: None,
                segment_s: request.segment_s,
                width_in: None,
                centred: request.centred,
                uncertainty: None,
            };
            let data = FigureData::new(&refit.study, options)?;
            Ok((data.file_stem(figure), data.draw(figure)?))
        }
        AnyRefit::Spatial(refit) => {
            if !FigureName::ALL_3D.contains(&figure) {
                return Err(FigureError::NotIn3d(figure));
            }
            let request = &refit.request;
            let data = FigureData3::new(
                &refit.study,
                Some(&request.subject),
                request.segment_s,
                None,
            )?;
            Ok((data.file_stem(figure), data.draw(figure)?))
        }
    }
}
