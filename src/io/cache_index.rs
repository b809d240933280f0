//! The pre-processed cache's index, as git's index serves `git status`: for
//! each session file last seen, the file's metadata (size, modification and
//! change times in ns, inode, device) and the hash of its bytes, so a file
//! whose metadata has not changed is not read again; and for each cache file
//! its size, hits and last use, for the size bound's least-recently-used
//! eviction.
//!
//! **Racy entries.** A file modified again within its file system's
//! timestamp granularity of being hashed can keep its metadata while its
//! bytes change. As in git ("racy git", Documentation/technical/racy-git),
//! a record whose file's modification time is not older than the record's
//! own hashing time by more than [`TIMESTAMP_GRANULARITY_NS`] is not trusted:
//! the file is hashed again on its next use, and served from metadata once
//! it is old enough.
//!
//! **Never more than a hint.** The index is a file of the cache folder
//! written to a temporary file and renamed; a missing, truncated or foreign
//! index is an empty one, and a lost update (two processes writing at once)
//! only costs a hash or a hit count.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

/// The index's file name in the cache folder.
pub const INDEX_FILE: &str = "index.json";
/// The index layout; another version is an empty index.
const INDEX_VERSION: u32 = 1;
/// Session records kept at most (about 200 bytes each in the file): past
/// it, the least recently hashed go (their files are only hashed again).
pub const MAX_SESSION_RECORDS: usize = 1 << 16;
/// The coarsest timestamp granularity of the file systems the cache may sit
/// on (FAT's 2 s; ext4, XFS, APFS and NTFS are finer).
pub const TIMESTAMP_GRANULARITY_NS: i64 = 2_000_000_000;

/// What the file system says of a file, without reading it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileStat {
    pub size: u64,
    /// Modification time, ns since the epoch.
    pub mtime_ns: i64,
    /// Change (inode) time, ns since the epoch (the modification time where
    /// the system has none).
    pub ctime_ns: i64,
    pub inode: u64,
    pub device: u64,
}

impl FileStat {
    /// The metadata of the file at `path`.
    pub fn of(path: &Path) -> std::io::Result<Self> {
        Ok(Self::from_metadata(&std::fs::metadata(path)?))
    }

    #[cfg(unix)]
    fn from_metadata(m: &std::fs::Metadata) -> Self {
        use std::os::unix::fs::MetadataExt;
        let ns = |s: i64, n: i64| s.saturating_mul(1_000_000_000).saturating_add(n);
        Self {
            size: m.len(),
            mtime_ns: ns(m.mtime(), m.mtime_nsec()),
            ctime_ns: ns(m.ctime(), m.ctime_nsec()),
            inode: m.ino(),
            device: m.dev(),
        }
    }

    #[cfg(not(unix))]
    fn from_metadata(m: &std::fs::Metadata) -> Self {
        let mtime_ns = m.modified().map_or(0, system_time_ns);
        Self {
            size: m.len(),
            mtime_ns,
            ctime_ns: mtime_ns,
            inode: 0,
            device: 0,
        }
    }
}

/// ns since the epoch of `t` (0 before it).
pub fn system_time_ns(t: SystemTime) -> i64 {
    t.duration_since(UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
}

/// Now, ns since the epoch.
pub fn now_ns() -> i64 {
    system_time_ns(SystemTime::now())
}

/// A session file as last hashed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SessionRecord {
    pub stat: FileStat,
    /// XXH3-128 of the file's bytes, hex.
    #[serde(with = "hex_u128")]
    pub content: u128,
    /// When the bytes were hashed, ns since the epoch.
    pub hashed_at_ns: i64,
}

/// Whether a record can stand for the file's bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Freshness {
    /// Same metadata, and the file was already old when hashed.
    Fresh,
    /// Another size, time, inode or device: the bytes may differ.
    Changed,
    /// Same metadata, but the file was modified within the timestamp
    /// granularity of its hashing: it may have changed since, unseen.
    Racy,
}

impl SessionRecord {
    /// The record against the file's metadata now.
    pub fn freshness(&self, now: &FileStat) -> Freshness {
        if *now != self.stat {
            Freshness::Changed
        } else if self.stat.mtime_ns.saturating_add(TIMESTAMP_GRANULARITY_NS) >= self.hashed_at_ns {
            Freshness::Racy
        } else {
            Freshness::Fresh
        }
    }
}

/// A cache file's use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EntryUse {
    pub bytes: u64,
    pub hits: u64,
    /// The last load or store, ns since the epoch.
    pub last_used_ns: i64,
}

/// The index: session records by path, cache-file uses by key.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CacheIndex {
    version: u32,
    sessions: BTreeMap<PathBuf, SessionRecord>,
    #[serde(with = "hex_keys")]
    entries: BTreeMap<u128, EntryUse>,
}

/// What one load learnt, merged into the index when the load ends.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct IndexUpdate {
    pub sessions: Vec<(PathBuf, SessionRecord)>,
    /// Cache files hit (their key) at `last_used_ns`.
    pub hits: Vec<(u128, i64)>,
    /// Cache files stored: key, bytes, time.
    pub stored: Vec<(u128, u64, i64)>,
}

impl IndexUpdate {
    pub fn is_empty(&self) -> bool {
        self.sessions.is_empty() && self.hits.is_empty() && self.stored.is_empty()
    }

    pub fn extend(&mut self, other: IndexUpdate) {
        self.sessions.extend(other.sessions);
        self.hits.extend(other.hits);
        self.stored.extend(other.stored);
    }
}

impl CacheIndex {
    /// The index in `dir`; empty when it is missing or cannot be read or
    /// parsed (it is only a hint).
    pub fn read(dir: &Path) -> Self {
        std::fs::read(dir.join(INDEX_FILE))
            .ok()
            .and_then(|bytes| serde_json::from_slice::<Self>(&bytes).ok())
            .filter(|index| index.version == INDEX_VERSION)
            .unwrap_or_default()
    }

    /// The record of the session file at `path` (as the load names it).
    pub fn session(&self, path: &Path) -> Option<&SessionRecord> {
        self.sessions.get(path)
    }

    /// How many session files the index knows.
    pub fn session_count(&self) -> usize {
        self.sessions.len()
    }

    /// Every cache file's use, by key.
    pub fn entries(&self) -> &BTreeMap<u128, EntryUse> {
        &self.entries
    }

    /// `update` applied: records replaced, hits counted, stores noted.
    pub fn merge(&mut self, update: &IndexUpdate) {
        self.version = INDEX_VERSION;
        for (path, record) in &update.sessions {
            self.sessions.insert(path.clone(), *record);
        }
        for &(key, bytes, at) in &update.stored {
            let entry = self.entries.entry(key).or_default();
            entry.bytes = bytes;
            entry.last_used_ns = entry.last_used_ns.max(at);
        }
        for &(key, at) in &update.hits {
            let entry = self.entries.entry(key).or_default();
            entry.hits += 1;
            entry.last_used_ns = entry.last_used_ns.max(at);
        }
    }

    /// Keeps the `max` most recently hashed session records.
    pub fn keep_newest_sessions(&mut self, max: usize) {
        if self.sessions.len() <= max {
            return;
        }
        // Newest first; ties by path, so every process keeps the same.
        let mut order: Vec<(i64, PathBuf)> = self
            .sessions
            .iter()
            .map(|(path, r)| (r.hashed_at_ns, path.clone()))
            .collect();
        order.sort_by(|a, b| b.0.cmp(&a.0).then_with(|| a.1.cmp(&b.1)));
        for (_, path) in order.into_iter().skip(max) {
            self.sessions.remove(&path);
        }
    }

    /// Keeps only the cache files `keep` says exist.
    pub fn retain_entries(&mut self, keep: impl Fn(u128) -> bool) {
        self.entries.retain(|&key, _| keep(key));
    }

    /// Writes the index into `dir` through a temporary file renamed into place.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let mut index = self.clone();
        index.version = INDEX_VERSION;
        let bytes = serde_json::to_vec(&index).map_err(std::io::Error::other)?;
        std::fs::create_dir_all(dir)?;
        crate::io::atomic::write_atomic_unsynced(&dir.join(INDEX_FILE), &bytes)
    }
}

/// A `u128` as 32 hex digits.
mod hex_u128 {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &u128, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&format!("{v:032x}"))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<u128, D::Error> {
        let text = String::deserialize(d)?;
        u128::from_str_radix(&text, 16).map_err(serde::de::Error::custom)
    }
}

/// A map keyed by `u128`, its keys as 32 hex digits.
mod hex_keys {
    use std::collections::BTreeMap;

    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use super::EntryUse;

    pub fn serialize<S: Serializer>(m: &BTreeMap<u128, EntryUse>, s: S) -> Result<S::Ok, S::Error> {
        m.iter()
            .map(|(k, v)| (format!("{k:032x}"), *v))
            .collect::<BTreeMap<String, EntryUse>>()
            .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<BTreeMap<u128, EntryUse>, D::Error> {
        BTreeMap::<String, EntryUse>::deserialize(d)?
            .into_iter()
            .map(|(k, v)| {
                u128::from_str_radix(&k, 16)
                    .map(|k| (k, v))
                    .map_err(serde::de::Error::custom)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stat(mtime_ns: i64) -> FileStat {
        FileStat {
            size: 100,
            mtime_ns,
            ctime_ns: mtime_ns,
            inode: 7,
            device: 1,
        }
    }

    #[test]
    fn a_record_is_racy_until_its_file_is_older_than_the_granularity() {
        let record = |hashed_at_ns| SessionRecord {
            stat: stat(10_000_000_000),
            content: 1,
            hashed_at_ns,
        };
        let now = stat(10_000_000_000);
        // Hashed in the same second as written, or within 2 s: racy.
        assert_eq!(record(10_000_000_000).freshness(&now), Freshness::Racy);
        assert_eq!(record(11_999_999_999).freshness(&now), Freshness::Racy);
        assert_eq!(record(12_000_000_000).freshness(&now), Freshness::Racy);
        assert_eq!(record(12_000_000_001).freshness(&now), Freshness::Fresh);
        // Any field of the metadata changed: changed, however old.
        let old = record(50_000_000_000);
        for changed in [
            FileStat { size: 101, ..now },
            FileStat {
                mtime_ns: now.mtime_ns + 1,
                ..now
            },
            FileStat {
                ctime_ns: now.ctime_ns + 1,
                ..now
            },
            FileStat { inode: 8, ..now },
            FileStat { device: 2, ..now },
        ] {
            assert_eq!(old.freshness(&changed), Freshness::Changed, "{changed:?}");
        }
    }

    #[test]
    fn the_index_round_trips_and_merges() -> Result<(), Box<dyn std::error::Error>> {
        let dir = tempfile::tempdir()?;
        let mut index = CacheIndex::read(dir.path());
        assert_eq!(index, CacheIndex::default());
        let record = SessionRecord {
            stat: stat(5),
            content: u128::MAX - 3,
            hashed_at_ns: 9,
        };
        index.merge(&IndexUpdate {
            sessions: vec![(PathBuf::from("/a/b.mcap"), record)],
            hits: vec![(u128::MAX, 20), (u128::MAX, 30)],
            stored: vec![(u128::MAX, 1234, 10)],
        });
        assert_eq!(
            index.entries()[&u128::MAX],
            EntryUse {
                bytes: 1234,
                hits: 2,
                last_used_ns: 30
            }
        );
        index.write(dir.path())?;
        let back = CacheIndex::read(dir.path());
        assert_eq!(back, index);
        assert_eq!(back.session(Path::new("/a/b.mcap")), Some(&record));
        // Past the bound, the least recently hashed records go.
        let mut many = CacheIndex::default();
        many.merge(&IndexUpdate {
            sessions: (0..5)
                .map(|i| {
                    let r = SessionRecord {
                        hashed_at_ns: [30, 10, 50, 10, 40][i],
                        ..record
                    };
                    (PathBuf::from(format!("/s{i}.mcap")), r)
                })
                .collect(),
            ..IndexUpdate::default()
        });
        many.keep_newest_sessions(3);
        let kept: Vec<i64> = many.sessions.values().map(|r| r.hashed_at_ns).collect();
        assert_eq!(kept, [30, 50, 40]);
        many.keep_newest_sessions(1);
        assert_eq!(many.session_count(), 1);
        assert!(many.session(Path::new("/s2.mcap")).is_some());
        // A foreign or truncated index is an empty one.
        std::fs::write(dir.path().join(INDEX_FILE), b"{\"version\": 1, \"sess")?;
        assert_eq!(CacheIndex::read(dir.path()), CacheIndex::default());
        Ok(())
    }
}
