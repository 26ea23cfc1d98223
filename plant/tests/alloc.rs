//! The plant's per-tick loop body allocates nothing: events due, state message, command, RK4
//! step, log row into the ring.

use plant::core::{Notice, PlantCore};
use plant::integrator::StepConfig;
use plant::log::{LogItem, Ring};
use quad_wire::Vehicle;
use quad_wire::ipc::{CommandV1, EVENT_FAULT, EVENT_REFERENCE, EventV1};

#[global_allocator]
static A: quad_wire::alloc_counter::CountingAllocator = quad_wire::alloc_counter::CountingAllocator;
use quad_wire::alloc_counter::allocations;

fn event(kind: u32, tick: u64, seq: u64) -> EventV1 {
    EventV1 {
        kind,
        rotor: 0,
        tick,
        delta: 0.4,
        r: [1.0, 1.0, 0.0, 0.0],
        source: 1,
        seq,
        schedule_len: 0,
        duration_ticks: 0,
    }
}

#[test]
fn the_tick_loop_body_allocates_nothing() {
    let v = Vehicle::DRAGANFLY_X_PRO;
    let n = 5000;
    let mut core = PlantCore::new(v, StepConfig::default(), n);
    core.push_event(&event(EVENT_FAULT, 1000, 1)).unwrap();
    core.push_event(&event(EVENT_REFERENCE, 2000, 2)).unwrap();
    let ring: std::sync::Arc<Ring<LogItem>> = Ring::new(n as usize + 16);
    let mut notices = 0;
    let before = allocations();
    while !core.done() {
        let k = core.tick;
        if k == 3000 {
            // A live event arriving mid-run is queued without allocating either.
            core.push_event(&event(EVENT_FAULT, quad_wire::ipc::ASAP, 3))
                .unwrap();
        }
        core.begin_tick(|m: Notice| {
            notices += 1;
            ring.push(LogItem::Notice(m))
        });
        let state = core.state_message(k, 0);
        let cmd = CommandV1 {
            tick: k,
            u: [v.hover_squared_voltage() + state.x[8]; 4],
            controller_id: 7,
            state_publish_ns: 0,
            receive_ns: 0,
            publish_ns: 0,
            compute_ns: 0,
            algorithm: 2,
            priority: 0,
            flags: 0,
            _pad: [0; 5],
        };
        let miss = k % 100 == 99;
        let row = core.finish_tick(if miss { None } else { Some(&cmd) }, (k, k, k));
        ring.push(LogItem::Row(row));
    }
    let after = allocations();
    assert_eq!(after - before, 0, "allocations in {n} ticks");
    assert_eq!(notices, 3);
    assert_eq!(core.misses, 50);
    assert_eq!(core.delta[0], 0.4);
}
