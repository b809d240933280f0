//! The live refit both faces of the workbench share — the window
//! (`crate::gui`) and the served page (`crate::web`): the request a
//! selection makes ([`refit::RefitRequest`]), the refitter with its caches
//! ([`refit::Refitter`], [`stats_cache`]), its 2-D/3-D variants ([`dims`]) and the worker
//! thread on which the newest request wins ([`worker`]), what a refit logs
//! to the viewer (`views`) and the figure it exports (`figure_export`).
//! No UI here.

pub mod dims;
#[cfg(feature = "figures")]
pub mod figure_export;
pub mod recent;
pub mod refit;
pub mod source;
pub mod stats_cache;
#[cfg(feature = "rerun")]
pub mod views;
pub mod worker;
