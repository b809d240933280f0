//! # warpbench
//!
//! A workbench for data-driven human-robot motion mappings, after Pierce &
//! Kuchenbecker, *A Data-Driven Method for Determining Natural Human-Robot
//! Motion Mappings in Teleoperation* (IEEE BioRob 2012).
//!
//! Data flow (docs/architecture.md, as built):
//!
//! ```text
//! sessions/*.mcap ─► io::mcap ─► Session ─► prep (grid · resample · align · trim) ─► study::Study
//! C3D / TRC / ROS 2 bags ─► io::import ─► Session        ▲   (io::study_folder loads a folder)
//! sim (PR2 + synthetic subjects) ─► Session ─────────────┘   (sim::raw: the same as a lab's raw files)
//!                       fit  (pure: traditional · similarity · affine · variable similarity)
//!                       eval (protocol: tests 1–4 · metric · stats: ANOVA, Tukey-Kramer ·
//!                             warps: each subject's own mappings · recovery vs a truth::TrueWarp)
//!        ┌──────────────────────┬──────────────────────┬──────────────────────┐
//!   gui (eframe window,    viz::rerun (+ entities,  viz::figures          cli (clap: fit · simulate ·
//!   worker, workbench)     blueprint: .rrd, serve)  (SVG/PDF/PNG)         import · validate · bench …)
//! ```
//!
//! The module map:
//!
//! | module | holds |
//! |---|---|
//! | [`fit`] | the shared fitting core: `Model`, `Mapping`, `PerModel`, one model a file, moments, warp grids; `Space` (`Planar`, `Spatial`) and the 3-D solvers in `fit::spatial`. Pure. |
//! | [`prep`] | resample, align, trim; shoulder frames and capture rates for imports. Pure. |
//! | [`eval`] | `protocol` (the four tests, `Test`, `PerTest`, `ValidationError`), `metric`, `stats`, `warps`, `recovery`, `validate`, written once over `EvalSpace`. Pure but for rayon over independent work. |
//! | [`robot`] | the PR2: planar kinematics and URDF limits (`planar`), the arm in space (`spatial`), the joint `controller`, the eight `motions`; any arm from its parsed URDF (`urdf`: chain, kinematics, IK, reach, workspace). Pure. |
//! | [`reach`] | how much of each subject's motion the robot reaches under each of its mappings (any `robot::reach_check::ReachCheck`). Pure but for rayon over independent cells. |
//! | [`sim`] | synthetic subjects mimicking the robot, the simulated study (2-D; 3-D in `spatial`; `Simulated` gives each space its simulator), raw-file export. Pure. |
//! | [`demo`] | the built-in demo study: the simulator run in memory and pre-processed (a study source the faces choose). |
//! | [`study`] | the data model: `Study`, `Subject`, `Recording`. |
//! | [`truth`] | a known warp to measure fits against (written by `sim`, read by `eval`). |
//! | [`session`] | one recording as read or simulated (`Session`, `SessionMeta`). |
//! | [`io`] | files: MCAP sessions and task sessions (one streamed reader), CDR, pairs CSV, imports (C3D, TRC, bags), robot descriptions (`urdf`), the study loader, atomic writes. |
//! | [`progress`] | the `Progress` trait the library reports through (only `cli` draws bars). |
//! | [`viz`] | `entities` (paths, views), `rerun` (the one logger of a study, in either dimension), `rerun_position` (`RerunPosition`: the archetypes of a 2-D or 3-D position), `rerun_spatial` (the 3-D lattice and frame), `views` (`ViewSpace`: lattice, axes and layout of a dimension), `blueprint`, `palette`, `figures` (with `warps3`: the 3-D Table I and Figs. 9–11). |
//! | [`live`] | the live refit the window and the served page share: `refit` (generic over the dimension), `dims` (a study, refit and refitter in 2-D or 3-D at run time), `worker` (newest request wins), `source`, `views` (what a refit re-logs to the viewer), `figure_export` (the figure of a refit). |
//! | `web` | the served workbench: `selection` (the posted JSON, checked against the study), `state` (the panel's numbers as JSON), `server` (the page and the HTTP API); refits through [`live`]. |
//! | `gui` | the window: `workbench` (state, messages), `app` (viewer shell), `panel`, `teleop_tab` + `teleop_loop` (the pad and its thread), `import_form`, `settings`. |
//! | [`task`] | task studies: the ISO 9241-9 ring task (`ring`), the simulated operator (`operator`, `correspondence`, `plan`), a block as recorded (`block`), its measures (`score`), the mappings compared across subjects (`compare`). Pure but for rayon over independent blocks. |
//! | [`teleop`] | the teleoperation loop: a mapping drives the planar arm of [`robot`] (its limits, the 1 kHz PD controller). Pure. |
//! | [`cli`] | the clap arguments in `cli`, then one file a command (`fit`, `simulate`, `inspect`, `validate`, …) and `study_source` (where a command's study and truth come from); flag names and progress bars live only here. |
//!
//! Departures from docs/architecture.md, kept because they read better: the study
//! loader is `io::study_folder` (beside the readers it calls) and the data
//! model alone is `study`; the entity paths and view selection have their own
//! module (`viz::entities`) so the logger and the blueprint share them
//! without importing each other; `eval` runs subjects and tests in parallel
//! (rayon iterators over independent work; the numbers do not depend on it);
//! `web/` is the served page's.

pub mod cli;
pub mod demo;
pub mod eval;
pub mod fit;
#[cfg(feature = "gui")]
pub mod gui;
pub mod io;
pub mod live;
pub mod prep;
pub mod progress;
pub mod reach;
pub mod report;
pub mod robot;
pub mod session;
pub mod sim;
pub mod study;
pub mod task;
pub mod teleop;
pub mod truth;
pub mod viz;
#[cfg(feature = "web")]
pub mod web;

/// Sample rate of the paired streams after pre-processing (docs/design.md §2), in Hz.
pub const SAMPLE_RATE_HZ: f64 = 120.0;
