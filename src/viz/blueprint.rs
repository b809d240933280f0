//! The Rerun blueprint: the layout a warpbench recording opens with.
//!
//! ```text
//! ┌ trajectories of the selected recording ┐┌ tabs ─────────────────────────────┐
//! │ robot · raw human · four mapped paths  ││ Table I: the subject's four warps │
//! ├ error after centring over time ────────┤│ Figs. 9–11: all subjects, 1 model │
//! │ one series per model                   ││ validation table (study/errors)   │
//! └────────────────────────────────────────┘└───────────────────────────────────┘
//! ```
//!
//! Every 2D view has the root as origin (so the axis flip logged on
//! `subject` applies) and picks its entities by query; the paths are
//! [`super::entities`]'.

use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Grid, Horizontal,
    SelectionPanel, Spatial2DView, Spatial3DView, Tabs, TextDocumentView, TimePanel,
    TimeSeriesView, Vertical,
};
use rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D;
use rerun::log::LogMsg;
use rerun::{RecordingStream, RecordingStreamBuilder, RecordingStreamResult};

use crate::fit::{Dims, Model};
use crate::viz::entities::{
    APPLICATION_ID, ERRORS_PATH, FrontTab, HUMAN_MAPPED, HUMAN_RAW, ORIGINAL_GRID, ROBOT, TIMELINE,
    ViewSelection, recording_path, warp_path,
};

/// A spatial view rooted at `/` showing `contents`.
fn spatial_view(views: Dims, name: String, contents: Vec<String>) -> ContainerLike {
    match views {
        Dims::Planar => Spatial2DView::new(name)
            .with_origin("/")
            .with_contents(contents)
            .into(),
        Dims::Spatial => Spatial3DView::new(name)
            .with_origin("/")
            .with_contents(contents)
            .into(),
    }
}

/// A warp view; a 3-D one's blueprint path goes into `eyes` (its eye is set
/// when the layout is sent: [`Layout::send`]).
fn warp_view(
    views: Dims,
    name: String,
    subject: &str,
    model: Model,
    eyes: &mut Vec<(String, EyeControls3D)>,
) -> ContainerLike {
    let base = warp_path(subject);
    let view = spatial_view(
        views,
        name,
        vec![
            format!("+ /{base}/{ORIGINAL_GRID}"),
            format!("+ /{base}/{}", model.name()),
            format!("+ /{base}/ellipses/{}", model.name()),
        ],
    );
    if let (Dims::Spatial, ContainerLike::View(v)) = (views, &view) {
        eyes.push((v.blueprint_path().to_string(), warp_eye()));
    }
    view
}

/// The eye of a 3-D warp view: from behind the subject's right shoulder and
/// above (robot frame, metres), looking at the middle of where the warped
/// lattices lie — far enough that a whole lattice and its ellipsoids show
/// (the viewer's default eye sits inside them).
fn warp_eye() -> EyeControls3D {
    EyeControls3D::new()
        .with_position([-0.36, -0.64, 0.55])
        .with_look_target([0.2, 0.6, -0.06])
        .with_eye_up([0.0, 0.0, 1.0])
}

/// A blueprint and the 3-D warp views whose eye it sets (the Rust
/// `Spatial3DView` builder has no setter for it: [`Layout::send`] logs the
/// `EyeControls3D` property into the blueprint's own store).
pub struct Layout {
    pub blueprint: Blueprint,
    eyes: Vec<(String, EyeControls3D)>,
}

impl From<Blueprint> for Layout {
    fn from(blueprint: Blueprint) -> Self {
        Self {
            blueprint,
            eyes: Vec::new(),
        }
    }
}

impl Layout {
    /// The 3-D view at `view_path` (a view's blueprint path) gets `eye`.
    pub fn with_eye(mut self, view_path: String, eye: EyeControls3D) -> Self {
        self.eyes.push((view_path, eye));
        self
    }

    /// Sends the layout to `rec`: the blueprint, then each 3-D warp view's
    /// eye in the same blueprint store, then the activation — so the viewer
    /// activates it whole.
    pub fn send(
        &self,
        rec: &RecordingStream,
        activation: BlueprintActivation,
    ) -> RecordingStreamResult<()> {
        if self.eyes.is_empty() {
            return self.blueprint.send(rec, activation);
        }
        // The blueprint's messages, caught in memory (its store id is its
        // own; taking them flushes the stream).
        let (staging, storage) = RecordingStreamBuilder::new(APPLICATION_ID).memory()?;
        self.blueprint.send(&staging, activation)?;
        let msgs: Vec<LogMsg> = storage
            .take()
            .into_iter()
            .filter(|m| !m.store_id().is_recording())
            .collect();
        let Some(store) = msgs.first().map(|m| m.store_id().clone()) else {
            return Ok(());
        };
        let (eyes, eye_storage) = RecordingStreamBuilder::new(APPLICATION_ID)
            .recording_id(store.recording_id().clone())
            .blueprint()
            .memory()?;
        eyes.set_time_sequence("blueprint", 0);
        for (view, eye) in &self.eyes {
            eyes.log(format!("{view}/EyeControls3D"), eye)?;
        }
        let eye_msgs = eye_storage
            .take()
            .into_iter()
            .filter(|m| matches!(m, LogMsg::ArrowMsg(..)) && *m.store_id() == store);
        let (activations, data): (Vec<LogMsg>, Vec<LogMsg>) = msgs
            .into_iter()
            .partition(|m| matches!(m, LogMsg::BlueprintActivationCommand(_)));
        for msg in data.into_iter().chain(eye_msgs).chain(activations) {
            rec.record_msg(msg);
        }
        Ok(())
    }
}

/// A tab added after the study's own (`log --urdf`'s reach and robot), and
/// the eye of a 3-D view in it.
pub struct ExtraTab {
    pub tab: ContainerLike,
    pub eye: Option<(String, EyeControls3D)>,
}

/// The layout for `selection`, with 2-D spatial views (the paper's study) or
/// 3-D ones (docs/design.md §2.1).
pub fn blueprint(selection: &ViewSelection, views: Dims) -> Layout {
    blueprint_with(selection, views, None)
}

/// [`blueprint`] with `extra` as the last tab on the right.
pub fn blueprint_with(selection: &ViewSelection, views: Dims, extra: Option<ExtraTab>) -> Layout {
    let mut eyes = Vec::new();
    let base = recording_path(&selection.subject, &selection.recording);
    let trajectories = spatial_view(
        views,
        format!(
            "{}: robot, raw human and mapped paths (Figs. 5–8)",
            selection.recording
        ),
        vec![
            format!("+ /{base}/{ROBOT}"),
            format!("+ /{base}/{HUMAN_RAW}"),
            format!("+ /{base}/{HUMAN_MAPPED}/**"),
        ],
    );
    let errors = TimeSeriesView::new(format!("{}: error after centring, m", selection.recording))
        .with_origin(format!("/{base}/error"));

    let table1 = Grid::new(Model::ALL.map(|model| {
        warp_view(
            views,
            format!("subject {}: {}", selection.subject, model.label()),
            &selection.subject,
            model,
            &mut eyes,
        )
    }))
    .with_grid_columns(2)
    .with_name(format!(
        "Table I: subject {}'s four mappings",
        selection.subject
    ));
    let small_multiples = Grid::new(selection.subjects.iter().map(|subject| {
        warp_view(
            views,
            format!("subject {subject}: {}", selection.model.label()),
            subject,
            selection.model,
            &mut eyes,
        )
    }))
    .with_grid_columns(3)
    .with_name(format!(
        "Figs. 9–11: {} warps of all subjects",
        selection.model.label()
    ));
    let table = TextDocumentView::new("validation").with_origin(format!("/{ERRORS_PATH}"));

    let left = Vertical::new([trajectories, errors.into()]).with_row_shares([3.0, 2.0]);
    // The first tab is the one in front.
    let mut tabs: Vec<(FrontTab, ContainerLike)> = vec![
        (FrontTab::TableI, table1.into()),
        (FrontTab::Subjects, small_multiples.into()),
        (FrontTab::Validation, table.into()),
    ];
    tabs.sort_by_key(|(tab, _)| *tab != selection.front);
    let mut right: Vec<ContainerLike> = tabs.into_iter().map(|(_, c)| c).collect();
    if let Some(extra) = extra {
        right.push(extra.tab);
        eyes.extend(extra.eye);
    }
    let right = Tabs::new(right);
    Layout {
        blueprint: quiet_panels(
            Blueprint::new(Horizontal::new([left.into(), right.into()])),
            PanelState::Collapsed,
        ),
        eyes,
    }
}

/// `layout` with the blueprint and selection panels collapsed and the time
/// panel on [`TIMELINE`] in `time_panel`'s state: the views alone, as the
/// workbench's layouts show them.
pub fn quiet_panels(layout: Blueprint, time_panel: PanelState) -> Blueprint {
    layout
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
        .with_time_panel(
            TimePanel::new()
                .with_state(time_panel)
                .with_timeline(TIMELINE),
        )
}
