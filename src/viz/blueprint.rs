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
    Blueprint, BlueprintPanel, ContainerLike, Grid, Horizontal, SelectionPanel, Spatial2DView,
    Spatial3DView, Tabs, TextDocumentView, TimePanel, TimeSeriesView, Vertical,
};

use crate::fit::{Dims, Model};
use crate::viz::entities::{
    ERRORS_PATH, FrontTab, HUMAN_MAPPED, HUMAN_RAW, ORIGINAL_GRID, ROBOT, TIMELINE, ViewSelection,
    recording_path, warp_path,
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

fn warp_view(views: Dims, name: String, subject: &str, model: Model) -> ContainerLike {
    let base = warp_path(subject);
    spatial_view(
        views,
        name,
        vec![
            format!("+ /{base}/{ORIGINAL_GRID}"),
            format!("+ /{base}/{}", model.name()),
            format!("+ /{base}/ellipses/{}", model.name()),
        ],
    )
}

/// The layout for `selection`, with 2-D spatial views (the paper's study) or
/// 3-D ones (docs/design.md §2.1).
pub fn blueprint(selection: &ViewSelection, views: Dims) -> Blueprint {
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
    let right = Tabs::new(tabs.into_iter().map(|(_, c)| c));
    quiet_panels(
        Blueprint::new(Horizontal::new([left.into(), right.into()])),
        PanelState::Collapsed,
    )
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
