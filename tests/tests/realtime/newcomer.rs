//! A realtime newcomer slower than the plant's decision (`quad_engine::plant::arbiter`: it
//! proves itself with answers to the tick just left, published before that tick's deadline):
//! `misbehaving-controller --delay-us 300`, started beside a running `controller run
//! --algorithm l1` with a higher priority, answers each state 300 us after it took it, long
//! after the plant has decided on L1's answer and long before the tick's deadline. It joins,
//! takes over after `--takeover-ticks`, and when it stops answering the plant hands back to
//! L1; every tick logged once.

use crate::machine::{self, MachineStalls};
use integration_tests::{Finished, own};
use quad_cosim::{Children, Output, Role, Session};
use quad_engine::plant::core::LogRow;
use quad_wire::Tick;
use std::path::PathBuf;
use std::time::Duration;

const FINISH: Duration = Duration::from_secs(120);
const WAIT: Duration = Duration::from_secs(30);
const DIR: &str = "quad-newcomer-tests";
/// The tick from which the newcomer answers nothing.
const STOP_AT: u64 = 4000;

fn client_program() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_misbehaving-controller"))
}

/// Runs it that many times at most until it takes over by its streak: a run in which this VM
/// stalls the loop itself (one CI run here: 1270 of 6000 deadlines missed, L1 late every few
/// ticks) leaves no streak to complete, or no answer of the newcomer in time at all. Every run
/// must hold every other check.
const ATTEMPTS: usize = 3;

#[test]
fn a_newcomer_slower_than_the_decision_joins_takes_over_and_hands_back() {
    let _one = crate::one_at_a_time();
    for attempt in 1..=ATTEMPTS {
        let (o, id, machine, timeout_ns) = run(attempt);
        check(&o, id, &machine, timeout_ns);
        // Taken over by the rule, not only applied where L1 had no answer.
        if o.answers
            .iter()
            .any(|a| a.applied == Some(id) && a.controller == Some(id) && a.rule == "settled")
        {
            return;
        }
        eprintln!(
            "attempt {attempt}: the newcomer never completed its streak (or drove no tick); the \
             loop missed {} of {} deadlines",
            o.misses(),
            o.rows.len()
        );
    }
    panic!("the newcomer took over by its streak in none of {ATTEMPTS} runs");
}

/// One run: the session, and the newcomer started at tick 1000; its outcome, the newcomer's
/// id, the machine's stalls over the run, and the plant's command timeout, ns.
fn run(attempt: usize) -> (quad_cosim::Outcome, u64, MachineStalls, u64) {
    let cfg = own::takeover_config(&format!("newcomer-{attempt}"), DIR);
    let (domain, out_path) = (cfg.domain.clone(), cfg.output_path("newcomer"));
    let timeout_ns = Tick(cfg.plant.command_timeout).nanos();
    let watch = machine::Watch::start();
    let s = Session::start(cfg).unwrap();
    assert!(s.wait_output(Role::Plant, WAIT, |o| o.contains("running")));
    let joined_at = s.wait_tick(1000, WAIT).unwrap();
    assert!(joined_at.is_some(), "the plant never reached tick 1000");
    let args = [
        "--domain",
        &domain,
        "--priority",
        "200",
        "--delay-us",
        "300",
        "--stop-at",
        &STOP_AT.to_string(),
    ]
    .map(String::from);
    let mut client = Children::default();
    let out = Output::File(out_path.clone());
    let id = u64::from(
        client
            .start("newcomer", &client_program(), &args, out)
            .unwrap()
            .id(),
    );
    let o = s.finished(FINISH);
    drop(client);
    let _ = std::fs::remove_file(out_path);
    (o, id, watch.stop(), timeout_ns)
}

/// What every run must show, whatever the machine's load: `machine`'s stalls explain a
/// failsafe tick outside the newcomer's turn (a stall of the machine within the command
/// timeout `timeout_ns` before it), and nothing else.
fn check(o: &quad_cosim::Outcome, id: u64, machine: &MachineStalls, timeout_ns: u64) {
    let rows = &o.rows;
    assert_eq!(rows.len(), 6000);
    assert!(rows.iter().enumerate().all(|(i, r)| r.tick == i as u64));
    let mut runs: Vec<(Option<u64>, usize)> = Vec::new();
    for r in rows {
        match runs.last_mut() {
            Some((who, n)) if *who == r.controller_id => *n += 1,
            _ => runs.push((r.controller_id, 1)),
        }
    }
    let l1 = rows.iter().find_map(|r| r.controller_id);
    assert!(
        l1.is_some_and(|l1| l1 != id),
        "L1 drove no tick first: {runs:?}"
    );
    let outside_is_l1 = |rows: &mut dyn Iterator<Item = &LogRow>| {
        assert_l1_or_the_machines(rows, l1, (machine, timeout_ns), &runs)
    };
    let Some(first) = rows.iter().position(|r| r.controller_id == Some(id)) else {
        // Never in time (the machine's load: the caller runs it again), L1 all along.
        outside_is_l1(&mut rows.iter().skip_while(|r| r.controller_id.is_none()));
        println!("newcomer {id}: drove no tick; runs {runs:?}");
        return;
    };
    // Its last answer applied to its own tick; the ticks after it that held that command (no
    // answer in time, L1's neither) are not its answers.
    let last = rows
        .iter()
        .rposition(|r| r.controller_id == Some(id) && r.command_tick == Some(r.tick))
        .expect("its first tick is its answer");
    println!(
        "newcomer {id}: drove ticks {first}..={last} ({} of them); runs {runs:?}",
        rows[first..=last]
            .iter()
            .filter(|r| r.controller_id == Some(id))
            .count()
    );
    // Started at tick 1000 or later, it proves itself (ADMIT_TICKS) and answers
    // --takeover-ticks (100) ticks in a row before it takes over; it drives until it stops
    // (or until it was last dropped before that: its return then needs another proof and
    // streak). How much of its turn it drives depends on the machine's load; that each tick it
    // did not is explained, below, does not. Before its proof and streak can be complete it
    // drives only ticks L1 failed, where its answer came in time and was the only valid one
    // (`only`, `highest`, then `kept`), never by the takeover rule.
    let proof = quad_engine::plant::arbiter::ADMIT_TICKS + 100;
    assert!(first >= 1000, "{first}: {runs:?}");
    let rule_at = |t: usize| {
        o.answers
            .iter()
            .find(|a| a.tick == t as u64 && a.applied == Some(id))
            .map(|a| a.rule.as_str())
    };
    let before_takeover = first..(1000 + proof as usize).min(last + 1);
    let its_answer =
        |t: usize| rows[t].controller_id == Some(id) && rows[t].command_tick == Some(t as u64);
    for t in before_takeover.filter(|&t| its_answer(t)) {
        let rule = rule_at(t);
        assert!(
            matches!(rule, Some("only" | "highest" | "kept")),
            "tick {t}, before its proof and streak, applied it by {rule:?}: {runs:?}"
        );
    }
    assert!((last as u64) < STOP_AT, "{first}..={last}: {runs:?}");
    // Its turn is its own, but for ticks that the plant's answer table explains (a loaded
    // machine delays its answers now and then).
    let turn = &rows[first..=last];
    let own = turn.iter().filter(|r| r.controller_id == Some(id)).count();
    let why = own::explain_turn(o, id, first, last);
    println!(
        "its turn: {own} of {} ticks; the others: {why:?}",
        turn.len()
    );
    // Before and after its turn, L1 (and before any answer, the held hover voltage).
    outside_is_l1(
        &mut rows[..first]
            .iter()
            .skip_while(|r| r.controller_id.is_none())
            .chain(&rows[last + 1..]),
    );
}

/// Each of `rows` applied L1's answer, or held the last command (a miss: no answer in time;
/// one CI run here held the newcomer's last for ticks 4000-4001, just after it stopped), or
/// applied the failsafe in a stall of the machine within the command timeout before it (one CI
/// run here: 14 failsafe ticks 1956 ticks after the newcomer's last, L1 silent for 100 ms).
fn assert_l1_or_the_machines(
    rows: &mut dyn Iterator<Item = &LogRow>,
    l1: Option<u64>,
    (machine, timeout_ns): (&MachineStalls, u64),
    runs: &[(Option<u64>, usize)],
) {
    for r in rows {
        let machines = machine.caused_failsafe(r, timeout_ns);
        let held = r.miss && !r.failsafe && r.command_tick.is_some_and(|k| k < r.tick);
        assert!(
            (r.controller_id == l1 && !r.failsafe) || held || machines,
            "tick {}: source {:?}, command of tick {:?}, miss {}, failsafe {}, outside the \
             newcomer's turn (L1 {l1:?}); the machine: {machine}; {runs:?}",
            r.tick,
            r.controller_id,
            r.command_tick,
            r.miss,
            r.failsafe,
        );
    }
}
