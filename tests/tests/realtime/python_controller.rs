//! A controller that is not this project's, in another language:
//! `examples/python-lqr-controller/lqr_controller.py`, on iceoryx2's own Python binding, against
//! the real plant and fault injector, each test on its own domain, every process reaped.
//! - its ctypes messages have the Rust types' layout, field by field;
//! - alone in lockstep it flies the run `bench run --controller lqr` flies, to 1e-9;
//! - beside a running `controller run --algorithm l1`, started later with a higher priority, it
//!   takes over at runtime in realtime (1 kHz) and hands back when it is killed, every tick
//!   logged once; a watcher on the command service sees every answer it sends, so the test
//!   bounds how often it is late itself, not only what the plant applied.
//!
//! These tests need `python3` with `iceoryx2` 0.10 (`python3 -m pip install iceoryx2==0.10.0`):
//! without them they fail, saying so.

use integration_tests::{Reaped, own};
use quad_cosim::{Role, Session};
use quad_engine::control::Algorithm;
use quad_wire::ipc::{self, CommandV1, Domain, ReferenceV1, StateV1};
use std::path::PathBuf;
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, mpsc};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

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

fn field_size<T, F>(_: fn(&T) -> &F) -> usize {
    std::mem::size_of::<F>()
}

/// `(type, size, align, [(field, offset, size)])` of message `$t`, its fields in declaration
/// order. The list must name every field: the destructuring does not compile if the struct has
/// one more.
macro_rules! layout {
    ($t:ident { $($f:ident),+ $(,)? }) => {{
        fn every_field_is_listed(m: &$t) {
            let $t { $($f: _),+ } = m;
        }
        let _ = every_field_is_listed;
        (
            stringify!($t),
            std::mem::size_of::<$t>(),
            std::mem::align_of::<$t>(),
            vec![$((
                stringify!($f),
                std::mem::offset_of!($t, $f),
                field_size(|m: &$t| &m.$f),
            )),+],
        )
    }};
}

#[test]
fn its_ctypes_messages_have_the_rust_layouts() {
    let (ok, out, err) = python(&[&script().display().to_string(), "--print-layout"]);
    assert!(ok, "--print-layout failed: {err}");
    let got: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| {
        panic!("--print-layout printed no JSON ({e}): {out}");
    });
    let want = [
        layout!(StateV1 {
            tick,
            sim_time_ns,
            publish_ns,
            plant_id,
            x,
            u_applied,
            delta,
            applied_command_tick,
            applied_controller_id,
            misses,
            events_applied,
            last_event_source,
            last_event_seq,
            reference_seq,
            duration_ticks,
            applied_algorithm,
            clock,
            flags,
            _pad,
        }),
        layout!(ReferenceV1 {
            seq,
            tick,
            r,
            plant_id
        }),
        layout!(CommandV1 {
            tick,
            u,
            controller_id,
            state_publish_ns,
            receive_ns,
            publish_ns,
            compute_ns,
            algorithm,
            priority,
            flags,
            _pad,
        }),
    ];
    for (name, size, align, fields) in want {
        let t = &got[name];
        assert!(t.is_object(), "{name}: not in the Python layout: {out}");
        assert_eq!(
            t["size"].as_u64(),
            Some(size as u64),
            "{name}: size in Python {}, in Rust {size}",
            t["size"]
        );
        assert_eq!(
            t["align"].as_u64(),
            Some(align as u64),
            "{name}: alignment in Python {}, in Rust {align}",
            t["align"]
        );
        let py = t["fields"].as_array().expect("a field list");
        let py_names: Vec<&str> = py.iter().filter_map(|f| f[0].as_str()).collect();
        let rust_names: Vec<&str> = fields.iter().map(|f| f.0).collect();
        assert_eq!(py_names, rust_names, "{name}: fields in Python and in Rust");
        for ((field, offset, size), p) in fields.iter().zip(py) {
            assert_eq!(
                p[1].as_u64(),
                Some(*offset as u64),
                "{name}.{field}: offset in Python {}, in Rust {offset}",
                p[1]
            );
            assert_eq!(
                p[2].as_u64(),
                Some(*size as u64),
                "{name}.{field}: size in Python {}, in Rust {size}",
                p[2]
            );
        }
    }
}

/// The ticks at which the plant itself, by its notices, held controller `id` for away or
/// returning: from the rejoin grace before each "stopped answering at tick A" to the takeover
/// streak (and two ticks) after the next "answering from tick B". The plant judged an answer
/// by its own look before the deadline, which the example's stamps cannot show (one run here
/// had the example stop answering for 90 ticks by the plant's view, every answer stamped in
/// time). Its notices are rate-limited (`plant::log::CONTROLLER_NOTICES_PER_SECOND`); one
/// left out here makes the check stricter, not looser.
fn reported_returns(plant: &str, id: u64) -> std::collections::BTreeSet<u64> {
    let (grace, takeover) = (
        quad_engine::plant::arbiter::REJOIN_GRACE_TICKS,
        quad_engine::plant::arbiter::DEFAULT_TAKEOVER_TICKS,
    );
    let tick_after = |line: &str, words: &str| -> Option<u64> {
        let rest = &line[line.find(words)? + words.len()..];
        rest.split_whitespace().next()?.parse().ok()
    };
    let (left, joined) = (
        format!("plant: controller {id} stopped answering at tick "),
        format!("plant: controller {id} (priority "),
    );
    let mut ticks = std::collections::BTreeSet::new();
    let mut away_from = None;
    for line in plant.lines() {
        if let Some(a) = tick_after(line, &left) {
            away_from = Some(a.saturating_sub(grace));
        } else if line.starts_with(&joined)
            && let Some(b) = tick_after(line, ") answering from tick ")
        {
            ticks.extend(away_from.take().unwrap_or(b)..=b + takeover + 2);
        }
    }
    ticks
}

/// For each tick in `ticks` (L1 applied in the example's turn): when the example stamped its
/// answer and when the plant took the command it applied, in us from the tick's start (the
/// deadline is at 1000), with the ticks around it; then the plant's lines about the example.
fn timelines(
    o: &quad_cosim::session::Outcome,
    answers: &std::collections::BTreeMap<u64, u64>,
    own_id: u64,
    ticks: &[usize],
) -> String {
    let us = |ns: u64, row: usize| (ns as f64 - o.rows[row].tick_deadline_ns as f64) / 1e3;
    let tick = |j: usize| {
        let r = &o.rows[j];
        let own = answers.get(&(j as u64)).map(|&p| us(p, j));
        format!(
            "{j}: applied {} (taken at {:.0}), the example stamped {}",
            if r.controller_id == Some(own_id) {
                "the example"
            } else {
                "L1"
            },
            us(r.command_receive_ns, j),
            own.map_or("nothing".into(), |t| format!("at {t:.0}"))
        )
    };
    let mut out = String::new();
    for &i in ticks {
        for j in i.saturating_sub(3)..=(i + 1).min(o.rows.len() - 1) {
            out += &format!("{}{}\n", if j == i { "> " } else { "  " }, tick(j));
        }
    }
    let own = own_id.to_string();
    let plant = o.output("plant").lines().filter(|l| l.contains(&own));
    out + &plant.take(40).collect::<Vec<_>>().join("\n")
}

const DIR: &str = "quad-python-controller-tests";
/// An answer published this close to its deadline may lose the race with the plant's decision.
const DEADLINE_RACE_NS: u64 = 50_000;
/// L1 ticks in the example's turn that the arbiter's rules, read from the example's own
/// stamps, do not explain, tolerated in one run (see their check).
const UNEXPLAINED_TICKS_ALLOWED: usize = 10;

#[test]
fn alone_in_lockstep_it_flies_the_in_process_lqr_run() {
    require_iceoryx2();
    let _one = crate::one_at_a_time();
    let mut cfg = own::config("py-lqr", DIR, "lockstep", Algorithm::Lqr, own::fault());
    let design = own::design_file(&cfg);
    let args = [
        script().display().to_string(),
        "--design".into(),
        design.display().to_string(),
        "--domain".into(),
        cfg.domain.clone(),
    ];
    cfg.own_controller = Some((PathBuf::from("python3"), args.to_vec()));
    let o = Session::start(cfg).unwrap().finish(FINISH).unwrap();
    let _ = std::fs::remove_file(design);
    own::assert_flew_the_in_process_lqr_run(&o);
    assert!(
        o.output("controller")
            .contains("the run ended at tick 4000; answered 4000 states"),
        "{}",
        o.output("controller")
    );
}

/// The `p`-quantile of `v` (sorted here), in microseconds.
fn quantile_us(v: &mut [u64], p: f64) -> f64 {
    v.sort_unstable();
    v[((v.len() - 1) as f64 * p).round() as usize] as f64 / 1e3
}

/// Every command published on a domain while it runs, as `(controller_id, tick, publish_ns)`:
/// the plant's log keeps the stamps of the applied command only, this sees every answer of the
/// example, also those that came too late to be applied.
struct CommandWatch {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<Vec<(u64, u64, u64)>>>,
}

impl CommandWatch {
    fn start(domain: &str) -> Self {
        let (domain, stop) = (domain.to_string(), Arc::new(AtomicBool::new(false)));
        let (ready, started) = mpsc::channel();
        let stopped = Arc::clone(&stop);
        let thread = std::thread::spawn(move || {
            let d = Domain::join_quietly(&domain, "python-test-watch").expect("joining");
            let sub = ipc::subscriber(&d.command_service().expect("command service"), "watch")
                .expect("a command subscriber");
            ready.send(()).expect("the test waits");
            let mut seen = Vec::new();
            loop {
                let last = stopped.load(Ordering::Relaxed);
                while let Some(c) = sub.receive().expect("receiving commands") {
                    seen.push((c.controller_id, c.tick, c.publish_ns));
                }
                if last {
                    return seen;
                }
                std::thread::sleep(Duration::from_millis(1));
            }
        });
        started
            .recv_timeout(WAIT)
            .expect("the command watcher started");
        Self {
            stop,
            thread: Some(thread),
        }
    }

    fn finish(mut self) -> Vec<(u64, u64, u64)> {
        self.stop.store(true, Ordering::Relaxed);
        let thread = self.thread.take().expect("running");
        thread.join().expect("the command watcher")
    }
}

impl Drop for CommandWatch {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[test]
fn started_later_with_a_higher_priority_it_takes_over_and_hands_back_when_killed() {
    require_iceoryx2();
    let _one = crate::one_at_a_time();
    let cfg = own::takeover_config("py-takeover", DIR);
    let design = own::design_file(&cfg);
    let domain = cfg.domain.clone();
    let out_path = cfg.output_path("python");
    let s = Session::start(cfg).unwrap();
    assert!(s.wait_output(Role::Plant, WAIT, |o| o.contains("running")));
    let watch = CommandWatch::start(&domain);
    std::thread::sleep(Duration::from_millis(1000));
    let out = std::fs::File::create(&out_path).unwrap();
    let own = Reaped(
        Command::new("python3")
            .arg(script())
            .args(["--design", &design.display().to_string()])
            .args(["--domain", &domain, "--priority", "200"])
            .stdout(out.try_clone().unwrap())
            .stderr(out)
            .spawn()
            .unwrap(),
    );
    let own_id = u64::from(own.0.id());
    let applied = format!("applied command from controller {own_id}");
    assert!(
        s.wait_output(Role::Plant, WAIT, |o| o.contains(&applied)),
        "never took over: {}\npython: {}",
        s.output(Role::Plant),
        std::fs::read_to_string(&out_path).unwrap_or_default()
    );
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_millis(1000) {
        std::thread::sleep(Duration::from_millis(10));
    }
    drop(own);
    let o = s.finish(FINISH).unwrap();
    let commands = watch.finish();
    let _ = std::fs::remove_file(design);
    let _ = std::fs::remove_file(out_path);
    let own::Turn {
        l1,
        first,
        last,
        runs,
    } = own::assert_took_over_and_handed_back(&o, own_id);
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
    let deadline = |tick: u64| o.rows[tick as usize].tick_deadline_ns + 1_000_000;
    // Late, or published so close to the deadline that the plant, deciding at the deadline,
    // may not have seen it yet (the last 50 us: a race no controller should count on).
    let late = |tick: u64| {
        answers
            .get(&tick)
            .is_none_or(|&p| p + DEADLINE_RACE_NS >= deadline(tick))
    };
    let late_ticks = (first as u64..=last as u64).filter(|&k| late(k)).count();
    // L1 (the settled standby) holds a tick of its turn only where the arbiter's rules (plant
    // arbiter.rs) say so: a tick it answered late or the tick after one (after a late answer the
    // plant still waits for it, a hiccup, so its next answer in time is applied although L1
    // answers sooner, ~50 us against its ~100); or, once it stayed away for the rejoin grace
    // (REJOIN_GRACE_TICKS late in a row: reported gone), until it has answered --takeover-ticks
    // ticks again (a returning controller re-earns the turn), and so too from its first answer
    // (a new controller earns it; the fallback may apply it before, where L1 missed a tick), or
    // where the plant's own notices report it gone and back. Two ticks of margin on each.
    let mut returning = returning_ticks(from..=last as u64, late);
    returning.extend(reported_returns(o.output("plant"), own_id));
    let unexplained = |&&i: &&usize| {
        let k = i as u64;
        !late(k) && !late(k - 1) && !returning.contains(&k)
    };
    let lost = (first..=last)
        .filter(|&i| o.rows[i].controller_id == Some(l1))
        .collect::<Vec<_>>();
    // A few such ticks remain on this VM (0-2 of ~1600 per run, in about one run of four):
    // isolated ticks whose answer the example stamped in time (100-850 us before the deadline)
    // and which the plant, waiting for it to the deadline, had not received there (a plant
    // instrumented for it printed "waited 986 us, missing [the example]" for one stamped 63 us
    // before). So the answer was not sent yet: the example, most likely, was descheduled
    // between stamping `publish_ns` and `send_copy` (`lqr_controller.py`), or its send took
    // longer than the race margin (not measured on its side). The stamps cannot tell that
    // from an arbiter fault, so a few are tolerated; an arbiter that ignored the priority or
    // the streak gives hundreds.
    let unexplained = lost
        .iter()
        .copied()
        .filter(|i| unexplained(&i))
        .collect::<Vec<_>>();
    assert!(
        unexplained.len() <= UNEXPLAINED_TICKS_ALLOWED,
        "L1 applied at {} ticks the arbiter's rules do not explain, more than \
         {UNEXPLAINED_TICKS_ALLOWED}:\n{}\n{runs:?}",
        unexplained.len(),
        timelines(&o, &answers, own_id, &unexplained)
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
    // How often an interpreter at normal priority is late depends on this VM's load (0-2 %
    // quiet, up to 15 % seen): not the protocol's to promise. It must still fly most of its
    // turn, and L1 may hold only what its late ticks explain (above).
    assert!(
        late_ticks * 4 <= window.len(),
        "{late_ticks} of the {} ticks of its turn answered late: {runs:?}",
        window.len()
    );
}

/// The ticks of `answering` (from the example's first answer on) at which it had not yet
/// answered the takeover streak since it joined or returned (plant arbiter.rs), with two
/// ticks' margin: at first, as a new controller (the arbiter may still apply it before, where
/// no settled controller answered a tick, and then L1 takes the turn back at its first miss
/// until the streak is there); and from the tick it had been away for the rejoin grace (that
/// many ticks answered `late` in a row), as a returning one.
fn returning_ticks(
    answering: std::ops::RangeInclusive<u64>,
    late: impl Fn(u64) -> bool,
) -> std::collections::BTreeSet<u64> {
    let (grace, takeover) = (
        quad_engine::plant::arbiter::REJOIN_GRACE_TICKS,
        quad_engine::plant::arbiter::DEFAULT_TAKEOVER_TICKS,
    );
    let mut returning = std::collections::BTreeSet::new();
    // It joins at the range's start: a new streak.
    let (mut late_in_a_row, mut answered_since) = (0, Some(0u64));
    for k in answering {
        late_in_a_row = if late(k) { late_in_a_row + 1 } else { 0 };
        if late_in_a_row + 1 >= grace {
            answered_since = Some(0);
        } else if let Some(n) = answered_since.as_mut() {
            *n += u64::from(!late(k));
        }
        if answered_since.is_some_and(|n| n <= takeover + 2) {
            returning.extend([k, k + 1, k + 2]);
        } else {
            answered_since = None;
        }
    }
    returning
}

#[test]
fn the_plants_own_reports_of_a_departure_and_a_return_are_read() {
    let out = "plant: controller 7 (priority 200) answering from tick 1492 (t = 1.492 s)\n\
               plant: controller 8 stopped answering at tick 1900 (t = 1.900 s); not waited ...\n\
               plant: controller 7 stopped answering at tick 2334 (t = 2.334 s); not waited ...\n\
               plant: controller 7 (priority 200) answering from tick 2423 (t = 2.423 s)\n";
    let r = reported_returns(out, 7);
    let takeover = quad_engine::plant::arbiter::DEFAULT_TAKEOVER_TICKS;
    assert!(r.contains(&1492) && r.contains(&(1492 + takeover)) && !r.contains(&1491));
    assert!(!r.contains(&1900) && !r.contains(&(1492 + takeover + 3)));
    let back = 2334 - quad_engine::plant::arbiter::REJOIN_GRACE_TICKS;
    assert!(r.contains(&back) && r.contains(&2400) && r.contains(&(2423 + takeover + 2)));
    assert!(!r.contains(&(back - 1)) && !r.contains(&(2423 + takeover + 3)));
    assert!(reported_returns(out, 9).is_empty());
}

#[test]
fn a_new_or_returning_example_earns_the_turn_and_a_hiccup_does_not_count() {
    let (grace, takeover) = (
        quad_engine::plant::arbiter::REJOIN_GRACE_TICKS,
        quad_engine::plant::arbiter::DEFAULT_TAKEOVER_TICKS,
    );
    // Joined at tick 0: new until it has answered the streak.
    let joined = returning_ticks(0..=1000, |_| false);
    assert!(joined.contains(&0) && joined.contains(&(takeover - 1)));
    assert!(!joined.contains(&(takeover + 5)));
    // A hiccup (fewer late ticks in a row than the grace) does not make it returning.
    let hiccup = 300..300 + grace - 2;
    assert_eq!(returning_ticks(0..=1000, |k| hiccup.contains(&k)), joined);
    // Away for the grace from tick 300: returning until it has answered the streak again.
    let away = 300..300 + grace;
    let r = returning_ticks(0..=1000, |k| away.contains(&k));
    let back = 300 + grace;
    assert!(r.contains(&(back + takeover - 1)) && !r.contains(&(back + takeover + 5)));
    assert!(!r.contains(&299));
    // Late ticks within the first streak delay it as they delay a returning one's.
    let slow = returning_ticks(0..=1000, |k| k % 2 == 1 && k < 60);
    assert!(slow.contains(&(takeover + 20)) && !slow.contains(&(takeover + 40)));
}
