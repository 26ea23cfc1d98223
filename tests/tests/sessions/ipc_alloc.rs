//! What the iceoryx2 calls of the 1 kHz path allocate once the ports exist, measured in one
//! process with a counting global allocator: receiving, notifying and draining events allocate
//! nothing; each publish allocates exactly one small block (iceoryx2 0.10 puts the shared state
//! of every loaned sample in an `Rc`/`Arc`: `ChunkMutSharedState::new`). So the plant's tick
//! makes one heap allocation (its state sample; two when the reference changes) and the
//! controller's answer one; the project's own code makes none (`plant/tests/alloc.rs`,
//! `engine/tests/engine/controller_alloc.rs`). This test pins that count so a change shows up.

use quad_wire::ipc::{self, CommandV1, Domain, StateV1};

use counting_alloc::allocations;

#[test]
fn the_ipc_calls_of_a_tick_allocate_one_block_per_publish_and_nothing_else() {
    let domain = format!("ipc-alloc-{}", std::process::id());
    let d = Domain::join(&domain, "test").unwrap();
    let state = d.state_service().unwrap();
    let command = d.command_service().unwrap();
    let events = d.events_service().unwrap();
    let state_pub = state.publisher_builder().create().unwrap();
    let state_sub = state.subscriber_builder().create().unwrap();
    let command_pub = command.publisher_builder().create().unwrap();
    let command_sub = command.subscriber_builder().create().unwrap();
    let events_sub = events.subscriber_builder().create().unwrap();
    let ready = d.state_ready_service().unwrap();
    let notifier = ipc::notifier(&ready).unwrap();
    let listener = ipc::listener(&ready).unwrap();
    // SAFETY: StateV1 and CommandV1 are #[repr(C)] plain data (integers, floats and byte
    // arrays), for which all-zero bytes are a valid value.
    let s0: StateV1 = unsafe { std::mem::zeroed() };
    // SAFETY: as above.
    let c0: CommandV1 = unsafe { std::mem::zeroed() };
    let tick = |k: u64| {
        let mut s = s0;
        s.tick = k;
        state_pub.send_copy(s).unwrap();
        notifier.notify().unwrap();
        while events_sub.receive().unwrap().is_some() {}
        listener.try_wait(|_| {}).unwrap();
        let got = state_sub.receive().unwrap().map(|x| x.tick);
        assert_eq!(got, Some(k));
        let mut c = c0;
        c.tick = k;
        command_pub.send_copy(c).unwrap();
        let back = command_sub.receive().unwrap().map(|x| x.tick);
        assert_eq!(back, Some(k));
        ipc::monotonic_ns()
    };
    for k in 0..100 {
        tick(k); // warm up
    }
    let before = allocations();
    for k in 100..2100 {
        tick(k);
    }
    let made = allocations() - before;
    // Two publishes per simulated tick here (state and command), one allocation each.
    assert_eq!(made, 2 * 2000, "allocations in 2000 ticks");
}
