//! The lab exports (Motive CSV, Qualisys TSV, Vicon Nexus CSV, robot logs
//! as text): the files `tests/reference/exports_reference.py` writes, read
//! as pandas and scipy read them; one capture written in every format
//! imports to one session and aligns against a robot log; bad exports are
//! refused naming the file, the line and the problem.

use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use warpbench::io::import::c3d::{C3dWrite, c3d_bytes};
use warpbench::io::import::capture::{Capture, Keep, LengthUnit};
use warpbench::io::import::motive::{motive_text, read_motive};
use warpbench::io::import::nexus::read_nexus;
use warpbench::io::import::qualisys::read_qualisys;
use warpbench::io::import::robot_csv::{ColumnRef, RobotCsvSpec, TimeUnit, read_robot_csv};
use warpbench::io::import::text_table::Delimiter;
use warpbench::io::import::trc::trc_text;
use warpbench::io::mcap::read_session;
use warpbench::prep::shoulder::ShoulderFrame;
use warpbench::session::Session;

use crate::alloc_probe::allocations;
use crate::support::{arg, data_path, stderr, warpbench};

/// The tool offset the reference turns into each body's frame, metres.
const OFFSET_M: [f64; 3] = [0.02, -0.01, 0.05];

fn export(name: &str) -> PathBuf {
    data_path(&format!("exports/{name}"))
}

fn reader(name: &str) -> BufReader<File> {
    BufReader::new(File::open(export(name)).expect("the export is in tests/data"))
}

/// Printed by tests/reference/exports_reference.py (pandas 3.1.2, scipy
/// 1.17.1): file, series, valid frames, the sum of every valid coordinate
/// (m), frame 7 (m; NaN: a gap).
#[rustfmt::skip]
const REFERENCE: &[(&str, &str, usize, f64, [f64; 3])] = &[
    ("motive_1_23.csv", "RSHO", 48, 81.64645349999999, [0.2114201, 0.0141822, 1.4129486]),
    ("motive_1_23.csv", "LSHO", 48, 63.699190800000004, [-0.1426389, 0.0081219, 1.413942]),
    ("motive_1_23.csv", "RELB", 47, 72.0522378, [0.25512860000000004, 0.0634109, 1.1631657]),
    ("motive_1_23.csv", "RFIN", 44, 71.3569872, [f64::NAN, f64::NAN, f64::NAN]),
    ("motive_1_23.csv", "Hand+offset", 45, 74.89033310431273, [0.34337876977431303, 0.2722849186763502, 1.0447769971701413]),
    ("motive_1_23.csv", "Hand", 45, 70.8655865, [0.32954180000000005, 0.2434822, 1.0002917]),
    ("motive_3_0.csv", "RSHO", 48, 81.64645349999999, [0.2114201, 0.0141822, 1.4129486]),
    ("motive_3_0.csv", "LSHO", 48, 63.699190800000004, [-0.1426389, 0.0081219, 1.413942]),
    ("motive_3_0.csv", "RELB", 47, 72.0522378, [0.25512860000000004, 0.0634109, 1.1631657]),
    ("motive_3_0.csv", "RFIN", 44, 71.3569872, [f64::NAN, f64::NAN, f64::NAN]),
    ("motive_3_0.csv", "Hand+offset", 45, 74.89033310431273, [0.34337876977431303, 0.2722849186763502, 1.0447769971701413]),
    ("motive_3_0.csv", "Hand", 45, 70.8655865, [0.32954180000000005, 0.2434822, 1.0002917]),
    ("qtm_3d.tsv", "RSHO", 48, 81.64645300000001, [0.21142, 0.014182, 1.412949]),
    ("qtm_3d.tsv", "LSHO", 48, 63.699189999999994, [-0.14263900000000002, 0.008122, 1.413942]),
    ("qtm_3d.tsv", "RELB", 47, 72.052237, [0.255129, 0.06341100000000001, 1.163166]),
    ("qtm_3d.tsv", "RFIN", 44, 71.35698900000001, [f64::NAN, f64::NAN, f64::NAN]),
    ("qtm_3d_bare.tsv", "RSHO", 48, 81.64645300000001, [0.21142, 0.014182, 1.412949]),
    ("qtm_3d_bare.tsv", "LSHO", 48, 63.699189999999994, [-0.14263900000000002, 0.008122, 1.413942]),
    ("qtm_3d_bare.tsv", "RELB", 47, 72.052237, [0.255129, 0.06341100000000001, 1.163166]),
    ("qtm_3d_bare.tsv", "RFIN", 44, 71.35698900000001, [f64::NAN, f64::NAN, f64::NAN]),
    ("qtm_6d.tsv", "Hand", 45, 70.865587, [0.329542, 0.243482, 1.000292]),
    ("qtm_6d.tsv", "Hand+offset", 45, 74.8903336044, [0.34337896979, 0.27228471867, 1.04477729717]),
    ("nexus.csv", "Subject:RSHO", 48, 81.64645349999999, [0.2114201, 0.0141822, 1.4129486]),
    ("nexus.csv", "Subject:LSHO", 48, 63.699190800000004, [-0.1426389, 0.0081219, 1.413942]),
    ("nexus.csv", "Subject:RELB", 47, 72.0522378, [0.25512860000000004, 0.0634109, 1.1631657]),
    ("nexus.csv", "Subject:RFIN", 44, 71.3569872, [f64::NAN, f64::NAN, f64::NAN]),
];

fn read_capture(name: &str) -> Capture {
    let all = Keep::All;
    let read = if name.starts_with("motive") {
        read_motive(reader(name), &all).map_err(|e| e.to_string())
    } else if name.starts_with("qtm") {
        read_qualisys(reader(name), &all).map_err(|e| e.to_string())
    } else {
        read_nexus(reader(name), &all).map_err(|e| e.to_string())
    };
    read.unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// A series of `capture` by the reference's name: a marker, a body's
/// origin, or (`NAME+offset`) a body's point at [`OFFSET_M`].
fn series(capture: &Capture, name: &str) -> Vec<Option<[f64; 3]>> {
    if let Some(body) = name.strip_suffix("+offset").and_then(|b| capture.body(b)) {
        return body
            .poses
            .iter()
            .map(|p| p.and_then(|p| p.point(OFFSET_M)))
            .collect();
    }
    if let Some(body) = capture.body(name) {
        return body.poses.iter().map(|p| p.map(|p| p.origin_m)).collect();
    }
    let i = capture
        .labels
        .iter()
        .position(|l| l == name)
        .unwrap_or_else(|| panic!("no series {name} in {:?}", capture.labels));
    capture.marker(i).collect()
}

fn check_series(what: &str, got: &[Option<[f64; 3]>], valid: usize, sum: f64, frame7: [f64; 3]) {
    assert_eq!(got.iter().flatten().count(), valid, "{what}: valid frames");
    let total: f64 = got.iter().flatten().flatten().sum();
    assert!(
        (total - sum).abs() <= 1e-9,
        "{what}: sum {total} against {sum}"
    );
    match got[7] {
        None => assert!(
            frame7[0].is_nan(),
            "{what}: frame 7 is a gap here, not in pandas"
        ),
        Some(p) => {
            for (a, b) in p.iter().zip(frame7) {
                assert!(
                    (a - b).abs() <= 1e-12,
                    "{what}: frame 7 {p:?} against {frame7:?}"
                );
            }
        }
    }
}

#[test]
fn each_export_reads_to_the_pandas_reference() {
    for &(file, name, valid, sum, frame7) in REFERENCE {
        let capture = read_capture(file);
        assert_eq!(capture.frames(), 48, "{file}: frames");
        assert_eq!(capture.rate_hz, 120.0, "{file}: rate");
        let got = series(&capture, name);
        check_series(&format!("{file} {name}"), &got, valid, sum, frame7);
    }
    // The header's facts.
    let motive = read_capture("motive_1_23.csv");
    assert_eq!(motive.units, LengthUnit::Millimetre);
    assert!(
        motive.body("Hand").is_some_and(|b| b.oriented),
        "a quaternion body is oriented"
    );
    // Times come from the file (6 decimals in Motive, 5 in QTM), the
    // bare QTM export's from its frames.
    let time = |c: &Capture, f: usize| c.time_s(f);
    assert_eq!(time(&motive, 1), 0.008333);
    assert_eq!(time(&read_capture("qtm_3d.tsv"), 1), 0.00833);
    assert_eq!(time(&read_capture("qtm_3d_bare.tsv"), 1), 1.0 / 120.0);
    assert_eq!(time(&read_capture("nexus.csv"), 47), 47.0 / 120.0);
}

#[test]
fn robot_logs_read_to_the_pandas_reference() {
    // UR's RTDE recorder: recognised by its columns, no flags.
    let ur = read_robot_csv(reader("ur_rtde.csv"), &RobotCsvSpec::default(), None).unwrap();
    assert!(ur.ur_rtde);
    assert_eq!(ur.delimiter, Delimiter::Space);
    let points: Vec<Option<[f64; 3]>> = ur.points_m.iter().copied().map(Some).collect();
    check_series(
        "ur_rtde.csv",
        &points,
        48,
        9.456779000000001,
        [0.305588, -0.370188, 0.25056],
    );
    assert_eq!(ur.stamps_ns[0], 1_798_000_000_000_000_000);
    assert_eq!(ur.stamps_ns[47], 1_798_000_000_376_000_000);
    // Any controller's columns, named; milliseconds and millimetres.
    let spec = RobotCsvSpec {
        time_column: Some(ColumnRef::Name("time_ms".into())),
        time_unit: TimeUnit::Millisecond,
        position_columns: Some(["tool_x_mm", "tool_y_mm", "3"].map(|c| c.parse().unwrap())),
        joint_columns: None,
        length_unit: Some(LengthUnit::Millimetre),
    };
    let log = read_robot_csv(reader("robot_log.csv"), &spec, None).unwrap();
    assert_eq!(log.delimiter, Delimiter::Comma);
    let points: Vec<Option<[f64; 3]>> = log.points_m.iter().copied().map(Some).collect();
    check_series(
        "robot_log.csv",
        &points,
        48,
        27.105446999999998,
        [0.414034, -0.091895, 0.2535],
    );
    assert_eq!(log.stamps_ns[47], 235_000_000);
}

/// Markers × frames in millimetres (`None` a gap) as each format writes them.
struct LabCapture {
    labels: Vec<String>,
    /// Frame `f` at `f / 120` s.
    first_frame: usize,
    /// Frames × labels, millimetres.
    points_mm: Vec<Option<[f64; 3]>>,
}

impl LabCapture {
    fn frames(&self) -> usize {
        self.points_mm.len() / self.labels.len()
    }

    fn time_s(&self, f: usize) -> f64 {
        (self.first_frame + f) as f64 / 120.0
    }

    fn cells(&self, f: usize, digits: usize, gap: &str) -> Vec<String> {
        let n = self.labels.len();
        self.points_mm[f * n..(f + 1) * n]
            .iter()
            .flat_map(|p| match p {
                Some(p) => p.map(|c| format!("{c:.digits$}")).to_vec(),
                None => vec![gap.to_owned(); 3],
            })
            .collect()
    }

    /// OptiTrack Motive CSV 1.23, markers only (the library's writer).
    fn motive(&self) -> String {
        motive_text(&self.labels, 120.0, self.first_frame, &self.points_mm)
    }

    /// Qualisys QTM TSV, 3D, with the column header; unseen markers as zeros.
    fn qualisys(&self) -> String {
        let mut out = format!(
            "NO_OF_FRAMES\t{}\nNO_OF_CAMERAS\t6\nNO_OF_MARKERS\t{}\nFREQUENCY\t120\nNO_OF_ANALOG\t0\n\
             ANALOG_FREQUENCY\t0\nDESCRIPTION\t--\nTIME_STAMP\t2026-12-23, 10:00:00.000\t1.0\n\
             DATA_INCLUDED\t3D\nMARKER_NAMES\t{}\n",
            self.frames(),
            self.labels.len(),
            self.labels.join("\t")
        );
        let columns: Vec<String> = self
            .labels
            .iter()
            .flat_map(|l| ["X", "Y", "Z"].map(|a| format!("{l} {a}")))
            .collect();
        out += &format!("Frame\tTime\t{}\n", columns.join("\t"));
        for f in 0..self.frames() {
            out += &format!(
                "{}\t{:.9}\t{}\n",
                self.first_frame + f + 1,
                self.time_s(f),
                self.cells(f, 6, "0.000").join("\t")
            );
        }
        out
    }

    /// Vicon Nexus CSV: a Devices section, then the Trajectories.
    fn nexus(&self) -> String {
        let n = self.labels.len();
        let mut out = String::from("Devices\n1000\n,,Plate,\nFrame,Sub Frame,Fz\n,,N\n1,0,1.0\n\n");
        out += "Trajectories\n120\n";
        out += &format!(
            ",,{}\n",
            self.labels
                .iter()
                .map(|l| format!("Subject:{l},,"))
                .collect::<Vec<_>>()
                .join(",")
        );
        out += &format!("Frame,Sub Frame,{}\n", ["X", "Y", "Z"].repeat(n).join(","));
        out += &format!(",,{}\n", vec!["mm"; 3 * n].join(","));
        for f in 0..self.frames() {
            out += &format!(
                "{},0,{}\n",
                self.first_frame + f + 1,
                self.cells(f, 6, "").join(",")
            );
        }
        out
    }

    fn trc(&self) -> String {
        trc_text(&self.labels, 120.0, LengthUnit::Millimetre, &self.points_mm)
            .lines()
            .enumerate()
            .map(|(i, line)| {
                // trc_text stamps frame i at i/rate: shift to this capture's start.
                if i < 5 || line.is_empty() {
                    return format!("{line}\n");
                }
                let mut cells: Vec<String> = line.split('\t').map(str::to_owned).collect();
                let f: usize = cells[0].parse::<usize>().unwrap() - 1;
                cells[0] = (self.first_frame + f + 1).to_string();
                cells[1] = format!("{:.9}", self.time_s(f));
                format!("{}\n", cells.join("\t"))
            })
            .collect()
    }

    fn c3d(&self) -> Vec<u8> {
        c3d_bytes(&C3dWrite {
            labels: &self.labels,
            rate_hz: 120.0,
            units: LengthUnit::Millimetre,
            points: &self.points_mm,
        })
        .unwrap()
    }
}

/// A millimetre value a C3D's float32 and every text export hold exactly
/// (a multiple of 1/64 mm).
fn exact_mm(m: f64) -> f64 {
    (m * 1e3 * 64.0).round() / 64.0
}

fn import(
    human: &Path,
    robot: &Path,
    out: &Path,
    session: &Session,
    robot_flags: &[&str],
) -> Session {
    let human_arm = session.meta.human_arm_m.to_string();
    let robot_arm = session.meta.robot_arm_m.to_string();
    let mut args = vec![
        "import",
        "--human",
        arg(human),
        "--robot",
        arg(robot),
        "--hand",
        "RFIN",
        "--shoulder",
        "RSHO",
        "--medial",
        "LSHO",
        "--human-arm-m",
        &human_arm,
        "--robot-arm-m",
        &robot_arm,
        "--subject",
        "01",
        "--motion",
        "3",
        "--viewing",
        "1",
        "--out",
        arg(out),
    ];
    args.extend_from_slice(robot_flags);
    let output = warpbench(&args);
    assert!(
        output.status.success(),
        "{}: {}",
        human.display(),
        stderr(&output)
    );
    read_session(out).unwrap()
}

#[test]
fn one_capture_in_every_format_imports_to_one_session_and_aligns_against_a_robot_log() {
    let dir = tempfile::tempdir().unwrap();
    let direct = dir.path().join("direct");
    let output = warpbench([
        "simulate",
        "--subjects",
        "1",
        "--only",
        "s01_m3_v1",
        "--out",
        arg(&direct),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let simulated = read_session(&direct.join("s01_m3_v1.mcap")).unwrap();

    // The person in a lab frame: the shoulder frame placed and turned.
    let shoulder = nalgebra::Vector3::new(0.8, 1.9, 1.35);
    let right = nalgebra::Vector3::new(0.6f64.cos(), 0.6f64.sin(), 0.0);
    let frame = ShoulderFrame::new(shoulder, shoulder - 0.3 * right, Default::default()).unwrap();
    let tick = |stamp_ns: i64| (stamp_ns as f64 * 120.0 / 1e9).round() as usize;
    let first_frame = tick(simulated.human[0].stamp_ns);
    let frames = tick(simulated.human.last().unwrap().stamp_ns) - first_frame + 1;
    let fixed = |p: [f64; 3]| Some(frame.to_lab(p).map(exact_mm));
    let (rsho, lsho) = (fixed([0.0; 3]), fixed([-0.3, 0.0, 0.0]));
    let mut points_mm = Vec::new();
    let mut at = simulated.human.iter().peekable();
    for f in 0..frames {
        let hand = at
            .next_if(|s| tick(s.stamp_ns) == first_frame + f)
            .map(|s| {
                frame
                    .to_lab([s.position_m.x, s.position_m.y, s.z_m])
                    .map(exact_mm)
            });
        points_mm.extend([rsho, lsho, hand]);
    }
    let capture = LabCapture {
        labels: ["RSHO", "LSHO", "RFIN"].map(String::from).to_vec(),
        first_frame,
        points_mm,
    };
    // The robot's log: seconds and metres, X right, Y forward (no turn, no offset).
    let mut log = String::from("time,x,y,z,extra\n");
    for s in &simulated.robot {
        log += &format!(
            "{}.{:09},{:.12},{:.12},{:.12},0\n",
            s.stamp_ns / 1_000_000_000,
            s.stamp_ns % 1_000_000_000,
            s.position_m.x,
            s.position_m.y,
            s.z_m
        );
    }
    let robot = dir.path().join("robot.csv");
    std::fs::write(&robot, log).unwrap();
    let flags = ["--robot-axes", "xyz"];

    let files: [(&str, Vec<u8>); 5] = [
        ("trial.c3d", capture.c3d()),
        ("trial.trc", capture.trc().into_bytes()),
        ("motive.csv", capture.motive().into_bytes()),
        ("qtm.tsv", capture.qualisys().into_bytes()),
        ("nexus.csv", capture.nexus().into_bytes()),
    ];
    let mut sessions = Vec::new();
    for (name, bytes) in &files {
        let human = dir.path().join(name);
        std::fs::write(&human, bytes).unwrap();
        let study = dir.path().join(format!("study_{name}"));
        std::fs::create_dir_all(&study).unwrap();
        let out = study.join("s01_m3_v1.mcap");
        sessions.push((
            name,
            study,
            import(&human, &robot, &out, &simulated, &flags),
        ));
    }
    let (_, _, first) = &sessions[0];
    // The robot back as it was logged.
    assert_eq!(first.robot.len(), simulated.robot.len());
    for (a, b) in first.robot.iter().zip(&simulated.robot) {
        assert_eq!(a.stamp_ns, b.stamp_ns);
        assert!((a.position_m - b.position_m).norm() < 1e-12 && (a.z_m - b.z_m).abs() < 1e-12);
    }
    // The person: the simulated hand (to the 1/64 mm of the files), the
    // same in every format to 1e-9 m.
    assert_eq!(first.human.len(), simulated.human.len());
    for (a, b) in first.human.iter().zip(&simulated.human) {
        assert!(
            (a.position_m - b.position_m).norm() < 2e-5,
            "the hand moved"
        );
    }
    for (name, _, session) in &sessions[1..] {
        assert_eq!(session.human.len(), first.human.len(), "{name}: samples");
        // A C3D's frame 1 is at 0 s (this writer's first frame); the text
        // exports carry the simulated clock: the same steps from the start.
        let (a0, b0) = (session.human[0].stamp_ns, first.human[0].stamp_ns);
        for (a, b) in session.human.iter().zip(&first.human) {
            assert!(
                ((a.stamp_ns - a0) - (b.stamp_ns - b0)).abs() <= 1,
                "{name}: stamps"
            );
            let d = (a.position_m - b.position_m).norm() + (a.z_m - b.z_m).abs();
            assert!(d < 1e-9, "{name}: {d} m from the C3D's session");
        }
    }
    // Each aligns against the robot's log at the simulated study's offset.
    let offset = |study: &Path| -> i64 {
        let output = warpbench(["inspect", "--json", "--study", arg(study)]);
        assert!(output.status.success(), "{}", stderr(&output));
        let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
        json["recordings"]["s01_m3_v1"]["offset_samples"]
            .as_i64()
            .unwrap()
    };
    let expected = offset(&direct);
    for (name, study, _) in &sessions {
        assert_eq!(offset(study), expected, "{name}: alignment offset");
    }
}

/// Runs `import` on `human` (and a small robot log) and returns its stderr;
/// checks it failed, named the file, and wrote nothing.
fn refused(dir: &Path, name: &str, human: &str, flags: &[&str]) -> String {
    let human_path = dir.join(name);
    std::fs::write(&human_path, human).unwrap();
    let robot = dir.join("robot_ok.csv");
    std::fs::write(&robot, "t,x,y,z\n0,0,0.4,0\n0.01,0.01,0.4,0\n").unwrap();
    let out = dir.join(format!("{name}.mcap"));
    let mut args = vec![
        "import",
        "--human",
        arg(&human_path),
        "--robot",
        arg(&robot),
        "--shoulder",
        "RSHO",
        "--medial",
        "LSHO",
        "--human-arm-m",
        "0.6",
        "--robot-arm-m",
        "0.8",
        "--subject",
        "01",
        "--motion",
        "1",
        "--viewing",
        "1",
        "--out",
        arg(&out),
    ];
    if !flags.contains(&"--rigid-body") {
        args.extend(["--hand", "RFIN"]);
    }
    args.extend_from_slice(flags);
    let output = warpbench(&args);
    let message = stderr(&output);
    assert!(!output.status.success(), "{name}: accepted");
    assert!(
        message.contains(name),
        "{name}: the file is not named: {message}"
    );
    assert!(!message.contains("panicked"), "{name}: {message}");
    assert!(!out.exists(), "{name}: a session was written");
    message
}

#[test]
fn bad_exports_are_refused_naming_the_file_the_line_and_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let good = LabCapture {
        labels: ["RSHO", "LSHO", "RFIN"].map(String::from).to_vec(),
        first_frame: 0,
        points_mm: (0..40)
            .flat_map(|f| {
                let x = f as f64;
                [
                    Some([200.0, 0.0, 1400.0]),
                    Some([-100.0, 0.0, 1400.0]),
                    Some([300.0 + x, 200.0, 1000.0]),
                ]
            })
            .collect(),
    };
    let motive = good.motive();
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "cut.csv",
            motive[..motive.find(",ID,").unwrap()].to_owned(),
            "cut short",
        ),
        (
            "old.csv",
            motive.replacen("1.23", "1.10", 1),
            "format version \"1.10\"",
        ),
        (
            "rate.csv",
            motive.replace("Export Frame Rate,120.000000", "Export Frame Rate,0"),
            "Export Frame Rate",
        ),
        (
            "cell.csv",
            motive.replacen("301.000000", "3o1.0", 1),
            "line 9, column 9: \"3o1.0\" is not a number",
        ),
        (
            "back.csv",
            motive.replacen("2,0.016666667", "2,0.001", 1),
            "line 10: time 0.001 s does not come after",
        ),
        (
            "unit.csv",
            motive.replace("Millimeters", "Furlongs"),
            "\"Furlongs\"",
        ),
        (
            "short.csv",
            format!("{}\n", &motive[..motive.trim_end().rfind(',').unwrap()]),
            "10 cells, but the header names 11",
        ),
        (
            "nomarker.tsv",
            good.qualisys().replace("RFIN", "RHND"),
            "no marker \"RFIN\"; the file's labels: RSHO, LSHO, RHND",
        ),
        (
            "gaps.tsv",
            good.clone_with_hand(None).qualisys(),
            "marker \"RFIN\" has no valid sample",
        ),
        (
            "twice.csv",
            good.nexus().replacen("Subject:LSHO", "Subject:RSHO", 1),
            "\"Subject:RSHO\" appears twice",
        ),
        (
            "units.csv",
            good.nexus().replacen(",,mm,", ",,in,", 1),
            "\"in\"",
        ),
    ];
    for (name, text, expected) in &cases {
        let message = refused(dir, name, text, &[]);
        assert!(message.contains(expected), "{name}: {message}");
    }
    // A rigid body that is not in the file names those that are.
    let take = std::fs::read_to_string(export("motive_1_23.csv")).unwrap();
    let message = refused(dir, "body.csv", &take, &["--rigid-body", "Wand"]);
    assert!(
        message.contains("no rigid body \"Wand\"; the file's bodies: Hand"),
        "{message}"
    );
    // A robot log with a column named twice, or time running back.
    for (name, log, expected) in [
        (
            "dup.csv",
            "t,x,x,z\n0,0,0,0\n",
            "column \"x\" appears twice",
        ),
        (
            "back_robot.csv",
            "t,x,y,z\n0,0,0,0\n1,0,0,0\n0.5,0,0,0\n",
            "line 4: time 0.5 s",
        ),
        (
            "missing.csv",
            "t,x,y\n0,0,0\n",
            "name them (--position-columns",
        ),
    ] {
        let robot = dir.join(name);
        std::fs::write(&robot, log).unwrap();
        let human = dir.join("human_ok.csv");
        std::fs::write(&human, &motive).unwrap();
        let out = dir.join("robot_bad.mcap");
        let output = warpbench([
            "import",
            "--human",
            arg(&human),
            "--robot",
            arg(&robot),
            "--hand",
            "RFIN",
            "--shoulder",
            "RSHO",
            "--medial",
            "LSHO",
            "--human-arm-m",
            "0.6",
            "--robot-arm-m",
            "0.8",
            "--subject",
            "01",
            "--motion",
            "1",
            "--viewing",
            "1",
            "--out",
            arg(&out),
        ]);
        let message = stderr(&output);
        assert!(!output.status.success(), "{name}: accepted");
        assert!(
            message.contains(name) && message.contains(expected),
            "{name}: {message}"
        );
        assert!(!out.exists(), "{name}: written");
    }
}

impl LabCapture {
    fn clone_with_hand(&self, hand: Option<[f64; 3]>) -> Self {
        let n = self.labels.len();
        let mut points_mm = self.points_mm.clone();
        for f in 0..self.frames() {
            points_mm[f * n + n - 1] = hand;
        }
        Self {
            labels: self.labels.clone(),
            first_frame: self.first_frame,
            points_mm,
        }
    }
}

#[test]
fn a_rigid_body_is_the_hand_at_its_tool_offset() {
    // Motive's quaternions and QTM's matrices give the same hand, through
    // the body's frame: the reference's points (scipy), as imported.
    let dir = tempfile::tempdir().unwrap();
    let robot = dir.path().join("robot.csv");
    let mut log = String::from("t,x,y,z\n");
    for k in 0..40 {
        log += &format!("{},{},0.4,0\n", k as f64 / 120.0, 0.001 * k as f64);
    }
    std::fs::write(&robot, log).unwrap();
    let mut hands = Vec::new();
    for file in ["motive_1_23.csv", "qtm_6d.tsv"] {
        let out = dir.path().join(format!("{file}.mcap"));
        let output = warpbench([
            "import",
            "--human",
            arg(&export(file)),
            "--robot",
            arg(&robot),
            "--rigid-body",
            "Hand",
            "--rigid-body-offset-m",
            "0.02,-0.01,0.05",
            "--shoulder",
            "200,0,1400",
            "--medial",
            "-100,0,1400",
            "--human-arm-m",
            "0.6",
            "--robot-arm-m",
            "0.8",
            "--subject",
            "01",
            "--motion",
            "1",
            "--viewing",
            "1",
            "--out",
            arg(&out),
        ]);
        assert!(output.status.success(), "{file}: {}", stderr(&output));
        hands.push(read_session(&out).unwrap().human);
    }
    let capture = read_capture("motive_1_23.csv");
    let expected = series(&capture, "Hand+offset");
    // Frame 0 is the first sample; with a fixed shoulder frame at
    // (0.2, 0, 1.4) m (the files' millimetres) facing +y, medial to −x:
    // shoulder x = lab x − 0.2, y = lab y, z = lab z − 1.4.
    let p = expected[0].unwrap();
    for (k, hand) in hands.iter().enumerate() {
        let s = hand[0];
        assert!(
            (s.position_m.x - (p[0] - 0.2)).abs() < 1e-6,
            "{k}: x {}",
            s.position_m.x
        );
        assert!((s.position_m.y - p[1]).abs() < 1e-6, "{k}: y");
        assert!((s.z_m - (p[2] - 1.4)).abs() < 1e-6, "{k}: z");
    }
    // The two files agree to the 9 decimals QTM's matrix was written with.
    assert_eq!(hands[0].len(), hands[1].len());
    for (a, b) in hands[0].iter().zip(&hands[1]) {
        assert!((a.position_m - b.position_m).norm() < 2e-6);
    }
}

#[test]
fn a_long_export_streams_keeping_only_what_is_asked() {
    // 40 markers, 2 minutes at 120 Hz (~7 MB); the reader keeps two.
    let labels: Vec<String> = (0..40).map(|m| format!("M{m:02}")).collect();
    let frames = 14_400;
    let capture = LabCapture {
        labels: labels.clone(),
        first_frame: 0,
        points_mm: (0..frames * 40)
            .map(|i| Some([i as f64 * 0.001, 1.0, 2.0]))
            .collect(),
    };
    let text = capture.motive();
    let keep = Keep::Named {
        markers: vec!["M03".into(), "M39".into()],
        bodies: vec![],
    };
    let (read, counted) = allocations(|| read_motive(text.as_bytes(), &keep));
    let read = read.unwrap();
    assert_eq!(read.labels, ["M03", "M39"]);
    assert_eq!(read.frames(), frames);
    let result_bytes = read.points_m.len() * std::mem::size_of::<Option<[f64; 3]>>() + frames * 8;
    assert!(
        counted.peak_live < 2 * result_bytes + (1 << 20),
        "peak {} B for a result of {result_bytes} B (the text is {} B)",
        counted.peak_live,
        text.len()
    );
    let m39 = read.points_m[1].unwrap();
    assert!(
        (m39[0] - 39e-6).abs() < 1e-15 && m39[1] == 1e-3 && m39[2] == 2e-3,
        "{m39:?}"
    );
}

#[test]
#[ignore = "heavy: writes and streams a 2 GB Motive export"]
fn a_two_gigabyte_export_streams_from_disk_in_the_memory_of_its_result() {
    use std::io::Write as _;
    // 40 markers a row (1.2 kB), 1.75 M rows: 2.1 GB on disk. M00's x is
    // the frame number in micrometres; the other cells are the same each row.
    let labels: Vec<String> = (0..40).map(|m| format!("M{m:02}")).collect();
    let frames: usize = 1_750_000;
    let header = motive_text(&labels, 120.0, 0, &[]).replace(
        "Total Exported Frames,0,",
        &format!("Total Exported Frames,{frames},"),
    );
    let rest: String = (0..40)
        .map(|m| {
            if m == 0 {
                ",1.500000,2.500000".to_owned()
            } else {
                format!(
                    ",{:.6},{:.6},{:.6}",
                    100.0 + m as f64,
                    -250.125,
                    1234.5 + m as f64
                )
            }
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("take.csv");
    {
        let mut file = std::io::BufWriter::with_capacity(1 << 20, File::create(&path).unwrap());
        file.write_all(header.as_bytes()).unwrap();
        for f in 0..frames {
            writeln!(file, "{f},{:.9},{}.000{rest}", f as f64 / 120.0, f).unwrap();
        }
        file.flush().unwrap();
    }
    let bytes = std::fs::metadata(&path).unwrap().len();
    assert!(bytes > 2_000_000_000, "{bytes} B written");
    let keep = Keep::Named {
        markers: vec!["M00".into(), "M39".into()],
        bodies: vec![],
    };
    let reader = BufReader::with_capacity(1 << 16, File::open(&path).unwrap());
    let (read, counted) = allocations(|| read_motive(reader, &keep));
    let read = read.unwrap();
    assert_eq!(read.frames(), frames);
    let result_bytes = read.points_m.len() * std::mem::size_of::<Option<[f64; 3]>>() + frames * 8;
    // A vector's last doubling holds both buffers: at most 3× what it keeps.
    assert!(
        counted.peak_live < 3 * result_bytes + (8 << 20),
        "peak {} B for a result of {result_bytes} B ({bytes} B on disk)",
        counted.peak_live
    );
    for f in [0, 1, frames / 2, frames - 1] {
        let m00 = read.points_m[2 * f].unwrap();
        assert!(
            (m00[0] - f as f64 * 1e-3).abs() < 1e-9 && m00[1] == 1.5e-3,
            "frame {f}: {m00:?}"
        );
        let m39 = read.points_m[2 * f + 1].unwrap();
        let expected = [0.139, -0.250125, 1.2735];
        assert!(
            (0..3).all(|k| (m39[k] - expected[k]).abs() < 1e-12),
            "frame {f}: {m39:?}"
        );
    }
}

#[test]
fn a_robot_log_is_read_in_about_the_memory_of_its_result() {
    // 8 MB of UR RTDE rows, streamed from disk as `import` reads them.
    use warpbench::io::import::robot_csv::read_robot_csv_sized;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rtde.csv");
    let mut text = String::from(
        "timestamp actual_TCP_pose_0 actual_TCP_pose_1 actual_TCP_pose_2 actual_q_0\n",
    );
    let mut rows = 0;
    while text.len() < 8 << 20 {
        let t = rows as f64 / 500.0;
        text += &format!(
            "{:.3} {:.6} {:.6} {:.6} {:.6}\n",
            1.8e9 + t,
            t.sin(),
            t.cos(),
            0.3,
            t
        );
        rows += 1;
    }
    std::fs::write(&path, &text).unwrap();
    let bytes = text.len() as u64;
    drop(text);
    let (log, counted) = allocations(|| {
        let file = BufReader::new(File::open(&path).unwrap());
        read_robot_csv_sized(file, bytes, &RobotCsvSpec::default(), None).unwrap()
    });
    assert_eq!(log.points_m.len(), rows);
    assert!(log.ur_rtde);
    let result = rows * (8 + 24);
    assert!(
        counted.peak_live <= 2 * result,
        "peak {} B for a result of {result} B ({bytes} B of text)",
        counted.peak_live
    );
}
