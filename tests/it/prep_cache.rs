//! The pre-processed cache: a study loaded through it is the study loaded
//! without it, bit for bit; a changed session, other options, a truncated,
//! foreign or corrupt cache file are each detected and rebuilt; two
//! processes filling one cache at once leave it whole; `cache --clear`
//! empties it.

use std::path::{Path, PathBuf};

use warpbench::io::prep_cache::{CacheUse, PrepCache};
use warpbench::io::study_folder::{LoadOptions, Loaded, load_study};
use warpbench::prep::PrepOptions;
use warpbench::progress::NoProgress;

use crate::support::{arg, stderr, two_subject_study, warpbench};

fn load(dir: &Path, cache: Option<&Path>, prep: PrepOptions) -> Loaded {
    let options = LoadOptions {
        prep,
        skip_bad: false,
        cache: cache.map(PrepCache::in_dir),
    };
    load_study(dir, &options, &NoProgress).expect("the study loads")
}

/// Hits, misses and rebuilt entries of a load.
fn served(loaded: &Loaded) -> (usize, usize, usize) {
    (loaded.cache.hits, loaded.cache.misses, loaded.cache.rebuilt)
}

/// The cache files, sorted.
fn cache_files(cache: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(cache)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "prep"))
        .collect();
    files.sort();
    files
}

#[test]
fn a_cached_study_is_the_study_read_anew_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let (study, cache) = (dir.path().join("study"), dir.path().join("cache"));
    two_subject_study(&study);
    let fresh = load(&study, None, PrepOptions::default());
    assert_eq!(fresh.cache, CacheUse::default());
    let first = load(&study, Some(&cache), PrepOptions::default());
    assert_eq!(served(&first), (0, 4, 0));
    assert_eq!(cache_files(&cache).len(), 4);
    let second = load(&study, Some(&cache), PrepOptions::default());
    assert_eq!(served(&second), (4, 0, 0));
    // Everything a recording holds: metadata, alignment, both 120 Hz streams, the pairs.
    assert_eq!(first.study, fresh.study);
    assert_eq!(second.study, fresh.study);

    // Other trims share the entries (the trims come after the cache) …
    let trims = PrepOptions::with_trims(10.0, 1.0);
    let retrimmed = load(&study, Some(&cache), trims);
    assert_eq!(served(&retrimmed), (4, 0, 0));
    assert_eq!(retrimmed.study, load(&study, None, trims).study);
    // … another alignment overlap does not.
    let overlap = PrepOptions {
        min_overlap: 0.8,
        ..PrepOptions::default()
    };
    assert_eq!(served(&load(&study, Some(&cache), overlap)), (0, 4, 0));
    assert_eq!(cache_files(&cache).len(), 8);
}

#[test]
fn the_command_line_prints_the_same_numbers_with_and_without_the_cache() {
    let dir = tempfile::tempdir().unwrap();
    let (study, cache) = (dir.path().join("study"), dir.path().join("cache"));
    two_subject_study(&study);
    let validate = |flags: &[&str]| {
        let mut args = vec!["validate", "--json", "--timings", "--study", arg(&study)];
        args.extend_from_slice(flags);
        let out = warpbench(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        let note = stderr(&out);
        (out.stdout, note)
    };
    let (uncached, note) = validate(&["--no-cache"]);
    assert!(!note.contains("pre-processed cache"), "{note}");
    let (filling, note) = validate(&["--cache-dir", arg(&cache)]);
    assert!(note.contains("0 of 4 session(s) from the cache"), "{note}");
    let (cached, note) = validate(&["--cache-dir", arg(&cache)]);
    assert!(note.contains("4 of 4 session(s) from the cache"), "{note}");
    assert_eq!(filling, uncached);
    assert_eq!(cached, uncached);

    let out = warpbench(["cache", "--cache-dir", arg(&cache)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(text.contains("4 pre-processed session(s)"), "{text}");
    let out = warpbench(["cache", "--clear", "--cache-dir", arg(&cache)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(text.contains("4 file(s)"), "{text}");
    assert!(cache_files(&cache).is_empty());
    let (_, note) = validate(&["--cache-dir", arg(&cache)]);
    assert!(note.contains("0 of 4 session(s) from the cache"), "{note}");
}

#[test]
fn a_session_with_one_byte_changed_is_read_again() {
    let dir = tempfile::tempdir().unwrap();
    let (study, cache) = (dir.path().join("study"), dir.path().join("cache"));
    two_subject_study(&study);
    let before = load(&study, Some(&cache), PrepOptions::default());
    // One digit of s02_m5_v1's human arm length (its metadata, outside the
    // compressed chunks): the session still reads, and says another length.
    let recording = &before.study.subjects[1].recordings[1];
    assert_eq!(recording.name, "s02_m5_v1");
    let path = study.join("s02_m5_v1.mcap");
    std::fs::write(
        &path,
        arm_length_digit_changed(&path, recording.meta.human_arm_m),
    )
    .unwrap();
    let after = load(&study, Some(&cache), PrepOptions::default());
    assert_eq!(served(&after), (3, 1, 0));
    read_again_with_another_arm(&study, &after, (1, 1), recording.meta.human_arm_m);
}

/// The bytes of the session at `path` with the last digit of its human arm
/// length (its metadata, outside the compressed chunks) changed: the
/// session still reads, and says another length.
fn arm_length_digit_changed(path: &Path, arm_m: f64) -> Vec<u8> {
    let mut bytes = std::fs::read(path).unwrap();
    let value = arm_m.to_string();
    let at = bytes
        .windows(value.len())
        .position(|w| w == value.as_bytes())
        .expect("the arm length in the file");
    let last = at + value.len() - 1;
    bytes[last] = if bytes[last] == b'1' { b'2' } else { b'1' };
    bytes
}

/// The recording `(s, r)` of `after` says another arm length than
/// `before_m`, and `after` is the study read without the cache.
fn read_again_with_another_arm(
    study: &Path,
    after: &Loaded,
    (s, r): (usize, usize),
    before_m: f64,
) {
    let changed = &after.study.subjects[s].recordings[r];
    assert_ne!(changed.meta.human_arm_m, before_m);
    assert_eq!(after.study, load(study, None, PrepOptions::default()).study);
}

#[test]
fn truncated_foreign_or_corrupt_cache_files_are_rebuilt_never_trusted() {
    let dir = tempfile::tempdir().unwrap();
    let (study, cache) = (dir.path().join("study"), dir.path().join("cache"));
    two_subject_study(&study);
    let fresh = load(&study, None, PrepOptions::default()).study;
    load(&study, Some(&cache), PrepOptions::default());
    let files = cache_files(&cache);
    let whole = std::fs::read(&files[0]).unwrap();

    let damages: Vec<(&str, Vec<u8>)> = vec![
        ("truncated", whole[..whole.len() / 2].to_vec()),
        ("empty", Vec::new()),
        ("a header only", whole[..48].to_vec()),
        ("foreign", b"PK\x03\x04 not a cache file at all".repeat(40)),
        ("one payload bit flipped", {
            let mut b = whole.clone();
            let i = b.len() - 100;
            b[i] ^= 0x10;
            b
        }),
        ("another entry's file", std::fs::read(&files[1]).unwrap()),
    ];
    for (what, damaged) in damages {
        std::fs::write(&files[0], &damaged).unwrap();
        let loaded = load(&study, Some(&cache), PrepOptions::default());
        assert_eq!(served(&loaded), (3, 1, 1), "{what}");
        assert_eq!(loaded.study, fresh, "{what}");
        // Rebuilt: the file is whole again.
        assert_eq!(std::fs::read(&files[0]).unwrap(), whole, "{what}");
    }
}

#[test]
fn two_processes_filling_one_cache_at_once_leave_it_whole() {
    let dir = tempfile::tempdir().unwrap();
    let (study, cache) = (dir.path().join("study"), dir.path().join("cache"));
    two_subject_study(&study);
    let spawn = || {
        crate::support::warpbench_command()
            .args(["validate", "--json", "--study", arg(&study)])
            .args(["--cache-dir", arg(&cache)])
            .output()
            .expect("binary runs")
    };
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(spawn);
        let b = s.spawn(spawn);
        (a.join().unwrap(), b.join().unwrap())
    });
    assert!(a.status.success(), "{}", stderr(&a));
    assert!(b.status.success(), "{}", stderr(&b));
    assert_eq!(a.stdout, b.stdout);
    // Every entry decodes (no temporary file left behind), and the numbers are the same.
    let leftovers: Vec<_> = std::fs::read_dir(&cache)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| !n.to_string_lossy().ends_with(".prep") && n != "index.json")
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let loaded = load(&study, Some(&cache), PrepOptions::default());
    assert_eq!(served(&loaded), (4, 0, 0));
    let c = spawn();
    assert_eq!(c.stdout, a.stdout);
}

/// Sets the modification time of every session under `dir` to `ago` in the
/// past, as `touch -d` would: old enough for the index to trust.
fn age_sessions(dir: &Path, ago: std::time::Duration) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "mcap") {
            set_mtime(&path, std::time::SystemTime::now() - ago);
        }
    }
}

fn set_mtime(path: &Path, when: std::time::SystemTime) {
    let file = std::fs::File::options().write(true).open(path).unwrap();
    file.set_modified(when).unwrap();
}

fn load_bounded(dir: &Path, cache: &Path, max_bytes: u64) -> Loaded {
    let options = LoadOptions {
        prep: PrepOptions::default(),
        skip_bad: false,
        cache: Some(PrepCache::in_dir(cache).with_max_bytes(max_bytes)),
    };
    load_study(dir, &options, &NoProgress).expect("the study loads")
}

const MINUTE: std::time::Duration = std::time::Duration::from_secs(60);

#[test]
fn a_study_whose_files_are_unchanged_is_served_without_reading_a_session_file() {
    let dir = tempfile::tempdir().unwrap();
    let (study, cache) = (dir.path().join("study"), dir.path().join("cache"));
    two_subject_study(&study);
    // Just written: within the timestamp granularity, so hashed on each use.
    let first = load(&study, Some(&cache), PrepOptions::default());
    assert_eq!((served(&first), first.cache.hashed), ((0, 4, 0), 4));
    let racy = load(&study, Some(&cache), PrepOptions::default());
    assert_eq!((served(&racy), racy.cache.hashed), ((4, 0, 0), 4));
    // Old files: hashed once more (their times changed), then keyed by metadata.
    age_sessions(&study, MINUTE);
    let rehashed = load(&study, Some(&cache), PrepOptions::default());
    assert_eq!((served(&rehashed), rehashed.cache.hashed), ((4, 0, 0), 4));
    let from_metadata = load(&study, Some(&cache), PrepOptions::default());
    assert_eq!(
        (served(&from_metadata), from_metadata.cache.hashed),
        ((4, 0, 0), 0)
    );
    assert_eq!(
        from_metadata.study,
        load(&study, None, PrepOptions::default()).study
    );

    // The whole process says so with --timings.
    let out = warpbench([
        "validate",
        "--timings",
        "--study",
        arg(&study),
        "--cache-dir",
        arg(&cache),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let note = stderr(&out);
    assert!(
        note.contains(
            "4 of 4 session(s) from the cache (0 rebuilt as untrusted); 0 session file(s) read"
        ),
        "{note}"
    );
}

#[test]
fn a_file_rewritten_in_place_in_the_same_second_with_the_same_size_is_detected() {
    let dir = tempfile::tempdir().unwrap();
    let (study, cache) = (dir.path().join("study"), dir.path().join("cache"));
    two_subject_study(&study);
    age_sessions(&study, MINUTE);
    let before = load(&study, Some(&cache), PrepOptions::default());
    let path = study.join("s01_m1_v1.mcap");
    let old_mtime = std::fs::metadata(&path).unwrap().modified().unwrap();
    let recording = &before.study.subjects[0].recordings[0];
    assert_eq!(recording.name, "s01_m1_v1");
    // Rewrite in place (same inode, same size), one digit of the arm length
    // changed, and put the modification time back to the old one, as a
    // coarse clock would leave it. (Only the change time, which no user
    // call sets, still moves: the racy rule's own case, an unchanged change
    // time too, is the unit test of `cache_index`.)
    let bytes = arm_length_digit_changed(&path, recording.meta.human_arm_m);
    let inode = std::fs::metadata(&path).unwrap();
    {
        use std::io::Write;
        let mut file = std::fs::File::options().write(true).open(&path).unwrap();
        file.write_all(&bytes).unwrap();
    }
    set_mtime(&path, old_mtime);
    let after_meta = std::fs::metadata(&path).unwrap();
    assert_eq!(after_meta.len(), inode.len());
    assert_eq!(after_meta.modified().unwrap(), old_mtime);
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        assert_eq!(after_meta.ino(), inode.ino(), "rewritten in place");
    }
    let after = load(&study, Some(&cache), PrepOptions::default());
    assert_eq!((served(&after), after.cache.hashed), ((3, 1, 0), 1));
    read_again_with_another_arm(&study, &after, (0, 0), recording.meta.human_arm_m);
}

#[test]
fn a_touched_unchanged_file_is_hashed_once_then_served_from_metadata_again() {
    let dir = tempfile::tempdir().unwrap();
    let (study, cache) = (dir.path().join("study"), dir.path().join("cache"));
    two_subject_study(&study);
    age_sessions(&study, 2 * MINUTE);
    load(&study, Some(&cache), PrepOptions::default());
    assert_eq!(
        load(&study, Some(&cache), PrepOptions::default())
            .cache
            .hashed,
        0
    );
    set_mtime(
        &study.join("s02_m5_v1.mcap"),
        std::time::SystemTime::now() - MINUTE,
    );
    let touched = load(&study, Some(&cache), PrepOptions::default());
    // Hashed again, the same bytes: the same entry, a hit.
    assert_eq!((served(&touched), touched.cache.hashed), ((4, 0, 0), 1));
    let again = load(&study, Some(&cache), PrepOptions::default());
    assert_eq!((served(&again), again.cache.hashed), ((4, 0, 0), 0));
}

#[test]
fn a_copied_study_shares_the_entries_through_the_content_hash() {
    let dir = tempfile::tempdir().unwrap();
    let (study, copy, cache) = (
        dir.path().join("study"),
        dir.path().join("copy"),
        dir.path().join("cache"),
    );
    two_subject_study(&study);
    load(&study, Some(&cache), PrepOptions::default());
    std::fs::create_dir(&copy).unwrap();
    for entry in std::fs::read_dir(&study).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, copy.join(path.file_name().unwrap())).unwrap();
    }
    let copied = load(&copy, Some(&cache), PrepOptions::default());
    // New files to the index (hashed), the same bytes (hits), no new entry.
    assert_eq!((served(&copied), copied.cache.hashed), ((4, 0, 0), 4));
    assert_eq!(cache_files(&cache).len(), 4);
    assert_eq!(
        copied.study,
        load(&study, None, PrepOptions::default()).study
    );
}

#[test]
fn the_cache_keeps_within_its_bound_deleting_the_least_recently_used() {
    let dir = tempfile::tempdir().unwrap();
    let (all, cache) = (dir.path().join("all"), dir.path().join("cache"));
    two_subject_study(&all);
    // Two studies of two sessions each: subject 1's and subject 2's.
    let (first, second) = (dir.path().join("first"), dir.path().join("second"));
    for (folder, subject) in [(&first, "s01"), (&second, "s02")] {
        std::fs::create_dir(folder).unwrap();
        for motion in ["m1", "m5"] {
            let name = format!("{subject}_{motion}_v1.mcap");
            std::fs::rename(all.join(&name), folder.join(&name)).unwrap();
        }
    }
    let unbounded = u64::MAX;
    let size = |files: &[PathBuf]| -> u64 {
        files
            .iter()
            .map(|f| std::fs::metadata(f).unwrap().len())
            .sum()
    };
    load_bounded(&first, &cache, unbounded);
    let first_files = cache_files(&cache);
    assert_eq!(first_files.len(), 2);
    let all_four = {
        load_bounded(&second, &cache, unbounded);
        size(&cache_files(&cache))
    };
    // The first study used again: the second's entries are now the least
    // recently used.
    assert_eq!(served(&load_bounded(&first, &cache, unbounded)), (2, 0, 0));
    // One of the first study's entries lost, and stored again under a bound
    // one byte short of all four: one entry must go, a second study's.
    std::fs::remove_file(&first_files[0]).unwrap();
    let bound = all_four - 1;
    let refilled = load_bounded(&first, &cache, bound);
    assert_eq!(served(&refilled), (1, 1, 0));
    let left = cache_files(&cache);
    assert!(size(&left) <= bound, "{} > {bound}", size(&left));
    assert_eq!(left.len(), 3);
    assert!(first_files.iter().all(|f| left.contains(f)), "{left:?}");
    assert_eq!(served(&load_bounded(&second, &cache, unbounded)), (1, 1, 0));
}

#[test]
fn an_unwritable_cache_folder_gives_one_warning_and_the_work_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("study");
    two_subject_study(&study);
    // A cache folder under a plain file cannot be created, even by root.
    let blocker = dir.path().join("not-a-folder");
    std::fs::write(&blocker, b"a file").unwrap();
    let cache = blocker.join("cache");
    let out = warpbench([
        "validate",
        "--json",
        "--study",
        arg(&study),
        "--cache-dir",
        arg(&cache),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let note = stderr(&out);
    let warnings: Vec<&str> = note.lines().filter(|l| l.contains("warning")).collect();
    assert_eq!(warnings.len(), 1, "{note}");
    assert!(
        warnings[0].starts_with("warning: the pre-processed cache")
            && warnings[0].contains(&cache.display().to_string())
            && warnings[0].contains("cannot be written"),
        "{note}"
    );
    let uncached = warpbench(["validate", "--json", "--study", arg(&study), "--no-cache"]);
    assert_eq!(out.stdout, uncached.stdout);
}

#[test]
fn the_cache_command_shows_entries_size_and_hits_and_shrinks_to_a_bound() {
    let dir = tempfile::tempdir().unwrap();
    let (study, cache) = (dir.path().join("study"), dir.path().join("cache"));
    two_subject_study(&study);
    load(&study, Some(&cache), PrepOptions::default());
    load(&study, Some(&cache), PrepOptions::default());
    load(&study, Some(&cache), PrepOptions::default());
    let bytes: u64 = cache_files(&cache)
        .iter()
        .map(|f| std::fs::metadata(f).unwrap().len())
        .sum();
    let out = warpbench(["cache", "--cache-dir", arg(&cache)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let size = format!("{:.1} MiB", bytes as f64 / f64::from(1 << 20));
    assert!(
        text.contains(&format!("4 pre-processed session(s), {size}, 8 hit(s)")),
        "{text}"
    );
    assert!(text.contains("4 session file(s) indexed"), "{text}");

    let out = warpbench(["cache", "--cache-dir", arg(&cache), "--cache-max-mb", "0"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        text.contains("4 least recently used session(s) deleted to fit 0 MiB"),
        "{text}"
    );
    assert!(
        text.contains("0 pre-processed session(s), 0.0 MiB, 0 hit(s)"),
        "{text}"
    );
    assert!(cache_files(&cache).is_empty());
}
