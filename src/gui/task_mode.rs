//! The Teleoperate tab's Task mode: a person drives the arm with the
//! pointer through each chosen mapping in turn (blocks in a Williams Latin
//! square keyed by the subject, [`task::plan::block_order`]), acquiring the
//! ISO 9241-9 targets the viewer shows (the pad shows only the pointer: the
//! person watches the robot). Each block runs through the pure
//! [`LiveBlock`] on the loop's 1 kHz clock, ends with an optional raw
//! NASA-TLX form, and is saved as a task session in the study's `tasks/`
//! folder; a block interrupted (stopped, the window closed) is never saved.
//! The tab then shows the running comparison of the finished blocks.

use std::path::{Path, PathBuf};

use egui::RichText;

use crate::fit::{Mapping, Model, PerModel, Point};
use crate::gui::teleop_loop::LoopState;
use crate::gui::{ERROR_RED, REPORT_AMBER};
use crate::live::refit::Refit;
use crate::task::live::{LiveBlock, Sample};
use crate::task::{self, BlockMeta, OperatorKind, TaskBlock, TaskSpec, Tlx, score};

/// A block under way.
pub struct RunningBlock {
    pub model: Model,
    pub mapping: Mapping,
    meta: BlockMeta,
    /// Started at the first sample the arm gives under this mapping.
    live: Option<LiveBlock>,
    /// The block's clock: the wall clock from its first sample (the loop
    /// sleeps while the arm rests, so its tick count stops with it).
    started: Option<std::time::Instant>,
    last_time_s: f64,
}

/// Where the mode is.
pub enum TaskState {
    /// Choosing mappings and conditions.
    Setup,
    /// Block `index` of `order` running.
    Running {
        order: Vec<Model>,
        index: usize,
        block: Box<RunningBlock>,
    },
    /// Block `index` finished: the workload form.
    Form {
        order: Vec<Model>,
        index: usize,
        block: Box<TaskBlock>,
        tlx: Tlx,
    },
}

/// The Task mode's state.
pub struct TaskMode {
    /// The design every block runs.
    pub spec: TaskSpec,
    /// The mappings to compare.
    pub chosen: PerModel<bool>,
    pub state: TaskState,
    /// The blocks finished in this window, in order, each scored once.
    pub finished: Vec<(TaskBlock, Result<score::BlockScore, crate::task::TaskError>)>,
    /// The last save or error.
    pub message: Option<Result<String, String>>,
    /// The arm driven: the rings go where it reaches every target.
    pub robot: crate::robot::choice::Robot,
    /// The rings' centre of the blocks under way.
    centre_m: Option<crate::fit::Point>,
}

/// Why a task could not start.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StartError {
    /// The design, or a ring the arm cannot reach.
    #[error(transparent)]
    Task(#[from] crate::task::TaskError),
    #[error("choose at least one mapping to compare")]
    NoMapping,
}

impl Default for TaskMode {
    fn default() -> Self {
        Self {
            spec: TaskSpec::default(),
            chosen: PerModel([true; 4]),
            state: TaskState::Setup,
            finished: Vec::new(),
            message: None,
            robot: crate::robot::choice::Robot::default(),
            centre_m: None,
        }
    }
}

/// The middle of the NASA-TLX scales, where the form starts.
const TLX_START: f64 = 50.0;

fn tlx_start() -> Tlx {
    Tlx {
        mental: TLX_START,
        physical: TLX_START,
        temporal: TLX_START,
        performance: TLX_START,
        effort: TLX_START,
        frustration: TLX_START,
    }
}

/// A file name in `dir` for the block that is not taken yet:
/// `task_s<subject>_<model>.mcap`, then `…_2.mcap`, `…_3.mcap` ….
fn free_path(dir: &Path, block: &TaskBlock) -> PathBuf {
    let stem = format!("task_s{}_{}", block.meta.subject, block.meta.model);
    let mut path = dir.join(format!("{stem}.mcap"));
    let mut n = 2;
    while path.exists() {
        path = dir.join(format!("{stem}_{n}.mcap"));
        n += 1;
    }
    path
}

impl TaskMode {
    /// The mapping the arm must follow now (a block under way), if any.
    pub fn mapping(&self) -> Option<Mapping> {
        match &self.state {
            TaskState::Running { block, .. } => Some(block.mapping),
            _ => None,
        }
    }

    /// The current ring, target and its width, metres (for the viewer).
    pub fn target(&self) -> Option<(Vec<Point>, Point, f64)> {
        let TaskState::Running { block, .. } = &self.state else {
            return None;
        };
        let Some(live) = block.live.as_ref() else {
            // Before the first sample: the sequence's first target.
            let spec = &block.meta.spec;
            let first = *spec.conditions().first()?;
            let centre = Point::new(block.meta.centre_m[0], block.meta.centre_m[1]);
            let ring = task::ring::ring_targets(centre, first.amplitude_m, spec.targets);
            return Some((ring.clone(), ring[0], first.width_m));
        };
        let (target, width) = live.target()?;
        let (condition, _) = live.position();
        let amplitude = live.meta().spec.conditions().get(condition)?.amplitude_m;
        let centre = Point::new(live.meta().centre_m[0], live.meta().centre_m[1]);
        let ring = task::ring::ring_targets(centre, amplitude, live.meta().spec.targets);
        Some((ring, target, width))
    }

    /// The mapping of the block under way, if any (what the viewer names and colours).
    pub fn model(&self) -> Option<Model> {
        match &self.state {
            TaskState::Running { block, .. } => Some(block.model),
            _ => None,
        }
    }

    /// Whether a block is under way.
    pub fn is_running(&self) -> bool {
        matches!(self.state, TaskState::Running { .. })
    }

    /// Starts the blocks of the chosen mappings for the refit's subject.
    pub fn start(&mut self, refit: &Refit) -> Result<(), StartError> {
        self.spec.check()?;
        let models: Vec<Model> = Model::ALL.into_iter().filter(|&m| self.chosen[m]).collect();
        if models.is_empty() {
            return Err(StartError::NoMapping);
        }
        let order: Vec<Model> = task::plan::block_order(refit.subject, models.len())
            .into_iter()
            .map(|i| models[i])
            .collect();
        let preferred = task::plan::robot_centre(&refit.study, refit.subject);
        self.centre_m = Some(task::ring::place_rings(&self.spec, preferred, &self.robot)?);
        self.begin(order, 0, refit);
        Ok(())
    }

    /// Block `index` of `order`, through the refit's mapping of that model.
    fn begin(&mut self, order: Vec<Model>, index: usize, refit: &Refit) {
        let model = order[index];
        let mapping = refit.recording_mappings[model];
        let centre = self
            .centre_m
            .unwrap_or_else(|| task::plan::robot_centre(&refit.study, refit.subject));
        let meta = BlockMeta {
            subject: refit.subject_id().to_owned(),
            mapping_json: mapping.to_json(),
            model: model.name().to_owned(),
            operator: OperatorKind::Pointer,
            seed: None,
            test: Some(refit.request.test.number()),
            spec: self.spec.clone(),
            centre_m: [centre.x, centre.y],
            tlx: None,
        };
        self.state = TaskState::Running {
            order,
            index,
            block: Box::new(RunningBlock {
                model,
                mapping,
                meta,
                live: None,
                started: None,
                last_time_s: f64::NEG_INFINITY,
            }),
        };
    }

    /// Feeds the loop's newest state to the running block, at most once a
    /// millisecond of the block's clock; a finished block goes to the form.
    pub fn step(&mut self, state: &LoopState) {
        let TaskState::Running {
            order,
            index,
            block,
        } = &mut self.state
        else {
            return;
        };
        let (Some(hand_m), Some(reached_m), Some(commanded_m)) =
            (state.hand_m, state.reached_m, state.commanded_m)
        else {
            return;
        };
        // Only samples of this block's mapping (the loop takes it a frame later).
        if (block.mapping.apply(hand_m) - commanded_m).norm() > 1e-12 {
            return;
        }
        let started = *block.started.get_or_insert_with(std::time::Instant::now);
        // Whole microseconds, as a task session's nanosecond stamps hold them.
        let time_s = started.elapsed().as_micros() as f64 / 1e6;
        if time_s < block.last_time_s + 1e-3 {
            return;
        }
        block.last_time_s = time_s;
        let sample = Sample {
            time_s,
            hand_m,
            reached_m,
            clamped: state.clamped,
        };
        match &mut block.live {
            None => match LiveBlock::start(block.meta.clone(), sample, &self.robot) {
                Ok(live) => block.live = Some(live),
                Err(e) => {
                    self.message = Some(Err(e.to_string()));
                    self.state = TaskState::Setup;
                    return;
                }
            },
            Some(live) => {
                live.sample(sample);
            }
        }
        if block.live.as_ref().is_some_and(LiveBlock::is_done) {
            let live = block.live.take();
            let (order, index) = (std::mem::take(order), *index);
            match live.map(LiveBlock::finish) {
                Some(Ok(finished)) => {
                    self.state = TaskState::Form {
                        order,
                        index,
                        block: Box::new(finished),
                        tlx: tlx_start(),
                    };
                }
                Some(Err(e)) => {
                    self.message = Some(Err(e.to_string()));
                    self.state = TaskState::Setup;
                }
                None => {}
            }
        }
    }

    /// Saves the finished block (with the form's answers or without) into
    /// `tasks_dir`, then starts the next block or returns to the setup.
    fn save(&mut self, with_tlx: bool, tasks_dir: Option<&Path>, refit: &Refit) {
        let TaskState::Form {
            order,
            index,
            block,
            tlx,
        } = std::mem::replace(&mut self.state, TaskState::Setup)
        else {
            return;
        };
        let mut block = *block;
        block.meta.tlx = with_tlx.then_some(tlx);
        self.message = Some(match tasks_dir {
            Some(dir) => std::fs::create_dir_all(dir)
                .map_err(|e| format!("{}: {e}", dir.display()))
                .and_then(|()| {
                    let path = free_path(dir, &block);
                    crate::io::task_session::write_task_session(&path, &block)
                        .map(|()| format!("saved {}", path.display()))
                        .map_err(|e| e.to_string())
                }),
            None => {
                Ok("kept in this window (the demo study has no folder to save into)".to_owned())
            }
        });
        let scored = score::score_block(&block, false);
        self.finished.push((block, scored));
        if index + 1 < order.len() {
            self.begin(order, index + 1, refit);
        }
    }

    /// The mode's controls, below the pad.
    pub fn ui(&mut self, ui: &mut egui::Ui, refit: &Refit, tasks_dir: Option<&Path>) {
        match &mut self.state {
            TaskState::Setup => {
                ui.label("Mappings to compare (one block each, in a Latin-square order):");
                ui.horizontal_wrapped(|ui| {
                    for model in Model::ALL {
                        ui.checkbox(&mut self.chosen[model], model.label());
                    }
                });
                ui.horizontal(|ui| {
                    ui.label("targets per ring");
                    let mut targets = self.spec.targets;
                    ui.add(egui::DragValue::new(&mut targets).range(3..=25).speed(0.1));
                    // Odd, so the order steps across the ring.
                    self.spec.targets = if targets.is_multiple_of(2) {
                        targets + 1
                    } else {
                        targets
                    };
                    ui.label(format!(
                        "· A {} m × W {} m · dwell {} s · time-out {} s",
                        join(&self.spec.amplitudes_m),
                        join(&self.spec.widths_m),
                        self.spec.dwell_s,
                        self.spec.timeout_s
                    ));
                });
                if ui
                    .button("Start task")
                    .on_hover_text(
                        "Reach each target the viewer shows with the robot's hand and hold it \
                         there for the dwell; the pad shows only your pointer",
                    )
                    .clicked()
                    && let Err(e) = self.start(refit)
                {
                    self.message = Some(Err(e.to_string()));
                }
            }
            TaskState::Running {
                order,
                index,
                block,
            } => {
                // The block's clock runs on frames: keep them coming.
                ui.ctx().request_repaint();
                let progress = block.live.as_ref().map_or((0, 0), LiveBlock::position);
                ui.label(
                    RichText::new(format!(
                        "Block {} of {}: the {} mapping — condition {} of {}, trial {} of {}",
                        *index + 1,
                        order.len(),
                        block.model.label(),
                        progress.0 + 1,
                        self.spec.conditions().len(),
                        progress.1,
                        self.spec.targets
                    ))
                    .strong(),
                );
                if block.live.is_none() {
                    ui.label("Move the pointer onto the pad to begin.");
                }
                ui.label("Watch the robot in the viewer: bring its hand into the orange target.");
                if ui
                    .button("Stop task")
                    .on_hover_text("The block under way is discarded, not saved")
                    .clicked()
                {
                    self.state = TaskState::Setup;
                    self.message =
                        Some(Ok("stopped: the block under way was not saved".to_owned()));
                }
            }
            TaskState::Form { block, tlx, .. } => {
                ui.label(
                    RichText::new(format!(
                        "Block done ({} mapping). How was it? (raw NASA-TLX, 0–100)",
                        block.meta.model
                    ))
                    .strong(),
                );
                for (label, value) in [
                    ("Mental demand", &mut tlx.mental),
                    ("Physical demand", &mut tlx.physical),
                    ("Temporal demand", &mut tlx.temporal),
                    ("Performance (0 perfect)", &mut tlx.performance),
                    ("Effort", &mut tlx.effort),
                    ("Frustration", &mut tlx.frustration),
                ] {
                    ui.add(egui::Slider::new(value, 0.0..=100.0).text(label));
                }
                let mut save = None;
                ui.horizontal(|ui| {
                    if ui.button("Save block").clicked() {
                        save = Some(true);
                    }
                    if ui.button("Save without the form").clicked() {
                        save = Some(false);
                    }
                });
                if let Some(with_tlx) = save {
                    self.save(with_tlx, tasks_dir, refit);
                }
            }
        }
        match &self.message {
            Some(Ok(text)) => {
                ui.label(RichText::new(text).small());
            }
            Some(Err(text)) => {
                ui.colored_label(ERROR_RED, text);
            }
            None => {}
        }
        self.comparison_ui(ui);
    }

    /// TP, MT and errors per mapping of the blocks finished so far.
    fn comparison_ui(&self, ui: &mut egui::Ui) {
        if self.finished.is_empty() {
            return;
        }
        ui.separator();
        ui.label(format!("{} block(s) finished:", self.finished.len()));
        egui::Grid::new("task_comparison")
            .num_columns(5)
            .striped(true)
            .show(ui, |ui| {
                for head in ["subject", "mapping", "TP bit/s", "MT s", "errors"] {
                    ui.label(RichText::new(head).strong());
                }
                ui.end_row();
                for (block, scored) in &self.finished {
                    ui.label(&block.meta.subject);
                    ui.label(&block.meta.model);
                    match scored {
                        Ok(s) => {
                            ui.label(format!("{:.2}", s.throughput_bps));
                            ui.label(format!("{:.2}", s.movement_time_s));
                            ui.label(format!("{:.0} %", 100.0 * s.error_rate));
                        }
                        Err(e) => {
                            ui.colored_label(REPORT_AMBER, e.to_string());
                        }
                    }
                    ui.end_row();
                }
            });
    }
}

fn join(values: &[f64]) -> String {
    values
        .iter()
        .map(f64::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}
