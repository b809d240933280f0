//! The workbench (docs/design.md §4): one eframe window with the control panel
//! and the Rerun viewer embedded in-process — a `RecordingStream` whose sink
//! forwards every message into the viewer's own log channel.

pub mod app;
pub mod import_form;
pub mod panel;
pub mod robot_chooser;
pub mod settings;
pub mod task_mode;
pub mod teleop_loop;
pub mod teleop_tab;
pub mod workbench;

use std::path::PathBuf;

use anyhow::{Context, Result, anyhow};

use crate::gui::settings::{Settings, StudySource};
use crate::viz::entities::APPLICATION_ID;

/// Text colours of the panel's messages: problems, reports (files skipped,
/// why validation cannot run), confirmations.
pub const ERROR_RED: egui::Color32 = egui::Color32::from_rgb(0xE0, 0x60, 0x50);
pub const REPORT_AMBER: egui::Color32 = egui::Color32::from_rgb(0xE0, 0xA0, 0x40);
pub const NOTICE_GREEN: egui::Color32 = egui::Color32::from_rgb(0x50, 0xC0, 0x70);

/// Window title and eframe app id.
pub const WINDOW_TITLE: &str = "warpbench";

/// How the window starts.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GuiOptions {
    /// A study folder instead of the one remembered (or the demo).
    pub study: Option<PathBuf>,
    /// Save a PNG of the window once the study and the first refit are drawn, then exit.
    pub screenshot_to: Option<PathBuf>,
    /// Inner window size, points.
    pub window_size: Option<[f32; 2]>,
    /// The viewer tab in front on the right.
    pub front: crate::viz::entities::FrontTab,
    /// 2-D or 3-D instead of the one remembered.
    pub dims: Option<settings::Dims>,
    /// The panel's tab instead of the one remembered.
    pub tab: Option<settings::PanelTab>,
    /// The Teleoperate tab's mode (Free when none).
    pub teleop_mode: Option<teleop_tab::TeleopMode>,
    /// Trims and their rule instead of the ones remembered.
    pub trim_start_s: Option<f64>,
    pub trim_end_s: Option<f64>,
    pub trim: Option<crate::prep::TrimRule>,
    /// Switch the Uncertainty toggle on (node ellipses, intervals, the warp verdict).
    pub uncertainty: bool,
    /// Open folders without the pre-processed cache.
    pub no_cache: bool,
    /// The pre-processed cache's folder instead of the user's cache folder.
    pub cache_dir: Option<PathBuf>,
    /// The cache's size bound, MiB (none: the default, 1 GiB).
    pub cache_max_mb: Option<u64>,
    /// The arm the Teleoperate tab drives: the built-in PR2 or one from its URDF.
    pub robot: crate::robot::choice::Robot,
}

impl GuiOptions {
    /// The pre-processed cache folders open through (the user's by default).
    pub fn cache(&self) -> Option<crate::io::prep_cache::PrepCache> {
        crate::io::prep_cache::PrepCache::chosen(self.no_cache, self.cache_dir.as_deref()).map(
            |cache| match self.cache_max_mb {
                Some(mb) => cache.with_max_bytes(mb.saturating_mul(1 << 20)),
                None => cache,
            },
        )
    }
}

/// Parses `WxH` (e.g. `1600x1000`).
pub fn parse_window_size(text: &str) -> Result<[f32; 2], String> {
    let (w, h) = text
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("{text:?}: expected WIDTHxHEIGHT, e.g. 1600x1000"))?;
    let parse = |s: &str| {
        s.trim()
            .parse::<u16>()
            .ok()
            .filter(|&v| v >= 200)
            .map(f32::from)
            .ok_or_else(|| format!("{text:?}: sizes are whole numbers of at least 200"))
    };
    Ok([parse(w)?, parse(h)?])
}

/// Opens the window; returns when it is closed.
pub fn run(options: GuiOptions) -> Result<()> {
    let started = std::time::Instant::now();
    let main_thread_token = re_viewer::MainThreadToken::i_promise_i_am_on_the_main_thread();
    // The viewer runs its background work on a tokio runtime we own.
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    let _entered = runtime.enter();

    // Screenshots are reproducible: defaults, nothing read or written to storage.
    let persist = options.screenshot_to.is_none();
    let mut native = re_viewer::native::eframe_options(None);
    native.viewport = native
        .viewport
        .with_app_id(WINDOW_TITLE)
        .with_title(WINDOW_TITLE)
        .with_inner_size(options.window_size.unwrap_or([1600.0, 1000.0]));
    native.persist_window = persist;

    let screenshot_error = std::sync::Arc::new(std::sync::Mutex::new(None::<String>));
    let error_slot = screenshot_error.clone();
    eframe::run_native(
        WINDOW_TITLE,
        native,
        Box::new(move |cc| {
            re_viewer::customize_eframe_and_setup_renderer(cc)?;
            let startup = re_viewer::StartupOptions {
                persist_state: persist,
                ..Default::default()
            };
            let mut viewer = re_viewer::App::new(
                main_thread_token,
                re_viewer::build_info(),
                re_viewer::AppEnvironment::Custom(WINDOW_TITLE.to_owned()),
                startup,
                cc,
                None,
                re_viewer::AsyncRuntimeHandle::from_current_tokio_runtime_or_wasmbindgen()?,
            );
            let (sender, receiver) = re_log_channel::log_channel(re_log_channel::LogSource::Sdk);
            viewer.add_log_receiver(receiver);
            let rec = rerun::RecordingStreamBuilder::new(APPLICATION_ID)
                .recording_name("workbench")
                .buffered()?;
            rec.set_sink(Box::new(rerun::sink::CallbackSink::new(move |msgs| {
                for msg in msgs {
                    let _ = sender.send(msg.clone().into());
                }
            })));

            let mut settings: Settings = if persist {
                cc.storage
                    .and_then(|s| eframe::get_value(s, app::SETTINGS_KEY))
                    .unwrap_or_default()
            } else {
                Settings::default()
            };
            if let Some(dir) = &options.study {
                settings.source = StudySource::Folder(dir.clone());
            }
            if let Some(tab) = options.tab {
                settings.tab = tab;
            }
            if let Some(start_s) = options.trim_start_s {
                settings.trim_start_s = start_s;
            }
            if let Some(end_s) = options.trim_end_s {
                settings.trim_end_s = end_s;
            }
            if let Some(rule) = options.trim {
                settings.trim_auto = rule == crate::prep::TrimRule::Auto;
            }
            if options.uncertainty {
                settings.uncertainty = true;
            }
            if let Some(dims) = options.dims
                && dims != settings.dims
            {
                settings.dims = dims;
                settings.segment_s = dims.default_segment_s();
            }
            Ok(Box::new(app::WorkbenchApp::new(
                &cc.egui_ctx,
                viewer,
                rec,
                settings,
                app::AppOptions {
                    screenshot_to: options.screenshot_to.clone(),
                    persist,
                    screenshot_error: error_slot,
                    started,
                    front: options.front,
                    teleop_mode: options.teleop_mode,
                    cache: options.cache(),
                    robot: options.robot.clone(),
                },
            )?))
        }),
    )
    .map_err(|e| anyhow!("the window: {e}"))?;
    match screenshot_error
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .take()
    {
        Some(message) => Err(anyhow!("--screenshot-to: {message}")),
        None => Ok(()),
    }
}
