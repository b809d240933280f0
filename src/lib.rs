//! # warpbench
//!
//! A workbench for data-driven human-robot motion mappings, after Pierce &
//! Kuchenbecker, *A Data-Driven Method for Determining Natural Human-Robot
//! Motion Mappings in Teleoperation* (IEEE BioRob 2012).
//!
//! Data flow (DESIGN.md §1):
//!
//! ```text
//! sessions/*.mcap ─► io::mcap ─► session::Session ─► prep (grid · resample · align · trim) ─► study::Study
//! C3D / TRC / ROS 2 bags ─► io::import (prep::shoulder, prep::capture_rate) ─► Session (written as MCAP)
//! sim (PR2 + synthetic subjects) ─► Session ────────┘   (sim::raw: the same as a lab's raw files)
//!                                                      fit (pure: traditional · similarity · affine · variable similarity)
//!                                                      eval (tests 1–4, ANOVA, Tukey-Kramer, recovery)
//!                                                      cli (fit · simulate · import · markers · inspect · validate · …)
//! ```
//!
//! [`fit`] is the shared fitting core: pure math on arrays, no I/O, no threads,
//! no UI; [`prep`] and [`sim`] are pure too, and so is [`eval`] but for one
//! departure from DESIGN.md §1 that issue 4 asks for: it runs subjects and
//! tests in parallel (rayon iterators over independent work; the numbers do
//! not depend on it). Everything else gets its numbers from them.

pub mod cli;
pub mod eval;
pub mod fit;
#[cfg(feature = "gui")]
pub mod gui;
pub mod io;
pub mod prep;
pub mod session;
pub mod sim;
pub mod study;
pub mod viz;

/// Sample rate of the paired streams after pre-processing (DESIGN.md §2), in Hz.
pub const SAMPLE_RATE_HZ: f64 = 120.0;
