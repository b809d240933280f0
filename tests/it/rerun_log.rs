//! The Rerun stream: what is logged, decoded back from Rerun's own
//! memory sink and `.rrd` decoder; `warpbench log` end to end, verified by the
//! official `rerun` CLI when it is on PATH; `warpbench serve`.

use std::collections::{BTreeMap, BTreeSet};

use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::{LineStrips2D, Points2D, Scalars, TextDocument};

use warpbench::demo::demo_study;
use warpbench::eval::{self, metric};
use warpbench::fit::Model;
use warpbench::fit::grid::{Grid, GridSpec};
use warpbench::progress::NoProgress;
use warpbench::sim::SimOptions;
use warpbench::study::Study;
use warpbench::viz::rerun::{self as rr, LogOptions};

use crate::support::{arg, stderr, warpbench};

fn small_study() -> Study {
    let options = SimOptions {
        seed: 5,
        subjects: 2,
    };
    demo_study::<warpbench::fit::Planar>(&options, &Default::default(), &NoProgress)
        .unwrap()
        .study
}

/// The data chunks of a stream, by entity path (blueprint stores left out).
pub(crate) fn recording_chunks(
    msgs: impl IntoIterator<Item = LogMsg>,
) -> BTreeMap<String, Vec<Chunk>> {
    let mut by_path: BTreeMap<String, Vec<Chunk>> = BTreeMap::new();
    for msg in msgs {
        if let LogMsg::ArrowMsg(store, arrow) = &msg
            && store.is_recording()
        {
            let chunk = Chunk::from_arrow_msg(arrow).expect("a valid chunk");
            let path = chunk.entity_path().to_string();
            let path = path.trim_start_matches('/');
            // Rerun's own recording properties are not ours.
            if !path.starts_with("__") {
                by_path.entry(path.to_owned()).or_default().push(chunk);
            }
        }
    }
    by_path
}

fn positions(chunks: &[Chunk]) -> Vec<[f32; 2]> {
    let component = Points2D::descriptor_positions().component;
    chunks
        .iter()
        .flat_map(|c| c.iter_component::<rerun::components::Position2D>(component))
        .flat_map(|batch| batch.iter().map(|p| [p.x(), p.y()]).collect::<Vec<_>>())
        .collect()
}

fn strips(chunks: &[Chunk]) -> Vec<Vec<[f32; 2]>> {
    let component = LineStrips2D::descriptor_strips().component;
    chunks
        .iter()
        .flat_map(|c| c.iter_component::<rerun::components::LineStrip2D>(component))
        .flat_map(|batch| {
            batch
                .iter()
                .map(|s| s.0.iter().map(|v| [v.x(), v.y()]).collect::<Vec<_>>())
                .collect::<Vec<_>>()
        })
        .collect()
}

fn scalars(chunks: &[Chunk]) -> Vec<f64> {
    let component = Scalars::descriptor_scalars().component;
    chunks
        .iter()
        .flat_map(|c| c.iter_component::<rerun::components::Scalar>(component))
        .flat_map(|batch| batch.iter().map(|s| s.0.0).collect::<Vec<_>>())
        .collect()
}

fn times_s(chunks: &[Chunk]) -> Vec<f64> {
    chunks
        .iter()
        .filter_map(|c| {
            c.timelines().get(&rerun::TimelineName::from(
                warpbench::viz::entities::TIMELINE,
            ))
        })
        .flat_map(|t| t.times_raw().iter().map(|&ns| ns as f64 * 1e-9))
        .collect()
}

/// Entity paths, row counts, positions, times and error values of the stream,
/// against the study, the core's mappings and the validation.
#[test]
fn the_stream_holds_every_entity_with_the_cores_numbers() {
    let study = small_study();
    let options = LogOptions::default();
    let step = options.step().unwrap();
    assert_eq!(step, 12, "10 Hz of 120 Hz pairs");
    let (rec, storage) =
        rerun::RecordingStreamBuilder::new(warpbench::viz::entities::APPLICATION_ID)
            .memory()
            .unwrap();
    let summary =
        rr::log_study::<warpbench::fit::Planar>(&rec, &study, &options, &NoProgress).unwrap();
    let chunks = recording_chunks(storage.take());
    assert_eq!(summary.recordings, study.recordings().count());
    assert_eq!(summary.subjects, 2);

    // Every entity of docs/design.md §3, and nothing else but the axis flip.
    let mut expected = BTreeSet::from(["study/errors".to_owned(), "subject".to_owned()]);
    for subject in &study.subjects {
        for name in [
            "original",
            "traditional",
            "similarity",
            "affine",
            "variable_similarity",
        ] {
            expected.insert(format!("subject/{}/warp/{name}", subject.id));
        }
        for recording in &subject.recordings {
            let base = format!("subject/{}/{}", subject.id, recording.name);
            expected.insert(format!("{base}/robot"));
            expected.insert(format!("{base}/human_raw"));
            for model in Model::ALL {
                expected.insert(format!("{base}/human_mapped/{}", model.name()));
                expected.insert(format!("{base}/error/{}", model.name()));
            }
        }
    }
    let logged: BTreeSet<String> = chunks.keys().cloned().collect();
    assert_eq!(logged, expected);

    // The subject's own mappings, as the core fits them.
    let stats = eval::StudyStats::new(&study, 60).unwrap();
    let mappings = eval::subject_mappings(&study, &stats, false).unwrap();
    let subject = &study.subjects[1];
    let recording = &subject.recordings[3];
    let pairs = recording.prepared.pairs.as_ref();
    let base = format!("subject/{}/{}", subject.id, recording.name);
    let rows = pairs.len().div_ceil(step);

    let robot = &chunks[&format!("{base}/robot")];
    let cursor = positions(robot);
    assert_eq!(cursor.len(), rows);
    assert_eq!(
        strips(robot),
        vec![cursor.clone()],
        "path = cursor positions"
    );
    for (j, p) in cursor.iter().enumerate() {
        let truth = pairs.robot_m[j * step];
        assert_eq!(*p, [truth.x as f32, truth.y as f32]);
    }
    let t = times_s(robot);
    assert_eq!(t.len(), rows);
    assert!((t[0] - f64::from(pairs.sample_index[0]) / 120.0).abs() < 1e-9);
    let last = (rows - 1) * step;
    assert!((t[rows - 1] - f64::from(pairs.sample_index[last]) / 120.0).abs() < 1e-9);
    assert!(
        t[0] >= 20.0,
        "the trim's first 20 s are not logged: {}",
        t[0]
    );

    for model in Model::ALL {
        let mapping = &mappings[1].as_ref().unwrap()[model];
        assert_eq!(mapping.model(), model);
        let mapped = positions(&chunks[&format!("{base}/human_mapped/{}", model.name())]);
        assert_eq!(mapped.len(), rows);
        let h = pairs.human_m[last];
        let f = mapping.apply(h);
        assert_eq!(mapped[rows - 1], [f.x as f32, f.y as f32]);
        assert_ne!(
            mapped[rows - 1],
            [h.x as f32, h.y as f32],
            "actually mapped"
        );

        let errors = scalars(&chunks[&format!("{base}/error/{}", model.name())]);
        let all = metric::centred_distances(mapping, pairs);
        assert_eq!(errors.len(), rows);
        for (j, e) in errors.iter().enumerate() {
            assert_eq!(*e, all[j * step]);
        }
    }

    // Warps: the grid's lines, warped by the subject's mapping.
    let grid = Grid::regular(&GridSpec::default()).unwrap();
    let original = strips(&chunks[&format!("subject/{}/warp/original", subject.id)]);
    assert_eq!(original.len(), grid.lines.len());
    let warped = strips(&chunks[&format!("subject/{}/warp/affine", subject.id)]);
    let truth = grid.warped(&mappings[1].as_ref().unwrap()[Model::Affine]);
    assert_eq!(warped.len(), truth.lines.len());
    let (p, q) = (warped[7][5], truth.lines[7][5]);
    assert_eq!(p, [q.x as f32, q.y as f32]);

    // The table: the validation's numbers, as text.
    let text_component = TextDocument::descriptor_text().component;
    let doc: Vec<String> = chunks["study/errors"]
        .iter()
        .flat_map(|c| c.iter_component::<rerun::components::Text>(text_component))
        .flat_map(|b| b.iter().map(|t| t.as_str().to_owned()).collect::<Vec<_>>())
        .collect();
    assert_eq!(doc.len(), 1);
    let validation = summary.validation.expect("2 subjects validate");
    let test4 = validation.test(eval::Test::OtherSubjects).unwrap();
    let mean_mm = test4.model_summary()[Model::Similarity].mean_m * 1e3;
    assert!(doc[0].contains(&format!("{mean_mm:.2} ±")), "{}", doc[0]);
    assert!(doc[0].contains(&eval::test_sentence(test4)));
}

/// A lower rate logs fewer samples; every pair at 120 Hz.
#[test]
fn the_rate_sets_the_step() {
    let rate = |rate_hz| {
        LogOptions {
            rate_hz,
            ..Default::default()
        }
        .step()
    };
    assert_eq!(rate(120.0).unwrap(), 1);
    assert_eq!(rate(500.0).unwrap(), 1);
    assert_eq!(rate(10.0).unwrap(), 12);
    assert!(rate(0.0).is_err());
    assert!(rate(f64::NAN).is_err());
}

/// `warpbench log` writes an `.rrd` that Rerun's decoder reads back (data and
/// blueprint) and the official CLI verifies; bad requests fail cleanly.
#[test]
fn log_writes_a_verified_rrd_atomically() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("study.rrd");
    let sessions = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions");
    let output = warpbench(["log", "--study", arg(&sessions), "--rrd", arg(&rrd)]);
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(stderr(&output).contains("wrote"), "{}", stderr(&output));

    let bytes = std::fs::read(&rrd).unwrap();
    let msgs: Vec<LogMsg> = DecoderApp::decode_lazy(bytes.as_slice())
        .collect::<Result<_, _>>()
        .expect("the .rrd decodes");
    let blueprint_msgs = msgs.iter().filter(|m| !m.store_id().is_recording()).count();
    assert!(blueprint_msgs > 5, "the blueprint is in the file");
    let chunks = recording_chunks(msgs);
    // The sample: one subject, two recordings — validated as far as it goes.
    assert!(chunks.contains_key("subject/01/s01_m1_v1/human_mapped/variable_similarity"));
    assert!(chunks.contains_key("subject/01/s01_m5_v2/error/affine"));
    assert!(chunks.contains_key("subject/01/warp/similarity"));
    let text_component = TextDocument::descriptor_text().component;
    let doc: String = chunks["study/errors"]
        .iter()
        .flat_map(|c| c.iter_component::<rerun::components::Text>(text_component))
        .flat_map(|b| b.iter().map(|t| t.as_str().to_owned()).collect::<Vec<_>>())
        .collect();
    // One subject: tests 1–3 are validated, test 4 and the ANOVA say why not.
    assert!(doc.contains("| Test 3 (n = 1) |"), "{doc}");
    assert!(
        doc.contains("Test 4 not run: the study has one subject"),
        "{doc}"
    );
    assert!(doc.contains("Test 1, statistics: the ANOVA"), "{doc}");

    crate::support::rrd_verifies(&rrd, &rrd.display().to_string());

    // An unknown subject: a clear error, no file written.
    let missing = dir.path().join("none.rrd");
    let output = warpbench([
        "log",
        "--study",
        arg(&sessions),
        "--subject",
        "42",
        "--rrd",
        arg(&missing),
    ]);
    assert!(!output.status.success());
    assert!(
        stderr(&output).contains("no subject \"42\""),
        "{}",
        stderr(&output)
    );
    assert!(!missing.exists());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers.len(), 1, "{leftovers:?}");
}

/// `warpbench serve` prints the viewer URL first, serves the page on
/// loopback, and stops cleanly on SIGINT.
#[cfg(feature = "web")]
#[test]
fn serve_prints_the_url_serves_and_stops_on_ctrl_c() {
    let sessions = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions");
    let line = serve_until_logged(&["--study", arg(&sessions)]);
    assert!(line.contains("serving 2 recordings"), "{line}");
}

/// `serve --dims 3` serves a 3-D study: the 3-D loader, its 24 recordings
/// counted when the server says it is serving.
#[cfg(feature = "web")]
#[test]
fn serve_dims_3_streams_a_3d_study() {
    let dir = tempfile::tempdir().unwrap();
    let study = crate::support::simulated_study3(dir.path());
    let line = serve_until_logged(&["--dims", "3", "--study", arg(&study)]);
    assert!(
        line.contains("serving 24 recordings of 2 subjects"),
        "{line}"
    );
}

/// `serve --urdf` serves the study with the reach views of the arm (the
/// same views `log --urdf` writes, tested there); a description that
/// cannot be read stops it before it serves, naming the file.
#[cfg(feature = "web")]
#[test]
fn serve_urdf_serves_the_reach_views_and_refuses_a_bad_robot() {
    let sessions = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions");
    if let Some(robots) = crate::urdf::shared_robots() {
        let so101 = robots.join("so101/so101_new_calib.urdf");
        let line = serve_until_logged(&["--study", arg(&sessions), "--urdf", arg(&so101)]);
        assert!(line.contains("serving 2 recordings"), "{line}");
    }
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.urdf");
    std::fs::write(&bad, "<robot name=\"x\"><link name=\"a\"/>").unwrap();
    let output = warpbench(["serve", "--study", arg(&sessions), "--urdf", arg(&bad)]);
    assert!(!output.status.success());
    let err = stderr(&output);
    assert!(
        err.contains("bad.urdf") && !err.contains("serving"),
        "{err}"
    );
}

/// Runs `serve ARGS` on ports the OS gave, checks the URL, the page and the
/// gRPC port, waits for the "serving …" line, interrupts the server and
/// checks it stopped cleanly.
#[cfg(feature = "web")]
fn serve_until_logged(args: &[&str]) -> String {
    use std::io::{BufRead, BufReader, Read, Write};
    let (mut child, ports) = crate::support::spawn_serve(args, std::process::Stdio::piped());
    let mut page = String::new();
    let mut stream = std::net::TcpStream::connect(("127.0.0.1", ports.page)).unwrap();
    stream
        .write_all(b"GET / HTTP/1.0\r\nHost: localhost\r\n\r\n")
        .unwrap();
    stream.read_to_string(&mut page).unwrap();
    assert!(
        page.starts_with("HTTP/1.1 200") || page.starts_with("HTTP/1.0 200"),
        "{page:.200}"
    );
    // The gRPC server binds on its own thread: poll until it listens (a
    // hang guard of 60 s).
    let grpc_open = (0..600).any(|_| {
        std::net::TcpStream::connect(("127.0.0.1", ports.grpc)).is_ok() || {
            std::thread::sleep(std::time::Duration::from_millis(100));
            false
        }
    });
    assert!(grpc_open, "gRPC port open");

    // Wait until the study is logged, then interrupt.
    let mut errors = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    while errors.read_line(&mut line).unwrap() > 0 && !line.contains("Ctrl-C stops") {
        line.clear();
    }
    let status = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let mut rest = String::new();
    errors.read_to_string(&mut rest).unwrap();
    let status = child.wait().unwrap();
    assert!(status.success(), "{rest}");
    line
}

/// `teleop --rrd`: the replay's arm, cursors, mimicked path and tracking
/// error decode back; the reached hand is the library's `teleop::drive` at
/// every second sample and each arm ends at it; the official CLI verifies it.
#[test]
fn teleop_rrd_holds_the_driven_arm_and_verifies() {
    use warpbench::eval::{StudyStats, Test};
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("teleop.rrd");
    let sessions = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions");
    let output = warpbench([
        "teleop",
        "--study",
        arg(&sessions),
        "--recording",
        "s01_m1_v1",
        "--model",
        "similarity",
        "--rrd",
        arg(&rrd),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let bytes = std::fs::read(&rrd).unwrap();
    let msgs: Vec<LogMsg> = DecoderApp::decode_lazy(bytes.as_slice())
        .collect::<Result<_, _>>()
        .expect("the .rrd decodes");
    let chunks = recording_chunks(msgs);
    let base = "teleop/s01_m1_v1";

    let study =
        warpbench::io::study_folder::load_study(&sessions, &Default::default(), &NoProgress)
            .unwrap()
            .study;
    let stats = StudyStats::new(&study, 60).unwrap();
    let (s, r) = (0, 0);
    assert_eq!(study.subjects[s].recordings[r].name, "s01_m1_v1");
    let mapping = eval::protocol::fit_unit(
        &study,
        &stats,
        Test::SameRecording,
        (s, r),
        Model::Similarity,
        false,
    )
    .unwrap();
    let pairs = study.subjects[s].recordings[r].prepared.pairs.as_ref();
    let steps = warpbench::teleop::drive(&mapping, pairs.human_m, 120.0);
    let expected: Vec<[f32; 2]> = steps
        .iter()
        .step_by(2)
        .map(|s| [s.reached_m.x as f32, s.reached_m.y as f32])
        .collect();
    let reached = positions(&chunks[&format!("{base}/similarity/reached")]);
    assert_eq!(reached, expected);
    let arms = strips(&chunks[&format!("{base}/similarity/arm")]);
    assert_eq!(arms.len(), expected.len());
    for (arm, hand) in arms.iter().zip(&expected) {
        assert_eq!(arm.len(), 3);
        assert_eq!(arm[0], [0.0, 0.0]);
        assert!((arm[2][0] - hand[0]).abs() < 1e-6 && (arm[2][1] - hand[1]).abs() < 1e-6);
    }
    assert_eq!(
        strips(&chunks[&format!("{base}/robot_path")])[0].len(),
        pairs.len()
    );
    let errors = scalars(&chunks[&format!("{base}/tracking_error/similarity")]);
    assert_eq!(errors.len(), expected.len());
    assert!(errors.iter().all(|e| e.is_finite() && *e >= 0.0));

    crate::support::rrd_verifies(&rrd, &rrd.display().to_string());
    // --rrd needs one recording.
    let output = warpbench(["teleop", "--study", arg(&sessions), "--rrd", arg(&rrd)]);
    assert!(!output.status.success());
    assert!(
        stderr(&output).contains("--recording"),
        "{}",
        stderr(&output)
    );
}

/// The `Asset3D` meshes under `robot_model/<robot>/visual_geometries/`.
fn mesh_count(chunks: &BTreeMap<String, Vec<Chunk>>, robot: &str) -> usize {
    let blob = rerun::Asset3D::descriptor_blob().component;
    let root = format!("robot_model/{robot}/visual_geometries/");
    chunks
        .iter()
        .filter(|(path, _)| path.starts_with(&root))
        .filter(|(_, c)| {
            c.iter().any(|c| {
                c.iter_component::<rerun::components::Blob>(blob)
                    .next()
                    .is_some()
            })
        })
        .count()
}

/// `teleop --urdf --rrd` draws the SO-101 from its own meshes: Rerun's
/// URDF loader logs one `Asset3D` a visual mesh and the joints at rest on
/// `tf_static`; every moving joint then carries, at each logged sample, the
/// transform the library's own drive gives (its parent and child links'
/// frames, float32); the official CLI verifies the file. A description
/// whose mesh is gone is drawn without it, the mesh named once.
#[test]
fn teleop_rrd_draws_a_urdf_arm_from_its_meshes() {
    use rerun::Transform3D;
    use warpbench::eval::{StudyStats, Test};
    let Some(robots) = crate::urdf::shared_robots() else {
        return;
    };
    let urdf = robots.join("so101/so101_new_calib.urdf");
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("so101.rrd");
    let sessions = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions");
    let output = warpbench([
        "teleop",
        "--study",
        arg(&sessions),
        "--recording",
        "s01_m1_v1",
        "--model",
        "similarity",
        "--urdf",
        arg(&urdf),
        "--rrd",
        arg(&rrd),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(
        !stderr(&output).contains("without a mesh"),
        "{}",
        stderr(&output)
    );
    let bytes = std::fs::read(&rrd).unwrap();
    let msgs: Vec<LogMsg> = DecoderApp::decode_lazy(bytes.as_slice())
        .collect::<Result<_, _>>()
        .expect("the .rrd decodes");
    let chunks = recording_chunks(msgs);

    let description = warpbench::io::urdf::read_description(&urdf).unwrap();
    let visual_meshes = description
        .links
        .iter()
        .flat_map(|l| &l.visual)
        .filter(|v| matches!(v.geometry, urdf_rs::Geometry::Mesh { .. }))
        .count();
    let meshes = mesh_count(&chunks, &description.name);
    assert_eq!(meshes, visual_meshes, "one Asset3D a visual mesh");
    assert!(chunks.contains_key("tf_static"), "the joints at rest");

    let chain = warpbench::io::urdf::load_chain(&urdf, &Default::default()).unwrap();
    let study =
        warpbench::io::study_folder::load_study(&sessions, &Default::default(), &NoProgress)
            .unwrap()
            .study;
    let stats = StudyStats::new(&study, 60).unwrap();
    let mapping = eval::protocol::fit_unit(
        &study,
        &stats,
        Test::SameRecording,
        (0, 0),
        Model::Similarity,
        false,
    )
    .unwrap();
    let pairs = study.subjects[0].recordings[0].prepared.pairs.as_ref();
    let robot = warpbench::robot::choice::Robot::Chain(std::sync::Arc::new(chain.clone()));
    let steps = warpbench::teleop::drive_robot(&robot, &mapping, pairs.human_m, 120.0);
    let kept: Vec<_> = steps.iter().step_by(2).collect();
    let translation = Transform3D::descriptor_translation().component;
    let quaternion = Transform3D::descriptor_quaternion().component;
    let child = Transform3D::descriptor_child_frame().component;
    let moving: Vec<_> = chain.joints.iter().filter(|j| j.kind.moves()).collect();
    assert_eq!(moving.len(), 5);
    for (j, joint) in moving.iter().enumerate() {
        let path = format!("robot_model/joints/{}", joint.name);
        // The model's rest is static; the replay one row a kept sample.
        let joint_chunks: Vec<Chunk> = chunks[&path]
            .iter()
            .filter(|c| !c.is_static())
            .cloned()
            .collect();
        let got: Vec<[f32; 3]> = joint_chunks
            .iter()
            .flat_map(|c| c.iter_component::<rerun::components::Translation3D>(translation))
            .flat_map(|b| b.iter().map(|t| [t.x(), t.y(), t.z()]).collect::<Vec<_>>())
            .collect();
        let rotations: Vec<[f32; 4]> = joint_chunks
            .iter()
            .flat_map(|c| c.iter_component::<rerun::components::RotationQuat>(quaternion))
            .flat_map(|b| b.iter().map(|q| q.0.xyzw()).collect::<Vec<_>>())
            .collect();
        let children: Vec<String> = joint_chunks
            .iter()
            .flat_map(|c| c.iter_component::<rerun::components::TransformFrameId>(child))
            .flat_map(|b| b.iter().map(|f| f.as_str().to_owned()).collect::<Vec<_>>())
            .collect();
        assert_eq!(got.len(), kept.len(), "{path}");
        assert_eq!(rotations.len(), kept.len(), "{path}");
        assert!(
            children.iter().all(|c| *c == joint.child_link),
            "{path}: {children:?}"
        );
        for (k, step) in kept.iter().enumerate() {
            let (_, motion) = chain.joint_motions(&step.joints_rad)[j];
            let t = motion.translation.vector;
            let r = motion.rotation.coords;
            let (g, q) = (got[k], rotations[k]);
            for (a, b) in g.iter().zip([t.x, t.y, t.z]) {
                assert!(
                    (f64::from(*a) - b).abs() < 1e-6,
                    "{path} {k}: {g:?} vs {t:?}"
                );
            }
            let dot: f64 = q
                .iter()
                .zip([r.x, r.y, r.z, r.w])
                .map(|(a, b)| f64::from(*a) * b)
                .sum();
            assert!(dot.abs() > 1.0 - 1e-6, "{path} {k}: {q:?} vs {r:?}");
        }
    }
    crate::support::rrd_verifies(&rrd, &rrd.display().to_string());

    // Its base mesh gone: drawn without it, named once.
    let copy = dir.path().join("so101");
    std::fs::create_dir_all(copy.join("assets")).unwrap();
    for entry in std::fs::read_dir(robots.join("so101/assets")).unwrap() {
        let entry = entry.unwrap();
        if entry.file_name() != "base_so101_v2.stl" {
            std::fs::copy(entry.path(), copy.join("assets").join(entry.file_name())).unwrap();
        }
    }
    std::fs::copy(&urdf, copy.join("so101.urdf")).unwrap();
    let output = warpbench([
        "teleop",
        "--recording",
        "s01_m1_v1",
        "--model",
        "similarity",
        "--urdf",
        arg(&copy.join("so101.urdf")),
        "--rrd",
        arg(&rrd),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let err = stderr(&output);
    let named: Vec<&str> = err
        .lines()
        .filter(|l| l.contains("without a mesh"))
        .collect();
    assert_eq!(named.len(), 1, "{err}");
    assert!(named[0].contains("assets/base_so101_v2.stl"), "{err}");
    let bytes = std::fs::read(&rrd).unwrap();
    let msgs: Vec<LogMsg> = DecoderApp::decode_lazy(bytes.as_slice())
        .collect::<Result<_, _>>()
        .unwrap();
    let chunks = recording_chunks(msgs);
    let meshes = mesh_count(&chunks, &description.name);
    assert_eq!(meshes, visual_meshes - 1);
}

/// `log --ci`: every subject's node ellipses under each model, one closed
/// ring a node about the node's image under the subject's own mapping, and
/// the same spreads the library's bootstrap gives.
#[test]
fn log_ci_draws_each_subjects_node_ellipses_about_the_warped_nodes() {
    use warpbench::eval::EvalSpace;
    use warpbench::fit::Planar;
    use warpbench::fit::bootstrap::BootstrapOptions;
    let study = small_study();
    let bootstrap = BootstrapOptions {
        resamples: 80,
        ..BootstrapOptions::default()
    };
    let options = LogOptions {
        uncertainty: Some(bootstrap),
        ..LogOptions::default()
    };
    let (rec, storage) =
        rerun::RecordingStreamBuilder::new(warpbench::viz::entities::APPLICATION_ID)
            .memory()
            .unwrap();
    rr::log_study::<Planar>(&rec, &study, &options, &NoProgress).unwrap();
    let chunks = recording_chunks(storage.take());
    let nodes = Planar::ellipse_nodes();
    let stats = eval::StudyStats::<Planar>::of_study(&study, 60).unwrap();
    for (s, subject) in study.subjects.iter().enumerate() {
        let expected = eval::uncertainty::subject_uncertainty::<Planar>(
            subject,
            &stats.subjects[s],
            60,
            false,
            &bootstrap,
            &nodes,
        )
        .unwrap();
        for model in Model::ALL {
            let path = format!("subject/{}/warp/ellipses/{}", subject.id, model.name());
            let rings = strips(&chunks[&path]);
            assert_eq!(rings.len(), nodes.len(), "{path}");
            for (ring, spread) in rings.iter().zip(&expected[model].nodes) {
                assert_eq!(ring.len(), 33, "32 points, closed");
                assert_eq!(ring.first(), ring.last());
                // The ring's points average to its centre: the node's image.
                let n = (ring.len() - 1) as f64;
                let cx = ring[..32].iter().map(|p| p[0] as f64).sum::<f64>() / n;
                let cy = ring[..32].iter().map(|p| p[1] as f64).sum::<f64>() / n;
                assert!((cx - spread.image.x).abs() < 1e-5 && (cy - spread.image.y).abs() < 1e-5);
            }
        }
    }
    // Without --ci: no ellipses.
    let (rec, storage) =
        rerun::RecordingStreamBuilder::new(warpbench::viz::entities::APPLICATION_ID)
            .memory()
            .unwrap();
    rr::log_study::<Planar>(&rec, &study, &LogOptions::default(), &NoProgress).unwrap();
    assert!(
        !recording_chunks(storage.take())
            .keys()
            .any(|p| p.contains("ellipses"))
    );
}

/// A 3-D study's layout sets each warp view's eye (`EyeControls3D` in the
/// blueprint's own store, before the activation command): Table I's four
/// and one a subject; a 2-D layout sets none.
#[test]
fn the_3d_warp_views_get_an_eye_that_frames_the_lattice() {
    let eyes = |bytes: &[u8]| -> (usize, bool) {
        let msgs: Vec<LogMsg> = DecoderApp::decode_lazy(bytes)
            .collect::<Result<_, _>>()
            .expect("the .rrd decodes");
        let blueprint: Vec<&LogMsg> = msgs
            .iter()
            .filter(|m| !m.store_id().is_recording())
            .collect();
        let eyes = blueprint
            .iter()
            .filter_map(|m| match m {
                LogMsg::ArrowMsg(_, arrow) => Some(Chunk::from_arrow_msg(arrow).unwrap()),
                _ => None,
            })
            .filter(|c| c.entity_path().to_string().ends_with("/EyeControls3D"))
            .count();
        let activated_last = matches!(
            blueprint.last(),
            Some(LogMsg::BlueprintActivationCommand(_))
        );
        (eyes, activated_last)
    };
    let options3 = SimOptions {
        seed: 5,
        subjects: 2,
    };
    let study3 = demo_study::<warpbench::fit::Spatial>(&options3, &Default::default(), &NoProgress)
        .unwrap()
        .study;
    let log3 = LogOptions {
        segment_s: warpbench::fit::DEFAULT_SEGMENT_3D_S,
        rate_hz: 2.0,
        ..LogOptions::default()
    };
    let (bytes, _) = rr::study_rrd::<warpbench::fit::Spatial>(&study3, &log3, &NoProgress).unwrap();
    assert_eq!(eyes(&bytes), (4 + 2, true));
    let (bytes, _) = rr::study_rrd::<warpbench::fit::Planar>(
        &small_study(),
        &LogOptions {
            rate_hz: 2.0,
            ..LogOptions::default()
        },
        &NoProgress,
    )
    .unwrap();
    assert_eq!(eyes(&bytes), (0, true));
}

/// `log --reach` / `log --urdf`: the reach table as a document, and per
/// subject and model exactly the mapped targets `validate` counts out of
/// reach, drawn at `subject/<id>/reach/<model>/outside`; the file verifies.
#[test]
fn log_draws_the_targets_out_of_reach() {
    let dir = tempfile::tempdir().unwrap();
    let sessions = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions");
    let mut robots: Vec<Vec<String>> = vec![vec!["--reach".to_owned()]];
    if let Some(shared) = crate::urdf::shared_robots() {
        let so101 = shared.join("so101/so101_new_calib.urdf");
        robots.push(vec!["--urdf".to_owned(), so101.display().to_string()]);
    }
    for robot in robots {
        let rrd = dir.path().join("reach.rrd");
        let mut args = vec!["log", "--study", arg(&sessions), "--rrd", arg(&rrd)];
        args.extend(robot.iter().map(String::as_str));
        let output = warpbench(args);
        assert!(output.status.success(), "{}", stderr(&output));
        let mut args = vec!["validate", "--study", arg(&sessions), "--json"];
        args.extend(robot.iter().map(String::as_str));
        let validated = warpbench(args);
        assert!(validated.status.success(), "{}", stderr(&validated));
        let json: serde_json::Value = serde_json::from_slice(&validated.stdout).unwrap();
        let bytes = std::fs::read(&rrd).unwrap();
        let msgs: Vec<LogMsg> = DecoderApp::decode_lazy(bytes.as_slice())
            .collect::<Result<_, _>>()
            .expect("the .rrd decodes");
        let chunks = recording_chunks(msgs);
        let text_component = TextDocument::descriptor_text().component;
        let doc: String = chunks["study/reach"]
            .iter()
            .flat_map(|c| c.iter_component::<rerun::components::Text>(text_component))
            .flat_map(|b| b.iter().map(|t| t.as_str().to_owned()).collect::<Vec<_>>())
            .collect();
        let robot_name = json["reach"]["robot"].as_str().unwrap();
        assert!(doc.contains(robot_name), "{doc}");
        for model in Model::ALL {
            let cell = &json["reach"]["by_model"][model.name()]["01"];
            let unreached = cell["checked"].as_u64().unwrap() - cell["reached"].as_u64().unwrap();
            let path = format!("subject/01/reach/{}/outside", model.name());
            let drawn = chunks.get(&path).map_or(0, |c| positions(c).len());
            assert_eq!(drawn as u64, unreached, "{robot:?} {path}");
        }
        // An arm from its URDF: drawn from its meshes over its sampled workspace.
        let meshes = chunks
            .keys()
            .filter(|k| k.starts_with("robot_model/so101_new_calib/visual_geometries/"))
            .count();
        let workspace: usize = chunks.get("robot_model/workspace").map_or(0, |c| {
            c.iter()
                .flat_map(|c| {
                    c.iter_component::<rerun::components::Position3D>(
                        rerun::Points3D::descriptor_positions().component,
                    )
                })
                .map(|b| b.len())
                .sum()
        });
        if robot[0] == "--urdf" {
            let chain = warpbench::io::urdf::load_chain(
                std::path::Path::new(&robot[1]),
                &Default::default(),
            )
            .unwrap();
            assert!(meshes > 0, "the meshes");
            assert_eq!(workspace, chain.workspace().points_m.len());
        } else {
            assert_eq!(
                (meshes, workspace),
                (0, 0),
                "the built-in PR2 has no meshes"
            );
        }
        crate::support::rrd_verifies(&rrd, &format!("log {robot:?}"));
    }
}
