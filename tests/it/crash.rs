//! Crash safety: `log`, `figure --figure all`,
//! `import --manifest`, `simulate` and `fit --out` are killed (SIGKILL) at
//! moments spread over their run, ten times each; every target is then
//! absent or complete and valid (read back by the project's readers, the
//! `.rrd` also by `rerun rrd verify`), leftover temporary files are ignored
//! by the study loader, and a re-run succeeds.

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::Instant;

use crate::support::{arg, raw_import_args, rrd_verifies, stderr, two_subject_study, warpbench};

/// Kills per command.
const KILLS: u32 = 10;

/// Runs `args` once to the end (its duration), then `KILLS` times killed
/// after 5 %…95 % of that duration; `check` runs after every kill and once
/// more after a final complete run.
fn kill_and_check(name: &str, args: &[String], check: &dyn Fn(&str)) {
    let start = Instant::now();
    let full = warpbench(args);
    assert!(full.status.success(), "{name}: {}", stderr(&full));
    let duration = start.elapsed();
    check(&format!("{name} after a full run"));
    let mut finished = 0;
    for kill in 0..KILLS {
        let fraction = 0.05 + 0.9 * f64::from(kill) / f64::from(KILLS - 1);
        let mut child = crate::support::warpbench_command()
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(duration.mul_f64(fraction));
        // SIGKILL: nothing of the process runs after it.
        let _ = child.kill();
        let status = child.wait().unwrap();
        if status.success() {
            finished += 1;
        }
        check(&format!("{name} killed at {:.0} %", fraction * 100.0));
    }
    let rerun = warpbench(args);
    assert!(rerun.status.success(), "{name} re-run: {}", stderr(&rerun));
    check(&format!("{name} re-run"));
    eprintln!(
        "{name}: {duration:.2?} a run; {} of {KILLS} runs killed before they finished",
        KILLS - finished
    );
}

/// The files of `dir` that are not the atomic writer's temporary files.
fn outputs(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = walkdir(dir)
        .into_iter()
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy();
            !(name.starts_with(".warpbench-") && name.ends_with(".tmp"))
        })
        .collect();
    files.sort();
    files
}

fn walkdir(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    entries
        .flatten()
        .flat_map(|e| {
            let path = e.path();
            if path.is_dir() {
                walkdir(&path)
            } else {
                vec![path]
            }
        })
        .collect()
}

fn session_is_valid(path: &Path, when: &str) {
    let bytes = std::fs::read(path).unwrap();
    warpbench::io::mcap::parse_session(path, &bytes)
        .unwrap_or_else(|e| panic!("{when}: {} is not a whole session: {e}", path.display()));
}

#[test]
#[ignore = "heavy: kills writers mid-write 50 times"]
fn killed_writers_leave_each_target_absent_or_complete() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    let study = root.join("study");
    two_subject_study(&study);
    let s = |p: &Path| arg(p).to_owned();

    // log: the .rrd decodes whole, and `rerun rrd verify` accepts it.
    let rrd = root.join("study.rrd");
    let args: Vec<String> = ["log", "--study", &s(&study), "--rrd", &s(&rrd)]
        .map(String::from)
        .to_vec();
    kill_and_check("log", &args, &|when| {
        if let Ok(bytes) = std::fs::read(&rrd) {
            use rerun::external::re_log_encoding::DecoderApp;
            let messages = DecoderApp::decode_lazy(bytes.as_slice())
                .collect::<Result<Vec<_>, _>>()
                .unwrap_or_else(|e| panic!("{when}: the .rrd does not decode: {e}"));
            assert!(messages.len() > 10, "{when}: {} messages", messages.len());
            rrd_verifies(&rrd, when);
        }
    });

    // figure --figure all: each SVG parses, each PDF ends, each PNG decodes.
    let figures = root.join("figures");
    let args: Vec<String> = [
        "figure",
        "--study",
        &s(&study),
        "--figure",
        "all",
        "--out",
        &format!("{}/", s(&figures)),
    ]
    .map(String::from)
    .to_vec();
    kill_and_check("figure", &args, &|when| {
        for file in outputs(&figures) {
            let bytes = std::fs::read(&file).unwrap();
            let shown = file.display();
            match file.extension().and_then(|e| e.to_str()) {
                Some("svg") => {
                    let text = String::from_utf8(bytes).unwrap();
                    roxmltree::Document::parse(&text)
                        .unwrap_or_else(|e| panic!("{when}: {shown}: {e}"));
                }
                Some("pdf") => assert!(
                    bytes.starts_with(b"%PDF-")
                        && bytes[bytes.len().saturating_sub(32)..]
                            .windows(5)
                            .any(|w| w == b"%%EOF"),
                    "{when}: {shown} is cut"
                ),
                Some("png") => {
                    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
                        .read_info()
                        .unwrap_or_else(|e| panic!("{when}: {shown}: {e}"));
                    let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
                    reader
                        .next_frame(&mut pixels)
                        .unwrap_or_else(|e| panic!("{when}: {shown}: {e}"));
                }
                other => panic!("{when}: unexpected {shown} ({other:?})"),
            }
        }
    });

    // simulate: each session reads whole, truth.json parses, and the loader
    // takes the folder with the killed run's temporary files in it.
    let simulated = root.join("simulated");
    let raw = root.join("raw");
    let args: Vec<String> = [
        "simulate",
        "--out",
        &s(&simulated),
        "--subjects",
        "1",
        "--no-joint-states",
        "--only",
        "s01_m1_v1",
        "s01_m2_v1",
        "--raw",
        &s(&raw),
    ]
    .map(String::from)
    .to_vec();
    kill_and_check("simulate", &args, &|when| {
        for file in outputs(&simulated) {
            match file.extension().and_then(|e| e.to_str()) {
                Some("mcap") => session_is_valid(&file, when),
                Some("json") => {
                    let text = std::fs::read_to_string(&file).unwrap();
                    serde_json::from_str::<serde_json::Value>(&text)
                        .unwrap_or_else(|e| panic!("{when}: {}: {e}", file.display()));
                }
                _ => {}
            }
        }
    });
    let leftovers = walkdir(&simulated).len() - outputs(&simulated).len();
    eprintln!("simulate: {leftovers} temporary files left by the kills");
    // What a kill mid-write leaves, whether or not these kills did: the
    // atomic writer's temporary file, half a session, here and one level down.
    let session = std::fs::read(simulated.join("s01_m1_v1.mcap")).unwrap();
    let half = &session[..session.len() / 2];
    std::fs::write(simulated.join(".warpbench-k1Ll3d.tmp"), half).unwrap();
    std::fs::create_dir_all(simulated.join("more")).unwrap();
    std::fs::write(simulated.join("more/.warpbench-Xy7zQ0.tmp"), half).unwrap();
    let loaded = warpbench::io::study_folder::load_study(
        &simulated,
        &warpbench::io::study_folder::LoadOptions::default(),
        &warpbench::progress::NoProgress,
    )
    .expect("the loader ignores temporary files");
    assert_eq!(loaded.study.recordings().count(), 2);
    assert!(
        loaded.skipped.is_empty(),
        "{leftovers} leftovers: {:?}",
        loaded.skipped
    );

    // import --manifest (the command IMPORT.txt gives): each session
    // written reads whole.
    let imported = root.join("imported");
    let mut args = raw_import_args(&raw, &imported);
    args.push("--force".to_owned());
    kill_and_check("import", &args, &|when| {
        for file in outputs(&imported) {
            if file.extension().is_some_and(|e| e == "mcap") {
                session_is_valid(&file, when);
            }
        }
    });

    // fit --out: the mapping JSON reads back.
    let mapping = root.join("mapping.json");
    let pairs = crate::support::data_path("variable_pairs.csv");
    let args: Vec<String> = [
        "fit",
        "--pairs",
        &s(&pairs),
        "--model",
        "variable_similarity",
        "--out",
        &s(&mapping),
    ]
    .map(String::from)
    .to_vec();
    kill_and_check("fit", &args, &|when| {
        if let Ok(text) = std::fs::read_to_string(&mapping) {
            warpbench::fit::AnyMapping::from_json(&text)
                .unwrap_or_else(|e| panic!("{when}: mapping.json: {e}"));
        }
    });
}
