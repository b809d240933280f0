//! Files: reading inputs and writing outputs atomically. Everything here
//! names the file in its errors.

pub mod atomic;
pub mod cache_index;
pub mod cdr;
pub mod import;
pub mod mcap;
pub mod pairs_csv;
pub mod prep_cache;
pub mod study_folder;
pub mod task_session;
pub mod urdf;
