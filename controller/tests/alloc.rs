//! The controller process's per-state work (reference in force, bank command) allocates nothing.

use controller::process::ControllerCore;
use controller::{Algorithm, Design};
use quad_wire::{State, Vehicle};

#[global_allocator]
static A: quad_wire::alloc_counter::CountingAllocator = quad_wire::alloc_counter::CountingAllocator;
use quad_wire::alloc_counter::allocations;

#[test]
fn answering_a_state_allocates_nothing() {
    let design = Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap();
    let mut core = ControllerCore::new(design, Algorithm::Lqri, &[]);
    let mut x = State::zeros();
    let before = allocations();
    for k in 0..5000u64 {
        assert!(core.use_reference(0));
        let sw = core.due_swap(k);
        let (u, _) = core.command(k, &x, sw);
        x[8] += 1e-6 * (u[0] - u[1]);
    }
    assert_eq!(allocations() - before, 0);
}
