//! The pre-processed cache: what reading and aligning a session produce —
//! its metadata, the robot stream resampled at 120 Hz, the human stream on
//! its 120 Hz grid and the alignment — kept in one file per session, so a
//! study opened or validated again is neither decoded nor aligned again.
//! The trims are applied after the cache (a trim costs two binary
//! searches), so every trim shares one entry.
//!
//! **Key.** A cache file is named by the XXH3-128 hash of the format
//! version, the dimension, the alignment's minimum overlap (the only
//! pre-processing option before the trims) and the XXH3-128 hash of the
//! session file's bytes. A changed session, or other options, names another
//! file; a copied study names the same files. The bytes' hash comes from the
//! cache's index ([`crate::io::cache_index`]) while the file's metadata is
//! unchanged, so a study served from the cache reads no session file.
//!
//! **Bound.** The cache files are kept under a size bound (default 1 GiB):
//! after a load stores new files, the least recently used are deleted until
//! the rest fit.
//!
//! **Never trusted.** A cache file starts with a magic, the format version,
//! the dimension and its own key, and its payload's length and XXH3-64
//! hash; a file that is short, foreign, of another key or whose payload
//! does not hash to its header is ignored and rebuilt, as is one whose
//! payload does not decode to finite streams of the header's sizes.
//!
//! **Concurrent use.** A file is written to a temporary file in the cache
//! folder and renamed into place: two processes storing the same entry at
//! once each rename a complete file, and a reader sees the old file, the
//! new one or none. A session that changes while it is read is not stored.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use xxhash_rust::xxh3::{Xxh3, xxh3_64, xxh3_128};

use crate::io::cache_index::{
    CacheIndex, FileStat, Freshness, INDEX_FILE, IndexUpdate, SessionRecord, now_ns, system_time_ns,
};

use crate::prep::align::Alignment;
use crate::prep::{HumanGrid, PrepOptions, SamplePosition};
use crate::session::SessionMeta;

/// The first bytes of every cache file.
const MAGIC: &[u8; 8] = b"WBPREP\r\n";
/// The layout of the payload; a new layout (or a new pre-processing) is a new version.
const FORMAT_VERSION: u32 = 2;
/// Magic, version, dimension, key, payload length, payload hash.
const HEADER_BYTES: usize = 8 + 4 + 4 + 16 + 8 + 8;
/// The cache files' extension.
const EXTENSION: &str = "prep";

/// The cache's default size bound.
pub const DEFAULT_MAX_BYTES: u64 = 1 << 30;

/// Where pre-processed sessions are kept, and how much of them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PrepCache {
    dir: PathBuf,
    max_bytes: u64,
}

/// A session's pre-processing up to the trims, as the cache holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct CachedSession<P> {
    pub meta: SessionMeta,
    pub alignment: Alignment,
    pub robot_m: Arc<[P]>,
    pub human: Arc<HumanGrid<P>>,
}

/// A session file's content, with the options: the cache key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SessionKey {
    key: u128,
    /// The file's metadata when keyed, to tell whether it changed since.
    identity: FileStat,
}

/// A key, and how it was found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Keyed {
    pub key: SessionKey,
    /// The file's absolute path and new record when its bytes were hashed
    /// (none when the index's record stood for them, or the file changed
    /// while hashed).
    pub hashed: Option<(PathBuf, SessionRecord)>,
    /// Whether the file's bytes were read.
    pub read_file: bool,
}

/// What a cache lookup found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Lookup {
    /// No file for this key.
    Miss,
    /// A file for this key that could not be trusted (why); it is rebuilt.
    Untrusted(String),
}

/// How a load used the cache.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CacheUse {
    /// Sessions taken from the cache.
    pub hits: usize,
    /// Sessions read and pre-processed (then stored).
    pub misses: usize,
    /// Of the misses, those whose cache file was there but untrusted.
    pub rebuilt: usize,
    /// Sessions whose bytes were hashed (their metadata changed, was new
    /// to the index, or racy); the others were keyed from metadata alone.
    pub hashed: usize,
}

impl CacheUse {
    pub fn add(&mut self, other: CacheUse) {
        self.hits += other.hits;
        self.misses += other.misses;
        self.rebuilt += other.rebuilt;
        self.hashed += other.hashed;
    }
}

/// What the cache holds: `warpbench cache`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CacheSummary {
    /// Pre-processed sessions (cache files) and their bytes.
    pub entries: usize,
    pub bytes: u64,
    /// Loads served by those entries, as the index counted them.
    pub hits: u64,
    /// Session files the index knows by their metadata.
    pub sessions_indexed: usize,
}

/// Why the cache could not be cleared.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct CacheError {
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

impl PrepCache {
    /// The cache in `dir` (created when a file is first stored).
    pub fn in_dir(dir: impl Into<PathBuf>) -> Self {
        Self {
            dir: dir.into(),
            max_bytes: DEFAULT_MAX_BYTES,
        }
    }

    /// The same cache bounded to `max_bytes`.
    pub fn with_max_bytes(self, max_bytes: u64) -> Self {
        Self { max_bytes, ..self }
    }

    /// The cache in the user's cache folder: `$XDG_CACHE_HOME/warpbench/prep`
    /// (`~/.cache/warpbench/prep`); none when the system names no home.
    pub fn user() -> Option<Self> {
        let dirs = directories::ProjectDirs::from("", "", "warpbench")?;
        Some(Self::in_dir(dirs.cache_dir().join("prep")))
    }

    /// The cache a command's flags choose: none with `no_cache`, else the
    /// one in `dir`, else the user's.
    pub fn chosen(no_cache: bool, dir: Option<&Path>) -> Option<Self> {
        if no_cache {
            return None;
        }
        dir.map(Self::in_dir).or_else(Self::user)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The index of this cache (empty when there is none).
    pub fn index(&self) -> CacheIndex {
        CacheIndex::read(&self.dir)
    }

    /// The key of the session at `path` for `options` in dimension `P`:
    /// the hash of its bytes from `index` while its metadata is unchanged
    /// and not racy, else read from the file.
    pub fn key<P: SamplePosition>(
        path: &Path,
        options: &PrepOptions,
        index: &CacheIndex,
    ) -> std::io::Result<Keyed> {
        let stat = FileStat::of(path)?;
        // The index knows files by absolute path (no symlink resolved: the
        // metadata tells a different file behind the same name).
        let absolute = std::path::absolute(path)?;
        let known = index
            .session(&absolute)
            .filter(|record| record.freshness(&stat) == Freshness::Fresh);
        let (content, hashed) = match known {
            Some(record) => (record.content, None),
            None => {
                let content = hash_file(path)?;
                let hashed_at_ns = now_ns();
                // Recorded only when the file did not change while hashed.
                let unchanged = FileStat::of(path)? == stat;
                let record = SessionRecord {
                    stat,
                    content,
                    hashed_at_ns,
                };
                (content, unchanged.then_some((absolute, record)))
            }
        };
        let mut keyed = Vec::with_capacity(40);
        keyed.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        keyed.extend_from_slice(&(P::DIMS as u32).to_le_bytes());
        keyed.extend_from_slice(&options.min_overlap.to_bits().to_le_bytes());
        keyed.extend_from_slice(&content.to_le_bytes());
        Ok(Keyed {
            key: SessionKey {
                key: xxh3_128(&keyed),
                identity: stat,
            },
            hashed,
            read_file: known.is_none(),
        })
    }

    /// The cache key's number (its file's name), for the index.
    pub fn key_number(key: &SessionKey) -> u128 {
        key.key
    }

    /// The cache file of `key`.
    pub fn file_of(&self, key: &SessionKey) -> PathBuf {
        self.dir.join(format!("{:032x}.{EXTENSION}", key.key))
    }

    /// The cached pre-processing of `key`, or why there is none.
    pub fn load<P: SamplePosition>(&self, key: &SessionKey) -> Result<CachedSession<P>, Lookup> {
        let path = self.file_of(key);
        let bytes = match std::fs::read(&path) {
            Ok(bytes) => bytes,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(Lookup::Miss),
            Err(e) => return Err(Lookup::Untrusted(format!("cannot read: {e}"))),
        };
        decode(&bytes, key.key, P::DIMS).map_err(|why| Lookup::Untrusted(why.to_owned()))
    }

    /// Stores `session` under `key` unless the session file at `path`
    /// changed since `key` was taken; the bytes written (none when it
    /// changed). A failure to store only loses the entry (the load goes on),
    /// so it is returned for the caller to report once.
    pub fn store<P: SamplePosition>(
        &self,
        key: &SessionKey,
        path: &Path,
        session: &CachedSession<P>,
    ) -> std::io::Result<Option<u64>> {
        if FileStat::of(path)? != key.identity {
            return Ok(None);
        }
        std::fs::create_dir_all(&self.dir)?;
        let bytes = encode(session, key.key);
        // No fsync: a cache file lost or torn by a crash is detected and rebuilt.
        crate::io::atomic::write_atomic_unsynced(&self.file_of(key), &bytes)?;
        Ok(Some(bytes.len() as u64))
    }

    /// Ends a load: merges what it learnt into the index and, when it
    /// stored files, deletes the least recently used cache files past the
    /// size bound; the number of files deleted.
    pub fn commit(&self, update: &IndexUpdate) -> Result<usize, CacheError> {
        if update.is_empty() {
            return Ok(0);
        }
        let fail = |path: PathBuf| move |source| CacheError { path, source };
        // Read again just before writing: another process's records since
        // this load began are kept.
        let mut index = self.index();
        index.merge(update);
        index.keep_newest_sessions(crate::io::cache_index::MAX_SESSION_RECORDS);
        let evicted = if update.stored.is_empty() {
            0
        } else {
            self.evict(&mut index)?
        };
        index
            .write(&self.dir)
            .map_err(fail(self.dir.join(INDEX_FILE)))?;
        Ok(evicted)
    }

    /// Deletes least recently used cache files until the rest fit the
    /// bound, now; the number deleted.
    pub fn shrink(&self) -> Result<usize, CacheError> {
        let mut index = self.index();
        let evicted = self.evict(&mut index)?;
        if evicted > 0 {
            index.write(&self.dir).map_err(|source| CacheError {
                path: self.dir.join(INDEX_FILE),
                source,
            })?;
        }
        Ok(evicted)
    }

    /// Deletes least recently used cache files until the rest fit the
    /// bound (a file the index does not know counts as used when last
    /// modified); drops the index's uses of files that are gone.
    fn evict(&self, index: &mut CacheIndex) -> Result<usize, CacheError> {
        let mut files = self.entry_files()?;
        let last_used = |key: u128, mtime_ns: i64| {
            index
                .entries()
                .get(&key)
                .map_or(mtime_ns, |entry| entry.last_used_ns)
        };
        // Oldest first; ties by key, so every process picks the same files.
        files.sort_by_key(|&(key, _, mtime_ns)| (last_used(key, mtime_ns), key));
        let mut total: u64 = files.iter().map(|f| f.1).sum();
        let mut gone = std::collections::HashSet::new();
        let mut evicted = 0;
        for &(key, bytes, _) in &files {
            if total <= self.max_bytes {
                break;
            }
            let path = self.dir.join(format!("{key:032x}.{EXTENSION}"));
            match std::fs::remove_file(&path) {
                Ok(()) => evicted += 1,
                // Another process evicted it first.
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(source) => return Err(CacheError { path, source }),
            }
            gone.insert(key);
            total -= bytes;
        }
        // The index keeps the uses of the files still there.
        let present: std::collections::HashSet<u128> = files
            .iter()
            .map(|f| f.0)
            .filter(|key| !gone.contains(key))
            .collect();
        index.retain_entries(|key| present.contains(&key));
        Ok(evicted)
    }

    /// The cache files: key, bytes and modification time.
    fn entry_files(&self) -> Result<Vec<(u128, u64, i64)>, CacheError> {
        let mut files = Vec::new();
        self.each_file(|path| {
            let key = path
                .file_stem()
                .and_then(|stem| stem.to_str())
                .filter(|_| path.extension().is_some_and(|e| e == EXTENSION))
                .and_then(|stem| u128::from_str_radix(stem, 16).ok());
            if let Some(key) = key {
                let metadata = std::fs::metadata(path)?;
                let mtime_ns = metadata.modified().map_or(0, system_time_ns);
                files.push((key, metadata.len(), mtime_ns));
            }
            Ok(())
        })?;
        Ok(files)
    }

    /// Entries, bytes and hits: what `warpbench cache` shows.
    pub fn summary(&self) -> Result<CacheSummary, CacheError> {
        let files = self.entry_files()?;
        let index = self.index();
        Ok(CacheSummary {
            entries: files.len(),
            bytes: files.iter().map(|f| f.1).sum(),
            hits: files
                .iter()
                .filter_map(|f| index.entries().get(&f.0))
                .map(|entry| entry.hits)
                .sum(),
            sessions_indexed: index.session_count(),
        })
    }

    /// Deletes every cache file, the index (and a crashed writer's temporary
    /// files); the number of cache files and the bytes removed. A missing
    /// folder is empty.
    pub fn clear(&self) -> Result<(usize, u64), CacheError> {
        self.each_file(|path| std::fs::remove_file(path))
    }

    /// Runs `action` on each of the cache's own files; their count and bytes.
    fn each_file(
        &self,
        mut action: impl FnMut(&Path) -> std::io::Result<()>,
    ) -> Result<(usize, u64), CacheError> {
        let fail = |path: &Path| {
            let path = path.to_owned();
            move |source| CacheError { path, source }
        };
        let entries = match std::fs::read_dir(&self.dir) {
            Ok(entries) => entries,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((0, 0)),
            Err(e) => return Err(fail(&self.dir)(e)),
        };
        let (mut files, mut bytes) = (0, 0);
        for entry in entries {
            let entry = entry.map_err(fail(&self.dir))?;
            let path = entry.path();
            let name = entry.file_name();
            let name = name.to_string_lossy();
            let ours = path.extension().is_some_and(|e| e == EXTENSION)
                || name == INDEX_FILE
                || (name.starts_with(".warpbench-") && name.ends_with(".tmp"));
            if !ours || !entry.file_type().map_err(fail(&path))?.is_file() {
                continue;
            }
            let size = entry.metadata().map_err(fail(&path))?.len();
            action(&path).map_err(fail(&path))?;
            if path.extension().is_some_and(|e| e == EXTENSION) {
                files += 1;
            }
            bytes += size;
        }
        Ok((files, bytes))
    }
}

/// XXH3-128 of the bytes of the file at `path`.
fn hash_file(path: &Path) -> std::io::Result<u128> {
    let mut file = std::fs::File::open(path)?;
    let mut hasher = Xxh3::new();
    let mut buffer = vec![0u8; 256 * 1024];
    loop {
        let read = file.read(&mut buffer)?;
        if read == 0 {
            break;
        }
        hasher.update(&buffer[..read]);
    }
    Ok(hasher.digest128())
}

/// The cache file of `session` under `key`.
fn encode<P: SamplePosition>(session: &CachedSession<P>, key: u128) -> Vec<u8> {
    let mut payload = Vec::new();
    let text = |out: &mut Vec<u8>, s: &str| {
        out.extend_from_slice(&(s.len() as u64).to_le_bytes());
        out.extend_from_slice(s.as_bytes());
    };
    let meta = &session.meta;
    text(&mut payload, &meta.subject);
    text(&mut payload, &meta.motion);
    text(&mut payload, &meta.viewing);
    payload.extend_from_slice(&meta.human_arm_m.to_le_bytes());
    payload.extend_from_slice(&meta.robot_arm_m.to_le_bytes());
    let a = &session.alignment;
    payload.extend_from_slice(&a.offset_samples.to_le_bytes());
    payload.extend_from_slice(&a.cost_m.to_le_bytes());
    payload.extend_from_slice(&(a.offsets_searched as u64).to_le_bytes());
    let points = |out: &mut Vec<u8>, points: &[P]| {
        out.extend_from_slice(&(points.len() as u64).to_le_bytes());
        for p in points {
            for i in 0..P::DIMS {
                out.extend_from_slice(&p.coord(i).to_le_bytes());
            }
        }
    };
    points(&mut payload, &session.robot_m);
    points(&mut payload, &session.human.positions_m);
    payload.extend(session.human.valid.iter().map(|&v| u8::from(v)));

    let mut out = Vec::with_capacity(HEADER_BYTES + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(P::DIMS as u32).to_le_bytes());
    out.extend_from_slice(&key.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&xxh3_64(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    out
}

/// Reads little-endian fields off a byte slice; every read is bounds-checked.
struct Fields<'a> {
    bytes: &'a [u8],
}

impl<'a> Fields<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], &'static str> {
        if self.bytes.len() < n {
            return Err("truncated payload");
        }
        let (head, rest) = self.bytes.split_at(n);
        self.bytes = rest;
        Ok(head)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N], &'static str> {
        let mut out = [0u8; N];
        out.copy_from_slice(self.take(N)?);
        Ok(out)
    }
    fn u64(&mut self) -> Result<u64, &'static str> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    fn f64(&mut self) -> Result<f64, &'static str> {
        Ok(f64::from_le_bytes(self.array()?))
    }
    fn len(&mut self, item_bytes: usize) -> Result<usize, &'static str> {
        let n = usize::try_from(self.u64()?).map_err(|_| "a length past memory")?;
        if n.checked_mul(item_bytes)
            .is_none_or(|b| b > self.bytes.len())
        {
            return Err("a length past the payload");
        }
        Ok(n)
    }
    fn text(&mut self) -> Result<String, &'static str> {
        let n = self.len(1)?;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|_| "text not UTF-8")
    }
    fn points<P: SamplePosition>(&mut self) -> Result<Vec<P>, &'static str> {
        let n = self.len(8 * P::DIMS)?;
        let mut coords = [0.0; 3];
        (0..n)
            .map(|_| {
                for c in coords.iter_mut().take(P::DIMS) {
                    *c = self.f64()?;
                }
                let p = P::from_coords(&coords);
                if p.is_finite() {
                    Ok(p)
                } else {
                    Err("a non-finite position")
                }
            })
            .collect()
    }
}

/// The session of a cache file, checked against `key` and `dims`.
fn decode<P: SamplePosition>(
    bytes: &[u8],
    key: u128,
    dims: usize,
) -> Result<CachedSession<P>, &'static str> {
    if bytes.len() < HEADER_BYTES || &bytes[..8] != MAGIC {
        return Err("not a warpbench cache file");
    }
    let mut header = Fields {
        bytes: &bytes[8..HEADER_BYTES],
    };
    if u32::from_le_bytes(header.array()?) != FORMAT_VERSION {
        return Err("another format version");
    }
    if u32::from_le_bytes(header.array()?) as usize != dims {
        return Err("another dimension");
    }
    if u128::from_le_bytes(header.array()?) != key {
        return Err("another session's entry");
    }
    let payload = &bytes[HEADER_BYTES..];
    if header.u64()? != payload.len() as u64 {
        return Err("truncated or extended");
    }
    if header.u64()? != xxh3_64(payload) {
        return Err("its payload does not match its hash");
    }
    let mut fields = Fields { bytes: payload };
    let meta = SessionMeta {
        subject: fields.text()?,
        motion: fields.text()?,
        viewing: fields.text()?,
        human_arm_m: fields.f64()?,
        robot_arm_m: fields.f64()?,
    };
    let alignment = Alignment {
        offset_samples: i64::from_le_bytes(fields.array()?),
        cost_m: fields.f64()?,
        offsets_searched: usize::try_from(fields.u64()?).map_err(|_| "a count past memory")?,
    };
    let robot_m: Vec<P> = fields.points()?;
    let positions_m: Vec<P> = fields.points()?;
    let valid = fields
        .take(positions_m.len())?
        .iter()
        .map(|&b| match b {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err("a validity flag neither 0 nor 1"),
        })
        .collect::<Result<Vec<bool>, _>>()?;
    if !fields.bytes.is_empty() {
        return Err("bytes after the payload");
    }
    Ok(CachedSession {
        meta,
        alignment,
        robot_m: robot_m.into(),
        human: Arc::new(HumanGrid { positions_m, valid }),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::Point3;

    fn session() -> CachedSession<Point3> {
        let point = |i: usize| Point3::new(i as f64 * 0.01, -0.2, 0.3 + i as f64 * 1e-3);
        CachedSession {
            meta: SessionMeta {
                subject: "07".into(),
                motion: "m3".into(),
                viewing: "v2".into(),
                human_arm_m: 0.61,
                robot_arm_m: 0.82,
            },
            alignment: Alignment {
                offset_samples: -42,
                cost_m: 0.0031,
                offsets_searched: 977,
            },
            robot_m: (0..9).map(point).collect::<Vec<_>>().into(),
            human: Arc::new(HumanGrid {
                positions_m: (0..7).map(point).collect(),
                valid: vec![true, true, false, true, true, true, false],
            }),
        }
    }

    #[test]
    fn a_cache_file_decodes_to_what_was_encoded_and_no_prefix_of_it_does() {
        let bytes = encode(&session(), 7);
        assert_eq!(decode::<Point3>(&bytes, 7, 3), Ok(session()));
        for len in 0..bytes.len() {
            assert!(decode::<Point3>(&bytes[..len], 7, 3).is_err(), "{len}");
        }
        assert_eq!(
            decode::<Point3>(&bytes, 8, 3),
            Err("another session's entry")
        );
        assert_eq!(decode::<Point3>(&bytes, 7, 2), Err("another dimension"));
        // Every single-bit flip is caught (the header's fields, or the payload's hash).
        for i in 0..bytes.len() {
            let mut flipped = bytes.clone();
            flipped[i] ^= 0x04;
            assert!(decode::<Point3>(&flipped, 7, 3).is_err(), "byte {i}");
        }
    }
}
