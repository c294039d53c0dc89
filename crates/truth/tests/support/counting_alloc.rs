//! A counting global allocator for the no-allocation tests (hot-loop rule).
//!
//! Counts only the allocations of the thread that called [`start`]: libtest's
//! main thread may allocate its own bookkeeping while a test runs (seen as a
//! rare failure on a loaded machine). The flag is const-initialised and has
//! no destructor, so reading it does not allocate.
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

thread_local! {
    static COUNT_HERE: Cell<bool> = const { Cell::new(false) };
}

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if COUNT_HERE.with(Cell::get) {
            ALLOCS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Start counting this thread's allocations; returns the count so far.
pub fn start() -> usize {
    COUNT_HERE.with(|c| c.set(true));
    ALLOCS.load(Ordering::SeqCst)
}

/// Stop counting; returns the allocations counted since `before` (from [`start`]).
pub fn stop(before: usize) -> usize {
    let after = ALLOCS.load(Ordering::SeqCst);
    COUNT_HERE.with(|c| c.set(false));
    after - before
}
