//! # warpbench
//!
//! A workbench for data-driven human-robot motion mappings, after Pierce &
//! Kuchenbecker, *A Data-Driven Method for Determining Natural Human-Robot
//! Motion Mappings in Teleoperation* (IEEE BioRob 2012).
//!
//! Data flow (DESIGN.md §1):
//!
//! ```text
//! sessions ─► io ─► prep (resample · align · trim) ─► pairs
//!                                                       │
//!                 fit (pure: traditional · similarity · affine · variable similarity)
//!                                                       │
//!                 eval (tests 1–4, statistics) ─► cli · figures · rerun · gui
//! ```
//!
//! [`fit`] is the shared fitting core: pure math on arrays, no I/O, no threads,
//! no UI. Everything else gets its numbers from it.

pub mod cli;
pub mod eval;
pub mod fit;
pub mod io;
pub mod prep;
pub mod session;
pub mod sim;
pub mod study;

/// Sample rate of the paired streams after pre-processing (DESIGN.md §2), in Hz.
pub const SAMPLE_RATE_HZ: f64 = 120.0;
