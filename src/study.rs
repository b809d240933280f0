//! The study data model: subjects and their pre-processed recordings
//! (docs/design.md §3). Subjects are grouped by the metadata key `subject` and
//! everything is sorted by name, so results never depend on the order the
//! recordings came in. Where a study comes from (a folder of sessions, the
//! built-in demo) is [`crate::io::study_folder`].

use std::collections::BTreeMap;

use crate::fit::{Point, Position};
use crate::prep::{PrepError, PrepOptions, Prepared, SamplePosition, prepare};
use crate::session::{Session, SessionMeta};

/// One pre-processed recording; `P` is [`Point`] (the paper's 2-D study) or
/// [`crate::fit::Point3`] (a 3-D study, docs/design.md §2.1).
#[derive(Clone, Debug, PartialEq)]
pub struct Recording<P = Point> {
    /// The file stem (or the simulator's name).
    pub name: String,
    pub meta: SessionMeta,
    pub prepared: Prepared<P>,
}

/// A subject and its recordings, sorted by name.
#[derive(Clone, Debug, PartialEq)]
pub struct Subject<P = Point> {
    pub id: String,
    pub recordings: Vec<Recording<P>>,
}

impl<P> Subject<P> {
    /// The recordings' names, in order.
    pub fn recording_list(&self) -> Vec<String> {
        self.recordings.iter().map(|r| r.name.clone()).collect()
    }

    /// The recordings' names, comma-separated (for messages that list the valid ones).
    pub fn recording_names(&self) -> String {
        self.recording_list().join(", ")
    }
}

/// Subjects sorted by id.
#[derive(Clone, Debug, PartialEq)]
pub struct Study<P = Point> {
    pub subjects: Vec<Subject<P>>,
}

impl<P> Default for Study<P> {
    fn default() -> Self {
        Self {
            subjects: Vec::new(),
        }
    }
}

impl<P: Position> Study<P> {
    /// What `prep`'s trims do to this study's recordings, in one line
    /// ([`PrepOptions::trim_summary`] of their durations).
    pub fn trim_summary(&self, prep: &PrepOptions) -> String {
        let durations_s: Vec<f64> = self.recordings().map(|r| r.prepared.duration_s()).collect();
        prep.trim_summary(&durations_s)
    }

    /// Groups recordings by subject and sorts everything by name.
    pub fn from_recordings(recordings: Vec<Recording<P>>) -> Self {
        let mut by_subject: BTreeMap<String, Vec<Recording<P>>> = BTreeMap::new();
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
    pub fn recordings(&self) -> impl Iterator<Item = &Recording<P>> {
        self.subjects.iter().flat_map(|s| s.recordings.iter())
    }

    /// `(subject, recording)` indices of every recording, in the order of
    /// [`Self::recordings`].
    pub fn units(&self) -> Vec<(usize, usize)> {
        self.subjects
            .iter()
            .enumerate()
            .flat_map(|(s, subject)| (0..subject.recordings.len()).map(move |r| (s, r)))
            .collect()
    }

    pub fn subject(&self, id: &str) -> Option<&Subject<P>> {
        self.subjects.iter().find(|s| s.id == id)
    }

    /// The subjects' ids, comma-separated (for messages that list the valid ones).
    pub fn subject_ids(&self) -> String {
        let ids: Vec<&str> = self.subjects.iter().map(|s| s.id.as_str()).collect();
        ids.join(", ")
    }

    /// The study with every recording trimmed anew (docs/design.md §2, step 4) —
    /// the alignment is kept, so this costs only the trim. The error names
    /// the first recording the new trim leaves too short.
    pub fn retrimmed(&self, options: &PrepOptions) -> Result<Study<P>, (String, PrepError)> {
        use rayon::prelude::*;
        let all: Vec<&Recording<P>> = self.recordings().collect();
        let mut trimmed = all
            .par_iter()
            .map(|r| {
                let p = &r.prepared;
                let pairs = p
                    .pairs
                    .retrim(p.robot_m.len(), options)
                    .map_err(|e| (r.name.clone(), e))?;
                // The streams and the untrimmed pairs are shared (`Arc`); only the range is new.
                Ok(Recording {
                    name: r.name.clone(),
                    meta: r.meta.clone(),
                    prepared: Prepared {
                        alignment: p.alignment,
                        pairs,
                        robot_m: p.robot_m.clone(),
                        human: p.human.clone(),
                    },
                })
            })
            // In order: the error names the first recording too short.
            .collect::<Vec<_>>()
            .into_iter()
            .collect::<Result<Vec<Recording<P>>, (String, PrepError)>>()?
            .into_iter();
        let subjects = self
            .subjects
            .iter()
            .map(|subject| Subject {
                id: subject.id.clone(),
                recordings: trimmed.by_ref().take(subject.recordings.len()).collect(),
            })
            .collect();
        Ok(Study { subjects })
    }
}

impl<P: SamplePosition> Recording<P> {
    /// Pre-processes one session into a named recording.
    pub fn prepare(name: String, session: &Session, prep: &PrepOptions) -> Result<Self, PrepError> {
        Ok(Recording {
            name,
            meta: session.meta.clone(),
            prepared: prepare(session, prep)?,
        })
    }
}
