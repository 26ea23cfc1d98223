//! A controller that is not this project's: `examples/rust-lqr-controller` (on `quad-wire`
//! alone, the protocol of `docs/protocol.md`) against the real plant and fault injector, each
//! test on its own domain, every process reaped when its session is dropped.
//! - alone in lockstep it flies the run `bench run --controller lqr` flies, to 1e-9;
//! - beside a running `controller run --algorithm l1`, started later with a higher priority, it
//!   takes over at runtime and hands back when it is killed, every tick logged once.

use crate::machine;
use integration_tests::{Finished, own};
use quad_cosim::{Binaries, Children, Output, Role, Session};
use quad_engine::plant::core::LogRow;
use quad_wire::Tick;
use std::path::PathBuf;
use std::time::{Duration, Instant};

const FINISH: Duration = Duration::from_secs(120);
const WAIT: Duration = Duration::from_secs(30);
const DIR: &str = "quad-own-controller-tests";

/// The example's executable, built with the workspace (its own test needs it).
fn example(bins: &Binaries) -> PathBuf {
    let p = bins.dir.join("rust-lqr-controller");
    assert!(
        p.is_file(),
        "{} is missing: build it with `cargo build -p rust-lqr-controller`",
        p.display()
    );
    p
}

#[test]
fn alone_in_lockstep_it_flies_the_in_process_lqr_run() {
    let _one = crate::one_at_a_time();
    let bins = Binaries::next_to_current_exe().expect("binaries built by cargo test");
    own::fly_alone_in_lockstep("own-lqr", DIR, example(&bins), &[]);
}

#[test]
fn started_later_with_a_higher_priority_it_takes_over_and_hands_back_when_killed() {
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
    let cfg = own::takeover_config("own-takeover", DIR);
    let timeout_ns = Tick(cfg.plant.command_timeout).nanos();
    let design = own::design_file(&cfg);
    let (program, domain) = (example(&cfg.bins), cfg.domain.clone());
    let out_path = cfg.output_path("own");
    let machine = machine::Watch::start();
    let s = Session::start(cfg).unwrap();
    assert!(s.wait_output(Role::Plant, WAIT, |o| o.contains("running")));
    std::thread::sleep(Duration::from_millis(1000));
    let args = [
        "--design",
        &design.display().to_string(),
        "--domain",
        &domain,
        "--priority",
        "200",
    ]
    .map(String::from);
    let mut own = Children::default();
    let out = Output::File(out_path.clone());
    let own_id = u64::from(own.start("own", &program, &args, out).unwrap().id());
    let applied = format!("applied command from controller {own_id}");
    if !s.wait_output(Role::Plant, WAIT, |o| o.contains(&applied)) {
        drop(own);
        let said = std::fs::read_to_string(&out_path).unwrap_or_default();
        let o = s.finished(FINISH);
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
    let _ = std::fs::remove_file(design);
    let _ = std::fs::remove_file(out_path);
    let machines = |r: &LogRow| machine.caused_failsafe(r, timeout_ns);
    let t = own::assert_took_over_and_handed_back(&o, own_id, &machines);
    // A tick the example answers late (this machine stalls now and then; how often depends
    // on its load) applies L1's answer, the settled standby's: each such tick is explained by
    // the plant's answer table.
    let window = &o.rows[t.first..=t.last];
    let own = window
        .iter()
        .filter(|r| r.controller_id == Some(own_id))
        .count();
    let why = own::explain_turn(&o, own_id, t.first, t.last);
    println!(
        "the example's turn: {own} of {} ticks; the others: {why:?}",
        window.len()
    );
    true
}
