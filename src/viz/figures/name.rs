//! The figures by name: the paper's, the 3-D study's and the task study's.

use super::*;

/// The figures, in the paper's order.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum FigureName {
    /// Table I: one subject's four warps of the workspace grid.
    Table1,
    /// Fig. 1: the directional-error field of a subject's variable similarity.
    Fig1,
    /// Fig. 3: the robot's hand paths of the eight motions.
    Fig3,
    /// Fig. 4: mean error per test × model, standard errors, Tukey marks.
    Fig4,
    /// Figs. 5–8: one recording's mapped motion under tests 1–4.
    Fig5,
    Fig6,
    Fig7,
    Fig8,
    /// Figs. 9–11: all subjects' similarity, affine and variable-similarity warps.
    Fig9,
    Fig10,
    Fig11,
    /// Task studies: throughput per mapping, mean ± s.e. over subjects, Tukey marks.
    TaskThroughput,
    /// Task studies: movement time against the index of difficulty per mapping, Fitts' lines.
    TaskFitts,
    /// Task studies: one subject's robot paths per mapping in the hardest condition.
    TaskPaths,
    /// One subject's mapped hand paths per model over the robot's reachable region.
    Reach,
}

impl FigureName {
    /// The figures of a task study ([`task::draw`]), drawn from its blocks.
    pub const TASK: [FigureName; 3] = [
        FigureName::TaskThroughput,
        FigureName::TaskFitts,
        FigureName::TaskPaths,
    ];

    /// The figures a 3-D study gives ([`FigureData3`]).
    pub const ALL_3D: [FigureName; 4] = [
        FigureName::Table1,
        FigureName::Fig9,
        FigureName::Fig10,
        FigureName::Fig11,
    ];

    pub const ALL: [FigureName; 11] = [
        FigureName::Table1,
        FigureName::Fig1,
        FigureName::Fig3,
        FigureName::Fig4,
        FigureName::Fig5,
        FigureName::Fig6,
        FigureName::Fig7,
        FigureName::Fig8,
        FigureName::Fig9,
        FigureName::Fig10,
        FigureName::Fig11,
    ];

    /// The name on the command line and in file names (`table1`, `fig4`, …).
    pub fn name(self) -> &'static str {
        match self {
            FigureName::Table1 => "table1",
            FigureName::Fig1 => "fig1",
            FigureName::Fig3 => "fig3",
            FigureName::Fig4 => "fig4",
            FigureName::Fig5 => "fig5",
            FigureName::Fig6 => "fig6",
            FigureName::Fig7 => "fig7",
            FigureName::Fig8 => "fig8",
            FigureName::Fig9 => "fig9",
            FigureName::Fig10 => "fig10",
            FigureName::Fig11 => "fig11",
            FigureName::TaskThroughput => "task-throughput",
            FigureName::TaskFitts => "task-fitts",
            FigureName::TaskPaths => "task-paths",
            FigureName::Reach => "reach",
        }
    }

    /// The name as the paper prints it.
    pub fn label(self) -> &'static str {
        match self {
            FigureName::Table1 => "Table I",
            FigureName::Fig1 => "Fig. 1",
            FigureName::Fig3 => "Fig. 3",
            FigureName::Fig4 => "Fig. 4",
            FigureName::Fig5 => "Fig. 5",
            FigureName::Fig6 => "Fig. 6",
            FigureName::Fig7 => "Fig. 7",
            FigureName::Fig8 => "Fig. 8",
            FigureName::Fig9 => "Fig. 9",
            FigureName::Fig10 => "Fig. 10",
            FigureName::Fig11 => "Fig. 11",
            FigureName::TaskThroughput => "Task throughput",
            FigureName::TaskFitts => "Task Fitts' law",
            FigureName::TaskPaths => "Task paths",
            FigureName::Reach => "Reach",
        }
    }

    /// What the figure shows, in a few words.
    pub fn description(self) -> &'static str {
        match self {
            FigureName::Table1 => "the subject's four warps of the workspace",
            FigureName::Fig1 => "directional errors over the workspace",
            FigureName::Fig3 => "the robot's hand paths of the eight motions",
            FigureName::Fig4 => "mean error per test and model",
            FigureName::Fig5 => "the recording's mapped motion, test 1",
            FigureName::Fig6 => "the recording's mapped motion, test 2",
            FigureName::Fig7 => "the recording's mapped motion, test 3",
            FigureName::Fig8 => "the recording's mapped motion, test 4",
            FigureName::Fig9 => "all subjects' similarity warps",
            FigureName::Fig10 => "all subjects' affine warps",
            FigureName::Fig11 => "all subjects' variable-similarity warps",
            FigureName::TaskThroughput => "throughput per mapping over subjects",
            FigureName::TaskFitts => "movement time against difficulty per mapping",
            FigureName::TaskPaths => "one subject's paths per mapping, hardest condition",
            FigureName::Reach => {
                "one subject's mapped hand paths in the robot's reach (the share in reach, %)"
            }
        }
    }

    /// The figure called `name` (any case), or an error listing the valid names.
    pub fn parse(name: &str) -> Result<Self, FigureError> {
        Self::ALL
            .into_iter()
            .chain(Self::TASK)
            .chain([Self::Reach])
            .find(|f| f.name().eq_ignore_ascii_case(name))
            .ok_or_else(|| FigureError::UnknownFigure(name.to_owned()))
    }

    /// Fig. 5–8 of `test`.
    pub fn of_test(test: Test) -> Self {
        match test {
            Test::SameRecording => FigureName::Fig5,
            Test::SplitRecording => FigureName::Fig6,
            Test::OtherRecordings => FigureName::Fig7,
            Test::OtherSubjects => FigureName::Fig8,
        }
    }

    /// Width when none is asked for: Table I's row of four spans both
    /// columns, every other figure fits one.
    pub fn default_width_in(self) -> f64 {
        match self {
            FigureName::Table1 => TWO_COLUMNS_IN,
            _ => ONE_COLUMN_IN,
        }
    }
}

/// The valid `--figure` values, comma-separated.
pub fn valid_names() -> String {
    let mut names: Vec<&str> = FigureName::ALL
        .iter()
        .chain(&FigureName::TASK)
        .map(|f| f.name())
        .collect();
    names.push("all");
    names.join(", ")
}
