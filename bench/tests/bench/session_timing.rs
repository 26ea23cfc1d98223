//! The timing tools' readings of real sessions: `bench lockstep`'s spinning settings keep the
//! bits, and the stamps `bench loop` reads from a realtime plant log are complete and causal.
//! The real binaries, each test on its own domain, every process reaped by its session.

use integration_tests::own;
use plant::args::ClockKind;
use plant::realtime::WaitStrategy;
use quad_cosim::{Outcome, Session, first_difference, in_process};
use quad_engine::control::Algorithm;
use quad_engine::control::swap::SwapSchedule;
use quad_engine::scenario::Scenario;
use std::time::Duration;

const FINISH: Duration = Duration::from_secs(120);

fn design() -> quad_engine::control::Design {
    quad_engine::control::Design::new(&quad_engine::Vehicle::DRAGANFLY_X_PRO).unwrap()
}

/// A lockstep session of `algorithm` whose fault injector sends `scenario`.
fn config(label: &str, algorithm: Algorithm, scenario: &Scenario) -> quad_cosim::CosimConfig {
    own::config(
        label,
        "quad-bench-session-tests",
        ClockKind::Lockstep,
        algorithm,
        scenario.clone(),
    )
}

fn assert_all_succeeded(o: &Outcome) {
    for (name, status, out) in &o.processes {
        assert!(
            status.is_some_and(|s| s.success()),
            "{name} exited with {status:?}:\n{out}"
        );
    }
}

#[test]
fn spinning_lockstep_is_bit_identical_to_the_in_process_runner() {
    // Both ends busy-poll (plant --wait spin, controller --spin): the IPC-speed lockstep of
    // `bench lockstep`; the wait changes the speed, never the bits.
    let scenario = Scenario::hover_fault(1, 0.4, 1.0, 5.0).unwrap();
    let reference = in_process(&design(), &scenario, Algorithm::L1, &SwapSchedule::none()).unwrap();
    let mut cfg = config("spin-lockstep", Algorithm::L1, &scenario);
    let settings = bench::timing::lockstep::mode_settings(true, None, None);
    settings.apply_to(&mut cfg);
    let o = Session::start(cfg).unwrap().finish(FINISH).unwrap();
    assert_all_succeeded(&o);
    assert!(
        o.output("plant").contains("spinning"),
        "{}",
        o.output("plant")
    );
    assert!(
        o.output("controller").contains("busy-polling"),
        "{}",
        o.output("controller")
    );
    assert_eq!(o.rows.len(), 5000);
    assert_eq!(first_difference(&o.records(), &reference), None);
}

#[test]
fn realtime_run_without_misses_matches_lockstep() {
    let scenario = Scenario::hover_fault(1, 0.4, 1.0, 2.0).unwrap();
    let mut cfg = config("realtime", Algorithm::Lqri, &scenario);
    cfg.plant.clock = ClockKind::Realtime;
    cfg.plant.wait = WaitStrategy::Hybrid;
    let o = Session::start(cfg).unwrap().finish(FINISH).unwrap();
    assert_all_succeeded(&o);
    assert_eq!(o.rows.len(), 2000, "one row per tick");
    let misses = o.misses();
    let plant = o.output("plant");
    assert!(
        plant.contains(&format!("{misses} deadline misses")),
        "the plant reports the misses its log shows ({misses}):\n{plant}"
    );
    assert!(plant.contains("2000 states published"), "{plant}");
    // The stamps `bench loop` reads: rows in tick order, each with its deadline, every answer
    // stamped in causal order on the one monotonic clock, and every miss attributed.
    for (k, r) in o.rows.iter().enumerate() {
        assert_eq!(r.tick, k as u64);
        assert!(
            r.tick_deadline_ns > 0 && r.tick_start_ns >= r.tick_deadline_ns,
            "{r:?}"
        );
        if !r.miss {
            assert!(r.state_publish_ns <= r.state_receive_ns, "{r:?}");
            assert!(
                r.state_receive_ns + r.compute_ns <= r.command_publish_ns,
                "{r:?}"
            );
            assert!(r.command_publish_ns <= r.command_receive_ns, "{r:?}");
        }
    }
    let figures = bench::timing::loop_timing::loop_figures(&o.rows);
    assert_eq!(figures.deadline_misses, misses as u64);
    assert_eq!(figures.misses_by_stage.total(), misses as u64);
    let reference =
        in_process(&design(), &scenario, Algorithm::Lqri, &SwapSchedule::none()).unwrap();
    let diff = first_difference(&o.records(), &reference);
    if misses == 0 {
        assert_eq!(
            diff, None,
            "no misses, so the realtime trajectory is the lockstep one"
        );
    } else {
        eprintln!(
            "realtime run had {misses} deadline misses; trajectory equality not asserted (first difference at tick {diff:?})"
        );
        // A missed tick holds the previous command and is flagged.
        for r in o.rows.iter().filter(|r| r.miss) {
            assert!(r.command_tick.is_none_or(|t| t < r.tick), "{r:?}");
        }
    }
}
