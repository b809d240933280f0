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
use crate::viz::rerun::{self as rr, LogOptions};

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
    #[arg(long, value_enum, default_value_t = fit::Dims::Planar, value_name = "2|3", hide_possible_values = true)]
    pub dims: fit::Dims,
    /// With --ci: each subject's warp node ellipses (95 %, bootstrap).
    #[command(flatten)]
    pub bootstrap: super::BootstrapArgs,
}

impl StreamArgs {
    /// The logger's options; a bad value is named by its flag.
    fn options(&self) -> Result<LogOptions> {
        let segment_s = self.segment_s.unwrap_or(self.dims.default_segment_s());
        let options = LogOptions {
            segment_s,
            subject: self.subject.clone(),
            rate_hz: self.rate_hz,
            allow_reflection: false,
            uncertainty: self.bootstrap.options()?,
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
    #[command(flatten)]
    pub reach: ReachArgs,
}

/// The reach views `log` and `serve` add.
#[derive(Debug, Args)]
pub struct ReachArgs {
    /// Add the reach table (`study/reach`, a tab of its own) and, in each
    /// subject's views, the mapped targets the robot does not reach (the
    /// built-in PR2, or the arm of --urdf, drawn from its meshes).
    #[arg(long)]
    pub reach: bool,
    /// The robot of the reach views, from its URDF (implies --reach).
    #[arg(long, value_name = "FILE.urdf")]
    pub urdf: Option<PathBuf>,
    #[command(flatten)]
    pub chain: super::robot::ChainArgs,
}

impl ReachArgs {
    /// `None`: no reach views; `Some(None)`: the built-in PR2's; else the chain's.
    fn robot(&self) -> Result<Option<Option<crate::robot::urdf::Chain>>> {
        let chain = self
            .urdf
            .as_deref()
            .map(|u| self.chain.load(u))
            .transpose()?;
        Ok((self.reach || chain.is_some()).then_some(chain))
    }
}

#[derive(Debug, Args)]
pub struct ServeArgs {
    #[command(flatten)]
    pub stream: StreamArgs,
    /// HTTP port of the workbench's page and its API (the URL printed).
    #[arg(long, default_value_t = 9090)]
    pub port: u16,
    /// HTTP port of Rerun's web viewer, which the page embeds.
    #[arg(long, default_value_t = 9091)]
    pub viewer_port: u16,
    /// Port of the gRPC server the page reads the data from.
    #[arg(long, default_value_t = 9876)]
    pub grpc_port: u16,
    /// Address to listen on; loopback unless you say otherwise (e.g. 0.0.0.0).
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    #[command(flatten)]
    pub reach: ReachArgs,
}

/// The study's `.rrd` in space `S`; with `reach`, the reach views of the
/// built-in PR2 (`Some(None)`) or of a chain.
fn log_in<S: crate::viz::views::ViewSpace + crate::sim::Simulated>(
    args: &LogArgs,
    options: &LogOptions,
    reach: Option<Option<&crate::robot::urdf::Chain>>,
    progress: &Bar,
) -> Result<(Vec<u8>, rr::LogSummary)>
where
    S::Point: crate::viz::rerun_position::RerunPosition + crate::prep::SamplePosition,
    crate::robot::reach_check::BuiltinPr2: crate::robot::reach_check::ReachCheck<S::Point>,
    crate::robot::urdf::Chain: crate::robot::reach_check::ReachCheck<S::Point>,
{
    let loaded = super::load_study::<S>(&args.stream.study)?;
    let study = &loaded.study;
    let Some(robot) = reach else {
        return Ok(rr::study_rrd::<S>(study, options, progress)?);
    };
    let (name, log) = reach_views::<S>(study, options, robot)?;
    let tab = crate::viz::rerun_reach::reach_tab(&name, robot);
    Ok(rr::study_rrd_with::<S>(
        study,
        options,
        progress,
        Some(tab),
        log,
    )?)
}

/// The reach views of `study` for `robot` (the built-in PR2 or a chain):
/// the robot's name (the layout's tab is [`crate::viz::rerun_reach::reach_tab`]),
/// and what logs the table, the targets out of reach and the arm from its
/// meshes.
fn reach_views<'a, S: crate::viz::views::ViewSpace + crate::sim::Simulated>(
    study: &crate::study::Study<S::Point>,
    options: &LogOptions,
    robot: Option<&'a crate::robot::urdf::Chain>,
) -> Result<(
    String,
    impl FnOnce(&rerun::RecordingStream) -> Result<(), rr::LogError> + 'a,
)>
where
    S::Point: crate::viz::rerun_position::RerunPosition + crate::prep::SamplePosition,
    crate::robot::reach_check::BuiltinPr2: crate::robot::reach_check::ReachCheck<S::Point>,
    crate::robot::urdf::Chain: crate::robot::reach_check::ReachCheck<S::Point>,
{
    let segment_samples = fit::segment_samples(options.segment_s)?;
    let (table, outside) = super::validate::reach_of::<S>(study, segment_samples, false, robot)?;
    let name = table.robot.clone();
    let log = move |rec: &rerun::RecordingStream| {
        crate::viz::rerun_reach::log_reach(rec, &table, &outside)?;
        match robot {
            Some(chain) => crate::viz::rerun_reach::log_reach_robot(rec, chain),
            None => Ok(()),
        }
    };
    Ok((name, log))
}

/// `warpbench log`: the study, its fits and grids to an `.rrd` file.
pub fn log_command(args: &LogArgs) -> Result<()> {
    let progress = Bar::new("logging", 0);
    let options = args.stream.options()?;
    let robot = args.reach.robot()?;
    let reach = robot.as_ref().map(Option::as_ref);
    let (bytes, summary) = match args.stream.dims {
        fit::Dims::Planar => log_in::<fit::Planar>(args, &options, reach, &progress)?,
        fit::Dims::Spatial => log_in::<fit::Spatial>(args, &options, reach, &progress)?,
    };
    write_atomic(&args.rrd, &bytes).with_context(|| format!("writing {}", args.rrd.display()))?;
    for why in &summary.left_out {
        eprintln!("no warps or mapped paths: {why}");
    }
    eprintln!(
        "wrote {} ({:.1} MB): {} recordings, warps of {} subjects, validation {}{}",
        args.rrd.display(),
        bytes.len() as f64 / 1e6,
        summary.recordings,
        summary.subjects,
        if summary.validation.is_some() {
            "table"
        } else {
            "skipped (study too small)"
        },
        if reach.is_some() {
            ", reach (study/reach; the targets out of reach under subject/<id>/reach)"
        } else {
            ""
        }
    );
    Ok(())
}

/// What a served study opens on: the selection, the test (test 3 where the
/// design allows it for the selected subject, else test 2) and the layout.
#[cfg(feature = "web")]
fn opening<S: crate::viz::views::ViewSpace>(
    study: &crate::study::Study<S::Point>,
    options: &rr::LogOptions,
) -> Result<(
    crate::viz::entities::ViewSelection,
    crate::eval::Test,
    crate::viz::blueprint::Layout,
)> {
    let selection = rr::default_selection(study, options)?;
    let s = study
        .subjects
        .iter()
        .position(|x| x.id == selection.subject)
        .unwrap_or(0);
    let test = crate::eval::protocol::allowed_test(study, s, crate::eval::Test::OtherRecordings);
    let layout = S::blueprint(&selection);
    Ok((selection, test, layout))
}

/// `warpbench serve`: the same stream over gRPC, with Rerun's web viewer.
#[cfg(feature = "web")]
pub fn serve_command(args: &ServeArgs) -> Result<()> {
    use crate::live::dims::AnyStudy;
    use crate::live::refit::RefitRequest;
    use crate::live::source::StudySource;
    // First, so that an early Ctrl-C still stops cleanly.
    let (stop_tx, stop_rx) = std::sync::mpsc::channel();
    ctrlc::set_handler(move || {
        let _ = stop_tx.send(());
    })
    .context("installing the Ctrl-C handler")?;
    if !args.bind.is_loopback() {
        eprintln!(
            "warning: serving on {}, reachable from other machines: anyone who can reach it \
             can change the selection and download the study",
            args.bind
        );
    }
    let options = args.stream.options()?;
    let bind = args.bind.to_string();
    // The study, its layout and its logger, in the study's dimension.
    // The page opens on test 3 where the design allows it (else test 2).
    // The reach views' robot, read before anything is served (a bad one stops here).
    let robot = args.reach.robot()?;
    let (study, selection, test, layout) = match args.stream.dims {
        fit::Dims::Planar => {
            let study = super::load_study::<fit::Planar>(&args.stream.study)?.study;
            let (selection, test, layout) = opening::<fit::Planar>(&study, &options)?;
            let study = AnyStudy::Planar(std::sync::Arc::new(study));
            (study, selection, test, layout)
        }
        fit::Dims::Spatial => {
            let study = super::load_study::<fit::Spatial>(&args.stream.study)?.study;
            let (selection, test, layout) = opening::<fit::Spatial>(&study, &options)?;
            let study = AnyStudy::Spatial(std::sync::Arc::new(study));
            (study, selection, test, layout)
        }
    };
    let rec = rerun::RecordingStreamBuilder::new(crate::viz::entities::APPLICATION_ID)
        .serve_grpc_opts(&bind, args.grpc_port, rerun::ServerOptions::default())
        .with_context(|| format!("starting the gRPC server on {bind}:{}", args.grpc_port))?;
    layout
        .send(&rec, rerun::blueprint::BlueprintActivation::default())
        .context("sending the layout")?;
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
        web_port: args.viewer_port.into(),
        connect_to: vec![grpc_url.clone()],
        open_browser: false,
        ..Default::default()
    }
    .host_web_viewer()
    .with_context(|| format!("starting the web viewer on {bind}:{}", args.viewer_port))?;

    // The stream shows what the selection shows, as the window does (the
    // whole study, 34 MB for the demo, would keep a browser busy for
    // half a minute): the live workbench logs its first refit at once.
    let (subjects, recordings) = study.counts();
    let request = RefitRequest {
        model: selection.model,
        segment_s: options.segment_s,
        trim_start_s: args.stream.study.trims.trim_start_s,
        trim_end_s: args.stream.study.trims.trim_end_s,
        trim_rule: args.stream.study.trims.trim,
        test,
        ..RefitRequest::opening(&selection.subject, &selection.recording, args.stream.dims)
    };
    let source = match &args.stream.study.study {
        Some(dir) => StudySource::Folder(dir.clone()),
        None => StudySource::Demo,
    };
    let workbench = std::sync::Arc::new(
        crate::web::WebWorkbench::start(source, study, request, rec.clone())
            .context("starting the refit worker")?,
    );
    // The reach views go the way the page's Robot section sends them.
    if let Some(chain) = robot {
        workbench
            .set_robot(chain)
            .map_err(|e| anyhow::anyhow!("the reach views: {e}"))?;
    }
    let address = std::net::SocketAddr::new(args.bind, args.port);
    let server = crate::web::server::WebServer::start(
        address,
        workbench,
        crate::web::server::ViewerPorts {
            viewer: args.viewer_port,
            grpc: args.grpc_port,
        },
    )
    .with_context(|| format!("starting the workbench's page on {address}"))?;
    let url = format!("http://{host}:{}/", args.port);
    println!("{url}");
    use std::io::Write as _;
    std::io::stdout().flush().ok();
    eprintln!(
        "serving {} recordings of {} subjects at {url} (Rerun's viewer alone: \
         http://{host}:{}/?url={}) — Ctrl-C stops",
        recordings,
        subjects,
        args.viewer_port,
        grpc_url.replace('+', "%2B")
    );

    let _ = stop_rx.recv();
    eprintln!("stopping");
    drop(server);
    drop(rec);
    Ok(())
}
