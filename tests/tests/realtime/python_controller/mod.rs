//! A controller that is not this project's, in another language:
//! `examples/python-lqr-controller/lqr_controller.py`, on iceoryx2's own Python binding, against
//! the real plant and fault injector, each test on its own domain, every process reaped.
//! - its ctypes messages have the Rust types' layout, field by field;
//! - alone in lockstep it flies the run `bench run --controller lqr` flies, to 1e-9;
//! - beside a running `controller run --algorithm l1`, started later with a higher priority, it
//!   takes over at runtime in realtime (1 kHz) and hands back when it is killed, every tick
//!   logged once; a watcher on the command service sees every answer it sends, so the test
//!   bounds how often it is late itself, not only what the plant applied;
//! - started first, before `plant --clock lockstep`, L1 and `fault-injector hover`, it creates
//!   the services with the plant's settings (`wire/protocol.json`): the run is the usual one.
//!
//! These tests need `python3` with `iceoryx2` 0.10 (`python3 -m pip install iceoryx2==0.10.0`):
//! without them they fail, saying so.

use crate::machine;
use fault_injector::args::InjectorCommand;
use integration_tests::{Finished, own};
use plant::args::ClockKind;
use quad_cli::preset::PresetCommand;
use quad_cosim::{Children, Output, Role, Session};
use quad_engine::Vehicle;
use quad_engine::control::swap::SwapSchedule;
use quad_engine::control::{Algorithm, Design};
use quad_engine::plant::core::LogRow;
use quad_engine::scenario::preset::{Params, Preset};
use quad_wire::Tick;
use quad_wire::ipc::{self, Domain};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, mpsc};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

mod evidence;
use evidence::{CommandWatch, quantile_us};

const FINISH: Duration = Duration::from_secs(120);
const WAIT: Duration = Duration::from_secs(30);
const INSTALL: &str = "python3 -m pip install iceoryx2==0.10.0";

/// The example's script.
fn script() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../examples/python-lqr-controller/lqr_controller.py");
    assert!(p.is_file(), "{} is missing", p.display());
    p
}

/// Runs `python3 args...` to completion: (success, stdout, stderr). Fails the test, saying how
/// to install it, when there is no `python3`.
fn python(args: &[&str]) -> (bool, String, String) {
    let out = Command::new("python3")
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run python3 ({e}): install Python 3, then `{INSTALL}`"));
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Fails the test, saying how to install it, unless `python3` imports iceoryx2 0.10.
fn require_iceoryx2() {
    let check = "import importlib.metadata as m, iceoryx2; print(m.version('iceoryx2'))";
    let (ok, version, err) = python(&["-c", check]);
    assert!(
        ok,
        "python3 cannot import the iceoryx2 module: `{INSTALL}`\n{}",
        err.trim()
    );
    assert!(
        version.trim().starts_with("0.10."),
        "python3 has iceoryx2 {}, the plant speaks iceoryx2 0.10: `{INSTALL}`",
        version.trim()
    );
}

#[test]
fn its_ctypes_messages_have_the_rust_layouts() {
    let (ok, out, err) = python(&[&script().display().to_string(), "--print-layout"]);
    assert!(ok, "--print-layout failed: {err}");
    let got: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| {
        panic!("--print-layout printed no JSON ({e}): {out}");
    });
    let python = got.as_object().expect("an object of messages");
    // wire/protocol.json writes the Rust layouts so, [field, type, offset, size] each.
    let rust: serde_json::Value = serde_json::from_str(&ipc::protocol_json()).unwrap();
    for (name, t) in python {
        assert_eq!(t, &rust["messages"][name], "{name} in Python, in Rust");
    }
    let mut names: Vec<&str> = python.keys().map(String::as_str).collect();
    names.sort_unstable();
    assert_eq!(names, ["CommandV1", "ReferenceV1", "StateV1"]);
}

const DIR: &str = "quad-python-controller-tests";
/// An answer published this close to its deadline may lose the race with the plant's decision.
const DEADLINE_RACE_NS: u64 = 50_000;

#[test]
fn alone_in_lockstep_it_flies_the_in_process_lqr_run() {
    require_iceoryx2();
    let _one = crate::one_at_a_time();
    let script = [script().display().to_string()];
    let o = own::fly_alone_in_lockstep("py-lqr", DIR, PathBuf::from("python3"), &script);
    assert!(
        o.output("controller")
            .contains("the run ended at tick 4000; answered 4000 states from tick 0"),
        "{}",
        o.output("controller")
    );
}

#[test]
fn started_later_with_a_higher_priority_it_takes_over_and_hands_back_when_killed() {
    require_iceoryx2();
    let _one = crate::one_at_a_time();
    for attempt in 1..=own::TAKEOVER_ATTEMPTS {
        if take_over_and_hand_back(attempt) {
            return;
        }
    }
    panic!("the machine spoiled all {} runs", own::TAKEOVER_ATTEMPTS);
}

/// One run of [`started_later_with_a_higher_priority_it_takes_over_and_hands_back_when_killed`]:
/// false where the example never took over in a run the machine spoiled
/// ([`machine::MachineStalls::spoiled`]), which is run again.
fn take_over_and_hand_back(attempt: usize) -> bool {
    let cfg = own::takeover_config("py-takeover", DIR);
    let timeout_ns = Tick(cfg.plant.command_timeout).nanos();
    let design = own::design_file(&cfg);
    let domain = cfg.domain.clone();
    let out_path = cfg.output_path("python");
    let machine = machine::Watch::start();
    let s = Session::start(cfg).unwrap();
    assert!(s.wait_output(Role::Plant, WAIT, |o| o.contains("running")));
    let watch = CommandWatch::start(&domain);
    std::thread::sleep(Duration::from_millis(1000));
    let own = start_example(&design, &domain, &out_path);
    let own_id = u64::from(own.pid(EXAMPLE).unwrap());
    let applied = format!("applied command from controller {own_id}");
    if !s.wait_output(Role::Plant, WAIT, |o| o.contains(&applied)) {
        drop(own);
        let said = std::fs::read_to_string(&out_path).unwrap_or_default();
        let o = s.finished(FINISH);
        let _ = watch.finish();
        let _ = (std::fs::remove_file(design), std::fs::remove_file(out_path));
        machine.stop().assert_spoiled_takeover(&o, attempt, &said);
        return false;
    }
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_millis(1000) {
        std::thread::sleep(Duration::from_millis(10));
    }
    drop(own);
    let o = s.finished(FINISH);
    let machine = machine.stop();
    let commands = watch.finish();
    let _ = std::fs::remove_file(design);
    let _ = std::fs::remove_file(out_path);
    let machines = |r: &LogRow| machine.caused_failsafe(r, timeout_ns);
    let own::Turn {
        l1, first, last, ..
    } = own::assert_took_over_and_handed_back(&o, own_id, &machines);
    let window = &o.rows[first..=last];
    // The example's own answers (the watcher's): one to every tick from its first answer on,
    // each in time when published before the tick's deadline, the start of the next tick.
    let mut answers = std::collections::BTreeMap::new();
    for &(id, tick, publish_ns) in &commands {
        if id == own_id {
            assert!(
                answers.insert(tick, publish_ns).is_none(),
                "two answers to tick {tick}"
            );
        }
    }
    let (&from, &to) = (
        answers.keys().next().expect("it answered"),
        answers.keys().next_back().expect("it answered"),
    );
    assert!(
        from <= first as u64
            && Some(to) >= o.rows[last].command_tick
            && answers.len() as u64 == to - from + 1,
        "it answered {} of the ticks {from}..={to}",
        answers.len()
    );
    let deadline = |tick: u64| o.rows[tick as usize].tick_deadline_ns + quad_wire::TICK_PERIOD_NS;
    // Late, or published so close to the deadline that the plant, deciding at the deadline,
    // may not have seen it yet (the last 50 us: a race no controller should count on).
    let late = |tick: u64| {
        answers
            .get(&tick)
            .is_none_or(|&p| p + DEADLINE_RACE_NS >= deadline(tick))
    };
    let late_ticks = (first as u64..=last as u64).filter(|&k| late(k)).count();
    // L1 (the settled standby) holds a tick of its turn only where the plant's own record of
    // the answers (its answer table) says why: the example failed there, waited for (absent,
    // late), or had not re-earned its turn (a streak, or not present after it was reported
    // gone). No tick is tolerated unexplained.
    let why = own::explain_turn(&o, own_id, first, last);
    // What the example's stamps alone cannot tell: ticks it stamped in time that the plant,
    // waiting for it until the deadline, had not received (absent in its record).
    let stamped_in_time_absent = (first..=last)
        .filter(|&i| o.rows[i].controller_id == Some(l1) && !late(i as u64))
        .filter(|&i| {
            o.answers
                .iter()
                .any(|a| a.tick == i as u64 && a.controller == Some(own_id) && a.answer == "absent")
        })
        .count();
    eprintln!(
        "python controller: L1's ticks in its turn, by the plant's record: {why:?}; \
         {stamped_in_time_absent} of them stamped in time by the example but not received"
    );
    let lost = (first..=last)
        .filter(|&i| {
            o.rows[i].controller_id == Some(l1) && o.rows[i - 1].controller_id == Some(own_id)
        })
        .collect::<Vec<_>>();
    let standby = window
        .iter()
        .filter(|r| r.controller_id == Some(l1))
        .count();
    let mut answer_ns: Vec<u64> = (first as u64..=last as u64)
        .filter_map(|k| {
            Some(
                answers
                    .get(&k)?
                    .saturating_sub(o.rows[k as usize].state_publish_ns),
            )
        })
        .collect();
    let mut l1_answer_ns: Vec<u64> = commands
        .iter()
        .filter(|c| c.0 == l1 && (first as u64..=last as u64).contains(&c.1))
        .map(|c| c.2.saturating_sub(o.rows[c.1 as usize].state_publish_ns))
        .collect();
    // The figures a note quotes (seen with --nocapture), asserted below.
    eprintln!(
        "python controller: its turn ticks {first}..={last} ({}), {late_ticks} answered late, \
         {} times it lost the turn, {standby} ticks applied L1; answer time (state published to \
         command published) p50 {:.1} us, p99 {:.1} us, max {:.1} us; L1's p50 {:.1} us",
        window.len(),
        lost.len(),
        quantile_us(&mut answer_ns, 0.5),
        quantile_us(&mut answer_ns, 0.99),
        quantile_us(&mut answer_ns, 1.0),
        quantile_us(&mut l1_answer_ns, 0.5)
    );
    true
}

/// The example's name among its supervisor's children.
const EXAMPLE: &str = "python-example";

/// Starts the example with priority 200 on `domain`, its output into `out`, under
/// [`EXAMPLE`].
fn start_example(design: &Path, domain: &str, out: &Path) -> Children {
    let mut args = vec![script().display().to_string()];
    let design = design.display().to_string();
    args.extend(["--design", &design, "--domain", domain, "--priority", "200"].map(String::from));
    let mut example = Children::default();
    let output = Output::File(out.to_path_buf());
    example
        .start(EXAMPLE, Path::new("python3"), &args, output)
        .expect("python3 starts");
    example
}

/// Whether the example has exited, and how.
fn exit_of(example: &mut Children) -> Option<std::process::ExitStatus> {
    let child = example.get_mut(EXAMPLE).expect("the example was started");
    child.try_wait().expect("waiting on the example")
}

/// What a new user starts after the example: `fault-injector hover --duration 4`.
fn hover_command() -> PresetCommand {
    let params = Params {
        duration: 4.0,
        ..Params::DEFAULT
    };
    PresetCommand {
        preset: Preset::Hover,
        params,
    }
}

/// The scenario `fault-injector` sends for [`hover_command`].
fn hover() -> quad_engine::scenario::Scenario {
    let c = hover_command();
    c.preset.scenario(&c.params).unwrap()
}

#[test]
fn started_before_the_plant_it_flies_as_if_the_plant_had_come_first() {
    require_iceoryx2();
    let _one = crate::one_at_a_time();
    // The example (priority 200) creates every service it uses; then `plant --clock
    // lockstep`, `controller run --algorithm l1` (priority 100) and `fault-injector hover`.
    let injector = InjectorCommand::Preset(hover_command());
    let cfg = own::config(
        "py-first",
        DIR,
        ClockKind::Lockstep,
        Algorithm::L1,
        injector,
    );
    let (design, out_path) = (own::design_file(&cfg), cfg.output_path("python-first"));
    let mut example = start_example(&design, &cfg.domain, &out_path);
    let said = || std::fs::read_to_string(&out_path).unwrap_or_default();
    let t0 = Instant::now();
    while !said().contains("waiting for the plant") {
        let running = exit_of(&mut example).is_none();
        assert!(
            running && t0.elapsed() < WAIT,
            "the example is not ready: {}",
            said()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let o = Session::start(cfg).unwrap().finish(FINISH).unwrap();
    let t0 = Instant::now();
    while exit_of(&mut example).is_none() && t0.elapsed() < WAIT {
        std::thread::sleep(Duration::from_millis(10));
    }
    let (status, said) = (exit_of(&mut example), said());
    let _ = (
        std::fs::remove_file(design),
        std::fs::remove_file(&out_path),
    );
    if let Some(f) = o.failure() {
        panic!("{f}\nthe example: {said}");
    }
    assert!(status.is_some_and(|s| s.success()), "{status:?}: {said}");
    let join_tick =
        assert_flew_as_if_the_plant_had_come_first(&o, u64::from(example.pid(EXAMPLE).unwrap()));
    assert_answered_every_state_it_read(&said, hover().duration_ticks, join_tick);
}

/// The example's last line: it answered every state it read, and the states it never read
/// all precede `join_tick`, the tick it joined at: from then on the plant waited for it. It
/// never read the states before its first one (`from tick F`: published while its first
/// wake-up was still on its way, 64 of them queued and the older ones overwritten) and those
/// in gaps after it (overwritten in its queue while it was slower than L1 alone, which paces
/// a lockstep run until the example has caught up).
fn assert_answered_every_state_it_read(said: &str, ticks: u64, join_tick: u64) {
    let ended = format!("the run ended at tick {ticks}; answered ");
    let line = said
        .split(&ended)
        .nth(1)
        .and_then(|rest| rest.lines().next())
        .unwrap_or_else(|| panic!("the example did not see the run end at tick {ticks}: {said}"));
    let number_after = |word: &str| -> Option<u64> {
        let rest = line.split(word).nth(1)?;
        rest.trim_start()
            .split([' ', ',', ';'])
            .next()?
            .parse()
            .ok()
    };
    let answered: u64 = line
        .split(' ')
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    let first = number_after("states from tick")
        .unwrap_or_else(|| panic!("the example did not name its first tick: {said}"));
    let (gaps, last_in_gap) = match number_after("; ") {
        Some(n) => (n, number_after("the last of tick")),
        None => (0, None),
    };
    let last_unread = last_in_gap.or(first.checked_sub(1));
    assert!(
        first + answered + gaps == ticks && last_unread.is_none_or(|t| t < join_tick),
        "answered {answered} from tick {first}, {gaps} never read after it, the last unread \
         of tick {last_unread:?}, of {ticks} states; it joined at tick {join_tick}: {said}"
    );
}

#[test]
fn the_states_it_never_read_are_those_before_its_first_and_those_in_gaps() {
    // A CI run's line: 64 states queued at its first read, ticks 0-6 overwritten before it.
    let said = |first: u64| {
        format!(
            "python-lqr-controller: the run ended at tick 4000; answered 3838 states from tick \
             {first}; 155 states overwritten before it read them, the last of tick 290\n"
        )
    };
    assert_answered_every_state_it_read(&said(7), 4000, 374);
    for (said, join_tick) in [(said(8), 374), (said(7), 290)] {
        let check = std::panic::catch_unwind(|| {
            assert_answered_every_state_it_read(&said, 4000, join_tick)
        });
        assert!(check.is_err(), "{said} passed with join tick {join_tick}");
    }
}

/// The lockstep run of [`hover`] with the example (priority 200) and L1 (100) on the
/// domain, as it flies with the plant started first: every tick logged once and in order, no
/// failsafe; the example applied from tick 0, or else L1 until the example has answered
/// `--takeover-ticks` ticks in a row (plant arbiter.rs) from the first tick it answered in
/// time, and the example from then to the end; and the trajectory of the in-process run of the
/// same laws: LQR throughout, or L1 swapped to LQR at the tick the example took over, every
/// tick within 1e-9 in state and command.
///
/// The tick the example joins at is the plant's to say (its notice "answering from tick J"):
/// a lockstep plant waits for the controllers that answer, so while the example (Python, its
/// first wake-ups slow) has not yet answered a tick in time, L1 alone paces the run, tens of
/// microseconds a tick, and the example's first answers are to ticks already decided.
/// Returns that tick.
fn assert_flew_as_if_the_plant_had_come_first(
    o: &quad_cosim::session::Outcome,
    own_id: u64,
) -> u64 {
    let scenario = hover();
    let mut runs: Vec<(Option<u64>, usize)> = Vec::new();
    for r in &o.rows {
        match runs.last_mut() {
            Some((id, n)) if *id == r.controller_id => *n += 1,
            _ => runs.push((r.controller_id, 1)),
        }
    }
    let plant = o.output("plant");
    let joined = format!("plant: controller {own_id} (priority 200) answering from tick ");
    let join_tick: u64 = plant
        .split(&joined)
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next()?.parse().ok())
        .unwrap_or_else(|| panic!("the plant never saw the example answer:\n{plant}"));
    // One simulated second of L1 alone is far more than the example's first wake-ups take.
    assert!(
        join_tick < 1000,
        "the example joined at tick {join_tick}:\n{plant}"
    );
    assert_eq!(o.rows.len() as u64, scenario.duration_ticks, "{runs:?}");
    assert!(o.rows.iter().enumerate().all(|(i, r)| r.tick == i as u64));
    assert!(o.rows.iter().all(|r| !r.failsafe && !r.miss), "{runs:?}");
    let takeover = o
        .rows
        .iter()
        .position(|r| r.controller_id == Some(own_id))
        .expect("the example's commands were never applied");
    let streak = quad_engine::plant::arbiter::DEFAULT_TAKEOVER_TICKS;
    assert!(
        o.rows[takeover..]
            .iter()
            .all(|r| r.controller_id == Some(own_id))
            && o.rows[..takeover]
                .iter()
                .all(|r| r.algorithm == Some(Algorithm::L1)
                    && r.controller_id == o.rows[0].controller_id)
            && (takeover == 0 || takeover as u64 <= join_tick + streak + 2),
        "the example joined at tick {join_tick} and took over at tick {takeover}, not from the \
         start or after its {streak}-tick streak: {runs:?}\n{plant}"
    );
    let (initial, swaps) = match takeover {
        0 => (Algorithm::Lqr, SwapSchedule::none()),
        k => (
            Algorithm::L1,
            SwapSchedule::from_ticks(&[(k as u64, Algorithm::Lqr)]).unwrap(),
        ),
    };
    let d = Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap();
    let want = quad_cosim::in_process(&d, &scenario, initial, &swaps).unwrap();
    // The in-process run flies the project's LQR where the example flew its own LQR law,
    // which it reports as the outside law.
    let reported = |a| match a {
        Algorithm::Lqr => Algorithm::Own,
        a => a,
    };
    for (g, w) in o.records().iter().zip(&want) {
        let (dx, du) = ((g.x - w.x).amax(), (g.u - w.u).amax());
        assert!(
            dx <= 1e-9 && du <= 1e-9 && g.controller == reported(w.controller),
            "tick {}: |dx| {dx:e}, |du| {du:e}, {:?} against {:?} in-process (took over at {takeover})",
            g.tick,
            g.controller,
            w.controller
        );
    }
    join_tick
}
