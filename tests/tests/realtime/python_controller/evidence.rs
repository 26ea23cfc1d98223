//! What the takeover test reads besides the plant's log: the plant's own notices of a
//! departure and a return, every answer the example published (a watcher on the command
//! service), and the ticks at which the arbiter's rules still hold the example back.

use super::*;

/// The ticks at which the plant itself, by its notices, held controller `id` for away or
/// returning: from the rejoin grace before each "stopped answering at tick A" to the takeover
/// streak (and two ticks) after the next "answering from tick B". The plant judged an answer
/// by its own look before the deadline, which the example's stamps cannot show (one run here
/// had the example stop answering for 90 ticks by the plant's view, every answer stamped in
/// time). Its notices are rate-limited (`plant::log::CONTROLLER_NOTICES_PER_SECOND`); one
/// left out here makes the check stricter, not looser.
pub(super) fn reported_returns(plant: &str, id: u64) -> std::collections::BTreeSet<u64> {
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
pub(super) fn timelines(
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

/// The `p`-quantile of `v` (sorted here), in microseconds.
pub(super) fn quantile_us(v: &mut [u64], p: f64) -> f64 {
    v.sort_unstable();
    v[((v.len() - 1) as f64 * p).round() as usize] as f64 / 1e3
}

/// Every command published on a domain while it runs, as `(controller_id, tick, publish_ns)`:
/// the plant's log keeps the stamps of the applied command only, this sees every answer of the
/// example, also those that came too late to be applied.
pub(super) struct CommandWatch {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<Vec<(u64, u64, u64)>>>,
}

impl CommandWatch {
    pub(super) fn start(domain: &str) -> Self {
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

    pub(super) fn finish(mut self) -> Vec<(u64, u64, u64)> {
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

/// The ticks of `answering` (from the example's first answer on) at which it had not yet
/// answered the takeover streak since it joined or returned (plant arbiter.rs), with two
/// ticks' margin: at first, as a new controller (the arbiter may still apply it before, where
/// no settled controller answered a tick, and then L1 takes the turn back at its first miss
/// until the streak is there); and from the tick it had been away for the rejoin grace (that
/// many ticks answered `late` in a row), as a returning one.
pub(super) fn returning_ticks(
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
