//! A misbehaving client on the domain cannot take the loop away from the active controller:
//! with the real binaries and a realtime plant, each run beside a client that misbehaves keeps
//! the same run's baseline without it ([`within_baseline`]: deadline misses at most twice the
//! baseline's and 20, no failsafe tick, the same peak distance from the reference). What is
//! compared is the loop's own: a miss or a failsafe tick in a stall of the machine (a stall of
//! a canary of [`crate::machine`] that the host caused: the whole VM stopped, or the host took
//! a CPU) is the machine's, in either run, and a run with a failsafe tick of the machine's is
//! not compared by its distance. Every client runs on the other CPU than the loop's
//! ([`BESIDE`]), beside the loop and not only while it sleeps: any client keeping that CPU busy
//! (a plain spin loop too) makes this VM's host take the loop's CPU away now and then, which
//! the machine's stalls account for. Each test has its own domain; every process is reaped
//! when its session is dropped; the client runs as a thread of the test, stopped before the
//! end.

use crate::machine::{self, MachineStalls};
use controller::args::RunArgs;
use iceoryx2::prelude::ZeroCopySend;
use integration_tests::{Finished, own};
use plant::args::ClockKind;
use quad_cosim::{Binaries, Children, CosimConfig, Outcome, Output, Role, Session, unique_domain};
use quad_engine::control::Algorithm;
use quad_engine::plant::core::LogRow;
use quad_engine::scenario::Scenario;
use quad_engine::state::ix;
use quad_wire::ipc::{self, CommandV1, Domain};
use quad_wire::{Algorithm as Code, TICK_PERIOD_NS, Tick};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

const FINISH: Duration = Duration::from_secs(120);
/// Where a client runs beside the loop: the other CPU than the loop's.
const BESIDE: usize = 1 - machine::LOOP_CPU;
const WAIT: Duration = Duration::from_secs(30);
/// The rotor-1 fault of section 5.1 at delta 0.6 from 1 s, 6 s in all: L1 adapts all along.
fn fault() -> Scenario {
    Scenario::hover_fault(1, 0.6, 1.0, 6.0).unwrap()
}

fn config(label: &str) -> CosimConfig {
    let bins = Binaries::next_to_current_exe().expect("binaries built by cargo test");
    let mut cfg = CosimConfig::new(bins, &unique_domain(label), Algorithm::L1, fault());
    // The recommended realtime settings (README, "Timing"): plant FIFO 80, controller FIFO 79,
    // both on CPU 1; the client runs at normal priority, on CPU 0 or 1.
    cfg.plant.clock = ClockKind::Realtime;
    own::realtime_plant(&mut cfg.plant);
    let c = &mut cfg.controller;
    (c.priority, c.fifo, c.cpu) = (100, Some(79), Some(machine::LOOP_CPU));
    cfg.stagger = Duration::from_millis(100);
    cfg.dir = std::env::temp_dir().join("quad-isolation-tests");
    cfg
}

/// What a run is judged on: misses, failsafe ticks, the largest distance from the reference.
struct Figures {
    misses: usize,
    /// Of `misses`, those in a stall of the machine.
    machine_misses: usize,
    failsafe: usize,
    /// Of `failsafe`, those in a stall of the machine.
    machine_failsafe: usize,
    distance: f64,
    /// Ticks that applied another law than the session's L1 (a client drove them).
    other_law: usize,
    /// The machine's stalls over the run, in words ([`MachineStalls`]).
    machine: String,
}

impl Figures {
    fn own_misses(&self) -> usize {
        self.misses - self.machine_misses
    }
}

impl std::fmt::Display for Figures {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} misses ({} the machine's), {} failsafe ticks ({} the machine's), peak distance \
             {:.4} m, {} ticks of another law; {}",
            self.misses,
            self.machine_misses,
            self.failsafe,
            self.machine_failsafe,
            self.distance,
            self.other_law,
            self.machine
        )
    }
}

/// The figures of `o`; a failsafe tick follows `timeout_ns` without an answer, so a stall of
/// the machine anywhere in it makes it the machine's.
fn figures(o: &Outcome, m: &MachineStalls, timeout_ns: u64) -> Figures {
    assert_eq!(o.rows.len(), 6000, "every tick logged once");
    let distance = o
        .rows
        .iter()
        .map(|r| {
            let e = |i, j| r.x[i] - r.reference[j];
            (e(ix::X, 0).powi(2) + e(ix::Y, 1).powi(2) + e(ix::Z, 2).powi(2)).sqrt()
        })
        .fold(0.0, f64::max);
    let count = |f: &dyn Fn(&LogRow) -> bool| o.rows.iter().filter(|r| f(r)).count();
    Figures {
        misses: o.misses(),
        machine_misses: count(&|r| r.miss && m.covers(r.tick_deadline_ns, TICK_PERIOD_NS)),
        failsafe: count(&|r| r.failsafe),
        machine_failsafe: count(&|r| m.caused_failsafe(r, timeout_ns)),
        distance,
        other_law: o
            .rows
            .iter()
            .filter(|r| r.algorithm.is_some_and(|a| a != Algorithm::L1))
            .count(),
        machine: m.to_string(),
    }
}

/// A misbehaving client: its body (given the domain and a stop flag), and the CPU it runs on.
type Client = (fn(&str, &AtomicBool), usize);

/// Runs the fault scenario, with `client` running on the domain from the plant's start until
/// 1 s before the end, and returns its figures.
fn run_with(label: &str, client: Option<Client>, writer_cpu: Option<usize>) -> Figures {
    let cfg = config(label);
    let domain = cfg.domain.clone();
    let timeout_ns = Tick(cfg.plant.command_timeout).nanos();
    let watch = machine::Watch::start();
    let s = Session::start(cfg).unwrap();
    assert!(s.wait_output(Role::Plant, WAIT, |o| o.contains("running")));
    if let Some(cpu) = writer_cpu {
        move_thread(s.pid("plant").expect("the plant runs"), "plant-log", cpu);
    }
    let stop = Arc::new(AtomicBool::new(false));
    let thread = client.map(|(f, cpu)| {
        let (d, stop) = (domain.clone(), stop.clone());
        std::thread::spawn(move || {
            ipc::rt::set_affinity(cpu).expect("the client's CPU");
            f(&d, &stop)
        })
    });
    std::thread::sleep(Duration::from_millis(4500));
    stop.store(true, Ordering::Relaxed);
    if let Some(t) = thread {
        t.join().unwrap();
    }
    let o = s.finished(FINISH);
    figures(&o, &watch.stop(), timeout_ns)
}

/// Whether a run beside a client kept the baseline of the same run without it: the loop's own
/// misses at most twice the baseline's and 20, no failsafe tick of the loop's own, the peak
/// distance from the reference within 5 % of the baseline's (where neither run had a failsafe
/// tick of the machine's, which flies another trajectory), and no tick driven by another law
/// than L1 (the clients answer as `lqr`).
fn within_baseline(with: &Figures, base: &Figures) -> bool {
    let machine_failsafe = with.machine_failsafe + base.machine_failsafe > 0;
    with.own_misses() <= 2 * base.own_misses() + 20
        && with.failsafe == with.machine_failsafe
        && (machine_failsafe || with.distance <= 1.05 * base.distance)
        && with.other_law == 0
}

/// The run without the client, then with it: within the baseline. This VM stalls now and
/// then for tens of ms (README, "Timing"), which can spoil a pair of runs (on the AMD EPYC
/// machine a baseline alone has had 389-758 misses and failsafe ticks in a CI run): up to
/// three pairs are run, and all must fail for the test to fail (each defect this guards
/// against failed every pair). Each pair's figures are printed.
fn assert_isolated(label: &str, client: fn(&str, &AtomicBool), cpu: usize) {
    assert_isolated_with(label, client, cpu, None)
}

/// Moves the thread named `name` of process `pid` to `cpu`.
fn move_thread(pid: u32, name: &str, cpu: usize) {
    let tasks = std::fs::read_dir(format!("/proc/{pid}/task")).expect("the plant's threads");
    let tid = tasks
        .flatten()
        .find(|t| std::fs::read_to_string(t.path().join("comm")).is_ok_and(|c| c.trim() == name))
        .and_then(|t| t.file_name().to_str()?.parse::<libc::pid_t>().ok())
        .unwrap_or_else(|| panic!("the plant has no thread {name}"));
    if let Err(e) = ipc::rt::set_thread_affinity(tid, cpu) {
        panic!("moving thread {tid} ({name}): {e}");
    }
}

/// [`assert_isolated`], with the plant's log writer moved to `writer_cpu` (in both runs).
fn assert_isolated_with(
    label: &str,
    client: fn(&str, &AtomicBool),
    cpu: usize,
    writer_cpu: Option<usize>,
) {
    let _turn = crate::one_at_a_time();
    let mut tries = Vec::new();
    for attempt in 1..=3 {
        let base = run_with(&format!("{label}-base-{attempt}"), None, writer_cpu);
        let with = run_with(
            &format!("{label}-{attempt}"),
            Some((client, cpu)),
            writer_cpu,
        );
        println!("{label}, pair {attempt}: with the client {with}; without it {base}");
        if within_baseline(&with, &base) {
            return;
        }
        tries.push(format!("with the client {with}; without it {base}"));
    }
    panic!("{label}: {}", tries.join("; then "));
}

/// Publishes stale commands (for tick 0, valid hover voltages, priority 50, below the active
/// controller's 100) on the command service as fast as it can, each with a command-ready
/// notification.
fn stale_command_flood(domain: &str, stop: &AtomicBool) {
    let d = Domain::join_quietly(domain, "flooder").unwrap();
    let publisher = ipc::publisher(&d.command_service().unwrap(), "flood publisher").unwrap();
    let ready = ipc::notifier(&d.command_ready_service().unwrap()).unwrap();
    let c = CommandV1 {
        publish_ns: ipc::monotonic_ns(),
        ..CommandV1::unstamped(
            0,
            [52.5; 4],
            u64::from(std::process::id()),
            Code::Lqr.code(),
            50,
        )
    };
    let t0 = Instant::now();
    while !stop.load(Ordering::Relaxed) && t0.elapsed() < Duration::from_secs(10) {
        let _ = publisher.send_copy(c);
        let _ = ready.notify();
    }
}

/// Notifies the plant's and the controllers' wake-up events as fast as it can, sending nothing.
fn wake_up_flood(domain: &str, stop: &AtomicBool) {
    let d = Domain::join_quietly(domain, "flooder").unwrap();
    let command_ready = ipc::notifier(&d.command_ready_service().unwrap()).unwrap();
    let state_ready = ipc::notifier(&d.state_ready_service().unwrap()).unwrap();
    let t0 = Instant::now();
    while !stop.load(Ordering::Relaxed) && t0.elapsed() < Duration::from_secs(10) {
        let _ = command_ready.notify();
        let _ = state_ready.notify();
    }
}

/// A controller of priority 200 that answers every state 1.5 ms after it was published: each
/// answer comes during the next tick, after its own tick's deadline, so it never proves itself
/// (`quad_engine::plant::arbiter`) and never drives; the plant reads its late answers beside
/// the active controller's.
fn late_answers(domain: &str, stop: &AtomicBool) {
    let d = Domain::join_quietly(domain, "late").unwrap();
    let state = ipc::subscriber(&d.state_service().unwrap(), "late subscriber").unwrap();
    let publisher = ipc::publisher(&d.command_service().unwrap(), "late publisher").unwrap();
    let ready = ipc::notifier(&d.command_ready_service().unwrap()).unwrap();
    let id = u64::from(std::process::id());
    let mut answered = 0u64;
    while !stop.load(Ordering::Relaxed) {
        let Ok(Some(s)) = state.receive() else {
            std::thread::sleep(Duration::from_micros(50));
            continue;
        };
        ipc::rt::spin_until(s.publish_ns + 1_500_000);
        let c = CommandV1 {
            publish_ns: ipc::monotonic_ns(),
            ..CommandV1::unstamped(s.tick, [52.5; 4], id, Code::Lqr.code(), 200)
        };
        let _ = publisher.send_copy(c);
        let _ = ready.notify();
        answered += 1;
    }
    assert!(
        answered > 1000,
        "the late client answered {answered} states"
    );
}

#[test]
fn a_controller_always_late_leaves_the_active_controller_in_charge() {
    assert_isolated("late", late_answers, BESIDE);
}

#[test]
fn a_wake_up_flood_leaves_the_active_controller_in_charge() {
    assert_isolated("wake-flood", wake_up_flood, BESIDE);
}

#[test]
fn a_stale_command_flood_leaves_the_active_controller_in_charge() {
    assert_isolated("stale-flood", stale_command_flood, BESIDE);
}

/// Subscribes to the state and keeps every sample it is given, as long as iceoryx2 lets it.
fn sample_hoarder(domain: &str, stop: &AtomicBool) {
    let d = Domain::join_quietly(domain, "hoarder").unwrap();
    let state = ipc::subscriber(&d.state_service().unwrap(), "hoarder").unwrap();
    let mut kept = Vec::new();
    while !stop.load(Ordering::Relaxed) {
        match state.receive() {
            Ok(Some(sample)) => kept.push(sample),
            // Refused (it holds as many as it may) or nothing new: keep trying.
            Ok(None) | Err(_) => std::thread::yield_now(),
        }
    }
    assert!(!kept.is_empty(), "the hoarder never got a state");
}

/// An older state layout under an older version name, as a client built from other sources.
#[derive(Clone, Copy, Debug, ZeroCopySend)]
#[repr(C)]
#[type_name("quad::StateV1")]
struct OtherState {
    tick: u64,
    x: [f64; 12],
}

/// Opens the state service with another layout of `quad::StateV1`, again and again: refused
/// each time with a clear error, the loop untouched.
fn other_layout(domain: &str, stop: &AtomicBool) {
    use iceoryx2::prelude::*;
    let d = Domain::join_quietly(domain, "other-layout").unwrap();
    let name = ServiceName::new(&d.names.state()).unwrap();
    let mut refused = 0;
    while !stop.load(Ordering::Relaxed) {
        let opened = d
            .node
            .service_builder(&name)
            .publish_subscribe::<OtherState>()
            .open();
        assert!(opened.is_err(), "another layout was let in");
        refused += 1;
        std::thread::sleep(Duration::from_millis(1));
    }
    assert!(refused > 100, "{refused}");
}

/// Sends `controller select` requests for the algorithm already active (L1), as fast as it can,
/// never waiting for the answers.
fn select_flood(domain: &str, stop: &AtomicBool) {
    let d = Domain::join_quietly(domain, "select-flood").unwrap();
    let client = d
        .select_service()
        .unwrap()
        .client_builder()
        .create()
        .unwrap();
    let request = ipc::SelectRequestV1 {
        at_tick: ipc::ASAP,
        algorithm: Code::L1.code(),
        _pad: [0; 7],
    };
    let mut pending = Vec::new();
    while !stop.load(Ordering::Relaxed) {
        if let Ok(p) = client.send_copy(request) {
            pending.push(p);
        }
        if pending.len() > 64 {
            pending.clear();
        }
    }
}

/// Sends live events as fast as it can: rotor 4 "faulted" to delta 1 (no change) at the next
/// tick, each a new event of its own source.
fn live_event_flood(domain: &str, stop: &AtomicBool) {
    let d = Domain::join_quietly(domain, "event-flood").unwrap();
    let events = ipc::publisher(&d.events_service().unwrap(), "event flood").unwrap();
    let mut e = ipc::EventV1 {
        kind: ipc::EVENT_FAULT,
        rotor: 3,
        tick: ipc::ASAP,
        delta: 1.0,
        r: [0.0; 4],
        source: u64::from(std::process::id()),
        seq: 0,
        schedule_len: 0,
        duration_ticks: 0,
    };
    while !stop.load(Ordering::Relaxed) {
        e.seq += 1;
        let _ = events.send_copy(e);
    }
}

#[test]
fn a_live_event_flood_leaves_the_active_controller_in_charge() {
    assert_isolated("event-flood", live_event_flood, BESIDE);
}

/// The same with the plant's log writer (SCHED_IDLE) on the flood's CPU, where it gets almost
/// no CPU time: every event is a notice, and the notices must not make the tick loop wait for
/// the writer (`plant/src/log/ring.rs`; before, 4155 misses and 4094 failsafe ticks).
#[test]
fn a_live_event_flood_beside_the_plants_log_writer_leaves_the_loop_untouched() {
    assert_isolated_with("event-flood-writer", live_event_flood, BESIDE, Some(BESIDE));
}

#[test]
fn a_client_that_keeps_every_sample_leaves_the_active_controller_in_charge() {
    assert_isolated("hoarder", sample_hoarder, BESIDE);
}

#[test]
fn a_client_with_another_message_layout_is_refused_and_the_loop_untouched() {
    assert_isolated("other-layout", other_layout, BESIDE);
}

#[test]
fn a_select_flood_leaves_the_active_controller_in_charge() {
    assert_isolated("select-flood", select_flood, BESIDE);
}

#[test]
fn eight_controllers_run_at_once_and_a_ninth_is_refused_with_the_limit() {
    let _turn = crate::one_at_a_time();
    // Lockstep, so that every controller answers every tick however loaded the machine is.
    let hover = Scenario::hover(2.0).unwrap();
    let bins = Binaries::next_to_current_exe().expect("binaries built by cargo test");
    let mut cfg = CosimConfig::new(bins, &unique_domain("eight"), Algorithm::Lqri, hover);
    cfg.controller.priority = 10;
    cfg.order = [Role::Controller, Role::Injector, Role::Plant];
    cfg.stagger = Duration::from_millis(2000);
    cfg.dir = std::env::temp_dir().join("quad-isolation-tests");
    let domain = cfg.domain.clone();
    let run = |priority: u8| {
        let args = RunArgs {
            priority,
            ..RunArgs::new(&domain, Algorithm::Lqr)
        };
        cfg.command(args)
    };
    std::fs::create_dir_all(&cfg.dir).unwrap();
    // Seven more before the session's own (priority 10) starts the plant.
    let mut others = Children::default();
    let mut outputs = Vec::new();
    for p in 1..=7u8 {
        let name = format!("c{p}");
        let (program, args) = run(p);
        let path = cfg.output_path(&name);
        others
            .start(&name, &program, &args, Output::File(path.clone()))
            .unwrap();
        outputs.push(path);
    }
    let (program, ninth_args) = run(20);
    let s = Session::start(cfg).unwrap();
    assert!(s.wait_output(Role::Plant, WAIT, |o| o.contains("running")));
    let ninth = std::process::Command::new(program)
        .args(ninth_args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&ninth.stderr);
    assert!(!ninth.status.success(), "a ninth controller ran: {err}");
    assert!(
        err.contains(&format!("domain {domain} already has 8 controllers")),
        "{err}"
    );
    let o = s.finished(FINISH);
    drop(others);
    assert_eq!(o.rows.len(), 2000, "every tick logged once");
    // The highest priority (the session's LQR+I at 10) flies once settled.
    let plant = o.output("plant");
    assert!(
        (1..=7).all(|p| plant.contains(&format!("(priority {p})"))),
        "not every controller answered: {plant}"
    );
    assert!(
        o.rows[1500..]
            .iter()
            .all(|r| r.algorithm == Some(Algorithm::Lqri))
    );
    // Passed: the seven controllers' outputs are not needed (a failure keeps them).
    for path in outputs {
        let _ = std::fs::remove_file(path);
    }
}
