//! Everything drawn: the model palette, the Rerun stream and its blueprint.
//! Numbers come from the fitting core and `eval`; nothing here fits.

pub mod palette;

#[cfg(feature = "rerun")]
pub mod blueprint;
#[cfg(feature = "rerun")]
pub mod rerun;
