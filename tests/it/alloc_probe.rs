//! The test binary's allocator: the system's, counting on each thread,
//! while a probe is armed, the largest single allocation, the peak of
//! the bytes live (the fuzz tests check a reader never allocates far more
//! than its input; the 1 GB session test that a reader streams)
//!
//! and the bytes allocated in all (a reader's work on hostile input is bounded).
//!
//! Counts are per thread: memory freed on another thread than the one that
//! allocated it is not subtracted, so measure work that runs on one thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

pub struct Probe;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static LARGEST: Cell<usize> = const { Cell::new(0) };
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
    static TOTAL: Cell<usize> = const { Cell::new(0) };
}

/// `allocated` bytes were allocated (`freed` freed) on this thread.
fn note(allocated: usize, freed: usize) {
    // `try_with`: the thread's locals may be gone while it exits.
    let _ = ARMED.try_with(|armed| {
        if !armed.get() {
            return;
        }
        let _ = LARGEST.try_with(|largest| largest.set(largest.get().max(allocated)));
        let _ = TOTAL.try_with(|total| total.set(total.get().saturating_add(allocated)));
        let _ = LIVE.try_with(|live| {
            let now = live.get() + allocated as isize - freed as isize;
            live.set(now);
            let _ = PEAK.try_with(|peak| peak.set(peak.get().max(now)));
        });
    });
}

unsafe impl GlobalAlloc for Probe {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size(), 0);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size(), 0);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        note(0, layout.size());
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size, layout.size());
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// What `work` allocated on this thread, bytes.
#[derive(Clone, Copy, Debug)]
pub struct Allocations {
    /// The largest single allocation.
    pub largest: usize,
    /// The peak of the bytes live, counted from the start of the work.
    pub peak_live: usize,
    /// Every allocation's bytes summed (a measure of the work done).
    pub total: usize,
}

/// Runs `work` and returns its result with what it allocated on this thread.
pub fn allocations<T>(work: impl FnOnce() -> T) -> (T, Allocations) {
    LARGEST.with(|l| l.set(0));
    LIVE.with(|l| l.set(0));
    PEAK.with(|p| p.set(0));
    TOTAL.with(|t| t.set(0));
    ARMED.with(|a| a.set(true));
    let out = work();
    ARMED.with(|a| a.set(false));
    let counted = Allocations {
        largest: LARGEST.with(Cell::get),
        peak_live: PEAK.with(Cell::get).max(0) as usize,
        total: TOTAL.with(Cell::get),
    };
    (out, counted)
}

/// Runs `work` and returns its result with the largest single allocation
/// it made on this thread, bytes.
pub fn largest_allocation<T>(work: impl FnOnce() -> T) -> (T, usize) {
    let (out, counted) = allocations(work);
    (out, counted.largest)
}
