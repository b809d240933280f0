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

/// Nanoseconds summed across threads.
#[derive(Default)]
pub struct CpuClock(std::sync::atomic::AtomicU64);

impl CpuClock {
    /// Runs `work`, adding its wall time to the total.
    pub fn time<T>(&self, work: impl FnOnce() -> T) -> T {
        let start = std::time::Instant::now();
        let out = work();
        let nanos = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.0
            .fetch_add(nanos, std::sync::atomic::Ordering::Relaxed);
        out
    }

    /// The time summed so far.
    pub fn total(&self) -> std::time::Duration {
        std::time::Duration::from_nanos(self.0.load(std::sync::atomic::Ordering::Relaxed))
    }
}
