//! The study data model: subjects and their pre-processed recordings
//! (DESIGN.md §3), loaded from a folder of sessions or simulated in memory.
//!
//! A study is a folder of session files, searched recursively; subjects are
//! grouped by the metadata key `subject`, recordings are named by file stem,
//! and everything is sorted by name so results never depend on directory order.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;

use crate::io::mcap::{SessionError, read_session};
use crate::prep::{PrepError, PrepOptions, Prepared, prepare};
use crate::session::{Session, SessionMeta};
use crate::sim::{self, SimOptions};

/// One pre-processed recording.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// The file stem (or the simulator's name).
    pub name: String,
    pub meta: SessionMeta,
    pub prepared: Prepared,
}

/// A subject and its recordings, sorted by name.
#[derive(Clone, Debug, PartialEq)]
pub struct Subject {
    pub id: String,
    pub recordings: Vec<Recording>,
}

impl Subject {
    /// The recordings' names, comma-separated (for messages that list the valid ones).
    pub fn recording_names(&self) -> String {
        let names: Vec<&str> = self.recordings.iter().map(|r| r.name.as_str()).collect();
        names.join(", ")
    }
}

/// Subjects sorted by id.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Study {
    pub subjects: Vec<Subject>,
}

impl Study {
    /// Groups recordings by subject and sorts everything by name.
    pub fn from_recordings(recordings: Vec<Recording>) -> Self {
        let mut by_subject: BTreeMap<String, Vec<Recording>> = BTreeMap::new();
        for recording in recordings {
            by_subject
                .entry(recording.meta.subject.clone())
                .or_default()
                .push(recording);
        }
        let subjects = by_subject
            .into_iter()
            .map(|(id, mut recordings)| {
                recordings.sort_by(|a, b| a.name.cmp(&b.name));
                Subject { id, recordings }
            })
            .collect();
        Self { subjects }
    }

    /// Every recording, subject by subject.
    pub fn recordings(&self) -> impl Iterator<Item = &Recording> {
        self.subjects.iter().flat_map(|s| s.recordings.iter())
    }

    pub fn subject(&self, id: &str) -> Option<&Subject> {
        self.subjects.iter().find(|s| s.id == id)
    }

    /// The subjects' ids, comma-separated (for messages that list the valid ones).
    pub fn subject_ids(&self) -> String {
        let ids: Vec<&str> = self.subjects.iter().map(|s| s.id.as_str()).collect();
        ids.join(", ")
    }

    /// The study with every recording trimmed anew (DESIGN.md §2, step 4) —
    /// the alignment is kept, so this costs only the trim. The error names
    /// the first recording the new trim leaves too short.
    pub fn retrimmed(&self, options: &PrepOptions) -> Result<Study, (String, PrepError)> {
        let subjects = self
            .subjects
            .iter()
            .map(|subject| {
                let recordings = subject
                    .recordings
                    .iter()
                    .map(|r| {
                        let p = &r.prepared;
                        let pairs = crate::prep::trim_pairs(
                            &p.human,
                            &p.robot_m,
                            p.alignment.offset_samples,
                            options,
                        )
                        .map_err(|e| (r.name.clone(), e))?;
                        let mut recording = r.clone();
                        recording.prepared.pairs = pairs;
                        Ok(recording)
                    })
                    .collect::<Result<Vec<_>, (String, PrepError)>>()?;
                Ok(Subject {
                    id: subject.id.clone(),
                    recordings,
                })
            })
            .collect::<Result<Vec<_>, (String, PrepError)>>()?;
        Ok(Study { subjects })
    }
}

/// Why one recording of a study could not be used.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error(transparent)]
    Session(#[from] SessionError),
    #[error("{}: {error}", path.display())]
    Prep { path: PathBuf, error: PrepError },
}

/// Why a study could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error("{}: not a folder", .0.display())]
    NotAFolder(PathBuf),
    #[error("{}: no session files (*.mcap) in this folder or below", .0.display())]
    NoSessions(PathBuf),
    #[error("{}: cannot list: {source}", path.display())]
    Walk {
        path: PathBuf,
        source: walkdir::Error,
    },
    #[error("{}: recordings are named by file stem, and {} has the same stem {name:?}", first.display(), second.display())]
    DuplicateName {
        name: String,
        first: PathBuf,
        second: PathBuf,
    },
    #[error("{0} (use --skip-bad to report and skip bad recordings)")]
    Recording(RecordingError),
    #[error("{}: every recording was bad; the first: {first}", path.display())]
    AllBad {
        path: PathBuf,
        first: RecordingError,
    },
}

/// How to load a study.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoadOptions {
    pub prep: PrepOptions,
    /// Report and skip bad recordings instead of failing.
    pub skip_bad: bool,
}

/// A loaded study and the recordings that were skipped (with `skip_bad`).
#[derive(Debug, Default)]
pub struct Loaded {
    pub study: Study,
    pub skipped: Vec<RecordingError>,
    /// Time spent reading (or simulating) and pre-processing, summed over
    /// the worker threads (CPU time, not wall-clock).
    pub read_cpu: std::time::Duration,
    pub prepare_cpu: std::time::Duration,
}

/// Nanoseconds summed across threads.
#[derive(Default)]
struct CpuClock(std::sync::atomic::AtomicU64);

impl CpuClock {
    fn time<T>(&self, work: impl FnOnce() -> T) -> T {
        let start = std::time::Instant::now();
        let out = work();
        let nanos = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.0
            .fetch_add(nanos, std::sync::atomic::Ordering::Relaxed);
        out
    }

    fn total(&self) -> std::time::Duration {
        std::time::Duration::from_nanos(self.0.load(std::sync::atomic::Ordering::Relaxed))
    }
}

/// Session files under `dir`, sorted by path.
pub fn session_files(dir: &Path) -> Result<Vec<PathBuf>, StudyError> {
    if !dir.is_dir() {
        return Err(StudyError::NotAFolder(dir.to_owned()));
    }
    let mut files = Vec::new();
    for entry in walkdir::WalkDir::new(dir).sort_by_file_name() {
        let entry = entry.map_err(|source| StudyError::Walk {
            path: dir.to_owned(),
            source,
        })?;
        if entry.file_type().is_file() && entry.path().extension().is_some_and(|e| e == "mcap") {
            files.push(entry.into_path());
        }
    }
    if files.is_empty() {
        return Err(StudyError::NoSessions(dir.to_owned()));
    }
    files.sort();
    Ok(files)
}

/// A progress bar on stderr when it is a terminal; hidden otherwise.
pub fn progress_bar(len: usize, what: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(
        Some(len as u64),
        if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} ({eta})") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(what.to_owned());
    bar
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Reads and pre-processes every session under `dir`, in parallel.
pub fn load_study(dir: &Path, options: &LoadOptions) -> Result<Loaded, StudyError> {
    let files = session_files(dir)?;
    let mut names: BTreeMap<String, &PathBuf> = BTreeMap::new();
    for file in &files {
        if let Some(first) = names.insert(stem(file), file) {
            return Err(StudyError::DuplicateName {
                name: stem(file),
                first: first.clone(),
                second: file.clone(),
            });
        }
    }
    let bar = progress_bar(files.len(), "loading");
    let (read_clock, prepare_clock) = (CpuClock::default(), CpuClock::default());
    let results: Vec<Result<Recording, RecordingError>> = files
        .par_iter()
        .map(|path| {
            let session = read_clock.time(|| read_session(path))?;
            let prepared =
                prepare_clock.time(|| prepare_recording(stem(path), &session, &options.prep));
            let result = prepared.map_err(|error| RecordingError::Prep {
                path: path.clone(),
                error,
            });
            bar.inc(1);
            result
        })
        .collect();
    bar.finish_and_clear();
    let mut recordings = Vec::new();
    let mut skipped = Vec::new();
    for result in results {
        match result {
            Ok(recording) => recordings.push(recording),
            Err(error) if options.skip_bad => skipped.push(error),
            Err(error) => return Err(StudyError::Recording(error)),
        }
    }
    if recordings.is_empty() {
        let first = skipped.remove(0);
        return Err(StudyError::AllBad {
            path: dir.to_owned(),
            first,
        });
    }
    Ok(Loaded {
        study: Study::from_recordings(recordings),
        skipped,
        read_cpu: read_clock.total(),
        prepare_cpu: prepare_clock.total(),
    })
}

/// Pre-processes one session into a named recording.
pub fn prepare_recording(
    name: String,
    session: &Session,
    prep: &PrepOptions,
) -> Result<Recording, PrepError> {
    Ok(Recording {
        name,
        meta: session.meta.clone(),
        prepared: prepare(session, prep)?,
    })
}

/// The built-in demo study: the simulator run in memory, pre-processed.
/// `read_cpu` of the result is the simulation's time.
pub fn demo_study(sim_options: &SimOptions, prep: &PrepOptions) -> Result<Loaded, PrepError> {
    let (simulate_clock, prepare_clock) = (CpuClock::default(), CpuClock::default());
    let simulator = simulate_clock.time(|| sim::Simulator::new(*sim_options));
    let plan = simulator.plan();
    let bar = progress_bar(plan.len(), "simulating");
    let recordings: Result<Vec<Recording>, PrepError> = plan
        .par_iter()
        .map(|planned| {
            let session = simulate_clock.time(|| simulator.recording(planned));
            let recording =
                prepare_clock.time(|| prepare_recording(planned.name.clone(), &session, prep));
            bar.inc(1);
            recording
        })
        .collect();
    bar.finish_and_clear();
    Ok(Loaded {
        study: Study::from_recordings(recordings?),
        skipped: Vec::new(),
        read_cpu: simulate_clock.total(),
        prepare_cpu: prepare_clock.total(),
    })
}
