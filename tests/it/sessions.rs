//! Sessions: MCAP interop with the Python ROS 2 tools, pre-processing
//! against a plain numpy implementation, the simulator, and bad input.

use std::path::{Path, PathBuf};
use std::process::Command;
use warpbench::fit::Point;

use warpbench::io::mcap::{
    Compression, SessionProblem, parse_session, read_session, session_bytes, write_session,
};
use warpbench::prep::{self, PrepError, PrepOptions};
use warpbench::session::Session;
use warpbench::sim::{self, SimOptions};

use crate::support::{arg, assert_close, data_path, stderr, warpbench};

fn python_session(name: &str) -> PathBuf {
    data_path("python_sessions").join(name)
}

/// Offsets, costs and pairs from `tests/reference/sessions_reference.py`: the
/// plain numpy/scikit-image pre-processing of the sessions it wrote with the
/// Python MCAP writers (zstd + an extra topic, lz4, unchunked without summary,
/// PoseStamped).
const PYTHON_REFERENCE: [(&str, i64, f64, usize, usize, usize); 4] = [
    ("py_lz4.mcap", 264, 0.01064857139535124, 1199, 3840, 4308),
    (
        "py_plain_nosummary.mcap",
        318,
        0.011254298709761575,
        1392,
        4080,
        4596,
    ),
    ("py_pose.mcap", 372, 0.011470387168715162, 1676, 4320, 4884),
    ("py_zstd.mcap", 210, 0.01006084763179504, 960, 3600, 4020),
];

#[test]
fn python_written_sessions_align_like_the_plain_reference() {
    for (name, offset, cost, pairs, robot_samples, human_grid) in PYTHON_REFERENCE {
        let session = read_session(&python_session(name)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(session.meta.subject, "py1", "{name}");
        assert_eq!(session.meta.human_arm_m, 0.64);
        let prepared = prep::prepare::<Point>(&session, &PrepOptions::default()).unwrap();
        assert_eq!(prepared.robot_m.len(), robot_samples, "{name}");
        assert_eq!(prepared.human.len(), human_grid, "{name}");
        assert_eq!(prepared.alignment.offset_samples, offset, "{name}");
        assert_close(prepared.alignment.cost_m, cost, 1e-9);
        assert_eq!(prepared.pairs.len(), pairs, "{name}");
        // The accelerated search and the plain one agree.
        let direct = prep::align_direct(&prepared.human, &prepared.robot_m, 0.9).unwrap();
        assert_eq!(direct.offset_samples, offset, "{name}");
    }
}

#[test]
fn inspect_json_reports_the_python_sessions() {
    let study = data_path("python_sessions");
    let output = warpbench(["inspect", "--json", "--study", arg(&study)]);
    assert!(output.status.success(), "{}", stderr(&output));
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let recordings = json["recordings"].as_object().unwrap();
    assert_eq!(recordings.len(), 4);
    for (name, offset, cost, pairs, _, _) in PYTHON_REFERENCE {
        let row = &recordings[name.trim_end_matches(".mcap")];
        assert_eq!(row["subject"], "py1");
        assert_eq!(row["motion"], "3");
        assert_eq!(row["viewing"], "1");
        assert_eq!(row["offset_samples"], offset);
        assert_close(
            row["offset_s"].as_f64().unwrap(),
            offset as f64 / 120.0,
            1e-12,
        );
        assert_close(row["alignment_cost_m"].as_f64().unwrap(), cost, 1e-9);
        assert_eq!(row["pairs"], pairs);
    }
}

fn small_study() -> (
    SimOptions,
    Vec<sim::SubjectParams>,
    Vec<sim::PlannedRecording>,
) {
    let options = SimOptions {
        seed: 7,
        subjects: 2,
    };
    (options, sim::subjects(&options), sim::plan(&options))
}

fn simulated(index: usize) -> Session {
    let (options, _, plan) = small_study();
    sim::Simulator::new(options).recording(&plan[index])
}

#[test]
fn round_trip_through_mcap_keeps_every_sample() {
    let session = simulated(3);
    for compression in [Compression::Zstd, Compression::Lz4, Compression::None] {
        let bytes = session_bytes(&session, compression).unwrap();
        let back = parse_session(Path::new("x.mcap"), &bytes).unwrap();
        assert_eq!(back.meta, session.meta);
        assert_eq!(back.human, session.human);
        assert_eq!(back.robot, session.robot);
        assert_eq!(back.joints, session.joints);
    }
}

#[test]
fn python_reader_decodes_warpbench_sessions() {
    let session = simulated(0);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.mcap");
    write_session(&path, &session, Compression::Zstd).unwrap();
    let script =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference/sessions_reference.py");
    let output = Command::new("python3").arg(&script).arg("--decode").arg(&path).output().expect(
        "python3 runs (the tests need `pip install mcap mcap-ros2-support numpy scikit-image`; scripts/test installs them)",
    );
    assert!(
        output.status.success(),
        "the Python ROS 2 reader failed (scripts/test installs mcap-ros2-support): {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let decoded: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(decoded["profile"], "ros2");
    let topics = &decoded["topics"];
    assert_eq!(topics["/human/hand"]["count"], session.human.len());
    assert_eq!(topics["/robot/hand"]["count"], session.robot.len());
    assert_eq!(
        topics["/human/hand"]["schema"],
        "geometry_msgs/msg/PointStamped"
    );
    assert_eq!(
        topics["/robot/joint_states"]["schema"],
        "sensor_msgs/msg/JointState"
    );
    let first = &topics["/robot/hand"]["first"];
    let r0 = session.robot[0];
    assert_eq!(
        first[0].as_i64().unwrap() * 1_000_000_000 + first[1].as_i64().unwrap(),
        r0.stamp_ns
    );
    assert_eq!(first[2].as_f64().unwrap(), r0.position_m.x);
    assert_eq!(first[3].as_f64().unwrap(), r0.position_m.y);
    assert_eq!(first[4], "robot_shoulder");
    assert_eq!(topics["/human/hand"]["last"][4], "human_shoulder");
    assert_eq!(
        topics["/robot/joint_states"]["first"][2][0],
        "r_shoulder_pan_joint"
    );
    let meta = &decoded["metadata"]["warpbench"];
    assert_eq!(meta["subject"], session.meta.subject);
    assert_eq!(meta["motion"], session.meta.motion);
    assert_eq!(meta["viewing"], session.meta.viewing);
    assert_eq!(
        meta["human_arm_m"]
            .as_str()
            .unwrap()
            .parse::<f64>()
            .unwrap(),
        session.meta.human_arm_m
    );
    assert_eq!(meta["robot_arm_m"], "0.821");
}

#[test]
fn simulation_is_deterministic_and_plausible() {
    let a = session_bytes(&simulated(5), Compression::Zstd).unwrap();
    let b = session_bytes(&simulated(5), Compression::Zstd).unwrap();
    assert_eq!(a, b, "same seed, byte-identical sessions");
    let other = SimOptions {
        seed: 8,
        subjects: 2,
    };
    let (_, _, plan) = small_study();
    let different = sim::Simulator::new(other).recording(&plan[5]);
    assert_ne!(session_bytes(&different, Compression::Zstd).unwrap(), a);

    let (_, subjects, plan) = small_study();
    assert_eq!(plan.len(), 2 * 7 * 2);
    let session = simulated(5);
    // Robot ~1 kHz and irregular, over the 3 s approach + 90 s motion.
    let intervals: Vec<i64> = session
        .robot
        .windows(2)
        .map(|w| w[1].stamp_ns - w[0].stamp_ns)
        .collect();
    let mean_ms = intervals.iter().sum::<i64>() as f64 / intervals.len() as f64 / 1e6;
    assert!((0.95..1.1).contains(&mean_ms), "{mean_ms}");
    assert!(intervals.iter().any(|&d| d < 800_000) && intervals.iter().any(|&d| d > 1_200_000));
    let span_s =
        (session.robot[session.robot.len() - 1].stamp_ns - session.robot[0].stamp_ns) as f64 * 1e-9;
    assert!((span_s - 93.0).abs() < 1e-6, "{span_s}");
    // Human 120 Hz with gaps, starting before and ending after the robot on its own clock.
    let human_span_s =
        (session.human[session.human.len() - 1].stamp_ns - session.human[0].stamp_ns) as f64 * 1e-9;
    assert!(human_span_s > span_s + 4.0, "{human_span_s}");
    let grid = prep::human_grid::<Point>(&session.human).unwrap();
    assert!(
        grid.valid_count() < grid.len(),
        "marker dropouts leave gaps"
    );
    // Alignment recovers a lead-plus-lag offset of 3–6.5 s.
    let prepared = prep::prepare::<Point>(&session, &PrepOptions::default()).unwrap();
    let offset_s = prepared.alignment.offset_samples as f64 / 120.0;
    assert!((3.0..6.6).contains(&offset_s), "{offset_s}");
    // Subjects: arm lengths in range; the true mapping inverts the perception.
    for s in &subjects {
        assert!((0.55..0.70).contains(&s.arm_m));
        for r in [(0.0, 0.4), (0.3, 0.6), (-0.1, 0.7)] {
            let r = warpbench::fit::Point::new(r.0, r.1);
            assert!((s.true_mapping(s.perceive(r)) - r).norm() < 1e-9);
        }
    }
    // Truth: one lattice per subject on the default 5 cm grid.
    let truth = sim::truth(&SimOptions {
        seed: 7,
        subjects: 2,
    });
    assert_eq!(truth.subjects.len(), 2);
    assert_eq!(truth.subjects["01"].warp.human_m.len(), 21 * 17);
}

#[test]
fn motions_file_holds_eight_reachable_motions() {
    let motions = warpbench::robot::motions::motions();
    assert_eq!(motions.len(), 8);
    assert_eq!(motions[0].id, "practice");
    for m in &motions {
        let path = m.path();
        for i in 0..200 {
            let p = path.hand_at(m.duration_s * i as f64 / 200.0);
            assert!(
                warpbench::robot::planar::inverse_kinematics(p).is_some(),
                "motion {} unreachable at {p:?}",
                m.id
            );
        }
        assert!((6..=10).contains(&m.repetitions));
    }
    let q =
        warpbench::robot::planar::inverse_kinematics(warpbench::fit::Point::new(0.2, 0.5)).unwrap();
    assert!(
        (warpbench::robot::planar::forward_kinematics(q) - warpbench::fit::Point::new(0.2, 0.5))
            .norm()
            < 1e-12
    );
}

// ---- bad input: each a clear error naming the file, no panic ----

fn problem_of(bytes: &[u8]) -> SessionProblem {
    parse_session(Path::new("bad.mcap"), bytes)
        .expect_err("must fail")
        .problem
}

#[test]
fn empty_truncated_random_and_magic_only_files() {
    let good = session_bytes(&simulated(1), Compression::Zstd).unwrap();
    assert!(matches!(problem_of(b""), SessionProblem::Empty));
    assert!(
        matches!(problem_of(&good[..8]), SessionProblem::Corrupt(_)),
        "magic only"
    );
    assert!(
        matches!(
            problem_of(&good[..good.len() / 2]),
            SessionProblem::Corrupt(_)
        ),
        "truncated"
    );
    assert!(
        matches!(
            problem_of(&good[..good.len() - 3]),
            SessionProblem::Corrupt(_)
        ),
        "end magic cut"
    );
    let random: Vec<u8> = (0..4096u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    assert!(matches!(problem_of(&random), SessionProblem::NotMcap));
    let error = parse_session(Path::new("dir/bad.mcap"), b"").unwrap_err();
    assert!(error.to_string().starts_with("dir/bad.mcap: "), "{error}");
}

/// A session file with the hand topics as the given schema (written with the mcap crate).
fn custom_mcap(schema: &str, topics: &[&str]) -> Vec<u8> {
    let mut writer = mcap::WriteOptions::new()
        .create(std::io::Cursor::new(Vec::new()))
        .unwrap();
    let sid = writer
        .add_schema(schema, "ros2msg", b"string data\n")
        .unwrap();
    for topic in topics {
        let ch = writer
            .add_channel(sid, topic, "cdr", &Default::default())
            .unwrap();
        let header = mcap::records::MessageHeader {
            channel_id: ch,
            sequence: 0,
            log_time: 1,
            publish_time: 1,
        };
        writer
            .write_to_known_channel(
                &header,
                &[0, 1, 0, 0, 5, 0, 0, 0, b'h', b'i', b'!', b'!', 0],
            )
            .unwrap();
    }
    writer.finish().unwrap();
    writer.into_inner().into_inner()
}

#[test]
fn wrong_types_missing_topics_and_missing_metadata() {
    let wrong = custom_mcap("std_msgs/msg/String", &["/human/hand", "/robot/hand"]);
    let problem = problem_of(&wrong);
    assert!(
        matches!(&problem, SessionProblem::WrongType { schema, .. } if schema == "std_msgs/msg/String"),
        "{problem}"
    );

    let mut session = simulated(2);
    session.robot.clear();
    let mut bytes = session_bytes(&session, Compression::None).unwrap();
    assert!(matches!(
        problem_of(&bytes),
        SessionProblem::EmptyTopic {
            topic: "/robot/hand"
        }
    ));

    let only_robot = rewrite(
        &simulated(2),
        |topic| topic != "/human/hand",
        Some(&FULL_META),
    );
    assert!(matches!(
        problem_of(&only_robot),
        SessionProblem::MissingTopic {
            topic: "/human/hand"
        }
    ));

    // Missing metadata: the message names the record and what writes it.
    let session = simulated(2);
    bytes = session_bytes(&session, Compression::None).unwrap();
    let stripped = rewrite(&session, |_| true, None);
    let problem = problem_of(&stripped);
    assert!(
        matches!(problem, SessionProblem::MissingMetadata),
        "{problem}"
    );
    assert!(
        problem.to_string().contains("warpbench simulate"),
        "{problem}"
    );
    assert!(parse_session(Path::new("ok.mcap"), &bytes).is_ok());
}

/// The session re-written with only the messages of topics `keep` accepts
/// and, instead of its own, the `warpbench` metadata given (none for `None`).
fn rewrite(
    session: &Session,
    keep: impl Fn(&str) -> bool,
    metadata: Option<&[(&str, &str)]>,
) -> Vec<u8> {
    let bytes = session_bytes(session, Compression::None).unwrap();
    let mut writer = mcap::WriteOptions::new()
        .create(std::io::Cursor::new(Vec::new()))
        .unwrap();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        if keep(&message.channel.topic) {
            writer.write(&message).unwrap();
        }
    }
    if let Some(pairs) = metadata {
        let metadata = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        writer
            .write_metadata(&mcap::records::Metadata {
                name: "warpbench".into(),
                metadata,
            })
            .unwrap();
    }
    writer.finish().unwrap();
    writer.into_inner().into_inner()
}

const FULL_META: [(&str, &str); 5] = [
    ("subject", "01"),
    ("motion", "1"),
    ("viewing", "1"),
    ("human_arm_m", "0.6"),
    ("robot_arm_m", "0.821"),
];

#[test]
fn missing_and_malformed_metadata_keys() {
    let session = simulated(2);
    let write = |meta: &[(&str, &str)]| rewrite(&session, |_| true, Some(meta));
    assert!(parse_session(Path::new("ok.mcap"), &write(&FULL_META)).is_ok());
    let without_subject: Vec<_> = FULL_META
        .iter()
        .copied()
        .filter(|(k, _)| *k != "subject")
        .collect();
    assert!(matches!(
        problem_of(&write(&without_subject)),
        SessionProblem::MissingMetadataKey { key: "subject" }
    ));
    let mut bad_arm = FULL_META.to_vec();
    bad_arm[3] = ("human_arm_m", "long");
    assert!(matches!(
        problem_of(&write(&bad_arm)),
        SessionProblem::BadMetadataValue {
            key: "human_arm_m",
            ..
        }
    ));
}

#[test]
fn nan_coordinates_and_backwards_stamps() {
    let mut session = simulated(1);
    session.human[17].position_m.x = f64::NAN;
    let bytes = session_bytes(&session, Compression::Lz4).unwrap();
    assert!(matches!(
        problem_of(&bytes),
        SessionProblem::NonFinite {
            topic: "/human/hand",
            index: 17
        }
    ));

    let mut session = simulated(1);
    session.robot[40].position_m.y = f64::INFINITY;
    let bytes = session_bytes(&session, Compression::None).unwrap();
    assert!(matches!(
        problem_of(&bytes),
        SessionProblem::NonFinite {
            topic: "/robot/hand",
            index: 40
        }
    ));

    let mut session = simulated(1);
    session.robot[100].stamp_ns = session.robot[98].stamp_ns - 5;
    let bytes = session_bytes(&session, Compression::None).unwrap();
    assert!(matches!(
        problem_of(&bytes),
        SessionProblem::StampsBackwards {
            topic: "/robot/hand",
            index: 100,
            ..
        }
    ));
}

#[test]
fn recording_too_short_for_the_trim() {
    let mut session = simulated(1);
    let keep_ns = session.robot[0].stamp_ns + 21_000_000_000;
    session.robot.retain(|s| s.stamp_ns <= keep_ns);
    let error = prep::prepare::<Point>(&session, &PrepOptions::default()).unwrap_err();
    assert!(
        matches!(error, PrepError::TooShortForTrim { .. }),
        "{error}"
    );
    assert!(error.to_string().contains("too short"), "{error}");
}

#[test]
fn studies_fail_on_a_bad_recording_unless_skipped() {
    let dir = tempfile::tempdir().unwrap();
    let nested = dir.path().join("day2");
    std::fs::create_dir(&nested).unwrap();
    let (options, _, plan) = small_study();
    let simulator = sim::Simulator::new(options);
    for (i, planned) in plan.iter().enumerate().take(3) {
        let folder = if i == 2 {
            &nested
        } else {
            &dir.path().to_path_buf()
        };
        let session = simulator.recording(planned);
        write_session(
            &folder.join(format!("{}.mcap", planned.name)),
            &session,
            Compression::Zstd,
        )
        .unwrap();
    }
    std::fs::write(nested.join("broken.mcap"), b"\x89MCAP0\r\n").unwrap();
    let run = |extra: &[&str]| {
        warpbench(
            ["inspect", "--json", "--study", arg(dir.path())]
                .iter()
                .chain(extra),
        )
    };
    let failed = run(&[]);
    assert!(!failed.status.success());
    let message = stderr(&failed);
    assert!(
        message.contains("broken.mcap") && message.contains("--skip-bad"),
        "{message}"
    );
    assert!(!message.contains("panicked"), "{message}");

    let skipped = run(&["--skip-bad"]);
    assert!(skipped.status.success(), "{}", stderr(&skipped));
    assert!(stderr(&skipped).contains("skipped: "));
    let json: serde_json::Value = serde_json::from_slice(&skipped.stdout).unwrap();
    let names: Vec<&String> = json["recordings"].as_object().unwrap().keys().collect();
    assert_eq!(
        names,
        [&plan[0].name, &plan[1].name, &plan[2].name],
        "found recursively, sorted by name"
    );

    let empty = tempfile::tempdir().unwrap();
    let output = warpbench(["inspect", "--study", arg(empty.path())]);
    assert!(!output.status.success());
    assert!(stderr(&output).contains("no session files"));
}

proptest::proptest! {
    /// The writer's fast PointStamped encoder gives the bytes of the serde
    /// CDR encoder, for any frame id (every padding length) and values.
    #[test]
    fn fast_point_stamped_encoding_is_the_cdr_encoding(
        sec in 0i32..i32::MAX, nanosec in 0u32..1_000_000_000,
        frame in "[a-z_]{0,17}", xyz in proptest::array::uniform3(proptest::num::f64::ANY),
    ) {
        use warpbench::io::cdr::{self, Header, Point3, PointStamped, Time};
        let stamp = Time { sec, nanosec };
        let mut fast = Vec::new();
        cdr::encode_point_stamped_le(&mut fast, stamp, &frame, xyz);
        let message = PointStamped {
            header: Header { stamp, frame_id: frame.clone() },
            point: Point3 { x: xyz[0], y: xyz[1], z: xyz[2] },
        };
        proptest::prop_assert_eq!(&fast, &cdr::encode(&message).unwrap());
        let (t, p) = cdr::decode_point_stamped_le(&fast).unwrap();
        proptest::prop_assert_eq!(t, stamp);
        proptest::prop_assert_eq!(p.map(f64::to_bits), xyz.map(f64::to_bits));
    }
}

proptest::proptest! {
    /// The direct JointState reader gives what the serde decoder gives, for
    /// any names, frame and positions (the layout's alignment included);
    /// cut short, it declines rather than read past the bytes.
    #[test]
    fn the_direct_joint_state_reader_equals_the_serde_decoder(
        frame in "[a-z_]{0,12}",
        names in proptest::collection::vec("[a-z_0-9]{0,24}", 0..9),
        positions in proptest::collection::vec(-4.0..4.0f64, 0..9),
        sec in 0i32..2_000_000_000,
        nanosec in 0u32..1_000_000_000,
        cut in 0usize..400,
    ) {
        use warpbench::io::cdr::{self, Header, JointState, Time};
        let message = JointState {
            header: Header { stamp: Time { sec, nanosec }, frame_id: frame },
            name: names.clone(),
            position: positions.clone(),
            velocity: vec![0.5; positions.len()],
            effort: Vec::new(),
        };
        let bytes = cdr::encode(&message).unwrap();
        let (stamp, read_names, read_positions) =
            cdr::decode_joint_state_le(&bytes, true).expect("its own layout");
        let decoded: JointState = cdr::decode(&bytes).unwrap();
        proptest::prop_assert_eq!(stamp, decoded.header.stamp);
        proptest::prop_assert_eq!(&read_names, &decoded.name);
        proptest::prop_assert_eq!(&read_positions, &decoded.position);
        proptest::prop_assert_eq!(&read_names, &names);
        let (_, skipped, _) = cdr::decode_joint_state_le(&bytes, false).unwrap();
        proptest::prop_assert!(skipped.is_empty());
        if cut < bytes.len() {
            // Positions end before the velocities: a cut inside them declines.
            let short = &bytes[..cut];
            if let Some((_, _, p)) = cdr::decode_joint_state_le(short, true) {
                proptest::prop_assert_eq!(p, positions);
            }
        }
    }
}
