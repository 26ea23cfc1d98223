//! Property tests of command validation at the plant: a NaN or infinite command never reaches
//! a rotor (refused, counted, the last valid one held), finite ones are applied saturated to
//! `[0, v_max^2]` (eq. 18), a command for another tick is never applied, and the watchdog fires
//! exactly when the applied command is older than its timeout.

use proptest::prelude::*;
use quad_engine::messages::CommandV1;
use quad_engine::plant::arbiter::{Arbiter, Offer};
use quad_engine::plant::core::{
    CommandRefusal, FailsafeAction, Notice, PlantCore, Watchdog, check_command,
};
use quad_engine::plant::integrator::StepConfig;
use quad_engine::{Input, Vehicle};

fn command(tick: u64, u: [f64; 4]) -> CommandV1 {
    CommandV1::unstamped(tick, u, 7, quad_wire::Algorithm::Lqri.code(), 100)
}

fn any_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e3..1e3f64,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        any::<f64>(),
    ]
}

fn plant() -> PlantCore {
    PlantCore::new(Vehicle::DRAGANFLY_X_PRO, StepConfig::default(), 1000)
}

proptest! {
    #[test]
    fn non_finite_commands_are_refused_and_the_last_valid_one_held(
        good in prop::array::uniform4(0.0..200.0f64),
        bad in prop::array::uniform4(any_value()),
    ) {
        let v = Vehicle::DRAGANFLY_X_PRO;
        let mut p = plant();
        let mut notices = Vec::new();
        let first = p.finish_tick(Some(&command(0, good)), (0, 0, 0), |n| notices.push(n));
        let held = first.u;
        prop_assert!(held.iter().all(|&u| (0.0..=v.u_max()).contains(&u)));
        let finite = bad.iter().all(|u| u.is_finite());
        prop_assert_eq!(check_command(&command(1, bad)).is_ok(), finite);
        let row = p.finish_tick(Some(&command(1, bad)), (0, 0, 0), |n| notices.push(n));
        if finite {
            let expected = Input::from(bad).map(|u| u.clamp(0.0, v.u_max()));
            prop_assert_eq!(row.u, expected);
            prop_assert_eq!(p.rejected_commands, 0);
        } else {
            prop_assert_eq!(row.u, held);
            prop_assert_eq!(p.rejected_commands, 1);
            let refused = matches!(
                notices.last(),
                Some(Notice::RejectedCommand { tick: 1, controller: 7, why: CommandRefusal::NonFinite })
            );
            prop_assert!(refused, "{:?}", notices);
        }
        prop_assert!(row.x.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn a_command_for_another_tick_is_never_applied(tick in 0u64..100, other in 0u64..100) {
        let mut a = Arbiter::default();
        a.begin(tick);
        let offer = a.offer(&command(other, [50.0; 4]), true, 0);
        if other == tick {
            let joined = matches!(offer, Offer::Joined { .. });
            prop_assert!(joined, "{:?}", offer);
            prop_assert_eq!(a.choice().map(|(c, _)| c.tick), Some(tick));
        } else {
            prop_assert!(a.choice().is_none());
        }
    }

    #[test]
    fn the_watchdog_fires_exactly_past_its_timeout(timeout in 1u64..50, silent in 0u64..80) {
        let mut p = plant();
        p.watchdog = Watchdog { timeout_ticks: timeout, action: FailsafeAction::MotorsOff };
        p.finish_tick(Some(&command(0, [60.0; 4])), (0, 0, 0), |_| {});
        let mut fired = Vec::new();
        for _ in 0..silent {
            let row = p.finish_tick(None, (0, 0, 0), |n| {
                if let Notice::Failsafe { tick, .. } = n {
                    fired.push(tick);
                }
            });
            prop_assert_eq!(row.failsafe, row.tick > timeout);
            let expected = if row.tick > timeout { 0.0 } else { 60.0 };
            prop_assert!(row.u.iter().all(|&u| u == expected));
        }
        let expected: Vec<u64> = if silent > timeout { vec![timeout + 1] } else { vec![] };
        prop_assert_eq!(fired, expected);
    }
}

#[test]
fn an_event_at_or_after_the_end_of_the_run_is_refused() {
    use quad_engine::plant::core::{Change, Due, Event, Refusal};
    let mut p = plant();
    let fault = |tick| Event {
        due: Due::At(tick),
        change: Change::Fault {
            rotor: 0,
            delta: 0.5,
        },
        source: 1,
        seq: 1,
    };
    assert_eq!(p.push_event(fault(999)), Ok(()));
    assert_eq!(
        p.push_event(fault(1000)),
        Err(Refusal::AfterEnd {
            tick: 1000,
            duration_ticks: 1000
        })
    );
}
