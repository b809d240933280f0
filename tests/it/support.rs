//! Helpers shared by the integration tests.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use warpbench::fit::{FitStats, Pairs, Point};
use warpbench::io::pairs_csv::read_pairs_csv;

/// `tests/data/<name>`.
pub fn data_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// Asserts `|actual − expected| ≤ rel·|expected| + 1e-15`.
#[track_caller]
pub fn assert_close(actual: f64, expected: f64, rel: f64) {
    let tolerance = rel * expected.abs() + 1e-15;
    assert!(
        (actual - expected).abs() <= tolerance,
        "actual {actual:e}, expected {expected:e}, difference {:e} > tolerance {tolerance:e}",
        (actual - expected).abs()
    );
}

/// The summed fit statistics of every recording of a pairs CSV under `tests/data`.
pub fn csv_stats(name: &str, segment_samples: usize) -> FitStats {
    let recordings = read_pairs_csv(&data_path(name)).expect("reference CSV reads");
    recordings
        .iter()
        .map(|r| {
            FitStats::from_pairs(r.pairs.as_ref(), segment_samples)
                .expect("reference pairs are valid")
        })
        .sum()
}

/// A pair as `((human_x_m, human_y_m), (robot_x_m, robot_y_m))`.
pub type PairTuple = ((f64, f64), (f64, f64));

/// Contiguous pairs from coordinate tuples.
pub fn pairs_from(points: &[PairTuple]) -> Pairs {
    let human = points.iter().map(|&((x, y), _)| Point::new(x, y)).collect();
    let robot = points.iter().map(|&(_, (x, y))| Point::new(x, y)).collect();
    Pairs::contiguous(human, robot).expect("equal lengths")
}

/// A deterministic, well-spread human path (a Lissajous figure), metres.
pub fn lissajous(n: usize, phase: f64) -> Vec<Point> {
    (0..n)
        .map(|i| {
            let t = i as f64 / 120.0;
            Point::new(
                0.1 + 0.2 * (2.0 * std::f64::consts::PI * 0.31 * t + phase).sin(),
                0.45 + 0.15 * (2.0 * std::f64::consts::PI * 0.47 * t + 2.0 * phase).sin(),
            )
        })
        .collect()
}

/// The `warpbench` binary, its pre-processed cache kept under the tests'
/// own folder (never the user's cache folder).
pub fn warpbench_command() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_warpbench"));
    command.env(
        "XDG_CACHE_HOME",
        Path::new(env!("CARGO_TARGET_TMPDIR")).join("xdg-cache"),
    );
    command
}

/// Runs the `warpbench` binary with `args`.
pub fn warpbench<S: AsRef<OsStr>>(args: impl IntoIterator<Item = S>) -> Output {
    warpbench_command()
        .args(args)
        .output()
        .expect("binary runs")
}

/// The process's stderr as text.
pub fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// A path as a command-line argument (test paths are UTF-8).
pub fn arg(path: &Path) -> &str {
    path.to_str().expect("UTF-8 test path")
}

/// `simulate --dims 3` of two subjects (no joint states) into `dir/study`; its path.
pub fn simulated_study3(dir: &Path) -> PathBuf {
    let study = dir.join("study");
    let out = warpbench([
        "simulate",
        "--dims",
        "3",
        "--subjects",
        "2",
        "--no-joint-states",
        "--out",
        arg(&study),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    study
}

/// A two-subject study of two recordings each (motions 1 and 5), simulated
/// into `dir`: the smallest study every test and the statistics run on.
pub fn two_subject_study(dir: &Path) {
    let out = warpbench([
        "simulate",
        "--out",
        arg(dir),
        "--subjects",
        "2",
        "--no-joint-states",
        "--only",
        "s01_m1_v1",
        "s01_m5_v1",
        "s02_m1_v1",
        "s02_m5_v1",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
}

/// `rerun rrd verify` (the official CLI) accepts `rrd`; `when` says which
/// file in the message. In CI the CLI must be there (scripts/test installs
/// rerun-sdk); elsewhere its absence skips, saying so.
#[cfg(feature = "rerun")]
pub fn rrd_verifies(rrd: &Path, when: &str) {
    match std::process::Command::new("rerun")
        .args(["rrd", "verify", arg(rrd)])
        .output()
    {
        Ok(verify) => assert!(
            verify.status.success(),
            "{when}: rerun rrd verify: {}{}",
            String::from_utf8_lossy(&verify.stdout),
            String::from_utf8_lossy(&verify.stderr)
        ),
        Err(e) if std::env::var_os("CI").is_some() => {
            panic!("the rerun CLI must be on PATH in CI (scripts/test installs rerun-sdk): {e}")
        }
        Err(_) => eprintln!("skipped rerun rrd verify: the rerun CLI is not on PATH"),
    }
}

/// The three ports of a served workbench.
#[cfg(feature = "web")]
#[derive(Clone, Copy, Debug)]
pub struct ServedPorts {
    pub page: u16,
    pub grpc: u16,
    pub viewer: u16,
}

/// Three ports the OS has free: each bound on 127.0.0.1 port 0 (all three at
/// once, so they differ), read back, and released for the server to bind.
#[cfg(feature = "web")]
pub fn free_ports() -> ServedPorts {
    let listeners: Vec<std::net::TcpListener> = (0..3)
        .map(|_| std::net::TcpListener::bind(("127.0.0.1", 0)).unwrap())
        .collect();
    let port = |i: usize| listeners[i].local_addr().unwrap().port();
    ServedPorts {
        page: port(0),
        grpc: port(1),
        viewer: port(2),
    }
}

/// `warpbench serve ARGS` on three ports the OS gave ([`free_ports`]), its
/// first stdout line checked to be the page's URL. Returns the child, its
/// stdout read past that line, and the ports.
#[cfg(feature = "web")]
pub fn spawn_serve(
    args: &[&str],
    stderr: std::process::Stdio,
) -> (std::process::Child, ServedPorts) {
    use std::io::{BufRead, BufReader};
    let ports = free_ports();
    let mut child = warpbench_command()
        .arg("serve")
        .args(args)
        .args(["--port", &ports.page.to_string()])
        .args(["--grpc-port", &ports.grpc.to_string()])
        .args(["--viewer-port", &ports.viewer.to_string()])
        .stdout(std::process::Stdio::piped())
        .stderr(stderr)
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert_eq!(first.trim(), format!("http://127.0.0.1:{}/", ports.page));
    (child, ports)
}

/// The arguments of the `warpbench import …` command that `simulate --raw`
/// wrote into `raw/IMPORT.txt`, as written, its `STUDY_DIR` made `into`.
pub fn raw_import_args(raw: &Path, into: &Path) -> Vec<String> {
    let readme = std::fs::read_to_string(raw.join("IMPORT.txt")).unwrap();
    let command = readme
        .lines()
        .find(|l| l.starts_with("warpbench import"))
        .expect("IMPORT.txt gives the import command");
    command
        .split_whitespace()
        .skip(1)
        .map(|a| {
            if a == "STUDY_DIR" {
                arg(into).to_owned()
            } else {
                a.to_owned()
            }
        })
        .collect()
}

/// The repository's two sample recordings (`sessions/`) as a study, loaded
/// with the default options.
pub fn sample_study() -> warpbench::study::Study {
    let sessions = Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions");
    warpbench::io::study_folder::load_study(
        &sessions,
        &warpbench::io::study_folder::LoadOptions::default(),
        &warpbench::progress::NoProgress,
    )
    .unwrap()
    .study
}
