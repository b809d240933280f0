//! A session of 1 GB: a real recording's hand topics
//! beside 1 GiB of camera frames, as a ROS 2 bag with a camera holds them.
//! The reader streams it (its peak memory is measured, in the reader and in
//! a whole `inspect`), gives the same session as the file without the
//! frames, and the window's worker loads it, reports the file when it is
//! overwritten with garbage while being loaded, answers when the whole
//! folder is deleted mid-load, and keeps working.

use std::collections::BTreeMap;
use std::io::{BufWriter, Read as _};
use std::path::Path;
use std::process::Stdio;
use std::time::Instant;

use warpbench::io::mcap::read_session;

use crate::alloc_probe::allocations;
use crate::support::{arg, two_subject_study};

/// One camera frame, bytes (a 512 × 512 RGBA image; content irrelevant).
const FRAME_BYTES: usize = 1 << 20;
/// Frames in the big session: 1 GiB of them.
const FRAMES: usize = 1024;

/// `original` re-written to `big` with `FRAMES` frames on `/camera/image_raw`
/// interleaved with its messages (uncompressed 8 MiB chunks, as rosbag2
/// writes with compression off), and its `warpbench` metadata.
fn write_big_session(original: &Path, big: &Path) {
    let bytes = std::fs::read(original).unwrap();
    let metadata = mcap::read::LinearReader::new(&bytes)
        .unwrap()
        .find_map(|record| match record.unwrap() {
            mcap::records::Record::Metadata(m) if m.name == "warpbench" => Some(m),
            _ => None,
        })
        .expect("the simulated session has its metadata");
    let messages: Vec<mcap::Message> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .collect();
    let file = BufWriter::new(std::fs::File::create(big).unwrap());
    let mut writer = mcap::WriteOptions::new()
        .profile("ros2")
        .compression(None)
        .chunk_size(Some(8 << 20))
        .create(file)
        .unwrap();
    let schema = writer
        .add_schema("sensor_msgs/msg/Image", "ros2msg", b"uint8[] data\n")
        .unwrap();
    let camera = writer
        .add_channel(schema, "/camera/image_raw", "cdr", &BTreeMap::new())
        .unwrap();
    let mut channels = BTreeMap::new();
    let frame: Vec<u8> = (0..FRAME_BYTES).map(|i| (i % 251) as u8).collect();
    for i in 0..FRAMES {
        let time = i as u64 * 33_333_333;
        let header = mcap::records::MessageHeader {
            channel_id: camera,
            sequence: i as u32,
            log_time: time,
            publish_time: time,
        };
        writer.write_to_known_channel(&header, &frame).unwrap();
        let batch = i * messages.len() / FRAMES..(i + 1) * messages.len() / FRAMES;
        for message in &messages[batch] {
            let channel_id = *channels
                .entry(message.channel.topic.clone())
                .or_insert_with(|| {
                    let schema = message.channel.schema.as_ref().unwrap();
                    let schema_id = writer
                        .add_schema(&schema.name, &schema.encoding, &schema.data)
                        .unwrap();
                    writer
                        .add_channel(
                            schema_id,
                            &message.channel.topic,
                            &message.channel.message_encoding,
                            &message.channel.metadata,
                        )
                        .unwrap()
                });
            let header = mcap::records::MessageHeader {
                channel_id,
                sequence: message.sequence,
                log_time: message.log_time,
                publish_time: message.publish_time,
            };
            writer
                .write_to_known_channel(&header, &message.data)
                .unwrap();
        }
    }
    writer.write_metadata(&metadata).unwrap();
    writer.finish().unwrap();
}

/// Runs `warpbench args` and returns its stdout and its peak resident
/// memory, bytes (`ru_maxrss` of this child alone, from `wait4`).
fn peak_rss_of(args: &[&str]) -> (String, u64) {
    #[allow(
        clippy::zombie_processes,
        reason = "reaped by wait4 below, which also gives its rusage"
    )]
    let mut child = crate::support::warpbench_command()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let mut stderr = child.stderr.take().unwrap();
    let out = std::thread::spawn(move || {
        let mut text = String::new();
        stdout.read_to_string(&mut text).unwrap();
        text
    });
    let err = std::thread::spawn(move || {
        let mut text = String::new();
        stderr.read_to_string(&mut text).unwrap();
        text
    });
    let mut status = 0;
    // SAFETY: an all-zero rusage is a valid value for wait4 to fill in.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: the pid is our own child, not yet waited for; the pointers
    // are to live locals.
    let waited = unsafe { libc::wait4(child.id() as i32, &mut status, 0, &mut usage) };
    assert_eq!(waited, child.id() as i32);
    let (out, err) = (out.join().unwrap(), err.join().unwrap());
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "warpbench {args:?}: {err}"
    );
    // Linux reports ru_maxrss in KiB.
    (out, usage.ru_maxrss as u64 * 1024)
}

#[test]
#[ignore = "heavy: writes and streams a 1 GiB session"]
fn a_one_gigabyte_session_is_streamed_and_faults_mid_load_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    two_subject_study(dir.path());
    let original = dir.path().join("s01_m1_v1.mcap");
    let small = dir.path().join("small-copy.mcap.orig");
    std::fs::copy(&original, &small).unwrap();
    let study = arg(dir.path()).to_owned();
    let inspect = ["inspect", "--study", &study, "--json"];
    let (inspected_small, rss_small) = peak_rss_of(&inspect);

    let start = Instant::now();
    write_big_session(&small, &original);
    let size = std::fs::metadata(&original).unwrap().len();
    assert!(size >= 1_000_000_000, "{size} bytes");
    eprintln!("wrote a {size}-byte session in {:.2?}", start.elapsed());

    // The reader: the same session as without the frames, in a fraction
    // of the file's size.
    let start = Instant::now();
    let (big, counted) = allocations(|| read_session(&original).unwrap());
    let read_time = start.elapsed();
    let expected = read_session(&small).unwrap();
    assert_eq!(big.human, expected.human);
    assert_eq!(big.robot, expected.robot);
    assert_eq!(big.meta, expected.meta);
    let (_, counted_small) = allocations(|| read_session(&small).unwrap());
    eprintln!(
        "read in {read_time:.2?}: peak {} B live on the reading thread \
         (largest allocation {} B); the file without its frames: peak {} B",
        counted.peak_live, counted.largest, counted_small.peak_live
    );
    assert!(
        counted.peak_live < counted_small.peak_live + (32 << 20),
        "the reader held {} B for a {size}-byte file",
        counted.peak_live
    );

    // The whole process: `inspect` prints the same rows, and its peak
    // resident memory grows by far less than the file.
    let (inspected_big, rss_big) = peak_rss_of(&inspect);
    assert_eq!(inspected_big, inspected_small);
    eprintln!("inspect: peak RSS {rss_big} B with the 1 GB session, {rss_small} B without");
    assert!(
        rss_big < rss_small + (128 << 20),
        "inspect peaked at {rss_big} B against {rss_small} B"
    );
    #[cfg(feature = "gui")]
    window_worker_under_a_big_session(dir.path(), &original, &small);
}

/// Waits until this process holds open a file whose path `wanted` accepts
/// (a reader is under way), as `/proc/self/fd` shows; false after `limit`.
#[cfg(feature = "gui")]
fn wait_until_open(wanted: impl Fn(&Path) -> bool, limit: std::time::Duration) -> bool {
    let start = Instant::now();
    while start.elapsed() < limit {
        let open = std::fs::read_dir("/proc/self/fd")
            .into_iter()
            .flatten()
            .flatten()
            .filter_map(|fd| std::fs::read_link(fd.path()).ok());
        if open.into_iter().any(|target| wanted(&target)) {
            return true;
        }
        std::thread::yield_now();
    }
    false
}

/// The window's worker loads the folder with the big session, refits;
/// then, the session overwritten with garbage while a reload reads it,
/// reports that file, keeps the others, and refits again; then, the big
/// session back (from `small`) and the folder deleted while a reload reads
/// it, answers for every recording, and says the folder is gone on the next.
#[cfg(feature = "gui")]
fn window_worker_under_a_big_session(folder: &Path, big: &Path, small: &Path) {
    use std::time::Duration;
    use warpbench::gui::settings::{Dims, StudySource};
    use warpbench::live::dims::AnyStudy;
    use warpbench::live::refit::RefitRequest;
    use warpbench::live::worker::{Job, LoadFailure, Outcome, Worker};

    const WAIT: Duration = Duration::from_secs(120);
    let worker = Worker::spawn(|| {}).unwrap();
    let load = || {
        worker.send(Job::Load(
            StudySource::Folder(folder.to_owned()),
            Dims::Planar,
            warpbench::prep::PrepOptions::default(),
        ))
    };
    let loaded = |worker: &Worker| match worker.outcomes.recv_timeout(WAIT).unwrap() {
        Outcome::Loaded {
            study: AnyStudy::Planar(study),
            skipped,
            ..
        } => (study, skipped),
        Outcome::LoadFailed { error, .. } => panic!("load failed: {error}"),
        _ => panic!("the load answers first"),
    };
    let refits = |worker: &Worker, study: &warpbench::study::Study, generation| {
        let subject = &study.subjects[0];
        // Test 4 (other subjects): s01 keeps one recording after the overwrite.
        let request = RefitRequest {
            test: warpbench::eval::Test::OtherSubjects,
            ..RefitRequest::opening(&subject.id, &subject.recordings[0].name, Dims::Planar)
        };
        worker.send(Job::Refit {
            generation,
            request,
        });
        // The refit, every subject's warps, then the validation (the worker's three stages).
        match worker.outcomes.recv_timeout(WAIT).unwrap() {
            Outcome::Refit { result, .. } => assert!(result.is_ok(), "{:?}", result.err()),
            _ => panic!("the refit answers"),
        }
        match worker.outcomes.recv_timeout(WAIT).unwrap() {
            Outcome::StudyWarps { result, .. } => assert!(result.is_ok(), "{:?}", result.err()),
            _ => panic!("every subject's warps follow"),
        }
        match worker.outcomes.recv_timeout(WAIT).unwrap() {
            Outcome::Validation { result, .. } => result,
            _ => panic!("the validation follows"),
        }
    };

    load();
    let (study, skipped) = loaded(&worker);
    assert!(skipped.is_empty(), "{skipped:?}");
    assert_eq!((study.subjects.len(), study.recordings().count()), (2, 4));
    let full = refits(&worker, &study, 1).expect("the full study validates");
    assert!(full.skipped.is_empty(), "{:?}", full.skipped);

    // Overwritten in place (truncated, then garbage) as the reload reads
    // it: once the loader has it open, of the 0.2 s its read takes (what
    // the error says depends on where the read was: see the report line).
    load();
    let big_real = std::fs::canonicalize(big).unwrap();
    assert!(
        wait_until_open(|p| p == big_real, WAIT),
        "the reload opens the big session"
    );
    std::fs::write(
        big,
        b"garbage: the recorder crashed and a script wrote over it",
    )
    .unwrap();
    let (study, skipped) = loaded(&worker);
    assert_eq!(skipped.len(), 1, "{skipped:?}");
    assert!(
        skipped[0].contains(&big.display().to_string()),
        "{}",
        skipped[0]
    );
    eprintln!("the session overwritten mid-load: {}", skipped[0]);
    assert_eq!((study.subjects.len(), study.recordings().count()), (2, 3));
    // The refit runs; the validation leaves subject 01 out of test 3 and says why.
    let validation = refits(&worker, &study, 2).expect("validated as far as it goes");
    let test3 = validation
        .test(warpbench::eval::Test::OtherRecordings)
        .unwrap();
    assert_eq!(test3.mean_error_m.keys().collect::<Vec<_>>(), ["02"]);
    let skipped = &validation.skipped[0];
    assert_eq!(
        (skipped.test.number(), skipped.subject.as_deref()),
        (3, Some("01"))
    );
    assert!(
        skipped.reason.contains("subject 01 has one recording"),
        "{skipped:?}"
    );

    // The folder deleted once a reload has a session of it open: what was
    // open reads to the end (the files live on until closed), the rest is
    // reported; either way every recording is accounted for, or the load
    // names the folder.
    write_big_session(small, big);
    load();
    let folder_real = std::fs::canonicalize(folder).unwrap();
    assert!(
        wait_until_open(|p| p.starts_with(&folder_real), WAIT),
        "the reload opens a session"
    );
    std::fs::remove_dir_all(folder).unwrap();
    let shown = folder.display().to_string();
    match worker.outcomes.recv_timeout(WAIT).unwrap() {
        Outcome::Loaded {
            study: AnyStudy::Planar(study),
            skipped,
            ..
        } => {
            assert_eq!(study.recordings().count() + skipped.len(), 4, "{skipped:?}");
            assert!(
                skipped.iter().all(|line| line.contains(&shown)),
                "{skipped:?}"
            );
            eprintln!(
                "the folder deleted mid-load: {} recordings read, {} reported",
                study.recordings().count(),
                skipped.len()
            );
        }
        Outcome::LoadFailed {
            error: error @ LoadFailure::Folder { .. },
            ..
        } => {
            assert!(error.to_string().contains(&shown), "{error}");
            eprintln!("the folder deleted mid-load: {error}");
        }
        _ => panic!("the load answers"),
    }
    load();
    match worker.outcomes.recv_timeout(WAIT).unwrap() {
        Outcome::LoadFailed {
            error: error @ LoadFailure::Folder { .. },
            ..
        } => assert!(error.to_string().contains(&shown), "{error}"),
        _ => panic!("a reload of a deleted folder fails"),
    }
}
