//! `warpbench apply`: rows of human positions through a mapping JSON, as a
//! controller would stream them (the mapping runtime).

use std::io::{BufRead, Write};
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use crate::fit::{AnyMapping, Point, Point3};
use crate::io::atomic::write_atomic;

#[derive(Debug, Args)]
pub struct ApplyArgs {
    /// The mapping JSON (`fit --out`; 2-D, or 3-D with "dims": 3).
    #[arg(long, value_name = "M.json")]
    pub mapping: PathBuf,
    /// Rows `x,y` (`x,y,z` for a 3-D mapping), metres, in the human's
    /// shoulder frame; an optional header line first. `-`: standard input.
    #[arg(long = "in", value_name = "FILE.csv|-", default_value = "-")]
    pub input: PathBuf,
    /// Where the mapped rows go (the header, if any, as `x,y[,z]`; full f64
    /// precision). A file is written atomically once every row has been
    /// read; `-`: standard output, a line as soon as its row is read.
    #[arg(long, value_name = "FILE.csv|-", default_value = "-")]
    pub out: PathBuf,
}

fn is_dash(path: &std::path::Path) -> bool {
    path.as_os_str() == "-"
}

/// One row's coordinates, or why the row is not one.
fn parse_row(line: &str, dims: usize) -> Result<[f64; 3], String> {
    let fields: Vec<&str> = line.split(',').map(str::trim).collect();
    if fields.len() != dims {
        return Err(format!(
            "{} field(s), expected {dims} ({})",
            fields.len(),
            if dims == 3 { "x,y,z" } else { "x,y" }
        ));
    }
    let mut out = [0.0; 3];
    for (slot, field) in out.iter_mut().zip(&fields) {
        let value: f64 = field
            .parse()
            .map_err(|_| format!("{field:?} is not a number"))?;
        if !value.is_finite() {
            return Err(format!("{field:?} is not a finite number"));
        }
        *slot = value;
    }
    Ok(out)
}

/// A first line that is not a row of numbers is a header.
fn is_header(line: &str) -> bool {
    line.split(',')
        .any(|field| field.trim().parse::<f64>().is_err())
}

/// The mapped row, `x,y` or `x,y,z`, each the shortest decimal that reads
/// back as the same f64; an image that is not finite is refused (a
/// controller is never handed one).
fn mapped_row(mapping: &AnyMapping, c: [f64; 3]) -> Result<String, String> {
    let (image, text) = match mapping {
        AnyMapping::Planar(m) => {
            let p = m.apply(Point::new(c[0], c[1]));
            (vec![p.x, p.y], format!("{},{}\n", p.x, p.y))
        }
        AnyMapping::Spatial(m) => {
            let p = m.apply(Point3::new(c[0], c[1], c[2]));
            (vec![p.x, p.y, p.z], format!("{},{},{}\n", p.x, p.y, p.z))
        }
    };
    if image.iter().all(|v| v.is_finite()) {
        Ok(text)
    } else {
        let shown: Vec<String> = c[..mapping.dims()].iter().map(f64::to_string).collect();
        Err(format!(
            "the mapping sends ({}) to a non-finite position ({})",
            shown.join(", "),
            text.trim_end()
        ))
    }
}

/// `warpbench apply`.
pub fn apply_command(args: &ApplyArgs) -> Result<()> {
    let text = std::fs::read_to_string(&args.mapping)
        .with_context(|| format!("{}: cannot read", args.mapping.display()))?;
    let mapping = AnyMapping::from_json(&text)
        .with_context(|| format!("{}: not a mapping JSON", args.mapping.display()))?;
    let dims = mapping.dims();
    let input_name = if is_dash(&args.input) {
        "standard input".to_owned()
    } else {
        args.input.display().to_string()
    };
    let reader: Box<dyn BufRead> = if is_dash(&args.input) {
        Box::new(std::io::stdin().lock())
    } else {
        let file = std::fs::File::open(&args.input)
            .with_context(|| format!("{input_name}: cannot open"))?;
        Box::new(std::io::BufReader::new(file))
    };
    // A file is written once all rows are good; standard output line by line.
    let mut collected = Vec::new();
    let mut stdout = std::io::LineWriter::new(std::io::stdout().lock());
    let to_file = !is_dash(&args.out);
    let mut emit = |text: &str| -> Result<()> {
        if to_file {
            collected.extend_from_slice(text.as_bytes());
            Ok(())
        } else {
            stdout.write_all(text.as_bytes()).context("standard output")
        }
    };
    let mut rows = 0usize;
    for (index, line) in reader.lines().enumerate() {
        let number = index + 1;
        let line = line.with_context(|| format!("{input_name}: line {number}: cannot read"))?;
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() {
            continue;
        }
        if number == 1 && is_header(line) {
            emit(if dims == 3 { "x,y,z\n" } else { "x,y\n" })?;
            continue;
        }
        let coords = parse_row(line, dims)
            .map_err(|why| anyhow::anyhow!("{input_name}: line {number}: {why}"))?;
        let row = mapped_row(&mapping, coords)
            .map_err(|why| anyhow::anyhow!("{input_name}: line {number}: {why}"))?;
        emit(&row)?;
        rows += 1;
    }
    if rows == 0 {
        bail!("{input_name}: no rows to map");
    }
    if to_file {
        write_atomic(&args.out, &collected)
            .with_context(|| format!("{}: cannot write", args.out.display()))?;
        eprintln!("mapped {rows} row(s) into {}", args.out.display());
    }
    Ok(())
}
