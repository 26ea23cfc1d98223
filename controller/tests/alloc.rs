//! The controller process's per-state work (reference in force, bank command) allocates nothing.

use controller::process::ControllerCore;
use controller::{Algorithm, Design};
use quad_wire::{State, Vehicle};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static A: Counting = Counting;

#[test]
fn answering_a_state_allocates_nothing() {
    let design = Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap();
    let mut core = ControllerCore::new(design, Algorithm::Lqri, &[]);
    let mut x = State::zeros();
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for k in 0..5000u64 {
        assert!(core.use_reference(0));
        let sw = core.due_swap(k);
        let (u, _) = core.command(k, &x, sw);
        x[8] += 1e-6 * (u[0] - u[1]);
    }
    assert_eq!(ALLOCATIONS.load(Ordering::SeqCst) - before, 0);
}
