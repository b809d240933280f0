//! The same command run twice, in two processes, writes the same bytes:
//! sessions (MCAP), validation and mapping JSON, figures (SVG, PDF, PNG).

use std::path::Path;

use crate::support::{arg, stderr, warpbench};

fn run(args: &[&str]) -> Vec<u8> {
    let output = warpbench(args);
    assert!(output.status.success(), "{args:?}: {}", stderr(&output));
    output.stdout
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&p).unwrap())
        })
        .collect();
    out.sort();
    out
}

#[test]
fn two_processes_write_identical_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let stems = ["s01_m1_v1", "s01_m2_v1", "s02_m1_v1", "s02_m2_v1"];
    let mut written = Vec::new();
    for copy in ["a", "b"] {
        let out = dir.path().join(copy);
        let mut args = vec!["simulate", "--out", arg(&out), "--subjects", "2", "--only"];
        args.extend(stems);
        run(&args);
        written.push(files(&out));
    }
    assert_eq!(written[0].len(), stems.len() + 1, "sessions and truth.json");
    assert!(written[0] == written[1], "simulate wrote different bytes");

    let study = dir.path().join("a");
    let study = arg(&study);
    let commands: Vec<Vec<&str>> = vec![
        vec!["validate", "--study", study, "--json"],
        vec!["inspect", "--study", study, "--json"],
        vec![
            "fit",
            "--study",
            study,
            "--subject",
            "01",
            "--model",
            "variable_similarity",
        ],
    ];
    for command in &commands {
        let (first, second) = (run(command), run(command));
        assert!(!first.is_empty(), "{command:?}");
        assert!(first == second, "{command:?} printed different bytes");
    }

    #[cfg(feature = "figures")]
    for format in ["svg", "pdf", "png"] {
        let outputs: Vec<Vec<u8>> = ["x", "y"]
            .iter()
            .map(|copy| {
                let path = dir.path().join(format!("fig4-{copy}.{format}"));
                run(&[
                    "figure",
                    "--study",
                    study,
                    "--figure",
                    "fig4",
                    "--out",
                    arg(&path),
                ]);
                std::fs::read(&path).unwrap()
            })
            .collect();
        assert!(outputs[0].len() > 100, "{format}");
        assert!(outputs[0] == outputs[1], "fig4.{format} differs");
    }
}
