//! `World::advance_to`, `World::update_environment` and `World::snapshot` must not allocate: counted with a
//! wrapping global allocator over three simulated hours (crossing orbit nodes,
//! Sun nodes, eclipses and wheel saturation).
use nadir_interfaces::WheelCommand;
use nadir_truth::world::{World, WorldConfig};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

thread_local! {
    /// Count only the allocations of the thread under test: libtest's main
    /// thread may allocate its own bookkeeping while the test runs (seen as
    /// a rare failure on a loaded machine). Const-initialised, no destructor:
    /// reading it does not allocate.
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

#[test]
fn advance_to_and_snapshot_do_not_allocate() {
    let mut cfg = WorldConfig::table1();
    cfg.spacecraft.disturbances.residual_dipole_body_am2 = [0.1, 0.0, 0.0];
    let mut w = World::new(&cfg).unwrap();
    let cmd = WheelCommand {
        torque_nm: [0.05, -0.05, 0.01, 0.0],
    }; // saturates the wheels after 100 s
    COUNT_HERE.with(|c| c.set(true));
    let before = ALLOCS.load(Ordering::SeqCst);
    let mut acc = 0.0;
    for k in 1..=(3 * 3600 * 4) as i64 {
        // Uneven event times: 250 ms with a 32.768 ms split inside.
        w.advance_to(k * 250_000_000 - 100_000_000, &cmd);
        w.advance_to(k * 250_000_000, &cmd);
        w.update_environment();
        acc += w.snapshot().sun_visible_fraction;
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    COUNT_HERE.with(|c| c.set(false));
    assert!(acc > 0.0);
    assert_eq!(
        after - before,
        0,
        "advance_to/snapshot allocated {} times",
        after - before
    );
}
