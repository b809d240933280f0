//! Task studies: the ISO 9241-9 measures against the numpy reference of
//! `tests/reference/task_reference.py`, the simulated operator's
//! properties, task session files (written here and by the Python ROS 2
//! writer), the command line, and bad input.

use std::path::Path;
use std::process::Command;

use warpbench::demo::demo_study;
use warpbench::eval::{StudyStats, Test};
use warpbench::fit::{Mapping, Model, Point, Similarity};
use warpbench::io::task_session::{
    parse_task_session, read_task_session, task_session_bytes, write_task_session,
};
use warpbench::prep::PrepOptions;
use warpbench::progress::NoProgress;
use warpbench::sim::{self, SimOptions, SubjectParams};
use warpbench::task::{
    self, BlockMeta, EventKind, OperatorKind, OperatorParams, TaskBlock, TaskEvent, TaskSpec,
    TimedPoint, operator, plan, ring, score,
};

use crate::support::{assert_close, stderr, warpbench};

// ---- the logged block of tests/reference/task_reference.py ---------------

const SAMPLE_NS: i64 = 10_000_000;
const TIMEOUT_TRIAL: usize = 16;
const CENTRE_M: [f64; 2] = [0.15, 0.5];

fn reference_spec() -> TaskSpec {
    TaskSpec {
        targets: 5,
        amplitudes_m: vec![0.1, 0.2],
        widths_m: vec![0.02, 0.04],
        dwell_s: 0.3,
        timeout_s: 6.0,
    }
}

/// A piece of the reference path: minimum jerk from `from` to `to` over `[t0, t1)` ns.
type Piece = (i64, i64, Point, Point);
/// A reference event: ns, kind, condition, trial, target.
type RefEvent = (i64, EventKind, usize, usize, Point);

/// The reference block's pieces, events (ns after the origin) and end, by
/// the script's formulas.
fn reference_pieces() -> (Vec<Piece>, Vec<RefEvent>, i64) {
    let spec = reference_spec();
    let order = ring::visit_order(spec.targets);
    let centre = Point::new(CENTRE_M[0], CENTRE_M[1]);
    let (mut pieces, mut events) = (Vec::new(), Vec::new());
    let (mut previous, mut start, mut g) = (centre, 0i64, 0usize);
    for (c, condition) in spec.conditions().iter().enumerate() {
        let targets = ring::ring_targets(centre, condition.amplitude_m, spec.targets);
        for (i, &j) in order.iter().enumerate() {
            let target = targets[j];
            let u = (target - previous).normalize();
            let n = nalgebra::Vector2::new(-u.y, u.x);
            let gf = g as f64;
            let over = 0.012 * (1.3 * gf + 0.2).sin();
            let lat = 0.006 * (0.7 * gf).cos();
            let q = target + u * over + n * lat;
            let e = if g == TIMEOUT_TRIAL {
                target + n * (condition.width_m / 2.0 + 0.01)
            } else {
                target + u * (0.003 * (2.1 * gf).sin()) + n * (0.002 * (1.7 * gf).cos())
            };
            let d1 = 400_000_000 + 3_700_000 * (g % 5) as i64;
            let p1 = 100_000_000 + 1_300_000 * (g % 3) as i64;
            let d2 = 250_000_000 + 2_900_000 * (g % 4) as i64;
            let hold = 350_000_000 + 1_100_000 * (g % 2) as i64;
            events.push((start, EventKind::Onset, c, i, target));
            match g {
                3 => {
                    events.push((start + 50_000_000, EventKind::ClampOn, c, i, target));
                    events.push((start + 300_000_000, EventKind::ClampOff, c, i, target));
                }
                9 => events.push((start + 120_000_000, EventKind::ClampOn, c, i, target)),
                10 => events.push((start + 20_000_000, EventKind::ClampOff, c, i, target)),
                _ => {}
            }
            let mut t = start;
            for (duration, from, to) in [(d1, previous, q), (p1, q, q), (d2, q, e), (hold, e, e)] {
                pieces.push((t, t + duration, from, to));
                t += duration;
            }
            let kind = if g == TIMEOUT_TRIAL {
                EventKind::Timeout
            } else {
                EventKind::Selection
            };
            events.push((t, kind, c, i, target));
            previous = e;
            start = t;
            g += 1;
        }
    }
    (pieces, events, start)
}

fn reference_position(pieces: &[Piece], t_ns: i64) -> Point {
    if t_ns <= pieces[0].0 {
        return pieces[0].2;
    }
    for &(t0, t1, a, b) in pieces {
        if t0 <= t_ns && t_ns < t1 {
            let s = operator::minimum_jerk((t_ns - t0) as f64 / (t1 - t0) as f64);
            return a + (b - a) * s;
        }
    }
    pieces[pieces.len() - 1].3
}

/// The reference block in memory, times as a task session gives them.
fn reference_block() -> TaskBlock {
    let (pieces, events, end) = reference_pieces();
    let time_s = |ns: i64| ns as f64 / 1e9;
    let robot: Vec<TimedPoint> = (0..=(end + 50_000_000) / SAMPLE_NS)
        .map(|k| TimedPoint {
            time_s: time_s(k * SAMPLE_NS),
            position_m: reference_position(&pieces, k * SAMPLE_NS),
        })
        .collect();
    let hand = robot
        .iter()
        .map(|s| TimedPoint {
            time_s: s.time_s,
            position_m: Point::new(0.8 * s.position_m.x - 0.05, 0.8 * s.position_m.y - 0.1),
        })
        .collect();
    let mapping = Mapping::Similarity(Similarity::new(1.3, 0.05, [0.02, -0.01], false));
    TaskBlock {
        meta: BlockMeta {
            subject: "07".into(),
            mapping_json: mapping.to_json(),
            model: "similarity".into(),
            operator: OperatorKind::Recorded,
            seed: None,
            test: None,
            spec: reference_spec(),
            centre_m: CENTRE_M,
            tlx: None,
        },
        hand,
        robot,
        events: events
            .into_iter()
            .map(|(ns, kind, condition, trial, target_m)| TaskEvent {
                time_s: time_s(ns),
                kind,
                condition,
                trial,
                target_m,
            })
            .collect(),
    }
}

/// `python3 tests/reference/task_reference.py` (numpy): the block's TP, MT,
/// error rate, path efficiency, corrections per trial, clamped fraction,
/// Fitts a, b, R².
const BLOCK: [f64; 9] = [
    3.4254452892532186,
    1.11426,
    0.05,
    0.9313277637332062,
    0.1,
    0.05669212501752628,
    1.116088881937104,
    -0.0007009418358340765,
    0.4991421002755042,
];
/// Per condition: We, Ae, IDe, TP, MT, error rate.
const CONDITIONS: [[f64; 6]; 4] = [
    [
        0.010753686953227558,
        0.0953831889380464,
        3.303022704503783,
        2.965863357969779,
        1.11368,
        0.0,
    ],
    [
        0.010747907632496882,
        0.09574361176302268,
        3.3086108108318366,
        2.9677898270889425,
        1.11484,
        0.0,
    ],
    [
        0.009133492978462039,
        0.18743820084142868,
        4.427745074812838,
        3.975778567283995,
        1.1136799999999998,
        0.2,
    ],
    [
        0.010724713931302724,
        0.19023048214956792,
        4.227862810302481,
        3.792349404670159,
        1.1148400000000003,
        0.0,
    ],
];
/// Per trial: MT, dx, actual amplitude, path length, path efficiency,
/// clamped fraction, entries, corrections, selected.
#[rustfmt::skip]
const TRIALS: [[f64; 9]; 20] = [
    [1.109, 0.0025896171949578257, 0.09709637844205721, 0.11713402452549676, 0.8289369443323742, 0.0, 2.0, 0.0, 1.0],
    [1.1158000000000001, -0.0026153371178236104, 0.09471940744681734, 0.1086227884793596, 0.8721846691306305, 0.0, 1.0, 0.0, 1.0],
    [1.1209000000000002, 5.001716145067166e-05, 0.09427091902441107, 0.09502710449285076, 0.9920743464070394, 0.2230350611116067, 1.0, 0.0, 1.0],
    [1.1160999999999994, 0.0025625958449009656, 0.09728785802849906, 0.09959596213915059, 0.9769814943114674, 0.0, 1.0, 1.0, 1.0],
    [1.1066000000000003, -0.0026390807157023206, 0.09354138174844742, 0.10989529108922974, 0.851256949061218, 0.0, 1.0, 0.0, 1.0],
    [1.1185, 0.0025369298379855324, 0.09895553362337856, 0.09905668958092075, 0.9991049042346464, 0.0, 1.0, 0.0, 1.0],
    [1.1136999999999997, -0.0026627937846142825, 0.09362702261748025, 0.09450409745763935, 0.9907783781418167, 0.0, 1.0, 0.0, 1.0],
    [1.1188000000000002, 0.00015125236970369078, 0.09252691092833688, 0.09606342401843675, 0.9633752167785247, 0.8927422238112255, 1.0, 1.0, 1.0],
    [1.1071000000000009, 0.0025094492947986095, 0.09881445236318831, 0.11035454637238434, 0.8954409774154077, 0.018065215427693578, 1.0, 0.0, 1.0],
    [1.1160999999999994, -0.002684848582959384, 0.09479413928272948, 0.12264685369392059, 0.7730712837848409, 0.0, 1.0, 0.0, 1.0],
    [1.1164000000000005, 0.002481148388771194, 0.19287355389101124, 0.1934367055843275, 0.9971416411041139, 0.0, 1.0, 0.0, 1.0],
    [1.1232000000000006, -0.0027076799503927785, 0.19067927977349042, 0.19480775419877533, 0.9788104372339624, 0.0, 1.0, 0.0, 1.0],
    [1.1098, 0.00025189400467890766, 0.18799837789398277, 0.20674282002889377, 0.9093793182243999, 0.0, 1.0, 0.0, 1.0],
    [1.1050000000000004, -1.9485164847749675e-06, 0.1893339516916415, 0.22067871441903136, 0.8627360079681327, 0.0, 2.0, 0.0, 0.0],
    [1.1139999999999972, -0.0027290105907087935, 0.1763058409570175, 0.18185448197241807, 0.9695295500837026, 0.0, 1.0, 0.0, 1.0],
    [1.1259000000000015, 0.0024225191556083844, 0.19142518718769233, 0.19238255258187711, 0.9950455009233775, 0.0, 1.0, 0.0, 1.0],
    [1.102599999999999, -0.002751835851584465, 0.18867990781155208, 0.2154439019568357, 0.8758081449088766, 0.0, 1.0, 0.0, 1.0],
    [1.1077000000000012, 0.000350752705179911, 0.18939457737294052, 0.20584350196302215, 0.920098969030898, 0.0, 1.0, 0.0, 1.0],
    [1.1144999999999996, 0.0023928361267454416, 0.19336859142127716, 0.19640252676559594, 0.9846005891604996, 0.0, 1.0, 0.0, 1.0],
    [1.1235, -0.002769351825545241, 0.18828414695437753, 0.1901479092229414, 0.990199952428191, 0.0, 1.0, 0.0, 1.0],
];

/// `value` within 1e-9 of `expected` (absolute, and relative for large values).
#[track_caller]
fn close(value: f64, expected: f64) {
    assert!(
        (value - expected).abs() <= 1e-9 * expected.abs().max(1.0),
        "{value} against the reference's {expected}"
    );
}

/// Checks a block's measures against the numpy reference.
fn assert_matches_reference(block: &TaskBlock) {
    let trials = score::trials(block).unwrap();
    assert_eq!(trials.len(), TRIALS.len());
    for (t, r) in trials.iter().zip(&TRIALS) {
        close(t.movement_time_s, r[0]);
        close(t.dx_m, r[1]);
        close(t.actual_amplitude_m, r[2]);
        close(t.path_length_m, r[3]);
        close(t.path_efficiency, r[4]);
        close(t.clamped_fraction, r[5]);
        assert_eq!(t.entries as f64, r[6], "entries of {t:?}");
        assert_eq!(t.corrections as f64, r[7], "corrections of {t:?}");
        assert_eq!(t.selected, r[8] == 1.0);
    }
    let s = score::score_block(block, false).unwrap();
    for (c, r) in s.conditions.iter().zip(&CONDITIONS) {
        close(c.effective_width_m, r[0]);
        close(c.effective_amplitude_m, r[1]);
        close(c.effective_id_bits, r[2]);
        close(c.throughput_bps, r[3]);
        close(c.movement_time_s, r[4]);
        close(c.error_rate, r[5]);
    }
    let values = [
        s.throughput_bps,
        s.movement_time_s,
        s.error_rate,
        s.path_efficiency,
        s.corrections_per_trial,
        s.clamped_fraction,
        s.fitts.a_s,
        s.fitts.b_s_per_bit,
        s.fitts.r2,
    ];
    for (value, expected) in values.into_iter().zip(BLOCK) {
        close(value, expected);
    }
}

#[test]
fn iso_measures_match_the_numpy_reference() {
    assert_matches_reference(&reference_block());
}

#[test]
fn a_task_session_reads_back_to_the_same_block() {
    let block = reference_block();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("block.mcap");
    write_task_session(&path, &block).unwrap();
    let back = read_task_session(&path).unwrap();
    assert_eq!(back, block);
    // The same bytes every time.
    assert_eq!(
        std::fs::read(&path).unwrap(),
        task_session_bytes(&block).unwrap()
    );
}

#[test]
fn a_task_session_from_the_python_ros2_writer_scores_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("python.mcap");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference/task_reference.py");
    let output = Command::new("python3")
        .arg(&script)
        .arg("--write")
        .arg(&path)
        .output()
        .expect("python3 runs (the tests need `pip install numpy mcap mcap-ros2-support`; scripts/test installs them)");
    assert!(
        output.status.success(),
        "the Python ROS 2 writer failed (scripts/test installs mcap-ros2-support): {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let block = read_task_session(&path).unwrap();
    assert_eq!(block.meta.operator, OperatorKind::Recorded);
    assert_eq!(block.meta.subject, "07");
    assert_eq!(block.meta.spec, reference_spec());
    // Stamps after the first robot stamp, as the block in memory has them;
    // positions to the last bits of Python's and Rust's sines.
    let ours = reference_block().robot;
    assert_eq!(block.robot.len(), ours.len());
    for (a, b) in block.robot.iter().zip(&ours) {
        assert_eq!(a.time_s, b.time_s);
        assert!((a.position_m - b.position_m).norm() < 1e-12, "{a:?} {b:?}");
    }
    assert_matches_reference(&block);
    // And through the command line.
    let out = warpbench(["task", "--report", path.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["operator"], "recorded");
    let tp = json["subjects"]["07"]["similarity"]["throughput_bps"]
        .as_f64()
        .unwrap();
    close(tp, BLOCK[0]);
    assert!(
        json["anova"]["throughput_bps"]["skipped"]
            .as_str()
            .unwrap()
            .contains("all four mappings"),
        "{json}"
    );
}

// ---- the simulated operator -------------------------------------------------

fn demo_subjects() -> Vec<SubjectParams> {
    sim::subjects(&SimOptions::default())
}

/// A block of `subject` through `mapping` (human → robot) with `params`.
fn simulated_block(
    subject: &SubjectParams,
    mapping: &(dyn Fn(Point) -> Point + Sync),
    params: &OperatorParams,
    seed: u64,
) -> TaskBlock {
    let meta = BlockMeta {
        subject: subject.id.clone(),
        mapping_json: String::new(),
        model: "similarity".into(),
        operator: OperatorKind::Simulated,
        seed: Some(seed),
        test: None,
        spec: TaskSpec::default(),
        centre_m: sim::subject::ROBOT_WORKSPACE_CENTRE_M,
        tlx: None,
    };
    operator::run_block(
        meta,
        mapping,
        subject,
        params,
        &warpbench::robot::choice::Robot::BuiltinPr2,
    )
    .unwrap()
}

#[test]
fn through_the_exact_inverse_without_noise_every_trial_is_one_submovement() {
    for subject in demo_subjects().iter().take(3) {
        let block = simulated_block(
            subject,
            &|h| subject.true_mapping(h),
            &OperatorParams::default().noiseless(),
            1,
        );
        let trials = score::trials(&block).unwrap();
        assert_eq!(trials.len(), 6 * 13);
        for t in &trials {
            assert!(t.selected, "subject {}: {t:?}", subject.id);
            assert_eq!(t.corrections, 0, "subject {}: {t:?}", subject.id);
            assert_eq!(t.entries, 1, "subject {}: {t:?}", subject.id);
            assert!(t.path_efficiency >= 0.99, "subject {}: {t:?}", subject.id);
        }
    }
}

#[test]
fn with_noise_the_oracles_movement_time_follows_fitts_law() {
    let subjects = demo_subjects();
    let mut per_condition = vec![0.0; 6];
    for subject in subjects.iter().take(3) {
        let block = simulated_block(
            subject,
            &|h| subject.true_mapping(h),
            &OperatorParams::default(),
            7,
        );
        let s = score::score_block(&block, false).unwrap();
        for (sum, c) in per_condition.iter_mut().zip(&s.conditions) {
            *sum += c.movement_time_s / 3.0;
        }
        assert!(s.corrections_per_trial > 0.0, "noise makes corrections");
        assert!(s.fitts.b_s_per_bit > 0.0, "{:?}", s.fitts);
    }
    let ids: Vec<f64> = TaskSpec::default()
        .conditions()
        .iter()
        .map(|c| c.nominal_id_bits())
        .collect();
    let fitts = score::fitts_regression(&ids, &per_condition);
    assert!(fitts.r2 >= 0.9, "{fitts:?} over {per_condition:?}");
}

#[test]
fn a_similarity_with_its_scale_off_gives_more_corrections_and_less_throughput() {
    // The demo study: each subject's ring centre is its robot paths' centre.
    let loaded = demo_study::<warpbench::fit::Planar>(
        &SimOptions::default(),
        &PrepOptions::default(),
        &NoProgress,
    )
    .unwrap();
    let study = loaded.study;
    let stats = StudyStats::new(&study, 60).unwrap();
    let truth = demo_subjects();
    for (s, person) in truth.iter().enumerate().take(2) {
        let plan = plan::plan_subject(
            &study,
            &stats,
            Test::SameRecording,
            s,
            &[Model::Similarity],
            Some(person),
        )
        .unwrap();
        // The similarity that matches the person at the ring's centre: the
        // conformal part of the true mapping's Jacobian there.
        let hand_centre = person.perceive(plan.centre_m);
        let j = warpbench::task::correspondence::jacobian(&|h| person.true_mapping(h), hand_centre);
        let (a, b) = (0.5 * (j[(0, 0)] + j[(1, 1)]), 0.5 * (j[(1, 0)] - j[(0, 1)]));
        let (mut corrections, mut throughput) = (Vec::new(), Vec::new());
        for error in [0.0, 0.1, 0.2, 0.4] {
            // The scale off by `error`, the mapping unchanged at the ring's centre.
            let mut off =
                Similarity::new(a.hypot(b) * (1.0 + error), b.atan2(a), [0.0, 0.0], false);
            let shift = person.true_mapping(hand_centre) - off.apply(hand_centre);
            off.offset_m = [shift.x, shift.y];
            assert!((off.apply(hand_centre) - person.true_mapping(hand_centre)).norm() < 1e-12);
            let block = simulated_block(person, &|h| off.apply(h), &OperatorParams::default(), 3);
            let score = score::score_block(&block, false).unwrap();
            corrections.push(score.corrections_per_trial);
            throughput.push(score.throughput_bps);
        }
        assert!(
            corrections.windows(2).all(|w| w[1] > w[0]),
            "subject {s}: corrections per trial {corrections:?}"
        );
        assert!(
            throughput.windows(2).all(|w| w[1] < w[0]),
            "subject {s}: throughput {throughput:?}"
        );
    }
}

#[test]
fn the_visit_order_crosses_the_ring_and_visits_every_target() {
    for n in [3usize, 5, 13, 25] {
        let order = ring::visit_order(n);
        assert_eq!(order.len(), n + 1);
        assert_eq!(order[0], 0);
        assert_eq!(order[n], 0);
        let mut seen = order[..n].to_vec();
        seen.sort_unstable();
        assert_eq!(seen, (0..n).collect::<Vec<_>>());
        let targets = ring::ring_targets(Point::new(0.0, 0.5), 0.2, n);
        // Each step spans the ring: at least the chord of (n − 1)/2 positions.
        let min_chord = 0.2 * (std::f64::consts::PI * ((n - 1) / 2) as f64 / n as f64).sin();
        for w in order.windows(2) {
            let step = (targets[w[1]] - targets[w[0]]).norm();
            assert!(step >= min_chord - 1e-12, "n {n}: step {step}");
        }
        for t in &targets {
            assert_close((t - Point::new(0.0, 0.5)).norm(), 0.1, 1e-12);
        }
    }
}

// ---- the command line ---------------------------------------------------------

#[test]
fn task_json_gives_every_field_and_the_same_seed_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let run = |out: &str| {
        let out_dir = dir.path().join(out);
        let output = warpbench([
            "task",
            "--subject",
            "02",
            "--json",
            "--trials",
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(output.status.success(), "{}", stderr(&output));
        // The written paths first, then the JSON.
        let text = String::from_utf8(output.stdout).unwrap();
        let json_at = text.find('{').unwrap();
        (text[json_at..].to_owned(), out_dir)
    };
    let (first, first_dir) = run("a");
    let (second, second_dir) = run("b");
    assert_eq!(first, second, "the same seed gives byte-identical JSON");
    for model in Model::ALL {
        let name = format!("task_s02_{}.mcap", model.name());
        let a = std::fs::read(first_dir.join(&name)).unwrap();
        assert_eq!(a, std::fs::read(second_dir.join(&name)).unwrap(), "{name}");
    }
    let json: serde_json::Value = serde_json::from_str(&first).unwrap();
    assert_eq!(json["task"]["targets"], 13);
    assert_eq!(json["task"]["amplitudes_m"], serde_json::json!([0.1, 0.2]));
    assert_eq!(
        json["task"]["widths_m"],
        serde_json::json!([0.01, 0.02, 0.04])
    );
    assert_eq!(json["task"]["dwell_s"], 0.3);
    assert_eq!(json["task"]["timeout_s"], 6.0);
    assert_eq!(json["operator"], "simulated");
    assert_eq!(json["test"], 3);
    let subject = &json["subjects"]["02"];
    for model in Model::ALL {
        let m = &subject[model.name()];
        for key in [
            "throughput_bps",
            "movement_time_s",
            "error_rate",
            "path_efficiency",
            "corrections_per_trial",
            "clamped_fraction",
        ] {
            assert!(m[key].is_number(), "{model}: {key} in {m}");
        }
        for key in ["a_s", "b_s_per_bit", "r2"] {
            assert!(m["fitts"][key].is_number(), "{model}: fitts {key}");
        }
        let conditions = m["conditions"].as_array().unwrap();
        assert_eq!(conditions.len(), 6);
        for c in conditions {
            for key in [
                "amplitude_m",
                "width_m",
                "effective_width_m",
                "effective_amplitude_m",
                "effective_id_bits",
                "throughput_bps",
                "movement_time_s",
                "error_rate",
            ] {
                assert!(c[key].is_number(), "{key} in {c}");
            }
            let trials = c["trials"].as_array().unwrap();
            assert_eq!(trials.len(), 13);
            for t in trials {
                for key in ["target_m", "start_m", "endpoint_m"] {
                    assert_eq!(t[key].as_array().unwrap().len(), 2, "{key} in {t}");
                }
                for key in ["movement_time_s", "path_length_m", "entries", "corrections"] {
                    assert!(t[key].is_number(), "{key} in {t}");
                }
                assert!(t["selected"].is_boolean());
            }
        }
    }
    // One subject: no ANOVA, and it says why.
    assert!(
        json["anova"]["throughput_bps"]["skipped"]
            .as_str()
            .unwrap()
            .contains("at least 2 subjects")
    );
    // The files score to the numbers the run printed.
    let files: Vec<String> = Model::ALL
        .iter()
        .map(|m| {
            first_dir
                .join(format!("task_s02_{}.mcap", m.name()))
                .display()
                .to_string()
        })
        .collect();
    let mut args = vec!["task".to_owned(), "--report".to_owned()];
    args.extend(files);
    args.extend(["--json".to_owned(), "--trials".to_owned()]);
    let report = warpbench(&args);
    assert!(report.status.success(), "{}", stderr(&report));
    let report: serde_json::Value = serde_json::from_slice(&report.stdout).unwrap();
    assert_eq!(report["subjects"], json["subjects"]);
}

#[test]
fn the_demo_task_study_compares_the_mappings() {
    let output = warpbench(["task", "--json"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(json["subjects"].as_object().unwrap().len(), 9);
    for measure in [
        "throughput_bps",
        "movement_time_s",
        "error_rate",
        "path_efficiency",
    ] {
        let a = &json["anova"][measure];
        if a.get("skipped").is_some() {
            continue;
        }
        assert_eq!(a["df_model"], 3, "{measure}");
        assert_eq!(a["df_error"], 24, "{measure}");
        assert_eq!(a["tukey"].as_array().unwrap().len(), 6, "{measure}");
    }
    assert!(json["anova"]["throughput_bps"]["F"].is_number());
}

// ---- bad input ------------------------------------------------------------------

#[test]
fn an_unreachable_ring_is_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tasks");
    let output = warpbench([
        "task",
        "--subject",
        "01",
        "--amplitudes-m",
        "0.1,0.8",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!output.status.success());
    let message = stderr(&output);
    assert!(
        message.contains("of the 0.8 m ring") && message.contains("not reachable"),
        "{message}"
    );
    assert!(message.contains("reach"), "names the limit: {message}");
    let written: Vec<_> = std::fs::read_dir(&out)
        .map(|d| d.flatten().collect())
        .unwrap_or_default();
    assert!(written.is_empty(), "{written:?}");
}

#[test]
fn the_reach_check_names_each_limit() {
    use warpbench::robot::planar::{ReachLimit, reach_limit};
    assert!(reach_limit(Point::new(0.15, 0.52)).is_none());
    assert!(matches!(
        reach_limit(Point::new(0.0, 0.9)),
        Some(ReachLimit::BeyondReach { .. })
    ));
    assert!(matches!(
        reach_limit(Point::new(0.0, 0.1)),
        Some(ReachLimit::InsideInnerReach { .. })
    ));
    // Behind the shoulder, past the pan limit.
    assert!(matches!(
        reach_limit(Point::new(-0.3, -0.4)),
        Some(ReachLimit::Shoulder { .. })
    ));
    assert!(matches!(
        reach_limit(Point::new(f64::NAN, 0.5)),
        Some(ReachLimit::NotFinite)
    ));
}

#[test]
fn test_1_without_a_truth_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    crate::support::two_subject_study(dir.path());
    std::fs::remove_file(dir.path().join("truth.json")).unwrap();
    let output = warpbench([
        "task",
        "--study",
        dir.path().to_str().unwrap(),
        "--test",
        "1",
    ]);
    assert!(!output.status.success());
    assert!(
        stderr(&output).contains("test 1 trains the mapping"),
        "{}",
        stderr(&output)
    );
}

#[test]
fn bad_task_sessions_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    // A recording session is not a task session: it has no /task/events.
    let session = dir.path().join("session.mcap");
    let mut block = reference_block();
    let bytes = task_session_bytes(&block).unwrap();
    assert!(
        warpbench::io::mcap::parse_session(Path::new("x"), &bytes).is_err(),
        "a task session is no recording session"
    );
    let stamped = |i: i64| warpbench::session::StampedPoint {
        stamp_ns: i * 8_333_333,
        position_m: Point::new(0.1 + 1e-3 * i as f64, 0.5),
        z_m: 0.0,
    };
    let missing = warpbench::session::Session {
        meta: warpbench::session::SessionMeta {
            subject: "01".into(),
            motion: "1".into(),
            viewing: "1".into(),
            human_arm_m: 0.6,
            robot_arm_m: 0.821,
        },
        human: (0..50).map(stamped).collect(),
        robot: (0..50).map(stamped).collect(),
        joints: None,
    };
    warpbench::io::mcap::write_session(&session, &missing, warpbench::io::mcap::Compression::Zstd)
        .unwrap();
    let error = read_task_session(&session).unwrap_err().to_string();
    assert!(
        error.starts_with(&session.display().to_string())
            && error.contains("no /task/events topic"),
        "{error}"
    );
    // Truncated.
    let cut = parse_task_session(Path::new("cut.mcap"), &bytes[..bytes.len() / 2])
        .unwrap_err()
        .to_string();
    assert!(cut.starts_with("cut.mcap: truncated or corrupt"), "{cut}");
    // NaN in a stream: refused, nothing written.
    let nan = dir.path().join("nan.mcap");
    block.robot[40].position_m.x = f64::NAN;
    let error = write_task_session(&nan, &block).unwrap_err().to_string();
    assert!(
        error.contains("robot stream, sample 40: not finite"),
        "{error}"
    );
    assert!(!nan.exists());
    // An empty block: refused, nothing written.
    let empty = dir.path().join("empty.mcap");
    let mut block = reference_block();
    block.events.retain(|e| e.kind == EventKind::Onset);
    let error = write_task_session(&empty, &block).unwrap_err().to_string();
    assert!(error.contains("empty block"), "{error}");
    assert!(!empty.exists());
    // An interrupted block: its last condition short of trials.
    let mut block = reference_block();
    let keep = block.events.len() - 4;
    block.events.truncate(keep);
    let error = score::trials(&block).unwrap_err().to_string();
    assert!(
        error.contains("condition 3: 4 of its 6 trials ended"),
        "{error}"
    );
    // Through the command line: the file named, exit non-zero.
    let garbage = dir.path().join("garbage.mcap");
    std::fs::write(&garbage, b"not an mcap file at all").unwrap();
    let output = warpbench(["task", "--report", garbage.to_str().unwrap()]);
    assert!(!output.status.success());
    assert!(
        stderr(&output).contains("garbage.mcap: not an MCAP file"),
        "{}",
        stderr(&output)
    );
}

#[test]
fn a_block_seed_depends_on_subject_and_model_only() {
    let a = task::block_seed(1, 0, Model::Affine);
    assert_eq!(a, task::block_seed(1, 0, Model::Affine));
    assert_ne!(a, task::block_seed(1, 1, Model::Affine));
    assert_ne!(a, task::block_seed(1, 0, Model::Similarity));
    assert_ne!(a, task::block_seed(2, 0, Model::Affine));
}

#[test]
fn a_folder_study_runs_and_its_tasks_folder_is_not_read_as_recordings() {
    let dir = tempfile::tempdir().unwrap();
    crate::support::two_subject_study(dir.path());
    let study = dir.path().to_str().unwrap();
    let tasks = dir.path().join(warpbench::io::study_folder::TASKS_FOLDER);
    let output = warpbench([
        "task",
        "--study",
        study,
        "--trim-start-s",
        "5",
        "--json",
        "--out",
        tasks.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = String::from_utf8(output.stdout).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text[text.find('{').unwrap()..]).unwrap();
    assert_eq!(json["operator_model"]["correspondence"], "truth");
    assert_eq!(json["subjects"].as_object().unwrap().len(), 2);
    assert_eq!(std::fs::read_dir(&tasks).unwrap().count(), 8);
    assert!(
        json["anova"]["throughput_bps"]["F"].is_number(),
        "{}",
        json["anova"]
    );
    // The study still holds its four recordings, the task sessions aside.
    let inspect = warpbench(["inspect", "--study", study, "--json", "--trim-start-s", "5"]);
    assert!(inspect.status.success(), "{}", stderr(&inspect));
    let recordings: serde_json::Value = serde_json::from_slice(&inspect.stdout).unwrap();
    assert_eq!(recordings["recordings"].as_object().unwrap().len(), 4);
    // Without the truth the operator is the held-out variable similarity.
    std::fs::remove_file(dir.path().join("truth.json")).unwrap();
    let output = warpbench([
        "task",
        "--study",
        study,
        "--trim-start-s",
        "5",
        "--test",
        "4",
        "--json",
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(
        json["operator_model"]["correspondence"],
        "held_out_variable_similarity"
    );
}

#[cfg(feature = "figures")]
#[test]
fn the_task_figures_draw_the_numbers_task_prints() {
    let dir = tempfile::tempdir().unwrap();
    let output = warpbench(["task", "--json"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    for figure in ["task-throughput", "task-fitts", "task-paths"] {
        let svg_path = dir.path().join(format!("{figure}.svg"));
        let out = warpbench([
            "figure",
            "--figure",
            figure,
            "--out",
            svg_path.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{figure}: {}", stderr(&out));
        let text = std::fs::read_to_string(&svg_path).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        match figure {
            "task-throughput" => {
                for model in Model::ALL {
                    let bar = doc
                        .descendants()
                        .find(|n| n.attribute("data-model") == Some(model.name()))
                        .unwrap_or_else(|| panic!("a bar for {model}"));
                    let drawn: f64 = bar.attribute("data-mean-bps").unwrap().parse().unwrap();
                    let printed = json["summary"]["throughput_bps"][model.name()]["mean"]
                        .as_f64()
                        .unwrap();
                    assert_eq!(drawn, printed, "{model}");
                }
                let significant: Vec<(String, String)> = json["anova"]["throughput_bps"]["tukey"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .filter(|t| t["significant"] == true)
                    .map(|t| {
                        (
                            t["a"].as_str().unwrap().to_owned(),
                            t["b"].as_str().unwrap().to_owned(),
                        )
                    })
                    .collect();
                let brackets: Vec<(String, String)> = doc
                    .descendants()
                    .filter(|n| n.attribute("class") == Some("tukey"))
                    .map(|n| {
                        (
                            n.attribute("data-a").unwrap().to_owned(),
                            n.attribute("data-b").unwrap().to_owned(),
                        )
                    })
                    .collect();
                assert!(!significant.is_empty(), "the demo's verdict has pairs");
                assert_eq!(brackets.len(), significant.len(), "{brackets:?}");
                for pair in &significant {
                    assert!(brackets.contains(pair), "{pair:?} in {brackets:?}");
                }
            }
            "task-fitts" => {
                let lines = doc
                    .descendants()
                    .filter(|n| n.attribute("class") == Some("fitts-line"))
                    .count();
                assert_eq!(lines, 4);
            }
            _ => {
                for model in Model::ALL {
                    let paths = doc
                        .descendants()
                        .find(|n| {
                            n.attribute("data-series")
                                .is_some_and(|s| s == format!("paths/{}", model.name()))
                        })
                        .unwrap_or_else(|| panic!("paths of {model}"));
                    assert_eq!(paths.attribute("data-trials"), Some("13"));
                }
            }
        }
    }
}

#[cfg(feature = "rerun")]
#[test]
fn task_rrd_logs_every_block_and_verifies() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("task.rrd");
    let output = warpbench([
        "task",
        "--subject",
        "03",
        "--rrd",
        rrd.to_str().unwrap(),
        "--json",
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let bytes = std::fs::read(&rrd).unwrap();
    assert!(bytes.len() > 50_000, "{} bytes", bytes.len());
    crate::support::rrd_verifies(&rrd, "task --rrd");
}

#[test]
fn a_live_block_selects_by_dwell_times_out_and_refuses_to_end_early() {
    use warpbench::task::live::{LiveBlock, Sample};
    let spec = TaskSpec {
        targets: 3,
        amplitudes_m: vec![0.1],
        widths_m: vec![0.02],
        dwell_s: 0.3,
        timeout_s: 1.0,
    };
    let centre = Point::new(0.15, 0.52);
    let meta = BlockMeta {
        subject: "01".into(),
        mapping_json: String::new(),
        model: "similarity".into(),
        operator: OperatorKind::Pointer,
        seed: None,
        test: None,
        spec,
        centre_m: [centre.x, centre.y],
        tlx: None,
    };
    let at = |k: usize, p: Point| Sample {
        time_s: operator::sample_time_s(k, 100.0),
        hand_m: p,
        reached_m: p,
        clamped: false,
    };
    let mut live = LiveBlock::start(
        meta,
        at(0, centre),
        &warpbench::robot::reach_check::BuiltinPr2,
    )
    .unwrap();
    let mut k = 0;
    let mut ends = Vec::new();
    let mut interrupted = None;
    while let Some((target, width)) = live.target() {
        assert_eq!(width, 0.02);
        let (_, step) = live.position();
        let onset = k;
        loop {
            k += 1;
            // Trial 2 never reaches its target; the others jump there after 0.2 s.
            let p = if step != 2 && k - onset >= 20 {
                target
            } else {
                centre
            };
            if let Some(kind) = live.sample(at(k, p)) {
                ends.push((kind, k - onset));
                break;
            }
        }
        if ends.len() == 2 {
            interrupted = Some(live.clone());
        }
    }
    assert!(live.is_done());
    assert_eq!(
        live.sample(at(k + 1, centre)),
        None,
        "samples after the end are ignored"
    );
    assert_eq!(
        ends,
        vec![
            (EventKind::Selection, 50),
            (EventKind::Selection, 50),
            (EventKind::Timeout, 100),
            (EventKind::Selection, 50),
        ]
    );
    let block = live.finish().unwrap();
    let trials = score::trials(&block).unwrap();
    assert_eq!(trials.len(), 3);
    for (t, (selected, mt)) in trials.iter().zip([(true, 0.5), (false, 1.0), (true, 0.5)]) {
        assert_eq!(t.selected, selected);
        assert!((t.movement_time_s - mt).abs() < 1e-9, "{t:?}");
    }
    let error = interrupted.unwrap().finish().unwrap_err().to_string();
    assert!(error.contains("2 of its 4 trials ended"), "{error}");
}

#[test]
fn blocks_run_in_a_williams_latin_square() {
    assert_eq!(plan::block_order(0, 4), vec![0, 1, 3, 2]);
    for n in 1..=8usize {
        let rows: Vec<Vec<usize>> = (0..n).map(|s| plan::block_order(s, n)).collect();
        for row in &rows {
            let mut sorted = row.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, (0..n).collect::<Vec<_>>(), "a permutation: {row:?}");
        }
        for position in 0..n {
            let mut column: Vec<usize> = rows.iter().map(|r| r[position]).collect();
            column.sort_unstable();
            assert_eq!(
                column,
                (0..n).collect::<Vec<_>>(),
                "n {n}, position {position}"
            );
        }
        if n % 2 == 0 {
            let mut follows = std::collections::BTreeSet::new();
            for row in &rows {
                for w in row.windows(2) {
                    assert!(follows.insert((w[0], w[1])), "n {n}: {w:?} twice");
                }
            }
            assert_eq!(follows.len(), n * (n - 1));
        }
        // Keyed by the subject: the (n + 1)-th subject starts the square again.
        assert_eq!(plan::block_order(n, n), rows[0]);
    }
}
