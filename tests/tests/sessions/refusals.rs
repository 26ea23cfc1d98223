//! Nothing stalls in lockstep (docs/protocol.md, sections 5 and 6), with the real plant and
//! `controller run` beside `misbehaving-controller` (this crate's test client, its own domain
//! per test): a refused answer is its controller's answer to the tick, so the plant decides
//! the tick at once (a standby's valid answer, or a miss: the held command, then the
//! watchdog's failsafe), logs every tick and counts the refusals; a client that answers only
//! the tick just left is waited for once, `CATCH_UP_PATIENCE_NS`, not at every tick.
//!
//! Timing is asserted only with wide margins (this runs on shared, noisy machines).

use integration_tests::{Finished, own};
use plant::args::ClockKind;
use quad_cosim::{Children, CosimConfig, Outcome, Output, Role, Session};
use quad_engine::control::Algorithm;
use quad_engine::plant::arbiter::CATCH_UP_PATIENCE_NS;
use quad_engine::plant::core::LogRow;
use quad_engine::scenario::Scenario;
use std::path::PathBuf;
use std::time::{Duration, Instant};

const FINISH: Duration = Duration::from_secs(120);
const WAIT: Duration = Duration::from_secs(30);
/// The longest a tick may take here without a wait for an answer: a loaded machine's stall.
const STALL_NS: u64 = 500_000_000;

fn client_program() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_misbehaving-controller"))
}

/// A lockstep session of `seconds` at hover, `controller run --algorithm lqri` its controller.
fn config(label: &str, seconds: f64) -> CosimConfig {
    let hover = Scenario::hover(seconds).unwrap();
    own::config(
        label,
        "quad-refusal-tests",
        ClockKind::Lockstep,
        Algorithm::Lqri,
        hover,
    )
}

/// `misbehaving-controller` with `args` on the session's domain, started before the session
/// and ready ("waiting for the plant"): its processes, its pid and its output file.
fn start_client(cfg: &CosimConfig, args: &[&str]) -> (Children, u64, PathBuf) {
    std::fs::create_dir_all(&cfg.dir).unwrap();
    let out = cfg.output_path("misbehaving");
    let mut all: Vec<String> = vec!["--domain".into(), cfg.domain.clone()];
    all.extend(args.iter().map(|a| a.to_string()));
    let mut children = Children::default();
    children
        .start(
            "misbehaving",
            &client_program(),
            &all,
            Output::File(out.clone()),
        )
        .unwrap();
    let t0 = Instant::now();
    let ready = || {
        std::fs::read_to_string(&out)
            .unwrap_or_default()
            .contains("waiting for the plant")
    };
    while !ready() && t0.elapsed() < WAIT {
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(ready(), "the test client did not start");
    let pid = children.pid("misbehaving").unwrap() as u64;
    (children, pid, out)
}

/// Every tick logged once, in order.
fn assert_contiguous(rows: &[LogRow], expected: u64) {
    assert_eq!(rows.len() as u64, expected, "rows");
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.tick, i as u64, "row {i}");
    }
}

/// How long tick `k` took: from its start to the next tick's, ns.
fn period(rows: &[LogRow], k: usize) -> u64 {
    rows[k + 1].tick_start_ns - rows[k].tick_start_ns
}

/// The plant's final report says `misses` deadline misses and `refused` commands refused.
fn assert_counted(o: &Outcome, misses: usize, refused: usize) {
    let plant = o.output("plant");
    let report = plant
        .lines()
        .find(|l| l.starts_with("plant: done after"))
        .unwrap_or_else(|| panic!("no final report:\n{plant}"));
    assert!(
        report.contains(&format!(", {misses} deadline misses")),
        "{report}"
    );
    let refusals = format!(", {refused} commands refused");
    assert!(
        report.contains(&refusals) || (refused == 0 && !report.contains("commands refused")),
        "{report}"
    );
}

#[test]
fn a_refused_answer_in_lockstep_is_a_miss_at_once_and_every_tick_is_logged() {
    let mut cfg = config("refused-alone", 1.0);
    let args = ["--refuse-every", "7", "--domain", &cfg.domain];
    cfg.own_controller = Some((client_program(), args.map(String::from).to_vec()));
    let started = Instant::now();
    let o = Session::start(cfg).unwrap().finished(FINISH);
    let wall = started.elapsed();
    assert_contiguous(&o.rows, 1000);
    let refused: Vec<usize> = (0..1000).filter(|k| k % 7 == 6).collect();
    let client = o.rows[0]
        .controller_id
        .expect("tick 0 applied the client's answer");
    for (k, r) in o.rows.iter().enumerate() {
        let held = refused.contains(&k);
        let applied = if held { k - 1 } else { k } as u64;
        assert!(
            r.miss == held && r.command_tick == Some(applied) && !r.failsafe,
            "tick {k}: {r:?}"
        );
        assert_eq!(r.controller_id, Some(client), "tick {k}");
    }
    assert_counted(&o, refused.len(), refused.len());
    let plant = o.output("plant");
    let first = format!(
        "plant: refused the command of controller {client} for tick 6: a squared voltage is NaN \
         or infinite; not applied, and not waited for again"
    );
    assert!(plant.contains(&first), "{plant}");
    let longest = refused[..refused.len() - 1]
        .iter()
        .map(|&k| period(&o.rows, k))
        .max()
        .unwrap();
    println!(
        "{} refused answers in 1000 lockstep ticks: the longest such tick {:.3} ms, the run {:.2} s",
        refused.len(),
        longest as f64 / 1e6,
        wall.as_secs_f64()
    );
    assert!(longest < STALL_NS, "a refused tick took {longest} ns");
}

#[test]
fn answers_refused_at_every_tick_bring_in_the_watchdog_in_lockstep() {
    let mut cfg = config("refused-always", 0.1);
    let args = ["--refuse-every", "1", "--domain", &cfg.domain];
    cfg.own_controller = Some((client_program(), args.map(String::from).to_vec()));
    let timeout = cfg.plant.command_timeout as usize;
    let o = Session::start(cfg).unwrap().finished(FINISH);
    assert_contiguous(&o.rows, 100);
    // No command has ever come: the hover voltage (eq. 49) is held, and the failsafe (hover)
    // applied from tick `timeout` on (docs/protocol.md, section 6).
    for (k, r) in o.rows.iter().enumerate() {
        assert!(
            r.miss && r.controller_id.is_none() && r.failsafe == (k >= timeout),
            "tick {k}: {r:?}"
        );
    }
    assert_counted(&o, 100, 100);
    let plant = o.output("plant");
    assert!(
        plant.contains(&format!("command watchdog fired at tick {timeout} ")),
        "{plant}"
    );
}

/// Both controllers wait for the plant; a run in which one joined after tick 49 on a loaded
/// machine (see [`both_in_before`]) is run again, [`ATTEMPTS`] at most.
#[test]
fn a_refused_primary_hands_the_tick_to_the_standby_at_once() {
    for attempt in 1..=ATTEMPTS {
        let (o, client, said) = refusing_primary_run("refused-primary", 2.0);
        assert_contiguous(&o.rows, 2000);
        if both_in_before(&o, client, 49, attempt) {
            return assert_refusals_handed_to_the_standby(&o, client, &said);
        }
    }
    panic!("both controllers were in before the first refusal in none of {ATTEMPTS} runs");
}

/// Each of the primary's 40 refusals hands its tick to the standby at once.
fn assert_refusals_handed_to_the_standby(o: &Outcome, client: u64, said: &str) {
    assert!(
        said.contains("the run ended at tick 2000; 40 answers NaN"),
        "{said}"
    );
    let standby = o
        .rows
        .iter()
        .find_map(|r| r.controller_id.filter(|&id| id != client))
        .expect("the standby's answer was applied");
    // After each refusal the primary answers 10 ticks in a row (--takeover-ticks) and takes
    // back over, long before the next one.
    for k in (49..2000).step_by(50) {
        let (before, at) = (&o.rows[k - 1], &o.rows[k]);
        assert!(
            before.controller_id == Some(client)
                && at.controller_id == Some(standby)
                && at.command_tick == Some(k as u64)
                && !at.miss,
            "tick {k} refused: {before:?} then {at:?}"
        );
    }
    assert!(o.rows.iter().all(|r| !r.miss && !r.failsafe));
    assert_counted(o, 0, 40);
}

/// A lockstep run of `seconds` with a primary (priority 200) that refuses every 50th answer,
/// started first, and the session's standby (`controller run`, 100) before the plant,
/// `--takeover-ticks 10`: its outcome, the primary's id and what the primary said.
fn refusing_primary_run(label: &str, seconds: f64) -> (Outcome, u64, String) {
    let mut cfg = config(label, seconds);
    cfg.plant.takeover_ticks = 10;
    cfg.controller.priority = 100;
    cfg.order = [Role::Controller, Role::Injector, Role::Plant];
    let (children, client, out) =
        start_client(&cfg, &["--priority", "200", "--refuse-every", "50"]);
    let o = Session::start(cfg).unwrap().finished(FINISH);
    let said = std::fs::read_to_string(&out).unwrap_or_default();
    drop(children);
    (o, client, said)
}

/// Whether, before `tick`, the primary `client` drove a tick and the standby answered one.
/// Both wait for the plant, but a lockstep plant waits only for the controllers that have
/// answered: on a loaded machine one's first wake-up can come after the other has flown past
/// the first refusal alone (seen in CI: the standby absent, the primary's refusal at tick 49
/// held; with three CPU hogs here: the primary absent, the standby kept at 49). Says so for
/// attempt `attempt` where not.
fn both_in_before(o: &Outcome, client: u64, tick: u64, attempt: usize) -> bool {
    let drove = o.rows[..tick as usize]
        .iter()
        .any(|r| r.controller_id == Some(client));
    let standby_answered = o.answers.iter().any(|a| {
        a.tick < tick
            && a.controller.is_some_and(|c| c != client)
            && ["applied", "not-chosen"].contains(&a.answer.as_str())
    });
    if !(drove && standby_answered) {
        eprintln!(
            "attempt {attempt}: before tick {tick} the primary drove a tick: {drove}, the \
             standby answered one: {standby_answered}; again"
        );
    }
    drove && standby_answered
}

/// Runs at most of a test whose controllers must both be in before the first refusal.
const ATTEMPTS: usize = 3;

#[test]
fn a_controller_one_tick_behind_is_waited_for_once_not_at_every_tick() {
    let mut cfg = config("behind", 1.0);
    cfg.controller.priority = 100;
    cfg.order = [Role::Controller, Role::Injector, Role::Plant];
    let (children, client, _) = start_client(&cfg, &["--priority", "50", "--behind"]);
    let o = Session::start(cfg).unwrap().finished(FINISH);
    drop(children);
    assert_contiguous(&o.rows, 1000);
    let standby = o.rows[0].controller_id;
    assert!(o.rows.iter().all(|r| r.controller_id == standby && !r.miss));
    let plant = o.output("plant");
    let behind = format!("plant: controller {client} answers only the tick just left, not tick ");
    assert_eq!(plant.matches(&behind).count(), 1, "{plant}");
    let tick: usize = plant
        .split(&behind)
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next()?.parse().ok())
        .unwrap();
    // It caught up at that tick, and was waited for the patience (checked every 5 ms),
    // then never again.
    let waited = period(&o.rows, tick);
    let rest = (0..999)
        .filter(|&k| k != tick)
        .map(|k| period(&o.rows, k))
        .max()
        .unwrap();
    println!(
        "one tick behind: waited for at tick {tick} for {:.1} ms; the longest other tick {:.3} ms",
        waited as f64 / 1e6,
        rest as f64 / 1e6
    );
    assert!(
        (CATCH_UP_PATIENCE_NS..CATCH_UP_PATIENCE_NS + STALL_NS).contains(&waited),
        "waited {waited} ns at tick {tick}"
    );
    assert!(rest < STALL_NS, "another tick took {rest} ns");
}

/// The plant's answer table (docs/plant-log.md) over a standby takeover in lockstep: the
/// primary (priority 200) refuses every 50th answer, the standby (`controller run`, 100) takes
/// the tick, and the primary takes back over after `--takeover-ticks` valid answers. Every
/// tick of the table has a rule and applies the log's source; the refusals and the streaks are
/// the reasons in `bench cosim`'s summary.
///
/// Both controllers wait for the plant; a run in which one joined after tick 49 on a loaded
/// machine (see [`both_in_before`]) is checked for what holds in any run and run again,
/// [`ATTEMPTS`] at most.
#[test]
fn the_answer_table_says_which_controller_drove_each_tick_and_why() {
    for attempt in 1..=ATTEMPTS {
        let (o, client) = answer_table_run();
        if both_in_before(&o, client, 49, attempt) {
            return assert_handed_over_at_each_refusal(&o, client);
        }
    }
    panic!("both controllers were in before the first refusal in none of {ATTEMPTS} runs");
}

/// One run of the takeover: its outcome, checked for what holds whenever the controllers
/// joined (every tick logged once, one decision per tick with a rule, and the log's source
/// applied), and the primary's id.
fn answer_table_run() -> (Outcome, u64) {
    let (o, client, _) = refusing_primary_run("answers", 1.0);
    assert_contiguous(&o.rows, 1000);
    let ticks = decisions(&o);
    assert_eq!(ticks.len(), 1000, "ticks in the answer table");
    for ((tick, rule, applied), row) in ticks.iter().zip(&o.rows) {
        assert_eq!(*tick, row.tick);
        assert!(!rule.is_empty(), "tick {tick}: no rule");
        assert_eq!(
            *applied, row.controller_id,
            "tick {tick}: applied, against the log"
        );
    }
    (o, client)
}

/// One (tick, rule, applied) per tick of the answer table, the same on each of the tick's rows.
fn decisions(o: &Outcome) -> Vec<(u64, &str, Option<u64>)> {
    let mut ticks: Vec<(u64, &str, Option<u64>)> = Vec::new();
    for r in &o.answers {
        let this = (r.tick, r.rule.as_str(), r.applied);
        match ticks.last() {
            Some(t) if t.0 == r.tick => assert_eq!(*t, this, "{r:?}"),
            _ => ticks.push(this),
        }
    }
    ticks
}

/// With the primary in charge and the standby answering before tick 49: no tick holds the last
/// command, each of the primary's 20 refusals (ticks 49, 99, ...) hands the tick to the standby
/// by the settled rule, and it takes back over 11 ticks later.
fn assert_handed_over_at_each_refusal(o: &Outcome, client: u64) {
    let ticks = decisions(o);
    if let Some(t) = ticks.iter().find(|t| t.1 == "held") {
        panic!("tick {}: held", t.0);
    }
    let standby = o.rows[49].controller_id.expect("tick 49 applied");
    assert_ne!(standby, client);
    for k in (49..1000).step_by(50) {
        assert_eq!(ticks[k], (k as u64, "settled", Some(standby)), "tick {k}");
    }
    let s = quad_cosim::summarise_answers(&o.answers);
    let primary = s
        .controllers
        .iter()
        .find(|c| c.controller == client)
        .unwrap();
    assert_eq!(primary.not_applied.get("refused-non-finite"), Some(&20));
    // After each refusal but the last (tick 999), 10 valid answers short of the streak.
    assert!(primary.not_applied["streak"] >= 190, "{primary:?}");
    let lines = s.lines().join("\n");
    println!("{lines}");
    let handed = format!("tick 49: {client} -> {standby} (settled; {client} refused-non-finite)");
    let back = format!("tick 60: {standby} -> {client} (settled)");
    assert!(lines.contains(&handed) && lines.contains(&back), "{lines}");
    assert!(lines.contains("refused-non-finite 20"), "{lines}");
}
