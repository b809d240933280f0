//! The panel's "Teleoperate" tab: a pad in which the pointer is
//! the subject's hand, in the subject's shoulder frame and to scale, over
//! the subject's recorded workspace; the chosen mapping turns it into the
//! simulated arm's command on [`TeleopLoop`]'s thread. "Replay recording"
//! plays the chosen recording's drive at real speed instead.

use std::sync::Arc;

use egui::{Color32, Pos2, Rect, RichText, Sense, Stroke, Vec2};

use crate::fit::{Mapping, Model, Point};
use crate::gui::task_mode::TaskMode;
use crate::gui::teleop_loop::{LoopInput, LoopState, ReplayInput, TeleopLoop};
use crate::gui::{ERROR_RED, REPORT_AMBER};
use crate::live::refit::Refit;
use crate::study::Study;
use crate::viz::palette;

/// The pad's accessible label (the kittest finds the pad by it).
pub const PAD_LABEL: &str = "Teleoperation pad";
/// Every `WORKSPACE_STRIDE`-th human sample is drawn (15 Hz).
const WORKSPACE_STRIDE: usize = 8;
/// The pad shows this many times the workspace's half extent around its
/// centre, and the subject's shoulder with [`PAD_MARGIN_M`] to spare: room
/// to leave the workspace and meet the arm's reach and limits.
const PAD_OVER_WORKSPACE: f64 = 1.8;
const PAD_MARGIN_M: f64 = 0.15;

/// The subject's recorded hand paths, and the square of the pad around them.
#[derive(Clone, Debug, PartialEq)]
pub struct Workspace {
    /// Which study (its allocation) and subject the paths are of.
    key: (usize, String),
    paths_m: Vec<Vec<Point>>,
    /// The pad's centre and half side, metres.
    pub centre_m: Point,
    pub half_side_m: f64,
}

impl Workspace {
    /// Of `subject`'s recordings in `study` (trimmed pairs, human side).
    fn of(study: &Arc<Study>, subject: usize) -> Self {
        let recordings = &study.subjects[subject].recordings;
        let paths_m: Vec<Vec<Point>> = recordings
            .iter()
            .map(|r| {
                let pairs = r.prepared.pairs.as_ref();
                pairs
                    .human_m
                    .iter()
                    .step_by(WORKSPACE_STRIDE)
                    .copied()
                    .collect()
            })
            .collect();
        let (mut lo, mut hi) = (
            Point::new(f64::INFINITY, f64::INFINITY),
            Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for p in paths_m.iter().flatten() {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let (centre_m, half_side_m) = if lo.x <= hi.x {
            let centre = nalgebra::center(&lo, &hi);
            let half = (PAD_OVER_WORKSPACE * 0.5 * (hi - lo).max())
                .max(centre.x.abs().max(centre.y.abs()) + PAD_MARGIN_M);
            (centre, half)
        } else {
            (Point::new(0.0, 0.4), 0.6)
        };
        Self {
            key: (
                Arc::as_ptr(study) as usize,
                study.subjects[subject].id.clone(),
            ),
            paths_m,
            centre_m,
            half_side_m,
        }
    }

    /// The pad position of `p`, metres → points (+y, forward, up).
    pub fn to_screen(&self, rect: Rect, p: Point) -> Pos2 {
        let scale = rect.width() as f64 / (2.0 * self.half_side_m);
        let c = rect.center();
        Pos2::new(
            c.x + ((p.x - self.centre_m.x) * scale) as f32,
            c.y - ((p.y - self.centre_m.y) * scale) as f32,
        )
    }

    /// The hand at pad position `pos`, metres.
    pub fn to_metres(&self, rect: Rect, pos: Pos2) -> Point {
        let scale = 2.0 * self.half_side_m / rect.width() as f64;
        let c = rect.center();
        Point::new(
            self.centre_m.x + f64::from(pos.x - c.x) * scale,
            self.centre_m.y - f64::from(pos.y - c.y) * scale,
        )
    }
}

/// What the tab draws from: the current planar refit and the chosen model.
pub struct TeleopView<'a> {
    pub refit: Option<&'a Refit>,
    pub model: Model,
    /// The study is 3-D: the planar arm cannot be driven.
    pub spatial: bool,
    /// Where the Task mode saves its blocks (the study folder's `tasks/`;
    /// none for the demo study).
    pub tasks_dir: Option<std::path::PathBuf>,
}

/// What the pointer does in the tab.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TeleopMode {
    /// The pointer drives the arm through the panel's mapping.
    Free,
    /// Target acquisition through each chosen mapping ([`TaskMode`]).
    Task,
}

/// The tab's state: the loop, what it was sent, the pad's workspace.
pub struct TeleopTab {
    looper: TeleopLoop,
    sent_mapping: Option<Mapping>,
    workspace: Option<Workspace>,
    last_hand_m: Option<Point>,
    /// The loop's state as last drawn (the app logs it to the viewer).
    pub state: LoopState,
    /// The human path of the recording last replayed (drawn while it plays).
    replay_path_m: Vec<Point>,
    pub mode: TeleopMode,
    /// The Task mode's blocks.
    pub task: TaskMode,
    /// The robot chooser above the tab.
    pub chooser: super::robot_chooser::RobotChooser,
    /// The robot changed since the app last asked ([`Self::take_robot_changed`]).
    robot_changed: bool,
}

impl TeleopTab {
    /// Starts the loop's thread; `wake` requests a repaint.
    pub fn new(wake: impl Fn() + Send + 'static) -> std::io::Result<Self> {
        Ok(Self {
            looper: TeleopLoop::spawn(wake)?,
            sent_mapping: None,
            workspace: None,
            last_hand_m: None,
            state: LoopState::default(),
            replay_path_m: Vec::new(),
            mode: TeleopMode::Free,
            task: TaskMode::default(),
            chooser: Default::default(),
            robot_changed: false,
        })
    }

    /// Drives `robot` from now on (the Task mode's rings are placed in its reach).
    pub fn set_robot(&mut self, robot: crate::robot::choice::Robot) {
        self.robot_changed = self.task.robot != robot;
        self.task.robot = robot.clone();
        self.looper.send(LoopInput::Robot(robot));
    }

    /// True once after the robot changed (the viewer's arm is drawn anew).
    pub fn take_robot_changed(&mut self) -> bool {
        std::mem::take(&mut self.robot_changed)
    }

    /// The chooser for the robot driven, drawn above the tab.
    pub fn chooser_ui(&mut self, ui: &mut egui::Ui, settings: &mut super::settings::Settings) {
        let current = self.robot().clone();
        if let Some(robot) = self.chooser.ui(ui, settings, &current) {
            self.set_robot(robot);
        }
    }

    /// The arm driven.
    pub fn robot(&self) -> &crate::robot::choice::Robot {
        &self.task.robot
    }

    /// Reads the loop's latest state (what the tab draws and the viewer shows).
    pub fn refresh(&mut self) -> &LoopState {
        self.state = self.looper.state();
        &self.state
    }

    /// The pad's square, metres, once a study is drawn.
    pub fn workspace(&self) -> Option<&Workspace> {
        self.workspace.as_ref()
    }

    /// The mapping the loop drives with.
    pub fn mapping(&self) -> Option<&Mapping> {
        self.sent_mapping.as_ref()
    }

    /// Puts the hand at `hand_m` as the pointer would (the screenshot's
    /// Task mode points at its first target).
    pub fn point_at(&mut self, hand_m: Point) {
        self.looper.send(LoopInput::Hand(hand_m));
        self.last_hand_m = Some(hand_m);
    }

    /// Replays the refit's recording under the chosen model at real speed.
    pub fn start_replay(&mut self, refit: &Refit, model: Model) {
        let recording = &refit.study.subjects[refit.subject].recordings[refit.recording];
        let pairs = recording.prepared.pairs.as_ref();
        self.replay_path_m = pairs.human_m.iter().step_by(2).copied().collect();
        self.looper.send(LoopInput::Replay(Box::new(ReplayInput {
            recording: recording.name.clone(),
            mapping: refit.recording_mappings[model],
            human_m: pairs.human_m.to_vec(),
            robot_m: pairs.robot_m.to_vec(),
        })));
    }

    /// Keeps the loop's mapping and the pad's workspace those of `view`.
    fn follow(&mut self, view: &TeleopView<'_>) {
        let mapping = match (self.mode, self.task.mapping()) {
            (TeleopMode::Task, Some(block_mapping)) => Some(block_mapping),
            _ => view.refit.map(|refit| refit.recording_mappings[view.model]),
        };
        if mapping != self.sent_mapping {
            self.looper.send(LoopInput::Mapping(mapping));
            self.sent_mapping = mapping;
        }
        if let Some(refit) = view.refit {
            let key = (
                Arc::as_ptr(&refit.study) as usize,
                refit.subject_id().to_owned(),
            );
            if self.workspace.as_ref().map(|w| &w.key) != Some(&key) {
                self.workspace = Some(Workspace::of(&refit.study, refit.subject));
            }
        }
    }

    /// Draws the tab (below the panel's choosers).
    pub fn ui(&mut self, ui: &mut egui::Ui, view: &TeleopView<'_>) {
        if view.spatial {
            ui.colored_label(
                REPORT_AMBER,
                "Teleoperation drives the planar PR2 arm: choose Dimensions 2-D \
                 in the Analyse tab.",
            );
            return;
        }
        self.follow(view);
        self.refresh();
        let Some(refit) = view.refit else {
            ui.label("No mapping yet: the study is loading or its fit failed.");
            return;
        };
        let recording = &refit.study.subjects[refit.subject].recordings[refit.recording];
        ui.horizontal(|ui| {
            let running = self.task.is_running();
            ui.add_enabled_ui(!running, |ui| {
                ui.selectable_value(&mut self.mode, TeleopMode::Free, "Free");
                ui.selectable_value(&mut self.mode, TeleopMode::Task, "Task")
                    .on_hover_text(
                        "ISO 9241-9 target acquisition through each mapping (warpbench task)",
                    );
            });
        });
        if self.mode == TeleopMode::Task {
            self.task.step(&self.state);
            ui.label(
                RichText::new(format!(
                    "Subject {}'s mappings, trained by test {} for {}. The pad shows only your \
                     pointer: watch the robot.",
                    refit.subject_id(),
                    refit.request.test.number(),
                    recording.name
                ))
                .small(),
            );
            self.pad_ui(ui, view.model, true);
            self.task.ui(ui, refit, view.tasks_dir.as_deref());
            return;
        }
        ui.label(
            RichText::new(format!(
                "The pointer is subject {}'s hand (shoulder frame, to scale, over the \
                 recorded paths); {} trained by test {} for {} drives the arm.",
                refit.subject_id(),
                view.model.label(),
                refit.request.test.number(),
                recording.name
            ))
            .small(),
        );
        self.pad_ui(ui, view.model, false);
        self.readout_ui(ui);
        ui.horizontal(|ui| {
            if self.state.replay.is_some() {
                if ui.button("Stop replay").clicked() {
                    self.looper.send(LoopInput::StopReplay);
                }
            } else if ui
                .button("Replay recording")
                .on_hover_text(format!(
                    "{}'s human stream through the mapping at real speed (warpbench teleop)",
                    recording.name
                ))
                .clicked()
            {
                self.start_replay(refit, view.model);
            }
        });
    }

    /// The pad; with `pointer_only` (the Task mode) it shows the pointer
    /// alone: the person watches the robot, as in real teleoperation.
    fn pad_ui(&mut self, ui: &mut egui::Ui, model: Model, pointer_only: bool) {
        let side = ui.available_width().clamp(200.0, 420.0);
        let (rect, response) = ui.allocate_exact_size(Vec2::splat(side), Sense::hover());
        response
            .widget_info(|| egui::WidgetInfo::labeled(egui::WidgetType::Other, true, PAD_LABEL));
        let Some(workspace) = &self.workspace else {
            return;
        };
        let painter = ui.painter_at(rect);
        let visuals = ui.visuals();
        painter.rect_filled(rect, 4.0, visuals.extreme_bg_color);
        if pointer_only {
            if let Some(pos) = response.hover_pos() {
                let hand_m = workspace.to_metres(rect, pos);
                if self.last_hand_m != Some(hand_m) {
                    self.looper.send(LoopInput::Hand(hand_m));
                    self.last_hand_m = Some(hand_m);
                }
                painter.circle_filled(pos, 5.0, visuals.text_color());
            }
            return;
        }
        // A 10 cm grid, faint.
        let grid = Stroke::new(1.0, visuals.weak_text_color().gamma_multiply(0.25));
        let lo = workspace.to_metres(rect, rect.left_bottom());
        let hi = workspace.to_metres(rect, rect.right_top());
        let mut x = (lo.x / 0.1).ceil() * 0.1;
        while x <= hi.x {
            let a = workspace.to_screen(rect, Point::new(x, lo.y));
            let b = workspace.to_screen(rect, Point::new(x, hi.y));
            painter.line_segment([a, b], grid);
            x += 0.1;
        }
        let mut y = (lo.y / 0.1).ceil() * 0.1;
        while y <= hi.y {
            let a = workspace.to_screen(rect, Point::new(lo.x, y));
            let b = workspace.to_screen(rect, Point::new(hi.x, y));
            painter.line_segment([a, b], grid);
            y += 0.1;
        }
        // The recorded workspace, faintly.
        let [r, g, b] = palette::HUMAN_RAW;
        let faint = Stroke::new(1.0, Color32::from_rgba_unmultiplied(r, g, b, 70));
        for path in &workspace.paths_m {
            let points: Vec<Pos2> = path.iter().map(|&p| workspace.to_screen(rect, p)).collect();
            painter.add(egui::Shape::line(points, faint));
        }
        if self.state.replay.is_some() {
            let points: Vec<Pos2> = self
                .replay_path_m
                .iter()
                .map(|&p| workspace.to_screen(rect, p))
                .collect();
            painter.add(egui::Shape::line(
                points,
                Stroke::new(1.5, Color32::from_rgb(r, g, b)),
            ));
        }
        // The shoulder, when on the pad.
        let shoulder = workspace.to_screen(rect, Point::origin());
        if rect.contains(shoulder) {
            painter.circle_stroke(shoulder, 5.0, Stroke::new(1.5, visuals.text_color()));
            painter.text(
                shoulder + Vec2::new(8.0, 0.0),
                egui::Align2::LEFT_CENTER,
                "shoulder",
                egui::FontId::proportional(11.0),
                visuals.weak_text_color(),
            );
        }
        painter.text(
            rect.left_top() + Vec2::new(6.0, 4.0),
            egui::Align2::LEFT_TOP,
            "10 cm grid · forward ↑",
            egui::FontId::proportional(11.0),
            visuals.weak_text_color(),
        );

        // The pointer is the hand (unless a replay drives it).
        if self.state.replay.is_none()
            && let Some(pos) = response.hover_pos()
        {
            let hand_m = workspace.to_metres(rect, pos);
            if self.last_hand_m != Some(hand_m) {
                self.looper.send(LoopInput::Hand(hand_m));
                self.last_hand_m = Some(hand_m);
            }
        }
        let hand_m = match self.state.replay {
            Some(_) => self.state.hand_m,
            None => self.last_hand_m.or(self.state.hand_m),
        };
        if let Some(hand_m) = hand_m {
            let [r, g, b] = palette::model_colour(model);
            let ink = if self.state.clamped {
                ERROR_RED
            } else {
                Color32::from_rgb(r, g, b)
            };
            let at = workspace.to_screen(rect, hand_m);
            painter.circle_filled(at, 6.0, ink);
            painter.circle_stroke(at, 9.0, Stroke::new(1.5, ink));
        }
    }

    fn readout_ui(&self, ui: &mut egui::Ui) {
        let s = &self.state;
        let xy = |p: Option<Point>| match p {
            Some(p) => format!("({:+.3}, {:+.3}) m", p.x, p.y),
            None => "—".to_owned(),
        };
        egui::Grid::new("teleop_readout")
            .num_columns(2)
            .show(ui, |ui| {
                ui.label("hand");
                ui.label(xy(s.hand_m));
                ui.end_row();
                ui.label("command f(h)");
                ui.label(xy(s.commanded_m));
                ui.end_row();
                ui.label("reached");
                ui.label(xy(s.reached_m));
                ui.end_row();
                ui.label("joints");
                ui.label(joints_text(&s.joints_rad));
                ui.end_row();
            });
        if s.clamped {
            ui.colored_label(
                ERROR_RED,
                "clamped: the command is out of reach or past a joint limit",
            );
        } else if s.commanded_m.is_some() {
            ui.label("in reach");
        } else {
            ui.label("move the pointer over the pad");
        }
        if let Some(replay) = &s.replay {
            ui.label(format!(
                "replaying {}: {:.1} / {:.1} s",
                replay.recording,
                replay.sample as f64 / crate::SAMPLE_RATE_HZ,
                replay.samples as f64 / crate::SAMPLE_RATE_HZ
            ));
        }
    }
}

/// The joints as the panel shows them: the built-in PR2's shoulder and
/// elbow, or every joint of a chain, in degrees.
fn joints_text(joints_rad: &[f64]) -> String {
    match joints_rad {
        [shoulder, elbow] => format!(
            "shoulder {:.1}°, elbow {:.1}°",
            shoulder.to_degrees(),
            elbow.to_degrees()
        ),
        joints => {
            let degrees: Vec<String> = joints
                .iter()
                .map(|q| format!("{:.1}", q.to_degrees()))
                .collect();
            format!("{}°", degrees.join(", "))
        }
    }
}
