//! Where a command's study comes from: a folder of sessions, or the
//! built-in demo study; its ground truth; and the atomic writes of a
//! command's outputs.

use std::path::Path;

use anyhow::{Context, Result};

use super::progress::Bar;
use super::{StudyArgs, error_text};
use crate::fit::{Dims, Position};
use crate::io::atomic::write_atomic;
use crate::io::study_folder::{self, LoadOptions, Loaded, StudyError};
use crate::prep::{PrepOptions, SamplePosition, TrimRule};
use crate::sim::{SimOptions, Simulated};
use crate::truth::TrueWarps;

/// Writes a command's output atomically (a temporary file, then a rename).
pub(crate) fn write_output(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic(path, bytes).with_context(|| format!("{}: cannot write", path.display()))
}

/// Writes an `.rrd` atomically (a temporary file, then a rename) and says
/// so on stderr: "wrote PATH (N MB)".
#[cfg(feature = "rerun")]
pub(crate) fn write_rrd_file(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic(path, bytes).with_context(|| format!("{}: cannot write", path.display()))?;
    eprintln!(
        "wrote {} ({:.1} MB)",
        path.display(),
        bytes.len() as f64 / 1e6
    );
    Ok(())
}

/// Loads the study of `--study` in space `S` (in space the sessions' z
/// kept), or the built-in demo study of `S`; in space, says once when every
/// z is 0.
pub fn load_study<S: Simulated>(args: &StudyArgs) -> Result<Loaded<S::Point>>
where
    S::Point: SamplePosition,
{
    let loaded = load_study_in(args, |prep| {
        crate::demo::demo_study::<S>(&SimOptions::default(), prep, &Bar::new("simulating", 0))
            .with_context(|| match S::DIMENSION {
                Dims::Planar => "the built-in demo study",
                Dims::Spatial => "the built-in 3-D demo study",
            })
    })?;
    let planar = S::DIMENSION == Dims::Spatial
        && loaded.study.recordings().all(|r| {
            let pairs = r.prepared.pairs.as_ref();
            pairs
                .human_m
                .iter()
                .chain(pairs.robot_m)
                .all(|p| p.coord(2) == 0.0)
        });
    if planar {
        eprintln!(
            "note: every session's z is 0 (a planar study): the 3-D models then predict what \
             the 2-D ones do; --dims 2 gives the paper's"
        );
    }
    Ok(loaded)
}

/// The ground truth of a simulated study in space `S`
/// ([`crate::demo::study_truth`]), its note on stderr.
pub fn load_truth<S: Simulated>(args: &StudyArgs) -> Result<Option<TrueWarps<S::Point>>> {
    let truth = crate::demo::study_truth::<S>(args.study.as_deref())?;
    if let Some(note) = &truth.note {
        eprintln!("note: {note}");
    }
    Ok(truth.warps)
}

/// The study of `--study` with positions `P` (skipped recordings reported),
/// or `demo` without it; both pre-processed with the trim flags.
fn load_study_in<P: SamplePosition>(
    args: &StudyArgs,
    demo: impl FnOnce(&PrepOptions) -> Result<Loaded<P>>,
) -> Result<Loaded<P>> {
    let prep = args.prep();
    let Some(dir) = &args.study else {
        return demo(&prep);
    };
    let options = LoadOptions {
        prep,
        skip_bad: args.skip_bad,
        cache: args.cache.cache(),
    };
    let loaded = study_folder::load_study_as::<P>(dir, &options, &Bar::new("loading", 0))
        .map_err(|e| with_skip_bad_hint(e, prep.trim_rule))?;
    for skipped in &loaded.skipped {
        eprintln!("skipped: {skipped}");
    }
    if let Some(warning) = &loaded.cache_warning {
        eprintln!("warning: {warning}");
    }
    Ok(loaded)
}

/// A bad recording stopped the load: say how to skip it, or, when the
/// fixed trims left it too short, how to trim it to fit.
pub(crate) fn with_skip_bad_hint(error: StudyError, rule: TrimRule) -> anyhow::Error {
    let too_short = match &error {
        StudyError::Recording(e) | StudyError::AllBad { first: e, .. } => {
            e.is_too_short_for_trim() && rule == TrimRule::Fixed
        }
        _ => false,
    };
    let fit_hint = "use --trim auto for trims that fit short recordings, or lower \
                    --trim-start-s and --trim-end-s";
    match error {
        StudyError::Recording(_) if too_short => anyhow::anyhow!(
            "{} ({fit_hint}; --skip-bad reports and skips bad recordings)",
            error_text(&error.into())
        ),
        StudyError::Recording(_) => anyhow::anyhow!(
            "{} (use --skip-bad to report and skip bad recordings)",
            error_text(&error.into())
        ),
        other if too_short => anyhow::anyhow!("{} ({fit_hint})", error_text(&other.into())),
        other => other.into(),
    }
}
