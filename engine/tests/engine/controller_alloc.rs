//! The controller's per-state work ([`ControllerCore::answer`]: reference in force, scheduled
//! swaps and switch requests, bank command, switch record) allocates nothing.

use quad_engine::control::core::ControllerCore;
use quad_engine::control::swap::{Swap, SwapSchedule};
use quad_engine::control::{Algorithm, Design};
use quad_engine::messages::{ReferenceV1, StateV1};
use quad_engine::{State, Vehicle};

use counting_alloc::allocations;

fn state(tick: u64, x: &State, reference_seq: u64) -> StateV1 {
    StateV1 {
        tick,
        sim_time_ns: 0,
        publish_ns: 0,
        plant_id: 1,
        x: (*x).into(),
        u_applied: [0.0; 4],
        delta: [1.0; 4],
        applied_command_tick: 0,
        applied_controller_id: 0,
        misses: 0,
        events_applied: 0,
        last_event_source: 0,
        last_event_seq: 0,
        reference_seq,
        duration_ticks: 5000,
        applied_algorithm: 0,
        clock: 1,
        flags: 0,
        _pad: [0; 5],
    }
}

#[test]
fn answering_a_state_allocates_nothing() {
    let design = Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap();
    let swaps = SwapSchedule::new(vec![
        Swap {
            tick: 4000,
            algorithm: Algorithm::Lqri,
        },
        Swap {
            tick: 1000,
            algorithm: Algorithm::L1,
        },
    ])
    .unwrap();
    let mut core = ControllerCore::new(&design, Algorithm::Lqri, swaps);
    core.request_switch(1, Some(2500), Algorithm::Lqr).unwrap();
    let mut x = State::zeros();
    let mut switches = 0;
    let mut granted = 0;
    let before = allocations();
    for k in 0..5000u64 {
        let seq = u64::from(k >= 3000);
        if k == 3000 {
            core.add_reference(&ReferenceV1 {
                seq: 1,
                tick: 3000,
                r: [0.5, 0.0, 0.0, 0.0],
                plant_id: 1,
            });
        }
        let a = core.answer(&state(k, &x, seq), |_| granted += 1).unwrap();
        switches += usize::from(a.switch.is_some());
        x[8] += 1e-6 * (a.u[0] - a.u[1]);
    }
    assert_eq!(allocations() - before, 0);
    assert_eq!((switches, granted), (3, 1));
    assert_eq!(core.active(), Algorithm::Lqri);
}

/// A warm standby's answers allocate nothing either: every state says another controller's
/// command (different from this one's) was applied, so each answer keeps the bank for a rewind
/// and redoes the previous tick as tracking of the applied command.
#[test]
fn a_standby_answering_allocates_nothing() {
    let design = Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap();
    let mut core = ControllerCore::new(&design, Algorithm::L1, SwapSchedule::none());
    core.id = 7;
    let mut x = State::zeros();
    let mut last = [0.0; 4];
    let before = allocations();
    for k in 0..3000u64 {
        let mut s = state(k, &x, 0);
        s.applied_controller_id = 8;
        s.u_applied = last.map(|u| u + 0.25);
        let a = core.answer(&s, |_| {}).unwrap();
        last = a.u.into();
        x[8] += 1e-6 * (a.u[0] - a.u[1]);
    }
    assert_eq!(allocations() - before, 0);
}
