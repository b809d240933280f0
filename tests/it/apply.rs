//! `warpbench apply`: rows through a mapping JSON the test writes itself,
//! checked against the transform computed here; bad rows and mappings are
//! errors naming the line or the file, and leave no output file.

use std::io::Write;
use std::process::Stdio;

use crate::support::{arg, stderr, warpbench};
use warpbench::fit::{AnyMapping, Point};

/// Runs `apply ARGS` with `input` on standard input.
pub(crate) fn apply_stdin(args: &[&str], input: &str) -> std::process::Output {
    let mut child = crate::support::warpbench_command()
        .arg("apply")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

#[test]
fn a_2d_similarity_maps_each_row_at_full_precision() {
    let dir = tempfile::tempdir().unwrap();
    let json = r#"{"model":"similarity","scale":1.7,"theta_rad":0.4,"offset_m":[0.05,-0.2]}"#;
    let mapping = dir.path().join("m.json");
    std::fs::write(&mapping, json).unwrap();
    let rows = [(0.1, 0.35), (-0.2, 0.5), (0.123456789, 0.987654321)];
    let input: String = std::iter::once("hand_x_m,hand_y_m\n".to_owned())
        .chain(rows.iter().map(|(x, y)| format!("{x},{y}\n")))
        .collect();
    let out = apply_stdin(&["--mapping", arg(&mapping)], &input);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("x,y"));
    let AnyMapping::Planar(library) = AnyMapping::from_json(json).unwrap() else {
        panic!("a 2-D mapping")
    };
    let (c, (s, k)) = (1.7f64, 0.4f64.sin_cos());
    for (&(x, y), line) in rows.iter().zip(lines) {
        let (a, b) = line.split_once(',').unwrap();
        let (a, b): (f64, f64) = (a.parse().unwrap(), b.parse().unwrap());
        // A counter-clockwise turn by θ, scaled, then offset.
        let expected = (c * (k * x - s * y) + 0.05, c * (s * x + k * y) - 0.2);
        assert!(
            (a - expected.0).abs() < 1e-15 && (b - expected.1).abs() < 1e-15,
            "{line}"
        );
        // Full precision: the text reads back as the library's f64s exactly.
        assert_eq!(Point::new(a, b), library.apply(Point::new(x, y)));
    }
}

#[test]
fn a_3d_affine_maps_a_file_into_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let m = [[1.1, 0.2, -0.3], [0.05, 0.9, 0.4], [-0.15, 0.25, 1.3]];
    let g = [0.01, -0.02, 0.03];
    let mapping = dir.path().join("m3.json");
    std::fs::write(
        &mapping,
        format!(r#"{{"model":"affine","dims":3,"matrix":{m:?},"offset_m":{g:?}}}"#),
    )
    .unwrap();
    let rows = [[0.1, 0.4, -0.1], [-0.2, 0.6, 0.05]];
    let input = dir.path().join("in.csv");
    let body: String = rows
        .iter()
        .map(|r| format!("{},{},{}\n", r[0], r[1], r[2]))
        .collect();
    std::fs::write(&input, format!("x,y,z\n{body}")).unwrap();
    let output = dir.path().join("out.csv");
    let out = warpbench([
        "apply",
        "--mapping",
        arg(&mapping),
        "--in",
        arg(&input),
        "--out",
        arg(&output),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&output).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("x,y,z"));
    for (h, line) in rows.iter().zip(lines) {
        let got: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        for k in 0..3 {
            let expected = (0..3).map(|j| h[j] * m[j][k]).sum::<f64>() + g[k];
            assert!((got[k] - expected).abs() < 1e-15, "{line}");
        }
    }
}

#[test]
fn bad_rows_and_mappings_name_the_line_or_the_file_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mapping = dir.path().join("m.json");
    std::fs::write(
        &mapping,
        r#"{"model":"traditional","scale":1.5,"offset_m":[0.0,0.1]}"#,
    )
    .unwrap();
    let input = dir.path().join("in.csv");
    let output = dir.path().join("out.csv");
    let run = |rows: &str, mapping: &std::path::Path| {
        std::fs::write(&input, rows).unwrap();
        warpbench([
            "apply",
            "--mapping",
            arg(mapping),
            "--in",
            arg(&input),
            "--out",
            arg(&output),
        ])
    };
    for (rows, why) in [
        ("x,y\n0.1,0.2\n0.3,abc\n", "line 3: \"abc\" is not a number"),
        ("0.1,0.2\n0.3\n", "line 2: 1 field(s), expected 2"),
        (
            "0.1,0.2\nNaN,0.1\n",
            "line 2: \"NaN\" is not a finite number",
        ),
        ("x,y\n", "no rows to map"),
    ] {
        let out = run(rows, &mapping);
        assert!(!out.status.success(), "{rows:?}");
        assert!(stderr(&out).contains(why), "{rows:?}: {}", stderr(&out));
        assert!(stderr(&out).contains("in.csv"), "{}", stderr(&out));
        assert!(!output.exists(), "{rows:?} left an output");
    }
    for (json, why) in [
        (r#"{"model":"rotation","scale":1.0}"#, "not a mapping JSON"),
        (
            r#"{"model":"traditional","scale":1.5}"#,
            "not a mapping JSON",
        ),
        (
            r#"{"model":"affine","dims":4,"matrix":[],"offset_m":[]}"#,
            "\"dims\": 4",
        ),
    ] {
        let bad = dir.path().join("bad.json");
        std::fs::write(&bad, json).unwrap();
        let out = run("0.1,0.2\n", &bad);
        assert!(!out.status.success(), "{json}");
        let message = stderr(&out);
        assert!(
            message.contains(why) && message.contains("bad.json"),
            "{json}: {message}"
        );
        assert!(!output.exists());
    }
    // A 2-D row for a 3-D mapping is a wrong field count.
    let m3 = dir.path().join("m3.json");
    std::fs::write(
        &m3,
        r#"{"model":"traditional","dims":3,"scale":1.5,"offset_m":[0.0,0.1,0.2]}"#,
    )
    .unwrap();
    let out = run("0.1,0.2\n", &m3);
    assert!(
        stderr(&out).contains("line 1: 2 field(s), expected 3 (x,y,z)"),
        "{}",
        stderr(&out)
    );
}

/// A fuzzed variable similarity whose scale plane has a coefficient of
/// 1e308 loads (its image of the 5 cm workspace lattice is finite), and a
/// row it sends to infinity is an error naming the line: nothing is
/// written to `--out`, and standard output stops before that row. One whose
/// coefficients overflow on the workspace itself is refused when loaded,
/// naming the point and the parameter; so is the same mapping in the
/// library's `from_json`.
#[test]
fn a_mapping_never_hands_a_controller_a_non_finite_point() {
    let dir = tempfile::tempdir().unwrap();
    let vs = |a: f64, b: f64| {
        format!(
            r#"{{"model":"variable_similarity","segments":3,"planes":{{"theta_rad":[0.1,0.0,0.0],"scale":[{a:e},{b:e},1.0],"offset_x_m":[0.0,0.0,0.0],"offset_y_m":[0.0,0.0,0.1]}}}}"#
        )
    };
    let mapping = dir.path().join("fuzzed.json");
    std::fs::write(&mapping, vs(1e308, 0.0)).unwrap();
    let input = dir.path().join("in.csv");
    std::fs::write(&input, "x,y\n0.1,0.2\n2.0,0.5\n0.3,0.4\n").unwrap();
    let output = dir.path().join("out.csv");
    let out = warpbench([
        "apply",
        "--mapping",
        arg(&mapping),
        "--in",
        arg(&input),
        "--out",
        arg(&output),
    ]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("in.csv: line 3: the mapping sends (2, 0.5) to a non-finite position"),
        "{err}"
    );
    assert!(!output.exists(), "nothing written to --out");
    let streamed = apply_stdin(
        &["--mapping", arg(&mapping)],
        "x,y\n0.1,0.2\n2.0,0.5\n0.3,0.4\n",
    );
    assert!(!streamed.status.success());
    let rows = String::from_utf8(streamed.stdout).unwrap();
    assert_eq!(
        rows.lines().count(),
        2,
        "the header and the first row only: {rows}"
    );
    assert!(!rows.contains("inf") && !rows.contains("NaN"), "{rows}");

    let overflowing = vs(1.7e308, 1.7e308);
    std::fs::write(&mapping, &overflowing).unwrap();
    let out = warpbench(["apply", "--mapping", arg(&mapping), "--in", arg(&input)]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("fuzzed.json")
            && err.contains("to a non-finite position")
            && err.contains("scale_")
            && err.contains("1.7e308"),
        "{err}"
    );
    assert!(matches!(
        AnyMapping::from_json(&overflowing),
        Err(warpbench::fit::MappingJsonError::ImageNotFinite { .. })
    ));
    // The fitted mappings of the demo's recordings all load back.
    let fitted = dir.path().join("fitted.json");
    let sessions = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions");
    for model in ["traditional", "similarity", "affine", "variable_similarity"] {
        let out = warpbench([
            "fit",
            "--study",
            arg(&sessions),
            "--subject",
            "01",
            "--model",
            model,
            "--out",
            arg(&fitted),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        AnyMapping::from_json(&std::fs::read_to_string(&fitted).unwrap()).unwrap();
    }
}
