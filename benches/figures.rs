//! Paper figures on the demo study: drawing every figure from scratch (the
//! statistics, the subjects' fits and the validation included — what
//! `warpbench figure --figure all` computes before writing), one figure from
//! the shared fits, and converting an SVG to PDF and to a 300 dpi PNG.
//! Prints each figure's sizes once.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use criterion::{Criterion, criterion_group, criterion_main};
use warpbench::demo::demo_study;
use warpbench::progress::NoProgress;
use warpbench::sim::SimOptions;
use warpbench::viz::figures::FigureSource as _;
use warpbench::viz::figures::{FigureData, FigureName, FigureOptions, Format, encode};

fn figures(c: &mut Criterion) {
    let study = demo_study::<warpbench::fit::Planar>(
        &SimOptions::default(),
        &Default::default(),
        &NoProgress,
    )
    .expect("demo study")
    .study;
    let data = FigureData::new(&study, FigureOptions::default()).expect("figure data");
    for figure in FigureName::ALL {
        let drawn = data.draw(figure).expect("draws");
        let size = |format| encode(&drawn.svg, format, 300.0).expect("encodes").len() / 1000;
        println!(
            "{:>7}: {:.2} × {:.2} in; SVG {} kB, PDF {} kB, PNG (300 dpi) {} kB",
            figure.label(),
            drawn.width_in,
            drawn.height_in,
            size(Format::Svg),
            size(Format::Pdf),
            size(Format::Png)
        );
    }
    let mut group = c.benchmark_group("figures");
    group.sample_size(10);
    group.bench_function("all 11 SVGs from the study (fits + validation)", |b| {
        b.iter(|| {
            let data = FigureData::new(&study, FigureOptions::default()).expect("figure data");
            FigureName::ALL.map(|figure| data.draw(figure).expect("draws"))
        })
    });
    group.bench_function("Fig. 11 SVG from the shared fits", |b| {
        b.iter(|| data.draw(FigureName::Fig11).expect("draws"))
    });
    for (figure, format) in [
        (FigureName::Fig4, Format::Pdf),
        (FigureName::Fig4, Format::Png),
        (FigureName::Fig7, Format::Pdf),
        (FigureName::Fig7, Format::Png),
        (FigureName::Fig11, Format::Png),
    ] {
        let svg = data.draw(figure).expect("draws").svg;
        let name = format!("{} → {}", figure.label(), format.extension().to_uppercase());
        group.bench_function(name, |b| {
            b.iter(|| encode(&svg, format, 300.0).expect("encodes"))
        });
    }
    group.finish();
}

criterion_group!(benches, figures);
criterion_main!(benches);
