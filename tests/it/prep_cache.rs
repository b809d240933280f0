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

fn used(hits: usize, misses: usize, rebuilt: usize) -> CacheUse {
    CacheUse {
        hits,
        misses,
        rebuilt,
    }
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
    assert_eq!(first.cache, used(0, 4, 0));
    assert_eq!(cache_files(&cache).len(), 4);
    let second = load(&study, Some(&cache), PrepOptions::default());
    assert_eq!(second.cache, used(4, 0, 0));
    // Everything a recording holds: metadata, alignment, both 120 Hz streams, the pairs.
    assert_eq!(first.study, fresh.study);
    assert_eq!(second.study, fresh.study);

    // Other trims share the entries (the trims come after the cache) …
    let trims = PrepOptions::with_trims(10.0, 1.0);
    let retrimmed = load(&study, Some(&cache), trims);
    assert_eq!(retrimmed.cache, used(4, 0, 0));
    assert_eq!(retrimmed.study, load(&study, None, trims).study);
    // … another alignment overlap does not.
    let overlap = PrepOptions {
        min_overlap: 0.8,
        ..PrepOptions::default()
    };
    assert_eq!(load(&study, Some(&cache), overlap).cache, used(0, 4, 0));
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
    let mut bytes = std::fs::read(&path).unwrap();
    let value = recording.meta.human_arm_m.to_string();
    let at = bytes
        .windows(value.len())
        .position(|w| w == value.as_bytes())
        .expect("the arm length in the file");
    let last = at + value.len() - 1;
    bytes[last] = if bytes[last] == b'1' { b'2' } else { b'1' };
    std::fs::write(&path, &bytes).unwrap();

    let after = load(&study, Some(&cache), PrepOptions::default());
    assert_eq!(after.cache, used(3, 1, 0));
    let changed = &after.study.subjects[1].recordings[1];
    assert_ne!(changed.meta.human_arm_m, recording.meta.human_arm_m);
    assert_eq!(
        after.study,
        load(&study, None, PrepOptions::default()).study
    );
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
        assert_eq!(loaded.cache, used(3, 1, 1), "{what}");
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
        .filter(|n| !n.to_string_lossy().ends_with(".prep"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let loaded = load(&study, Some(&cache), PrepOptions::default());
    assert_eq!(loaded.cache, used(4, 0, 0));
    let c = spawn();
    assert_eq!(c.stdout, a.stdout);
}
