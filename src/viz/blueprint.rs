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
//! Every 2D view has the root as origin (so the `subject` axis flip of
//! [`super::rerun::log_view_flip`] applies) and picks its entities by query.

use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    Blueprint, BlueprintPanel, ContainerLike, Grid, Horizontal, SelectionPanel, Spatial2DView,
    Tabs, TextDocumentView, TimePanel, TimeSeriesView, Vertical,
};

use crate::fit::Model;
use crate::viz::rerun::{ERRORS_PATH, ORIGINAL_GRID, TIMELINE, recording_path, warp_path};

/// The tab that opens in front on the right.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum FrontTab {
    /// Table I: the subject's four warps.
    #[default]
    TableI,
    /// Figs. 9–11: the model's warps of every subject.
    Subjects,
    /// The validation table.
    Validation,
}

/// What the views show: one recording, one subject's four warps, one model's
/// warps of all subjects.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ViewSelection {
    pub subject: String,
    pub recording: String,
    pub model: Model,
    /// Every subject, for the small multiples.
    pub subjects: Vec<String>,
    pub front: FrontTab,
}

fn warp_view(name: String, subject: &str, model: Model) -> ContainerLike {
    let base = warp_path(subject);
    Spatial2DView::new(name)
        .with_origin("/")
        .with_contents([
            format!("+ /{base}/{ORIGINAL_GRID}"),
            format!("+ /{base}/{}", model.name()),
        ])
        .into()
}

/// The layout for `selection`.
pub fn blueprint(selection: &ViewSelection) -> Blueprint {
    let base = recording_path(&selection.subject, &selection.recording);
    let trajectories = Spatial2DView::new(format!(
        "{}: robot, raw human and mapped paths (Figs. 5–8)",
        selection.recording
    ))
    .with_origin("/")
    .with_contents([
        format!("+ /{base}/robot"),
        format!("+ /{base}/human_raw"),
        format!("+ /{base}/human_mapped/**"),
    ]);
    let errors = TimeSeriesView::new(format!("{}: error after centring, m", selection.recording))
        .with_origin(format!("/{base}/error"));

    let table1 = Grid::new(Model::ALL.map(|model| {
        warp_view(
            format!("subject {}: {}", selection.subject, model.label()),
            &selection.subject,
            model,
        )
    }))
    .with_grid_columns(2)
    .with_name(format!(
        "Table I: subject {}'s four mappings",
        selection.subject
    ));
    let small_multiples = Grid::new(selection.subjects.iter().map(|subject| {
        warp_view(
            format!("subject {subject}: {}", selection.model.label()),
            subject,
            selection.model,
        )
    }))
    .with_grid_columns(3)
    .with_name(format!(
        "Figs. 9–11: {} warps of all subjects",
        selection.model.label()
    ));
    let table = TextDocumentView::new("validation").with_origin(format!("/{ERRORS_PATH}"));

    let left = Vertical::new([trajectories.into(), errors.into()]).with_row_shares([3.0, 2.0]);
    // The first tab is the one in front.
    let mut tabs: Vec<(FrontTab, ContainerLike)> = vec![
        (FrontTab::TableI, table1.into()),
        (FrontTab::Subjects, small_multiples.into()),
        (FrontTab::Validation, table.into()),
    ];
    tabs.sort_by_key(|(tab, _)| *tab != selection.front);
    let right = Tabs::new(tabs.into_iter().map(|(_, c)| c));
    Blueprint::new(Horizontal::new([left.into(), right.into()]))
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
        .with_time_panel(
            TimePanel::new()
                .with_state(PanelState::Collapsed)
                .with_timeline(TIMELINE),
        )
}
