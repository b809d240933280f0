//! `warpbench log` and `warpbench serve`: the study's Rerun stream to an
//! `.rrd` file, or live to Rerun's web viewer.

use std::net::IpAddr;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use super::StudyArgs;
use super::progress::Bar;
use crate::fit;
use crate::io::atomic::write_atomic;
use crate::viz::blueprint::blueprint;
use crate::viz::entities::APPLICATION_ID;
use crate::viz::rerun::{self as rr, LogError, LogOptions, LogSummary};
use rerun::RecordingStream;
use rerun::blueprint::Blueprint;

/// What goes into the stream (shared by `log` and `serve`).
#[derive(Debug, Args)]
pub struct StreamArgs {
    #[command(flatten)]
    pub study: StudyArgs,
    /// Only this subject's recordings (every subject's warp grids are logged regardless).
    #[arg(long, value_name = "ID")]
    pub subject: Option<String>,
    /// Variable-similarity segment length, seconds [default: 0.5; 3 with --dims 3].
    #[arg(long, value_name = "S")]
    pub segment_s: Option<f64>,
    /// Samples per second of the logged paths, cursors and error series (120 = every pair).
    #[arg(long, default_value_t = rr::DEFAULT_RATE_HZ, value_name = "HZ")]
    pub rate_hz: f64,
    /// 2: the paper's planar study; 3: a 3-D study, in 3-D views (`log` only so far).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3), value_name = "2|3")]
    pub dims: u8,
}

impl StreamArgs {
    /// The logger's options; a bad value is named by its flag.
    fn options(&self) -> Result<LogOptions> {
        let segment_s = self.segment_s.unwrap_or(fit::default_segment_s(self.dims));
        let options = LogOptions {
            segment_s,
            subject: self.subject.clone(),
            rate_hz: self.rate_hz,
            allow_reflection: false,
        };
        options.step().context("--rate-hz")?;
        fit::segment_samples(segment_s).context("--segment-s")?;
        Ok(options)
    }
}

#[derive(Debug, Args)]
pub struct LogArgs {
    #[command(flatten)]
    pub stream: StreamArgs,
    /// The recording to write (atomically: a temporary file, then a rename).
    #[arg(long, value_name = "FILE.rrd")]
    pub rrd: PathBuf,
}

#[derive(Debug, Args)]
pub struct ServeArgs {
    #[command(flatten)]
    pub stream: StreamArgs,
    /// HTTP port of the web viewer's page.
    #[arg(long, default_value_t = 9090)]
    pub port: u16,
    /// Port of the gRPC server the page reads the data from.
    #[arg(long, default_value_t = 9876)]
    pub grpc_port: u16,
    /// Address to listen on; loopback unless you say otherwise (e.g. 0.0.0.0).
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
}

/// `warpbench log`: the study, its fits and grids to an `.rrd` file.
pub fn log_command(args: &LogArgs) -> Result<()> {
    let progress = Bar::new("logging", 0);
    let options = args.stream.options()?;
    let (bytes, summary) = if args.stream.dims == 3 {
        let loaded = super::load_study3(&args.stream.study)?;
        crate::viz::rerun_spatial::study3_rrd(&loaded.study, &options, &progress)?
    } else {
        let loaded = super::load_study(&args.stream.study)?;
        rr::study_rrd(&loaded.study, &options, &progress)?
    };
    write_atomic(&args.rrd, &bytes).with_context(|| format!("writing {}", args.rrd.display()))?;
    eprintln!(
        "wrote {} ({:.1} MB): {} recordings, warps of {} subjects, validation {}",
        args.rrd.display(),
        bytes.len() as f64 / 1e6,
        summary.recordings,
        summary.subjects,
        if summary.validation.is_some() {
            "table"
        } else {
            "skipped (study too small)"
        }
    );
    Ok(())
}

/// `warpbench serve`: the same stream over gRPC, with Rerun's web viewer.
pub fn serve_command(args: &ServeArgs) -> Result<()> {
    // First, so that an early Ctrl-C still stops cleanly.
    let (stop_tx, stop_rx) = std::sync::mpsc::channel();
    ctrlc::set_handler(move || {
        let _ = stop_tx.send(());
    })
    .context("installing the Ctrl-C handler")?;
    let options = args.stream.options()?;
    // The study, its layout and its logger, in the study's dimension.
    type Logger =
        Box<dyn FnOnce(&RecordingStream, &LogOptions, &Bar) -> Result<LogSummary, LogError>>;
    let (layout, log): (Blueprint, Logger) = if args.stream.dims == 3 {
        let study = super::load_study3(&args.stream.study)?.study;
        let selection = rr::default_selection(&study, &options)?;
        (
            crate::viz::blueprint::blueprint3(&selection),
            Box::new(move |rec, options, bar| {
                crate::viz::rerun_spatial::log_study3(rec, &study, options, bar)
            }),
        )
    } else {
        let study = super::load_study(&args.stream.study)?.study;
        let selection = rr::default_selection(&study, &options)?;
        (
            blueprint(&selection),
            Box::new(move |rec, options, bar| rr::log_study(rec, &study, options, bar)),
        )
    };
    let bind = args.bind.to_string();
    let rec = rerun::RecordingStreamBuilder::new(APPLICATION_ID)
        .with_blueprint(layout)
        .serve_grpc_opts(&bind, args.grpc_port, rerun::ServerOptions::default())
        .with_context(|| format!("starting the gRPC server on {bind}:{}", args.grpc_port))?;
    // The page must reach the data from the browser: a wildcard bind is
    // reached on localhost; a specific address on itself.
    let host = if args.bind.is_unspecified() {
        "localhost".to_owned()
    } else {
        match args.bind {
            IpAddr::V6(v6) => format!("[{v6}]"),
            IpAddr::V4(v4) => v4.to_string(),
        }
    };
    let grpc_url = format!("rerun+http://{host}:{}/proxy", args.grpc_port);
    let _web = rerun::web_viewer::WebViewerConfig {
        bind_ip: bind.clone(),
        web_port: args.port.into(),
        connect_to: vec![grpc_url.clone()],
        open_browser: false,
        ..Default::default()
    }
    .host_web_viewer()
    .with_context(|| format!("starting the web viewer on {bind}:{}", args.port))?;
    let url = format!(
        "http://{host}:{}/?url={}",
        args.port,
        grpc_url.replace('+', "%2B")
    );
    println!("{url}");
    use std::io::Write as _;
    std::io::stdout().flush().ok();

    let summary = log(&rec, &options, &Bar::new("logging", 0))?;
    rec.flush_blocking().ok();
    eprintln!(
        "serving {} recordings of {} subjects at {url} — Ctrl-C stops",
        summary.recordings, summary.subjects
    );

    let _ = stop_rx.recv();
    eprintln!("stopping");
    drop(rec);
    Ok(())
}
