//! The co-simulation surviving its own faults, with the real binaries, each test on its own
//! domain (README, "Failure behaviour"): kill -9 of the active controller with a warm standby
//! running (realtime and lockstep), of the only controller (the command watchdog and its
//! failsafe, then a restarted controller), of the fault injector and of the plant (its log, and
//! a restarted plant), a `controller select` that gave up, and a plant without an injector.
//! Every process is reaped when its session is dropped, also when an assertion fails.
//!
//! Timing is asserted only with wide margins (this runs on shared, noisy machines): the
//! watchdog's tick is exact by construction; the period checks compare against the same run.

use controller::args::{RunArgs, SelectArgs};
use fault_injector::args::{InjectorArgs, InjectorCommand};
use integration_tests::Finished;
use integration_tests::own::fault;
use plant::args::{ClockKind, Failsafe, PlantArgs};
use plant::log::read_log;
use quad_cosim::{Children, CosimConfig, Injector, Outcome, Output, Role, Session};
use quad_engine::control::Algorithm;
use quad_engine::control::swap::SwapSchedule;
use quad_engine::plant::core::LogRow;
use quad_engine::scenario::Scenario;
use quad_engine::state::ix;
use quad_wire::ipc::monotonic_ns;
use std::time::Duration;

const FINISH: Duration = Duration::from_secs(120);
const WAIT: Duration = Duration::from_secs(30);

fn config(
    label: &str,
    clock: ClockKind,
    algorithm: Algorithm,
    injector: impl Into<Injector>,
) -> CosimConfig {
    integration_tests::own::config(label, "quad-failover-tests", clock, algorithm, injector)
}

/// `seconds` at hover, no fault.
fn hover(seconds: f64) -> Scenario {
    Scenario::hover(seconds).unwrap()
}

/// `controller run --algorithm A --priority P` (on the session's domain when started there).
fn controller(domain: &str, algorithm: Algorithm, priority: u8) -> RunArgs {
    RunArgs {
        priority,
        ..RunArgs::new(domain, algorithm)
    }
}

/// A second run on the session's domain, after the first plant has gone: a new plant (lockstep,
/// logging to its own file) and a new injector (1 s at hover); waits until that plant is done
/// and returns its log's path.
fn second_run(s: &mut Session) -> std::path::PathBuf {
    let domain = s.cfg.domain.clone();
    let log = s.cfg.dir.join(format!("{domain}-2.csv"));
    let plant = PlantArgs {
        log: Some(log.clone()),
        ..PlantArgs::new(&domain, ClockKind::Lockstep)
    };
    s.add("plant2", plant).unwrap();
    s.add_injector("injector2", &hover(1.0)).unwrap();
    assert!(s.wait_output_of("plant2", WAIT, |o| o.contains("done after")));
    log
}

/// Every tick logged once, in order.
fn assert_contiguous(rows: &[LogRow], expected: usize) {
    assert_eq!(rows.len(), expected, "rows");
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.tick, i as u64, "row {i}");
    }
}

/// Largest distance from the origin (the hover reference) over `rows`, m.
fn max_distance(rows: &[LogRow]) -> f64 {
    rows.iter()
        .map(|r| (r.x[ix::X].powi(2) + r.x[ix::Y].powi(2) + r.x[ix::Z].powi(2)).sqrt())
        .fold(0.0, f64::max)
}

/// The p99 of the tick periods over `rows`, ns.
fn period_p99(rows: &[LogRow]) -> f64 {
    let mut p: Vec<f64> = rows
        .windows(2)
        .map(|w| (w[1].tick_start_ns - w[0].tick_start_ns) as f64)
        .collect();
    p.sort_by(f64::total_cmp);
    p[((p.len() as f64 * 0.99) as usize).min(p.len() - 1)]
}

/// Kills the active controller (priority 200, L1) of a run of `scenario` with a standby
/// (priority 100, running `standby`) once the plant has published tick `kill_at`, and returns
/// the outcome and the two process ids; `plant` sets the plant's options.
fn failover(
    label: &str,
    clock: ClockKind,
    plant: &dyn Fn(&mut PlantArgs),
    scenario: Scenario,
    standby: Algorithm,
    kill_at: u64,
) -> (Outcome, u64, u64) {
    let mut cfg = config(label, clock, Algorithm::L1, scenario);
    plant(&mut cfg.plant);
    cfg.controller.priority = 200;
    // Both controllers answer from tick 0: the standby is up first, the active one before the
    // plant starts the run.
    cfg.order = [Role::Controller, Role::Injector, Role::Plant];
    cfg.stagger = Duration::from_millis(1000);
    let domain = cfg.domain.clone();
    std::fs::create_dir_all(&cfg.dir).unwrap();
    let out = cfg.output_path("standby");
    let mut standby_process = Children::default();
    let (program, args) = cfg.command(controller(&domain, standby, 100));
    standby_process
        .start("standby", &program, &args, Output::File(out.clone()))
        .unwrap();
    let ready = || {
        std::fs::read_to_string(&out)
            .unwrap_or_default()
            .contains("waiting for a plant")
    };
    let t0 = std::time::Instant::now();
    while !ready() && t0.elapsed() < WAIT {
        std::thread::sleep(Duration::from_millis(10));
    }
    let standby = standby_process.pid("standby").unwrap() as u64;
    let mut s = Session::start(cfg).unwrap();
    // On the plant's own progress, not after a sleep: a loaded machine slows lockstep to half
    // its pace.
    let reached = s.wait_tick(kill_at, WAIT).unwrap();
    assert!(reached.is_some(), "the plant never reached tick {kill_at}");
    let active = s.pid("controller").unwrap() as u64;
    assert!(s.kill("controller"));
    let o = s.finished(FINISH);
    drop(standby_process);
    let _ = std::fs::remove_file(out);
    let plant = o.output("plant");
    assert!(
        plant.contains(&format!("controller {active}"))
            && plant.contains(&format!("applied command from controller {standby}")),
        "{plant}"
    );
    (o, active, standby)
}

/// After the last tick of the killed controller, every tick applies the standby's command:
/// no failsafe, no other source. Returns that last tick.
fn assert_handed_over(o: &Outcome, active: u64, standby: u64) -> usize {
    assert_contiguous(&o.rows, 4000);
    let last = o
        .rows
        .iter()
        .rposition(|r| r.controller_id == Some(active))
        .expect("the active controller's commands were applied");
    assert!(last > 1000 && last < 3900, "killed at tick {last}");
    let after = &o.rows[last + 1..];
    if let Some(r) = after
        .iter()
        .find(|r| r.controller_id != Some(standby) || r.failsafe)
    {
        panic!(
            "tick {} after the failover at {last} applied {:?} (failsafe {}, miss {}), not the standby {standby}",
            r.tick, r.controller_id, r.failsafe, r.miss
        );
    }
    last
}

#[test]
fn killing_the_active_controller_hands_over_to_the_standby_in_realtime() {
    // At hover, the standby another law (LQR+I tracking the applied L1 commands).
    // A long command timeout: the failover is under test, not the watchdog (a standby stalled
    // for 10 ms by a loaded machine would otherwise bring in the failsafe).
    let plant = |p: &mut PlantArgs| p.command_timeout = 1000;
    let (o, active, standby) = failover(
        "failover-rt",
        ClockKind::Realtime,
        &plant,
        hover(4.0),
        Algorithm::Lqri,
        1700,
    );
    let last = assert_handed_over(&o, active, standby);
    let d = max_distance(&o.rows);
    assert!(d < 0.05, "the vehicle went {d} m from the reference");
    // The tick the active one died in was answered by the standby before the deadline.
    let next = &o.rows[last + 1];
    println!(
        "realtime failover after tick {last}: tick {} applied the standby's command (miss: {})",
        next.tick, next.miss
    );
}

#[test]
fn killing_the_active_controller_hands_over_to_the_standby_in_lockstep() {
    // Under the fault, the standby the same law: it saw every state and tracked every applied
    // command, so the run is the in-process run without any failover (to the last bits: the
    // in-process simulation of the same failover, tests/standby.rs, is bit for bit; through
    // the processes the standby's first applied command has differed in the last bit).
    let rate = |p: &mut PlantArgs| p.rate = 1.0;
    let (o, active, standby) = failover(
        "failover-lockstep",
        ClockKind::Lockstep,
        &rate,
        fault(),
        Algorithm::L1,
        1700,
    );
    let last = assert_handed_over(&o, active, standby);
    assert_eq!(o.misses(), 0, "lockstep never misses");
    let design = quad_engine::control::Design::new(&quad_engine::Vehicle::DRAGANFLY_X_PRO).unwrap();
    let none = SwapSchedule::none();
    let reference = quad_cosim::in_process(&design, &fault(), Algorithm::L1, &none).unwrap();
    let records = o.records();
    assert_eq!(records.len(), reference.len());
    let apart = records
        .iter()
        .zip(&reference)
        .map(|(a, b)| (a.x - b.x).amax())
        .fold(0.0, f64::max);
    println!("lockstep failover: largest state difference from the run without one {apart:.3e}");
    assert!(
        apart < 1e-9,
        "the failover moved the vehicle {apart} from the run without one"
    );
    let first = quad_cosim::first_difference(&records, &reference);
    assert!(
        first.is_none_or(|k| k as usize > last),
        "differs before the failover: {first:?}"
    );
    let gap = o.rows[last + 1].tick_start_ns - o.rows[last].tick_start_ns;
    assert!(
        gap < 2_000_000_000,
        "the plant waited {gap} ns for a dead node"
    );
    println!(
        "lockstep failover after tick {last}: the next tick started {:.1} ms later",
        gap as f64 / 1e6
    );
}

#[test]
fn killing_the_only_controller_fires_the_watchdog_and_a_restarted_controller_recovers() {
    let mut cfg = config("watchdog", ClockKind::Realtime, Algorithm::Lqri, hover(4.0));
    let domain = cfg.domain.clone();
    let timeout = 10;
    cfg.plant.command_timeout = timeout;
    cfg.plant.failsafe = Failsafe::Hover;
    let mut s = Session::start(cfg).unwrap();
    assert!(s.wait_output(Role::Plant, WAIT, |o| o.contains("answering from tick")));
    std::thread::sleep(Duration::from_millis(1000));
    let first = s.pid("controller").unwrap() as u64;
    assert!(s.kill("controller"));
    std::thread::sleep(Duration::from_millis(1000));
    s.add("restarted", controller(&domain, Algorithm::Lqri, 100))
        .unwrap();
    let second = s.pid("restarted").unwrap() as u64;
    let o = s.finished(FINISH);
    assert_contiguous(&o.rows, 4000);
    let rows = &o.rows;
    let last = rows
        .iter()
        .rposition(|r| r.controller_id == Some(first))
        .unwrap();
    let back = rows
        .iter()
        .position(|r| r.controller_id == Some(second))
        .unwrap();
    // The last command of the killed controller answered tick k0: it is held until it is
    // older than the timeout (10 ticks), then the failsafe (hover voltage) is applied until the
    // restarted controller answers.
    let k0 = rows[last].command_tick.expect("the standby answered") as usize;
    let fired = k0 + 11;
    let hover = quad_engine::Vehicle::DRAGANFLY_X_PRO.hover_squared_voltage();
    for r in &rows[last + 1..fired] {
        assert!(
            r.miss && !r.failsafe && r.u == rows[last].u,
            "tick {} (last {last}): miss {} failsafe {} source {:?} u {:?} vs {:?}",
            r.tick,
            r.miss,
            r.failsafe,
            r.controller_id,
            r.u,
            rows[last].u
        );
    }
    for r in &rows[fired..back] {
        assert!(r.failsafe && r.controller_id.is_none(), "tick {}", r.tick);
        assert!(r.u.iter().all(|&u| u == hover), "tick {}", r.tick);
    }
    // After it came back the watchdog fires again only where the log shows why: the restarted
    // controller's last applied command older than the timeout (a loaded machine can hold a
    // controller up for more than 10 ms). It drives the run to its end.
    let mut held = k0;
    for r in &rows[back..] {
        match r.controller_id {
            Some(id) if id == second => held = r.command_tick.expect("an applied command") as usize,
            _ => assert!(
                r.failsafe == (r.tick - held as u64 > timeout),
                "tick {}: failsafe {} with the command of tick {held} held",
                r.tick,
                r.failsafe
            ),
        }
    }
    let end = rows.last().unwrap();
    assert!(
        end.controller_id == Some(second) && !end.failsafe,
        "{end:?}"
    );
    let plant = o.output("plant");
    assert!(
        plant.contains(&format!("command watchdog fired at tick {fired}"))
            && plant.contains(&format!("commands resumed at tick {back}")),
        "{plant}"
    );
    // The clock kept its period while nobody answered. Before the fix a tick stalled ~8 ms
    // every ~8 ticks (p99 7.9 ms): 1 period in 8 over 3 ms. A loaded machine stalls this plant
    // (normal priority) too, with a controller or without: the share of such periods while
    // nobody answered is compared with the same run's while the controller did.
    let (normal, alone) = (period_p99(&rows[100..last]), period_p99(&rows[last..back]));
    let stall_share = |rows: &[LogRow]| {
        let stalls = rows
            .windows(2)
            .filter(|w| w[1].tick_start_ns - w[0].tick_start_ns > 3_000_000)
            .count();
        stalls as f64 / rows.len() as f64
    };
    let (with, without) = (
        stall_share(&rows[100..last]),
        stall_share(&rows[last..back]),
    );
    println!(
        "period p99: {normal:.0} ns with a controller, {alone:.0} ns without; periods over 3 ms: \
         {:.1} % with, {:.1} % without ({} ticks)",
        100.0 * with,
        100.0 * without,
        back - last
    );
    assert!(
        without < 0.03 + 2.0 * with,
        "periods over 3 ms: {:.1} % without a controller against {:.1} % with",
        100.0 * without,
        100.0 * with
    );
    let d = max_distance(&rows[back..]);
    assert!(d < 0.05, "the vehicle went {d} m from the reference");
}

#[test]
fn a_killed_plant_leaves_a_readable_log_and_a_restarted_plant_runs() {
    let mut cfg = config(
        "plant-kill",
        ClockKind::Lockstep,
        Algorithm::Lqri,
        hover(600.0),
    );
    cfg.plant.rate = 1.0;
    cfg.controller.persist = true;
    let log = cfg.log_path();
    let mut s = Session::start(cfg).unwrap();
    assert!(s.wait_output(Role::Plant, WAIT, |o| o.contains("answering from tick")));
    std::thread::sleep(Duration::from_millis(1500));
    let killed_ns = monotonic_ns();
    assert!(s.kill("plant"));
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.ends_with('\n'), "the log ends inside a row");
    let rows = read_log(&log).unwrap();
    assert_contiguous(&rows, rows.len());
    let last = rows.last().unwrap();
    let behind_ms = (killed_ns - last.tick_start_ns) as f64 / 1e6;
    println!(
        "kill -9 of the plant: {} rows, the last {behind_ms:.0} ms before the kill",
        rows.len()
    );
    assert!(
        rows.len() > 1000 && behind_ms < 300.0,
        "{behind_ms} ms lost"
    );
    // A new plant on the same domain starts a new run at once; the controller follows it. The
    // first run's injector (600 s at hover) goes too, so that the new run's length is its own
    // injector's (1 s), not whichever schedule reaches the new plant first.
    s.kill("fault-injector");
    let log2 = second_run(&mut s);
    s.terminate(Role::Controller);
    let o = s.finished(FINISH);
    assert_contiguous(&read_log(&log2).unwrap(), 1000);
    assert!(!o.output("plant2").contains("another plant"));
    let _ = std::fs::remove_file(log2);
}

#[test]
fn a_killed_injector_is_replaced_by_live_events() {
    let mut cfg = config(
        "injector-kill",
        ClockKind::Lockstep,
        Algorithm::Lqri,
        hover(600.0),
    );
    cfg.plant.rate = 1.0;
    let domain = cfg.domain.clone();
    let mut s = Session::start(cfg).unwrap();
    assert!(s.wait_output(Role::Plant, WAIT, |o| o.contains("answering from tick")));
    assert!(s.kill("fault-injector"));
    let set = InjectorCommand::Set {
        rotor: 2,
        delta: 0.7,
        at_tick: None,
        timeout: 20.0,
    };
    let (status, out) = s.tool(InjectorArgs::new(&domain, set)).unwrap();
    assert!(status.success(), "{out}");
    s.terminate(Role::Plant);
    let o = s.finished(FINISH);
    assert!(
        o.rows.last().unwrap().delta[1] == 0.7,
        "the live fault was not applied"
    );
}

#[test]
fn a_select_that_gave_up_is_never_carried_out_later() {
    let mut cfg = config(
        "select-gave-up",
        ClockKind::Lockstep,
        Algorithm::Lqri,
        hover(1.0),
    );
    cfg.controller.persist = true;
    let domain = cfg.domain.clone();
    let mut s = Session::start(cfg).unwrap();
    assert!(s.wait_output(Role::Plant, WAIT, |o| o.contains("done after")));
    let select = SelectArgs {
        timeout: 1.0,
        ..SelectArgs::new(&domain, Algorithm::Lqr)
    };
    let (status, out) = s.tool(select).unwrap();
    assert!(!status.success(), "{out}");
    let log2 = second_run(&mut s);
    s.terminate(Role::Controller);
    let o = s.finished(FINISH);
    let rows = read_log(&log2).unwrap();
    assert!(
        rows.iter().all(|r| r.algorithm == Some(Algorithm::Lqri)),
        "the abandoned switch to lqr was carried out"
    );
    assert!(o.output("controller").contains("abandoned"));
    let _ = std::fs::remove_file(log2);
}

#[test]
fn a_plant_without_an_injector_flies_with_a_controller_alone() {
    let mut cfg = config(
        "no-injector",
        ClockKind::Lockstep,
        Algorithm::Lqri,
        // No schedule: the injector only reads the running plant's state and prints it.
        InjectorCommand::status(10.0),
    );
    cfg.plant.no_injector = true;
    cfg.plant.duration = Some(1.5);
    // Paced, so the plant is still running when the injector, started last, looks.
    cfg.plant.rate = 1.0;
    let o = Session::start(cfg).unwrap().finished(FINISH);
    assert_contiguous(&o.rows, 1500);
    let plant = o.output("plant");
    assert!(plant.contains("no fault injector"), "{plant}");
    let status = o.output("fault-injector");
    assert!(
        status.contains("no rotor fault (delta = [1.0, 1.0, 1.0, 1.0]), 0 events applied"),
        "{status}"
    );
    assert!(max_distance(&o.rows) < 1e-9);
}

#[test]
fn a_lockstep_failover_is_the_in_process_run_bit_for_bit_every_time() {
    // The standby saw every state and tracked every applied command: whichever tick the
    // active controller dies at, the run is the one without a failover, to the last bit.
    let rate = |p: &mut PlantArgs| p.rate = 2.0;
    let design = quad_engine::control::Design::new(&quad_engine::Vehicle::DRAGANFLY_X_PRO).unwrap();
    let reference =
        quad_cosim::in_process(&design, &fault(), Algorithm::L1, &SwapSchedule::none()).unwrap();
    // Killed at another tick each time, early in the fault (from tick 500) to late in it. Each
    // run has its own domain and waits on its plant's progress, so four go at once (a paced
    // lockstep run is mostly waiting); a failed assertion in any of them fails the test.
    let runs: Vec<u64> = (0..20).collect();
    let differed: Vec<String> = std::thread::scope(|scope| {
        let lanes: Vec<_> = runs
            .chunks(5)
            .map(|lane| {
                let (rate, reference) = (&rate, &reference);
                scope.spawn(move || {
                    let mut differed = Vec::new();
                    for &i in lane {
                        let (o, active, standby) = failover(
                            &format!("repeat-{i}"),
                            ClockKind::Lockstep,
                            rate,
                            fault(),
                            Algorithm::L1,
                            1100 + 120 * i,
                        );
                        let last = assert_handed_over(&o, active, standby);
                        if let Some(k) = quad_cosim::first_difference(&o.records(), reference) {
                            differed.push(format!(
                                "run {i}: failover after tick {last}, differs from tick {k}"
                            ));
                        }
                    }
                    differed
                })
            })
            .collect();
        lanes
            .into_iter()
            .flat_map(|lane| lane.join().expect("a failover run failed (above)"))
            .collect()
    });
    assert!(differed.is_empty(), "{differed:#?}");
}
