//! Progress of long library work (loading, logging, importing), reported to
//! whoever shows it: the command line draws a bar (`cli::progress`), the
//! window and the tests show nothing. The library never draws.

/// A counter of finished items that the library advances, from any thread.
pub trait Progress: Sync {
    /// Work of `total` items called `what` begins.
    fn start(&self, _what: &str, _total: u64) {}
    /// `items` more are done.
    fn advance(&self, _items: u64) {}
    /// All done (the display may go away).
    fn finish(&self) {}
}

/// Progress nobody watches.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoProgress;

impl Progress for NoProgress {}
