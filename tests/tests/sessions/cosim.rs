//! The co-simulation as a user runs it: the real `plant`, `controller` and `fault-injector`
//! binaries started as separate processes, each test on its own domain. Every process is
//! reaped when its session is dropped, also when an assertion fails.
//!
//! No timed assertions: realtime runs may miss deadlines on a busy machine; where a requirement
//! holds only "with no misses", it is asserted only when the run had none, and reported
//! otherwise.

use controller::args::{RunArgs, SelectArgs};
use fault_injector::args::{InjectorArgs, InjectorCommand};
use integration_tests::{Finished, Rng};
use plant::args::ClockKind;
use quad_cosim::{
    Binaries, Children, CosimConfig, Injector, Outcome, Output, Role, Session, first_difference,
    in_process, unique_domain,
};
use quad_engine::control::Algorithm;
use quad_engine::control::swap::SwapSchedule;
use quad_engine::plant::effects::Effects;
use quad_engine::scenario::Scenario;
use quad_engine::state::ix;
use std::time::Duration;

pub(crate) fn design() -> quad_engine::control::Design {
    quad_engine::control::Design::new(&quad_engine::Vehicle::DRAGANFLY_X_PRO).unwrap()
}

pub(crate) const FINISH: Duration = Duration::from_secs(120);

pub(crate) fn config(
    label: &str,
    algorithm: Algorithm,
    injector: impl Into<Injector>,
) -> CosimConfig {
    let dir = "quad-cosim-tests";
    integration_tests::own::config(label, dir, ClockKind::Lockstep, algorithm, injector)
}

/// The swap partner of lqri in the swap tests: the L1 controller (the lqri -> l1 -> lqri).
fn partner() -> Algorithm {
    Algorithm::L1
}

/// Rotor 1 at delta 0.4 from 1 s, `seconds` long.
pub(crate) fn hover_fault(seconds: f64) -> Scenario {
    Scenario::hover_fault(1, 0.4, 1.0, seconds).unwrap()
}

/// `seconds` at hover, no fault.
fn hover(seconds: f64) -> Scenario {
    Scenario::hover(seconds).unwrap()
}

#[test]
fn lockstep_is_bit_identical_to_the_in_process_runner_for_every_controller() {
    // Paper 5.1: rotor 1 at delta 0.4 from t = 1 s, the full 20 s.
    let scenario = hover_fault(20.0);
    for a in Algorithm::LAWS {
        let cfg = config(&format!("det-{a}"), a, scenario.clone());
        let o = Session::start(cfg).unwrap().finished(FINISH);
        assert_eq!(
            o.effects,
            Effects::OFF,
            "the paper's plant leaves no effects file"
        );
        assert!(
            o.output("plant")
                .contains("plant effects off (the paper's plant)")
        );
        let reference = in_process(&design(), &scenario, a, &SwapSchedule::none()).unwrap();
        assert_eq!(o.rows.len(), 20_000);
        assert_eq!(
            first_difference(&o.records(), &reference),
            None,
            "{a}: three-process lockstep differs from quad_engine::sim::runner::run"
        );
    }
}

/// `controller run --wake-before-us`: against a paced plant it sleeps to just before each
/// state and busy-polls for it, against an unpaced one it never sleeps; either way every state
/// is answered, in order, and lockstep gives the in-process bits.
#[test]
fn a_controller_that_wakes_before_each_state_flies_the_in_process_run() {
    let scenario = hover_fault(2.0);
    let a = Algorithm::L1;
    let reference = in_process(&design(), &scenario, a, &SwapSchedule::none()).unwrap();
    for rate in [1.0, 0.0] {
        let mut cfg = config(&format!("wake-before-{rate}"), a, scenario.clone());
        cfg.controller.wake_before_us = Some(40);
        if rate > 0.0 {
            cfg.plant.rate = rate;
        }
        let o = Session::start(cfg).unwrap().finished(FINISH);
        assert_eq!(
            first_difference(&o.records(), &reference),
            None,
            "waking before each state, plant rate {rate}"
        );
    }
}

#[test]
fn every_start_order_gives_the_same_bits() {
    let scenario = hover_fault(3.0);
    let orders = [
        [Role::Plant, Role::Controller, Role::Injector],
        [Role::Plant, Role::Injector, Role::Controller],
        [Role::Controller, Role::Plant, Role::Injector],
        [Role::Controller, Role::Injector, Role::Plant],
        [Role::Injector, Role::Plant, Role::Controller],
        [Role::Injector, Role::Controller, Role::Plant],
    ];
    for a in Algorithm::LAWS {
        let reference = in_process(&design(), &scenario, a, &SwapSchedule::none()).unwrap();
        for order in orders {
            let label = format!("order-{a}-{}", order.map(|r| &r.name()[..1]).concat());
            let mut cfg = config(&label, a, scenario.clone());
            cfg.order = order;
            let o = Session::start(cfg).unwrap().finished(FINISH);
            assert_eq!(
                first_difference(&o.records(), &reference),
                None,
                "{a}, start order {order:?}"
            );
            // Each process said what it waited for.
            assert!(o.output("plant").contains("running 3000 ticks"));
        }
    }
}

#[test]
fn scheduled_swaps_match_the_runner_swaps() {
    let scenario = Scenario::intermittent(2, 0.5, 1.0, 3.0, 6.0).unwrap();
    let p = partner();
    // Given unsorted, as a user may type them (`--swap 4:lqri --swap 2:lqr`).
    let swaps = SwapSchedule::from_ticks(&[(4000, Algorithm::Lqri), (2000, p)]).unwrap();
    let mut cfg = config("sched-swap", Algorithm::Lqri, scenario.clone());
    cfg.controller.swap = swaps.swaps().to_vec();
    let o = Session::start(cfg).unwrap().finished(FINISH);
    let reference = in_process(&design(), &scenario, Algorithm::Lqri, &swaps).unwrap();
    assert_eq!(first_difference(&o.records(), &reference), None);
    let switches = o
        .output("controller")
        .lines()
        .filter(|l| l.contains("switched"))
        .count();
    assert_eq!(switches, 2, "{}", o.output("controller"));
    let from_log: Vec<(u64, Algorithm)> = quad_cosim::log_events(&o.records())
        .into_iter()
        .filter_map(|e| match e {
            quad_cosim::LogEvent::Switch { tick, to, .. } => Some((tick, to)),
            _ => None,
        })
        .collect();
    assert_eq!(from_log, vec![(2000, p), (4000, Algorithm::Lqri)]);
}

fn max_displacement(o: &Outcome, from_tick: u64) -> f64 {
    o.rows
        .iter()
        .filter(|r| r.tick >= from_tick)
        .map(|r| {
            let x = &r.x;
            let e = &r.reference;
            (x[ix::X] - e[0])
                .abs()
                .max((x[ix::Y] - e[1]).abs())
                .max((x[ix::Z] - e[2]).abs())
        })
        .fold(0.0, f64::max)
}

/// The session of `cfg` paced at real time (`plant --rate 1`), once its controller answers.
fn paced(mut cfg: CosimConfig) -> Session {
    cfg.plant.rate = 1.0;
    let s = Session::start(cfg).unwrap();
    assert!(
        s.wait_output(Role::Controller, Duration::from_secs(30), |o| o
            .contains("answering plant"))
    );
    s
}

/// Live `controller select` lqri -> partner -> lqri on a paced lockstep run.
fn live_swap(label: &str, scenario: Scenario) -> (Outcome, Vec<String>) {
    let s = paced(config(label, Algorithm::Lqri, scenario));
    let domain = s.cfg.domain.clone();
    std::thread::sleep(Duration::from_millis(700));
    let mut answers = Vec::new();
    for a in [partner(), Algorithm::Lqri] {
        let (status, out) = s.tool(SelectArgs::new(&domain, a)).unwrap();
        assert!(status.success(), "{out}");
        assert!(
            out.contains("switched") && out.contains(&format!("-> {a}")),
            "{out}"
        );
        answers.push(out.trim().to_string());
        std::thread::sleep(Duration::from_millis(700));
    }
    let o = s.finished(FINISH);
    (o, answers)
}

#[test]
fn live_swap_at_hover_moves_the_vehicle_less_than_a_centimetre() {
    let (o, answers) = live_swap("swap-hover", hover(4.0));
    let switches: Vec<&str> = o
        .output("controller")
        .lines()
        .filter(|l| l.contains("switched"))
        .collect();
    assert_eq!(switches.len(), 2, "{}", o.output("controller"));
    let d = max_displacement(&o, 0);
    eprintln!("live swap at hover: {answers:?}; max displacement {d:.3e} m");
    assert!(d < 0.01, "moved {d} m");
    // The log shows which algorithm answered each tick.
    let p = partner();
    assert!(o.rows.iter().any(|r| r.algorithm == Some(p)));
    assert_eq!(o.rows.last().unwrap().algorithm, Some(Algorithm::Lqri));
}

#[test]
fn live_swap_during_the_manoeuvre_stays_bounded() {
    // Section 5.2: rotor 2 at 0.5 for 1 <= t < 3 s during the step.
    let scenario = Scenario::intermittent(2, 0.5, 1.0, 3.0, 4.0).unwrap();
    let (o, answers) = live_swap("swap-52", scenario.clone());
    // Bounded (the verdict's limits: finite, position error < 10 m, tilt < 1.2 rad)...
    let v = quad_engine::sim::metrics::verdict(
        &o.records(),
        &quad_engine::sim::metrics::StabilityCriteria::default(),
    );
    assert!(
        !matches!(
            v,
            quad_engine::sim::metrics::Verdict::NonFinite { .. }
                | quad_engine::sim::metrics::Verdict::Diverged { .. }
        ),
        "{v:?}"
    );
    // ... and compared with the same manoeuvre without the swaps.
    let plain = in_process(&design(), &scenario, Algorithm::Lqri, &SwapSchedule::none()).unwrap();
    let worst = o
        .rows
        .iter()
        .zip(&plain)
        .map(|(a, b)| {
            (0..3)
                .map(|i| (a.x[ix::X + i] - b.x[ix::X + i]).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    eprintln!(
        "live swap during 5.2: {answers:?}; verdict {v:?}; largest position difference from the run without swaps {worst:.4} m"
    );
}

#[test]
fn live_fault_and_reference_take_effect_at_a_tick_and_late_joiners_learn_them() {
    let s = paced(config("live-fault", Algorithm::Lqri, hover(4.0)));
    let domain = s.cfg.domain.clone();
    let (status, out) = s
        .tool(InjectorArgs::new(&domain, InjectorCommand::set(2, 0.5)))
        .unwrap();
    assert!(status.success(), "{out}");
    let tick: u64 = out
        .split("from tick ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no tick in: {out}"));
    // A process that joins later learns the fault state.
    let (status, st) = s
        .tool(InjectorArgs::new(&domain, InjectorCommand::status(2.0)))
        .unwrap();
    assert!(status.success() && st.contains("rotor 2 delta 0.5"), "{st}");
    let (status, rf) = s
        .tool(InjectorArgs::new(
            &domain,
            InjectorCommand::reference([0.0, 0.0, -0.5, 0.0]),
        ))
        .unwrap();
    assert!(status.success(), "{rf}");
    let o = s.finished(FINISH);
    assert!(
        o.output("plant")
            .contains(&format!("fault took effect at tick {tick} ")),
        "{}",
        o.output("plant")
    );
    for r in &o.rows {
        let expected = if r.tick >= tick { 0.5 } else { 1.0 };
        assert_eq!(r.delta[1], expected, "tick {}", r.tick);
    }
    assert_eq!(o.rows.last().unwrap().reference[2], -0.5);
}

#[test]
fn sigterm_and_sigint_shut_down_cleanly_and_release_the_services() {
    let mut s = paced(config("shutdown", Algorithm::Lqri, hover(600.0)));
    let domain = s.cfg.domain.clone();
    // The services are visible to iceoryx2's own listing (what `iox2 service list` shows).
    let listed = quad_wire::ipc::list_services(&domain);
    for name in quad_wire::ipc::ServiceNames::new(&domain).all() {
        assert!(listed.contains(&name), "{name} not in {listed:?}");
    }
    std::thread::sleep(Duration::from_millis(300));
    s.terminate(Role::Plant);
    let o = s.finished(Duration::from_secs(30));
    let plant = o.output("plant");
    assert!(plant.contains("plant: stopped after"), "{plant}");
    let ticks: usize = plant
        .split("stopped after ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|t| t.parse().ok())
        .unwrap();
    assert_eq!(o.rows.len(), ticks, "every tick logged and flushed");
    assert!(o.output("controller").contains("run ended"));
    assert!(o.output("fault-injector").contains("run ended"));
    assert!(quad_wire::ipc::list_services(&domain).is_empty());
}

#[test]
fn sigint_stops_a_waiting_controller() {
    let bins = Binaries::next_to_current_exe().unwrap();
    let domain = unique_domain("sigint");
    let mut guard = Children::default();
    let args = RunArgs::new(&domain, Algorithm::Lqri).to_args();
    let child = guard
        .start(
            "controller",
            &bins.path(Role::Controller),
            &args,
            Output::Piped,
        )
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    guard.signal("controller", libc::SIGINT);
    let mut text = String::new();
    std::io::Read::read_to_string(&mut stdout, &mut text).unwrap();
    let status = guard.get_mut("controller").unwrap().wait().unwrap();
    assert!(status.success(), "{text}");
    assert!(text.contains("waiting for a plant on domain"), "{text}");
    assert!(text.contains("SIGINT"), "{text}");
    assert!(quad_wire::ipc::list_services(&domain).is_empty());
}

#[test]
fn bad_input_gets_a_one_line_error() {
    let bins = Binaries::next_to_current_exe().unwrap();
    let dir = std::env::temp_dir().join(unique_domain("bad-scenario"));
    std::fs::write(
        &dir,
        "duration = 5.0\n[[fault]]\nat = 1.0\nrotor = 1\ndelta = 1.5\n",
    )
    .unwrap();
    let scenario_file = dir.display().to_string();
    let cases: Vec<(Role, Vec<&str>, &str)> = vec![
        (
            Role::Plant,
            vec!["--domain", "a/b", "--clock", "lockstep"],
            "domain",
        ),
        (Role::Plant, vec!["--clock", "sometimes"], "sometimes"),
        // A usage error names what was missing, not only "were not provided:".
        (Role::Plant, vec![], "not provided: --clock <CLOCK>"),
        (
            Role::Plant,
            vec!["--fifo", "100", "--clock", "realtime"],
            "1-99",
        ),
        (
            Role::Plant,
            vec!["--cpu", "4095", "--clock", "realtime"],
            "--cpu 4095",
        ),
        (
            Role::Injector,
            vec!["set", "--rotor", "1", "--delta", "1.5"],
            "delta",
        ),
        (
            Role::Injector,
            vec!["set", "--rotor", "9", "--delta", "0.5"],
            "rotor",
        ),
        (
            Role::Injector,
            vec!["hover-fault", "--delta", "NaN"],
            "delta",
        ),
        (
            Role::Injector,
            vec!["scenario", &scenario_file],
            "line 5, field `delta`",
        ),
        (
            Role::Injector,
            vec!["scenario", "/nonexistent.toml"],
            "cannot read",
        ),
        (
            Role::Controller,
            vec!["select", "pid"],
            "unknown controller",
        ),
        (Role::Controller, vec!["run", "--swap", "abc"], "swap"),
    ];
    for (role, args, needle) in cases {
        let out = std::process::Command::new(bins.path(role))
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{role:?} {args:?} succeeded");
        assert_eq!(err.trim().lines().count(), 1, "{role:?} {args:?}: {err}");
        assert!(err.contains(needle), "{role:?} {args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let _ = std::fs::remove_file(dir);
}

#[test]
fn a_normal_start_prints_no_warnings() {
    let o = Session::start(config("quiet", Algorithm::Lqri, hover(0.5)))
        .unwrap()
        .finished(FINISH);
    for (name, _, out) in &o.processes {
        assert!(
            !out.contains("[W]") && !out.contains("No config file"),
            "{name}: {out}"
        );
        for line in out.lines() {
            assert!(
                line.starts_with(&format!("{name}:")),
                "{name}: stray line {line:?}"
            );
        }
    }
}

#[test]
fn a_killed_plant_is_noticed_by_its_peers() {
    let mut s = paced(config("killed", Algorithm::Lqri, hover(600.0)));
    assert!(s.wait_output(Role::Injector, Duration::from_secs(30), |o| {
        o.contains("running on domain")
    }));
    // SIGKILL: the plant cannot release anything or say goodbye.
    assert!(s.kill("plant"));
    let o = s.finished(Duration::from_secs(60));
    for name in ["controller", "fault-injector"] {
        let p = o.processes.iter().find(|p| p.0 == name).unwrap();
        assert!(
            p.1.is_some_and(|st| st.success()),
            "{name}: {:?} {}",
            p.1,
            p.2
        );
        assert!(p.2.contains("went away"), "{name}: {}", p.2);
    }
}

#[test]
fn a_scenario_file_runs_as_the_in_process_runner_runs_it() {
    // A file as a user writes it (`at` in seconds, events in any order): the session sends the
    // scenario it reads to, written back as the fault injector's file.
    let text = "name = \"file\"\nduration = 3.0\n[[fault]]\nat = 0.5\nrotor = 3\ndelta = 0.6\n[[reference]]\ntick = 1000\nx = 0.5\npsi = 0.1\n[[fault]]\ntick = 2000\nrotor = 3\ndelta = 1.0\n";
    let scenario = quad_engine::scenario::file::parse(text, "file.toml").unwrap();
    let cfg = config("scenario-file", Algorithm::Lqri, scenario.clone());
    let sent = cfg.scenario_path(Role::Injector.name());
    let s = Session::start(cfg).unwrap();
    let file = std::fs::read_to_string(&sent).unwrap();
    assert_eq!(
        quad_engine::scenario::file::parse(&file, "sent").unwrap(),
        scenario
    );
    let o = s.finished(FINISH);
    assert!(
        !sent.exists(),
        "the session removes the scenario file it wrote"
    );
    let reference =
        in_process(&design(), &scenario, Algorithm::Lqri, &SwapSchedule::none()).unwrap();
    assert_eq!(first_difference(&o.records(), &reference), None);
    assert!(
        o.output("plant")
            .contains("reference took effect at tick 1000")
    );
}

#[test]
fn a_lockstep_plant_waits_for_a_replacement_controller() {
    let mut cfg = config("replace", Algorithm::Lqri, Scenario::step(2.0).unwrap());
    cfg.plant.rate = 2.0;
    let domain = cfg.domain.clone();
    let mut s = Session::start(cfg).unwrap();
    assert!(
        s.wait_output(Role::Controller, Duration::from_secs(30), |o| o
            .contains("answering plant"))
    );
    std::thread::sleep(Duration::from_millis(300));
    s.terminate(Role::Controller);
    assert!(s.wait_output(Role::Plant, Duration::from_secs(30), |o| {
        o.contains("waiting for a controller")
    }));
    s.add("controller2", RunArgs::new(&domain, Algorithm::Lqri))
        .unwrap();
    let o = s.finished(FINISH);
    assert_eq!(o.rows.len(), 2000, "every tick ran");
    let second = o.output("controller2");
    assert!(
        second.contains("answering plant") && second.contains("run ended"),
        "{second}"
    );
    assert!(!second.contains("never arrived"), "{second}");
}

/// A random scenario file (faults and references at random ticks) and an unsorted swap list
/// with distinct ticks.
fn random_case(seed: u64, ticks: u64) -> (String, Vec<quad_engine::control::swap::Swap>) {
    let mut rng = Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let mut toml = format!(
        "name = \"random-{seed}\"\nduration = {}\n",
        quad_wire::Tick(ticks).seconds()
    );
    for _ in 0..1 + rng.below(4) {
        let delta = 0.4 + 0.6 * rng.unit();
        toml += &format!(
            "[[fault]]\ntick = {}\nrotor = {}\ndelta = {delta}\n",
            rng.below(ticks),
            1 + rng.below(4)
        );
    }
    for _ in 0..rng.below(3) {
        toml += &format!(
            "[[reference]]\ntick = {}\nx = {}\ny = {}\n",
            rng.below(ticks),
            rng.unit() - 0.5,
            rng.unit() - 0.5
        );
    }
    let mut swaps = Vec::new();
    let mut used = std::collections::HashSet::new();
    for _ in 0..rng.below(4) {
        let tick = rng.below(ticks);
        if used.insert(tick) {
            swaps.push(quad_engine::control::swap::Swap {
                tick,
                algorithm: Algorithm::LAWS[rng.below(3) as usize],
            });
        }
    }
    swaps.sort_by_key(|s| std::cmp::Reverse(s.tick));
    (toml, swaps)
}

#[test]
fn random_cases_are_bit_identical_through_the_three_processes() {
    for seed in 1..=3u64 {
        let (toml, swaps) = random_case(seed, 1500);
        let scenario =
            quad_engine::scenario::file::parse(&toml, &format!("random-{seed}")).unwrap();
        let initial = Algorithm::LAWS[seed as usize % 3];
        let mut cfg = config(&format!("random-{seed}"), initial, scenario.clone());
        cfg.controller.swap = swaps;
        let schedule = cfg.controller.swaps().unwrap();
        let o = Session::start(cfg).unwrap().finished(FINISH);
        let reference = in_process(&design(), &scenario, initial, &schedule).unwrap();
        assert_eq!(
            first_difference(&o.records(), &reference),
            None,
            "seed {seed}: {toml}\nswaps {:?}",
            schedule.swaps()
        );
    }
}
