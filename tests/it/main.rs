//! All integration tests in one binary (DESIGN.md §6: each file directly
//! under `tests/` would link its own copy of everything).

mod cli_fit;
mod fit_degenerate;
mod fit_properties;
mod fit_reference;
mod grid;
mod prep;
mod sessions;
mod support;
mod validate;
