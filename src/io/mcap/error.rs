//! What went wrong with a session file, and which file.

use std::path::{Path, PathBuf};

/// A session file that could not be read or written: the file and the problem.
#[derive(Debug, thiserror::Error)]
#[error("{}: {problem}", path.display())]
pub struct SessionError {
    pub path: PathBuf,
    pub problem: SessionProblem,
}

/// What is wrong with a session file.
#[derive(Debug, thiserror::Error)]
pub enum SessionProblem {
    #[error("cannot read: {0}")]
    Read(std::io::Error),
    #[error("cannot write: {0}")]
    Write(std::io::Error),
    #[error("empty file (not an MCAP session)")]
    Empty,
    #[error("not an MCAP file (bad magic bytes)")]
    NotMcap,
    #[error("truncated or corrupt MCAP file: {0}")]
    Corrupt(String),
    #[error("no {topic} topic (a session needs /human/hand and /robot/hand)")]
    MissingTopic { topic: &'static str },
    #[error("{topic} has no messages")]
    EmptyTopic { topic: &'static str },
    #[error(
        "{topic} carries {schema:?} with message encoding {encoding:?}; expected geometry_msgs/msg/PointStamped \
         (or PoseStamped) in cdr"
    )]
    WrongType {
        topic: String,
        schema: String,
        encoding: String,
    },
    #[error("{topic} message {index}: cannot decode CDR: {reason}")]
    BadMessage {
        topic: String,
        index: usize,
        reason: String,
    },
    #[error("{topic} message {index}: non-finite coordinate (NaN or infinite)")]
    NonFinite { topic: &'static str, index: usize },
    #[error("{topic} message {index}: stamp goes backwards ({stamp_ns} ns after {previous_ns} ns)")]
    StampsBackwards {
        topic: &'static str,
        index: usize,
        stamp_ns: i64,
        previous_ns: i64,
    },
    #[error(
        "no metadata record named \"warpbench\" (it holds subject, motion, viewing, human_arm_m, robot_arm_m: \
         `warpbench simulate` writes it; for recordings from elsewhere add it with an MCAP tool)"
    )]
    MissingMetadata,
    #[error(
        "the \"warpbench\" metadata lacks {key:?} (keys: subject, motion, viewing, human_arm_m, robot_arm_m; \
         `warpbench simulate` writes them all)"
    )]
    MissingMetadataKey { key: &'static str },
    #[error("metadata {key} = {value:?} is not a positive length in metres")]
    BadMetadataValue { key: &'static str, value: String },
    #[error("cannot encode: {0}")]
    Encode(String),
}

pub(super) fn fail(path: &Path, problem: SessionProblem) -> SessionError {
    SessionError {
        path: path.to_owned(),
        problem,
    }
}
