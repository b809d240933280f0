//! `warpbench inspect`: one row per recording — its alignment, pairs and trims.

use anyhow::Result;
use clap::Args;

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
    let rows = crate::report::inspection(study, prep);
    if json {
        let rows: std::collections::BTreeMap<&str, &crate::report::InspectRow> = rows
            .iter()
            .map(|(name, row)| (name.as_str(), row))
            .collect();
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
