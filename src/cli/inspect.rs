//! `warpbench inspect`: one row per recording — its alignment, pairs and trims.

use anyhow::Result;
use clap::Args;
use serde::Serialize;

use super::StudyArgs;
use super::study_source::load_study;
use crate::fit::{self, Dims, Planar, Spatial};
use crate::prep::{PrepOptions, SamplePosition};

#[derive(Debug, Args)]
pub struct InspectArgs {
    #[command(flatten)]
    pub study: StudyArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// 2: every recording seen from above (x, y); 3: each 3-D recording aligned in
    /// its own coordinate plane, as `validate --dims 3` and the 3-D window align it.
    #[arg(long, value_enum, default_value_t = fit::Dims::Planar, value_name = "2|3", hide_possible_values = true)]
    pub dims: fit::Dims,
}

/// One row of `inspect --json`.
#[derive(Serialize)]
struct InspectRow<'a> {
    subject: &'a str,
    motion: &'a str,
    viewing: &'a str,
    /// The coordinate plane the recording was aligned in (`prep::AlignmentPlane`).
    alignment_plane: &'static str,
    offset_samples: i64,
    offset_s: f64,
    alignment_cost_m: f64,
    pairs: usize,
    duration_s: f64,
    /// The trims this recording got (the auto rule shortens them for a short one).
    trim_start_s: f64,
    trim_end_s: f64,
}

/// `warpbench inspect`: alignment and pairs per recording.
pub(super) fn inspect_command(args: &InspectArgs) -> Result<()> {
    let prep = args.study.prep();
    match args.dims {
        Dims::Planar => {
            print_inspection(&load_study::<Planar>(&args.study)?.study, &prep, args.json)
        }
        Dims::Spatial => {
            print_inspection(&load_study::<Spatial>(&args.study)?.study, &prep, args.json)
        }
    }
}

/// `inspect`'s table or JSON of a loaded study.
fn print_inspection<P: SamplePosition>(
    study: &crate::study::Study<P>,
    prep: &PrepOptions,
    json: bool,
) -> Result<()> {
    let rows: Vec<(&str, InspectRow)> = study
        .recordings()
        .map(|r| {
            let a = &r.prepared.alignment;
            let trim = prep.trims_for(r.prepared.duration_s());
            let row = InspectRow {
                subject: &r.meta.subject,
                motion: &r.meta.motion,
                viewing: &r.meta.viewing,
                alignment_plane: P::alignment_plane(&r.prepared.robot_m).name(),
                offset_samples: a.offset_samples,
                offset_s: a.offset_samples as f64 / crate::SAMPLE_RATE_HZ,
                alignment_cost_m: a.cost_m,
                pairs: r.prepared.pairs.len(),
                duration_s: r.prepared.duration_s(),
                trim_start_s: trim.start_s,
                trim_end_s: trim.end_s,
            };
            (r.name.as_str(), row)
        })
        .collect();
    if json {
        let rows: std::collections::BTreeMap<&str, InspectRow> = rows.into_iter().collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({ "recordings": rows }))?
        );
        return Ok(());
    }
    println!("{}", study.trim_summary(prep));
    println!(
        "{:<16} {:>7} {:>6} {:>7} {:>10} {:>8} {:>9} {:>10} {:>7} {:>10}",
        "recording",
        "subject",
        "motion",
        "viewing",
        "plane",
        "offset",
        "offset_s",
        "cost_mm",
        "pairs",
        "duration_s"
    );
    for (name, row) in rows {
        println!(
            "{:<16} {:>7} {:>6} {:>7} {:>10} {:>8} {:>9.3} {:>10.2} {:>7} {:>10.1}",
            name,
            row.subject,
            row.motion,
            row.viewing,
            row.alignment_plane,
            row.offset_samples,
            row.offset_s,
            row.alignment_cost_m * 1000.0,
            row.pairs,
            row.duration_s
        );
    }
    Ok(())
}
