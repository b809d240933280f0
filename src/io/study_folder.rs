//! Where a study comes from: a folder of session files, searched
//! recursively (read, pre-processed, bad recordings skipped or not), or the
//! built-in demo study simulated in memory. Recordings are named by file
//! stem; the [`Study`] sorts them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::fit::Point;
use crate::io::cache_index::{CacheIndex, IndexUpdate, now_ns};
use crate::io::mcap::{SessionError, read_session};
use crate::io::prep_cache::{CacheUse, CachedSession, Lookup, PrepCache};
use crate::prep::{PrepError, PrepOptions, Prepared, SamplePosition, align_session};
use crate::progress::{CpuClock, Progress};
use crate::study::{Recording, Study};

/// Why one recording of a study could not be used.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error(transparent)]
    Session(#[from] SessionError),
    #[error("{}: {error}", path.display())]
    Prep { path: PathBuf, error: PrepError },
}

impl RecordingError {
    /// True when the trims left too few pairs (other trims would open it).
    pub fn is_too_short_for_trim(&self) -> bool {
        matches!(
            self,
            RecordingError::Prep {
                error: PrepError::TooShortForTrim { .. },
                ..
            }
        )
    }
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
    #[error(transparent)]
    Recording(RecordingError),
    #[error("{}: every recording was bad; the first: {first}", path.display())]
    AllBad {
        path: PathBuf,
        first: RecordingError,
    },
}

/// How to load a study.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadOptions {
    pub prep: PrepOptions,
    /// Report and skip bad recordings instead of failing.
    pub skip_bad: bool,
    /// Where pre-processed sessions are kept between loads (none: every
    /// session read and aligned; see [`crate::io::prep_cache`]).
    pub cache: Option<PrepCache>,
}

/// A loaded study and the recordings that were skipped (with `skip_bad`).
#[derive(Debug)]
pub struct Loaded<P = Point> {
    pub study: Study<P>,
    pub skipped: Vec<RecordingError>,
    /// Time spent reading (or simulating) and pre-processing, summed over
    /// the worker threads (CPU time, not wall-clock); with a cache, reading
    /// includes hashing each session and reading its cache file.
    pub read_cpu: std::time::Duration,
    pub prepare_cpu: std::time::Duration,
    /// How the pre-processed cache served the load.
    pub cache: CacheUse,
    /// Why the cache could not be written, once per load (the load went on
    /// without storing or indexing).
    pub cache_warning: Option<String>,
}

impl<P> Default for Loaded<P> {
    fn default() -> Self {
        Self {
            study: Study::default(),
            skipped: Vec::new(),
            read_cpu: std::time::Duration::ZERO,
            prepare_cpu: std::time::Duration::ZERO,
            cache: CacheUse::default(),
            cache_warning: None,
        }
    }
}

/// The folder of a study that holds its task sessions (one block of a task
/// study a file, `io::task_session`): not recordings, so the loader skips it.
pub const TASKS_FOLDER: &str = "tasks";

/// Session files under `dir`, sorted by path (the study's own
/// [`TASKS_FOLDER`] left out).
pub fn session_files(dir: &Path) -> Result<Vec<PathBuf>, StudyError> {
    if !dir.is_dir() {
        return Err(StudyError::NotAFolder(dir.to_owned()));
    }
    let mut files = Vec::new();
    let walk = walkdir::WalkDir::new(dir)
        .sort_by_file_name()
        .into_iter()
        .filter_entry(|e| {
            !(e.depth() == 1 && e.file_type().is_dir() && e.file_name() == TASKS_FOLDER)
        });
    for entry in walk {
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

fn stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Reads and pre-processes every session under `dir`, in parallel;
/// `progress` counts the files.
pub fn load_study(
    dir: &Path,
    options: &LoadOptions,
    progress: &dyn Progress,
) -> Result<Loaded, StudyError> {
    load_study_as::<Point>(dir, options, progress)
}

/// [`load_study`] keeping positions of type `P`: [`crate::fit::Point3`] loads a 3-D
/// study (the sessions' z kept, docs/design.md §2.1).
pub fn load_study_as<P: SamplePosition>(
    dir: &Path,
    options: &LoadOptions,
    progress: &dyn Progress,
) -> Result<Loaded<P>, StudyError> {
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
    progress.start("loading", files.len() as u64);
    let (read_clock, prepare_clock) = (CpuClock::default(), CpuClock::default());
    let index = options
        .cache
        .as_ref()
        .map(PrepCache::index)
        .unwrap_or_default();
    let results: Vec<RecordingLoad<P>> = files
        .par_iter()
        .map(|path| {
            let result = load_recording(path, options, &index, &read_clock, &prepare_clock);
            progress.advance(1);
            result
        })
        .collect();
    progress.finish();
    let mut cache = CacheUse::default();
    let mut update = IndexUpdate::default();
    let mut cache_warning = None;
    let results: Vec<Result<Recording<P>, RecordingError>> = results
        .into_iter()
        .map(|load| {
            cache.add(load.used);
            update.extend(load.update);
            if cache_warning.is_none() {
                cache_warning = load.store_error;
            }
            load.result
        })
        .collect();
    if let Some(store) = &options.cache
        && let Err(e) = store.commit(&update)
    {
        cache_warning.get_or_insert_with(|| e.to_string());
    }
    let cache_warning = cache_warning.map(|why| {
        let dir = options.cache.as_ref().map(|c| c.dir().display().to_string()).unwrap_or_default();
        format!("the pre-processed cache {dir} cannot be written ({why}); sessions are read without storing them")
    });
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
        cache,
        cache_warning,
    })
}

/// One recording's load: the recording or why not, how the cache served
/// it, what the index learnt, and why the cache could not store it.
struct RecordingLoad<P> {
    result: Result<Recording<P>, RecordingError>,
    used: CacheUse,
    update: IndexUpdate,
    store_error: Option<String>,
}

/// One session as a recording: from the cache when it holds the session
/// (then only trimmed), else read and pre-processed (and stored there).
fn load_recording<P: SamplePosition>(
    path: &Path,
    options: &LoadOptions,
    index: &CacheIndex,
    read_clock: &CpuClock,
    prepare_clock: &CpuClock,
) -> RecordingLoad<P> {
    let prep_error = |error| RecordingError::Prep {
        path: path.to_owned(),
        error,
    };
    let mut used = CacheUse::default();
    let mut update = IndexUpdate::default();
    let mut store_error = None;
    // A session that cannot be keyed is read as without a cache (its read says why).
    let cached = options.cache.as_ref().and_then(|cache| {
        let keyed = read_clock
            .time(|| PrepCache::key::<P>(path, &options.prep, index))
            .ok()?;
        if keyed.read_file {
            used.hashed += 1;
        }
        update.sessions.extend(keyed.hashed);
        let key = keyed.key;
        match read_clock.time(|| cache.load::<P>(&key)) {
            Ok(session) => {
                update.hits.push((PrepCache::key_number(&key), now_ns()));
                Some(Ok(session))
            }
            Err(lookup) => {
                used.misses += 1;
                if matches!(lookup, Lookup::Untrusted(_)) {
                    used.rebuilt += 1;
                }
                Some(Err((cache, key)))
            }
        }
    });
    let result = || -> Result<Recording<P>, RecordingError> {
        let (meta, aligned) = match cached {
            Some(Ok(session)) => {
                used.hits += 1;
                let aligned = (session.alignment, session.robot_m, session.human);
                (session.meta, aligned)
            }
            store => {
                let session = read_clock.time(|| read_session(path))?;
                let aligned = prepare_clock
                    .time(|| align_session::<P>(&session, &options.prep))
                    .map_err(prep_error)?;
                if let Some(Err((cache, key))) = store {
                    let entry = CachedSession {
                        meta: session.meta.clone(),
                        alignment: aligned.0,
                        robot_m: aligned.1.clone(),
                        human: aligned.2.clone(),
                    };
                    // A cache that cannot be written only costs the next load its time.
                    match cache.store(&key, path, &entry) {
                        Ok(Some(bytes)) => {
                            update
                                .stored
                                .push((PrepCache::key_number(&key), bytes, now_ns()))
                        }
                        Ok(None) => {}
                        Err(e) => store_error = Some(e.to_string()),
                    }
                }
                (session.meta, aligned)
            }
        };
        Prepared::trimmed(aligned, &options.prep)
            .map(|prepared| Recording {
                name: stem(path),
                meta,
                prepared,
            })
            .map_err(prep_error)
    };
    let result = result();
    RecordingLoad {
        result,
        used,
        update,
        store_error,
    }
}
