//! Everything drawn: the model palette, the Rerun stream and its blueprint,
//! the paper figures.
//! Numbers come from the fitting core and `eval`; nothing here fits.

pub mod entities;
pub mod palette;

#[cfg(feature = "figures")]
pub mod figures;

#[cfg(feature = "rerun")]
pub mod blueprint;
#[cfg(feature = "rerun")]
pub mod rerun;
#[cfg(feature = "rerun")]
pub mod rerun_position;
#[cfg(feature = "rerun")]
pub mod rerun_reach;
#[cfg(feature = "rerun")]
pub mod rerun_robot;
#[cfg(feature = "rerun")]
pub mod rerun_spatial;
#[cfg(feature = "rerun")]
pub mod rerun_task;
#[cfg(feature = "rerun")]
pub mod rerun_teleop;
#[cfg(feature = "rerun")]
pub mod views;
