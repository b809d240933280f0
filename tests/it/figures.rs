//! Paper figures: every figure's SVG parsed back (panels, series,
//! numbers), PDF and PNG checked as files, `warpbench figure` end to end —
//! Fig. 4's numbers against `warpbench validate --json`.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use warpbench::demo::demo_study;
use warpbench::fit::Model;
use warpbench::progress::NoProgress;
use warpbench::sim::SimOptions;
use warpbench::study::Study;
use warpbench::viz::figures::FigureSource as _;
use warpbench::viz::figures::{
    self, FigureData, FigureName, FigureOptions, Format, encode, export,
};

use crate::support::{arg, stderr, warpbench};

/// Three synthetic subjects: every figure has something to draw, fast.
fn study() -> &'static Study {
    static STUDY: OnceLock<Study> = OnceLock::new();
    STUDY.get_or_init(|| {
        let options = SimOptions {
            seed: 11,
            subjects: 3,
        };
        demo_study::<warpbench::fit::Planar>(&options, &Default::default(), &NoProgress)
            .unwrap()
            .study
    })
}

fn draw(figure: FigureName, options: FigureOptions) -> String {
    let data = FigureData::new(study(), options).unwrap();
    data.draw(figure).unwrap().svg
}

/// A figure's panels (`data-panel`) and, per panel, its series (`data-series`), in order.
fn panels(svg: &str) -> Vec<(String, Vec<String>)> {
    let doc = roxmltree::Document::parse(svg).expect("well-formed SVG");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter(|n| n.attribute("class") == Some("panel"))
        .map(|panel| {
            let series = panel
                .descendants()
                .filter(|n| n.attribute("class") == Some("series"))
                .map(|n| n.attribute("data-series").unwrap().to_owned())
                .collect();
            (panel.attribute("data-panel").unwrap().to_owned(), series)
        })
        .collect()
}

fn model_names() -> Vec<String> {
    Model::ALL.iter().map(|m| m.name().to_owned()).collect()
}

#[test]
fn table1_has_the_four_models_warps_over_the_faint_grid() {
    let panels = panels(&draw(FigureName::Table1, FigureOptions::default()));
    assert_eq!(
        panels.iter().map(|p| p.0.clone()).collect::<Vec<_>>(),
        model_names()
    );
    for (model, series) in &panels {
        assert_eq!(
            series,
            &["grid/original".to_owned(), format!("grid/{model}")]
        );
    }
}

#[test]
fn figs_9_to_11_have_one_panel_a_subject_of_one_model() {
    for (figure, model) in [
        (FigureName::Fig9, "similarity"),
        (FigureName::Fig10, "affine"),
        (FigureName::Fig11, "variable_similarity"),
    ] {
        let panels = panels(&draw(figure, FigureOptions::default()));
        let ids: Vec<String> = study().subjects.iter().map(|s| s.id.clone()).collect();
        assert_eq!(panels.iter().map(|p| p.0.clone()).collect::<Vec<_>>(), ids);
        for (_, series) in &panels {
            assert_eq!(
                series,
                &["grid/original".to_owned(), format!("grid/{model}")]
            );
        }
    }
}

#[test]
fn figs_5_to_8_draw_raw_mapped_and_robot_paths_per_model() {
    for figure in [
        FigureName::Fig5,
        FigureName::Fig6,
        FigureName::Fig7,
        FigureName::Fig8,
    ] {
        let panels = panels(&draw(figure, FigureOptions::default()));
        assert_eq!(panels.len(), 4, "{figure:?}");
        for (model, series) in &panels {
            assert_eq!(
                series,
                &[
                    "human_raw".to_owned(),
                    format!("human_mapped/{model}"),
                    "robot".to_owned()
                ]
            );
        }
    }
    let one = panels(&draw(
        FigureName::Fig6,
        FigureOptions {
            model: Some(Model::Affine),
            ..FigureOptions::default()
        },
    ));
    assert_eq!(one.len(), 1);
    assert_eq!(one[0].0, "affine");
}

/// The panels of Figs. 5–8 carry the error the GUI shows: the (centred, or
/// with centring off uncentred) median error of the test's mapping on the
/// test's validation pairs.
#[test]
fn figs_5_to_8_errors_are_the_tests_errors() {
    use warpbench::eval::{metric, protocol};
    for centred in [true, false] {
        let options = FigureOptions {
            centred,
            ..FigureOptions::default()
        };
        let data = FigureData::new(study(), options).unwrap();
        let svg = data.draw(FigureName::Fig7).unwrap().svg;
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let drawn: BTreeMap<String, f64> = doc
            .descendants()
            .filter(|n| n.attribute("class") == Some("panel"))
            .map(|n| {
                (
                    n.attribute("data-panel").unwrap().to_owned(),
                    n.attribute("data-error-m").unwrap().parse().unwrap(),
                )
            })
            .collect();
        let recording = data.chosen_recording();
        // The default recording is the paper's: motion 3 of subject 06, else the first subject's.
        assert_eq!(recording.meta.motion, "3");
        assert_eq!(recording.meta.subject, study().subjects[0].id);
        let mut scratch = metric::Scratch::default();
        for model in Model::ALL {
            let test = protocol::Test::OtherRecordings;
            let mapping = protocol::fit_unit(
                study(),
                &data.stats,
                test,
                (0, data.recording),
                model,
                false,
            )
            .unwrap();
            let pairs = protocol::validation_pairs(test, recording);
            let expected = if centred {
                metric::centred_median_error(&mapping, pairs, &mut scratch)
            } else {
                metric::uncentred_median_error(&mapping, pairs, &mut scratch)
            };
            assert_eq!(
                drawn[model.name()],
                expected,
                "{model:?}, centred {centred}"
            );
        }
    }
}

#[test]
fn fig3_has_the_eight_motions_recorded_where_the_study_has_them() {
    let svg = draw(FigureName::Fig3, FigureOptions::default());
    let panels = panels(&svg);
    let ids: Vec<&str> = panels.iter().map(|p| p.0.as_str()).collect();
    assert_eq!(ids, ["practice", "1", "2", "3", "4", "5", "6", "7"]);
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let sources: Vec<&str> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("series"))
        .map(|n| n.attribute("data-source").unwrap())
        .collect();
    assert_eq!(sources[0], "programmed");
    assert!(sources[1..].iter().all(|&s| s == "recorded"), "{sources:?}");
}

#[test]
fn fig1_has_an_arrow_per_lattice_point() {
    let svg = draw(FigureName::Fig1, FigureOptions::default());
    let panels = panels(&svg);
    assert_eq!(panels.len(), 1);
    assert_eq!(panels[0].1[..2], ["straight-ahead", "hand-direction"]);
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let subpaths = |series: &str| {
        let node = doc
            .descendants()
            .find(|n| n.attribute("data-series") == Some(series))
            .unwrap();
        node.attribute("d").unwrap().matches('M').count()
    };
    let heads = doc
        .descendants()
        .find(|n| n.attribute("class") == Some("arrowheads"))
        .unwrap()
        .children()
        .filter(|n| n.has_tag_name("polygon"))
        .count();
    assert!(heads >= 20, "{heads} arrows");
    assert_eq!(subpaths("hand-direction"), heads);
    assert_eq!(subpaths("straight-ahead"), heads);
}

#[test]
fn every_figure_is_byte_identical_when_drawn_again_and_parses_as_svg() {
    let data = FigureData::new(study(), FigureOptions::default()).unwrap();
    for figure in FigureName::ALL {
        let first = data.draw(figure).unwrap();
        let again = data.draw(figure).unwrap();
        assert_eq!(first.svg, again.svg, "{figure:?}");
        assert!(export::parse(&first.svg).is_ok(), "{figure:?}");
        assert!(
            !first.svg.contains("NaN") && !first.svg.contains("inf"),
            "{figure:?}"
        );
        assert!((first.width_in - figure.default_width_in()).abs() < 1e-9);
    }
    let svg = data.draw(FigureName::Fig4).unwrap().svg;
    for format in [Format::Pdf, Format::Png] {
        assert_eq!(
            encode(&svg, format, 300.0).unwrap(),
            encode(&svg, format, 300.0).unwrap(),
            "{format:?}"
        );
    }
}

#[test]
fn widths_follow_the_option_and_bad_widths_are_refused() {
    let data = FigureData::new(
        study(),
        FigureOptions {
            width_in: Some(figures::TWO_COLUMNS_IN),
            ..FigureOptions::default()
        },
    )
    .unwrap();
    let figure = data.draw(FigureName::Fig4).unwrap();
    assert!((figure.width_in - 7.16).abs() < 1e-9);
    assert!(figure.svg.contains("width=\"7.16in\""));
    for bad in [0.5, 50.0, f64::NAN] {
        let error = FigureData::new(
            study(),
            FigureOptions {
                width_in: Some(bad),
                ..FigureOptions::default()
            },
        )
        .err()
        .expect("a bad width is refused");
        assert!(
            error
                .to_string()
                .contains(&format!("figure width {bad} in: must be between 2 and 10")),
            "{error}"
        );
    }
}

#[test]
fn unknown_subjects_recordings_and_figures_name_the_valid_ones() {
    let error = FigureData::new(
        study(),
        FigureOptions {
            subject: Some("99".to_owned()),
            ..FigureOptions::default()
        },
    )
    .err()
    .unwrap();
    assert!(
        error.to_string().contains("subjects: 01, 02, 03"),
        "{error}"
    );
    let error = FigureData::new(
        study(),
        FigureOptions {
            recording: Some("nope".to_owned()),
            ..FigureOptions::default()
        },
    )
    .err()
    .unwrap();
    assert!(error.to_string().contains("no recording 'nope'"), "{error}");
    let error = FigureName::parse("fig2").unwrap_err().to_string();
    assert!(error.contains("table1, fig1, fig3, fig4"), "{error}");
    assert!(
        error.ends_with("fig11, task-throughput, task-fitts, task-paths, all"),
        "{error}"
    );
}

/// `--recording` alone picks that recording and its subject; the file stem
/// names the selection.
#[test]
fn a_recording_picks_its_subject() {
    let recording = &study().subjects[2].recordings[5];
    let data = FigureData::new(
        study(),
        FigureOptions {
            recording: Some(recording.name.clone()),
            ..FigureOptions::default()
        },
    )
    .unwrap();
    assert_eq!(data.subject, 2);
    assert_eq!(data.chosen_recording().name, recording.name);
    assert_eq!(
        data.file_stem(FigureName::Fig6),
        format!("fig6-{}", recording.name)
    );
    assert_eq!(
        data.file_stem(FigureName::Table1),
        format!("table1-subject{}", study().subjects[2].id)
    );
    assert_eq!(data.file_stem(FigureName::Fig4), "fig4");
}

#[test]
fn pdf_is_one_vector_page_of_the_figure_size_with_embedded_text() {
    let data = FigureData::new(study(), FigureOptions::default()).unwrap();
    let figure = data.draw(FigureName::Fig4).unwrap();
    let pdf = encode(&figure.svg, Format::Pdf, 300.0).unwrap();
    let text = String::from_utf8_lossy(&pdf);
    assert!(pdf.starts_with(b"%PDF-"));
    assert!(text.trim_end().ends_with("%%EOF"));
    assert!(text.contains("/Count 1"), "one page");
    let media_box = media_box(&text);
    crate::support::assert_close(media_box[2], 252.0, 1e-6);
    crate::support::assert_close(media_box[3], figure.height_in * 72.0, 1e-4);
    // Text as text: an embedded (subset) TrueType font with a Unicode map.
    assert!(text.contains("/FontFile2"));
    assert!(text.contains("/ToUnicode"));
    assert!(text.contains("DejaVuSans"));
}

/// The numbers of the PDF's `/MediaBox [x0 y0 x1 y1]`.
fn media_box(pdf: &str) -> Vec<f64> {
    let start = pdf.find("/MediaBox").expect("a MediaBox") + "/MediaBox".len();
    let open = start + pdf[start..].find('[').unwrap() + 1;
    let close = open + pdf[open..].find(']').unwrap();
    pdf[open..close]
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

fn decode_png(bytes: &[u8]) -> (png::OutputInfo, Vec<u8>, Option<png::PixelDimensions>) {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let dims = reader.info().pixel_dims;
    let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buffer).unwrap();
    (info, buffer, dims)
}

#[test]
fn png_size_is_width_times_dpi_and_records_the_dpi() {
    let data = FigureData::new(study(), FigureOptions::default()).unwrap();
    let figure = data.draw(FigureName::Fig5).unwrap();
    for dpi in [300.0, 150.0] {
        let png = encode(&figure.svg, Format::Png, dpi).unwrap();
        let (info, pixels, dims) = decode_png(&png);
        assert_eq!(info.width, (3.5 * dpi).round() as u32);
        assert_eq!(info.height, (figure.height_in * dpi).round() as u32);
        let dims = dims.unwrap();
        assert_eq!(dims.unit, png::Unit::Meter);
        assert_eq!(dims.xppu, (dpi / 0.0254).round() as u32);
        // White paper with ink on it.
        let dark = pixels
            .chunks(3)
            .filter(|p| p.iter().all(|&c| c < 100))
            .count();
        assert!(dark > 1000, "{dark} dark pixels");
        assert_eq!(&pixels[..3], &[255, 255, 255]);
    }
    assert!(encode(&figure.svg, Format::Png, 1.0).is_err());
}

/// The shipped font is what renders text: a text-only SVG comes out inked.
#[test]
fn text_renders_with_the_shipped_font() {
    let svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"1in\" height=\"0.5in\" \
         viewBox=\"0 0 72 36\"><text x=\"4\" y=\"24\" font-family=\"{}\" \
         font-size=\"20\">Aq1</text></svg>",
        figures::svg::FONT_FAMILY
    );
    let (_, pixels, _) = decode_png(&encode(&svg, Format::Png, 300.0).unwrap());
    let inked = pixels.chunks(3).filter(|p| p[0] < 128).count();
    assert!(inked > 500, "{inked} inked pixels: the font did not load");
}

/// Fig. 4 from `warpbench figure` shows exactly what `warpbench validate
/// --json` reports: each bar's mean and standard error over subjects, bar
/// heights to one scale, and a bracket for each significant Tukey pair of a
/// test whose ANOVA is significant.
#[test]
fn fig4_numbers_are_the_ones_validate_json_reports() {
    let dir = tempfile::tempdir().unwrap();
    let svg_path = dir.path().join("fig4.svg");
    let out = warpbench(["figure", "--figure", "fig4", "--out", arg(&svg_path)]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), arg(&svg_path));
    let out = warpbench(["validate", "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let bars: Vec<_> = doc
        .descendants()
        .filter(|n| n.attribute("data-mean-m").is_some())
        .collect();
    assert_eq!(bars.len(), 16);
    let mut pt_per_m = Vec::new();
    for test in json["tests"].as_array().unwrap() {
        let number = test["test"].as_u64().unwrap().to_string();
        let subjects = test["mean_error_m"].as_object().unwrap();
        for model in Model::ALL {
            let values: Vec<f64> = subjects
                .values()
                .map(|m| m[model.name()].as_f64().unwrap())
                .collect();
            let n = values.len() as f64;
            let mean = values.iter().sum::<f64>() / n;
            let sd = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
            let bar = bars
                .iter()
                .find(|b| {
                    b.attribute("data-test") == Some(number.as_str())
                        && b.attribute("data-model") == Some(model.name())
                })
                .unwrap();
            let drawn = |key: &str| bar.attribute(key).unwrap().parse::<f64>().unwrap();
            crate::support::assert_close(drawn("data-mean-m"), mean, 1e-12);
            crate::support::assert_close(drawn("data-standard-error-m"), sd / n.sqrt(), 1e-9);
            pt_per_m.push(drawn("height") / mean);
        }
        let anova = &test["anova"];
        let significant: Vec<(String, String)> = if anova["p"].as_f64().unwrap() < 0.05 {
            anova["tukey"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|p| p["significant"].as_bool().unwrap())
                .map(|p| {
                    (
                        p["a"].as_str().unwrap().to_owned(),
                        p["b"].as_str().unwrap().to_owned(),
                    )
                })
                .collect()
        } else {
            Vec::new()
        };
        let panel = doc
            .descendants()
            .find(|n| n.attribute("data-panel") == Some(&format!("test{number}")))
            .unwrap();
        let mut drawn: Vec<(String, String)> = panel
            .descendants()
            .filter(|n| n.attribute("class") == Some("tukey"))
            .map(|n| {
                (
                    n.attribute("data-a").unwrap().to_owned(),
                    n.attribute("data-b").unwrap().to_owned(),
                )
            })
            .collect();
        let order = |name: &str| Model::ALL.iter().position(|m| m.name() == name).unwrap();
        let normalise = |pairs: &mut Vec<(String, String)>| {
            for pair in pairs.iter_mut() {
                if order(&pair.0) > order(&pair.1) {
                    std::mem::swap(&mut pair.0, &mut pair.1);
                }
            }
            pairs.sort();
        };
        let mut expected = significant;
        normalise(&mut expected);
        normalise(&mut drawn);
        assert_eq!(drawn, expected, "test {number}");
    }
    // One scale: every bar's height is its mean times the same points per metre.
    for ratio in &pt_per_m {
        crate::support::assert_close(*ratio, pt_per_m[0], 1e-3);
    }
}

#[test]
fn figure_all_writes_every_figure_in_three_formats() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = format!("{}/", dir.path().join("out").display());
    let out = warpbench(["figure", "--figure", "all", "--out", &out_dir]);
    assert!(out.status.success(), "{}", stderr(&out));
    let listed: Vec<String> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(str::to_owned)
        .collect();
    assert_eq!(listed.len(), 33);
    let mut names: Vec<String> = std::fs::read_dir(dir.path().join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut expected: Vec<String> = FigureName::ALL
        .iter()
        .flat_map(|f| ["svg", "pdf", "png"].map(|ext| format!("{}.{ext}", f.name())))
        .collect();
    expected.sort();
    // No temporary files left behind.
    assert_eq!(names, expected);
    // The demo study's nine subjects: 3 × 3 small multiples.
    let fig11 = std::fs::read_to_string(dir.path().join("out/fig11.svg")).unwrap();
    assert_eq!(panels(&fig11).len(), 9);
    let png = std::fs::read(dir.path().join("out/table1.png")).unwrap();
    let (info, _, _) = decode_png(&png);
    assert_eq!(info.width, (7.16f64 * 300.0).round() as u32);
    assert!(
        std::fs::read(dir.path().join("out/fig3.pdf"))
            .unwrap()
            .starts_with(b"%PDF-")
    );
}

#[test]
fn one_figure_into_a_folder_comes_in_three_formats() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = format!("{}/", dir.path().display());
    let out = warpbench([
        "figure",
        "--figure",
        "fig3",
        "--out",
        &out_dir,
        "--width-in",
        "7.16",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    for ext in ["svg", "pdf", "png"] {
        assert!(dir.path().join(format!("fig3.{ext}")).is_file(), "{ext}");
    }
    let svg = std::fs::read_to_string(dir.path().join("fig3.svg")).unwrap();
    assert!(svg.contains("width=\"7.16in\""));
    // The eight motions, one panel each.
    assert_eq!(panels(&svg).len(), 8);
}

/// A one-subject study has no Fig. 4 (no ANOVA) and no Fig. 8 (test 4 has
/// no other subjects to train on): `--figure all` writes the other nine,
/// says why those two are missing, and exits non-zero.
#[test]
fn figure_all_on_a_one_subject_study_writes_what_it_can() {
    let dir = tempfile::tempdir().unwrap();
    let study_dir = dir.path().join("study");
    let out = warpbench([
        "simulate",
        "--out",
        arg(&study_dir),
        "--subjects",
        "1",
        "--only",
        "s01_m1_v1",
        "s01_m3_v1",
        "--no-joint-states",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let out_dir = dir.path().join("figs");
    let out = warpbench([
        "figure",
        "--figure",
        "all",
        "--study",
        arg(&study_dir),
        "--out",
        &format!("{}/", out_dir.display()),
    ]);
    assert!(!out.status.success());
    let message = stderr(&out);
    assert!(
        message.contains("1 of 11 figures could not be drawn"),
        "{message}"
    );
    // Fig. 8 is test 4, which trains on other subjects: the design's reason.
    assert!(
        message.contains(
            "Fig. 8 (fig8): the study has one subject; test 4 trains on the other subjects"
        ),
        "{message}"
    );
    let written = std::fs::read_dir(&out_dir).unwrap().count();
    assert_eq!(written, 10 * 3);
    assert!(!out_dir.join("fig8.png").exists());
    // Fig. 4 draws the tests one subject allows, each marked n = 1 (no ANOVA).
    let fig4 = std::fs::read_to_string(out_dir.join("fig4.svg")).unwrap();
    for test in 1..=3 {
        assert!(
            fig4.contains(&format!("data-test=\"{test}\"")),
            "test {test} drawn"
        );
    }
    assert!(!fig4.contains("data-test=\"4\""), "test 4 is not drawn");
    assert_eq!(fig4.matches("n = 1").count(), 3);
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 30);
}

#[test]
fn figure_refuses_bad_names_outputs_and_subjects_writing_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("x.svg");
    let cases: [(&[&str], &str); 5] = [
        (&["--figure", "fig2"], "valid: table1, fig1, fig3"),
        (&["--figure", "fig4", "--dpi", "0"], "--dpi"),
        (&["--figure", "fig5", "--subject", "42"], "no subject '42'"),
        (&["--figure", "all"], "must be a folder"),
        (&["--figure", "fig4", "--width-in", "1"], "--width-in"),
    ];
    for (args, message) in cases {
        let mut full = vec!["figure"];
        full.extend_from_slice(args);
        full.extend_from_slice(&["--out", arg(&target)]);
        let out = warpbench(full);
        assert!(!out.status.success(), "{args:?}");
        assert!(stderr(&out).contains(message), "{args:?}: {}", stderr(&out));
    }
    let txt = dir.path().join("fig.txt");
    let out = warpbench(["figure", "--figure", "fig4", "--out", arg(&txt)]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains(".svg, .pdf or .png"),
        "{}",
        stderr(&out)
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

/// `--uncertainty`: Table I and Figs. 9–11 get each node's ellipse over
/// their warps (one ring a node of the figure grid), and Fig. 4's whiskers
/// become the 95 % t-interval, `t(0.975, n − 1)` standard errors.
#[test]
fn uncertainty_draws_node_ellipses_and_fig4_intervals() {
    let options = FigureOptions {
        uncertainty: Some(warpbench::fit::bootstrap::BootstrapOptions {
            resamples: 60,
            ..Default::default()
        }),
        ..FigureOptions::default()
    };
    let nodes = warpbench::fit::grid::lattice_nodes(
        &warpbench::viz::figures::figure_grid_spec(study()).unwrap(),
    );
    for figure in [FigureName::Table1, FigureName::Fig11] {
        let svg = draw(figure, options.clone());
        for (panel, series) in panels(&svg) {
            assert_eq!(
                series.last().map(String::as_str),
                Some("ellipses/95"),
                "{panel}"
            );
        }
        // One ring (one `M` of the path) a node, in every panel.
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let rings: Vec<usize> = doc
            .descendants()
            .filter(|n| n.attribute("data-series") == Some("ellipses/95"))
            .map(|n| n.attribute("d").unwrap().matches('M').count())
            .collect();
        let panels = if figure == FigureName::Table1 { 4 } else { 3 };
        assert_eq!(rings, vec![nodes.len(); panels], "{figure:?}");
    }
    // Fig. 4: the whisker half-width is t(0.975, 2) = 4.303 standard errors (3 subjects).
    let plain = draw(FigureName::Fig4, FigureOptions::default());
    let ci = draw(FigureName::Fig4, options);
    let attr = |svg: &str, key: &str| -> Vec<f64> {
        roxmltree::Document::parse(svg)
            .unwrap()
            .descendants()
            .filter_map(|n| n.attribute(key).map(|v| v.parse().unwrap()))
            .collect()
    };
    let se = attr(&plain, "data-standard-error-m");
    let half = attr(&ci, "data-ci95-half-width-m");
    assert_eq!(se.len(), 16);
    for (h, s) in half.iter().zip(&se) {
        assert!((h / s - 4.302_652_729_911_275).abs() < 1e-9, "{h} / {s}");
    }
}

/// `figure --figure reach`: a panel per model with the reachable region,
/// the mapped paths and the targets out of reach. The region is the grid
/// cells the PR2's closed form reaches (80 × 80 over its reach); the dots
/// out of reach are the ones `validate --reach` counts; the SVG names the
/// robot and the subject.
#[test]
fn the_reach_figure_draws_the_region_the_paths_and_what_is_out_of_reach() {
    use warpbench::robot::planar;
    let dir = tempfile::tempdir().unwrap();
    let sessions = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions");
    let svg_path = dir.path().join("reach.svg");
    let output = warpbench([
        "figure",
        "--figure",
        "reach",
        "--study",
        arg(&sessions),
        "--out",
        arg(&svg_path),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    let found = panels(&svg);
    let names: Vec<String> = found.iter().map(|(p, _)| p.clone()).collect();
    assert_eq!(names, model_names());
    for (model, series) in &found {
        assert_eq!(
            series,
            &[
                "reachable".to_owned(),
                format!("mapped/{model}"),
                "outside".to_owned()
            ]
        );
    }
    let validated = warpbench(["validate", "--study", arg(&sessions), "--reach", "--json"]);
    assert!(validated.status.success(), "{}", stderr(&validated));
    let json: serde_json::Value = serde_json::from_slice(&validated.stdout).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert_eq!(
        doc.root_element().attribute("data-robot"),
        json["reach"]["robot"].as_str()
    );
    assert_eq!(doc.root_element().attribute("data-subject"), Some("01"));
    let cells = 80;
    let side = 2.0 * planar::ARM_M / f64::from(cells);
    let expected_cells = (0..cells)
        .flat_map(|j| (0..cells).map(move |i| (i, j)))
        .filter(|&(i, j)| {
            let centre = |k: u32| -planar::ARM_M + (f64::from(k) + 0.5) * side;
            planar::reach_limit(warpbench::fit::Point::new(centre(i), centre(j))).is_none()
        })
        .count();
    for panel in doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("panel"))
    {
        let model = panel.attribute("data-panel").unwrap();
        let series = |name: &str| {
            panel
                .descendants()
                .find(|n| n.attribute("data-series") == Some(name))
                .unwrap()
        };
        let rects = series("reachable")
            .descendants()
            .filter(|n| n.tag_name().name() == "rect")
            .count();
        assert_eq!(rects, expected_cells, "{model}");
        let outside = series("outside");
        let dots = outside
            .descendants()
            .filter(|n| n.tag_name().name() == "circle")
            .count();
        let cell = &json["reach"]["by_model"][model]["01"];
        let unreached = cell["checked"].as_u64().unwrap() - cell["reached"].as_u64().unwrap();
        assert_eq!(dots as u64, unreached, "{model}");
        assert_eq!(
            outside.attribute("data-count"),
            Some(unreached.to_string().as_str())
        );
    }
    let refused = warpbench([
        "figure",
        "--figure",
        "fig3",
        "--urdf",
        "x.urdf",
        "--out",
        arg(&dir.path().join("f.svg")),
    ]);
    assert!(!refused.status.success());
    assert!(
        stderr(&refused).contains("--figure reach"),
        "{}",
        stderr(&refused)
    );
}
