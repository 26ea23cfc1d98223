//! `integration-tests` owns the checks that cross crate boundaries: the plant model against the
//! controller's linearisation, and (with the co-simulation) the real binaries started as
//! separate processes. The library holds [`Rng`], the tests' random-case generator,
//! [`Finished`], how every test ends a session (a process that failed on its own fails the
//! test), and [`own`], what the tests of controllers that are not this project's share: the process
//! harness (the one supervisor of child processes, `quad_cosim::Children`, and the processes'
//! command lines as their crates' types) lives in `quad_cosim`, the counting allocator in
//! `quad_wire::alloc_counter`.
//!
//! `tests/cosim.rs` runs the `plant`, `controller` and `fault-injector` executables found next to
//! the test executable. `cargo test --workspace` builds them first; `cargo test -p
//! integration-tests` alone does not rebuild them, so run `cargo build` before it.

/// How a test ends a session: [`quad_cosim::Session::finish`], then the test fails if a process
/// failed on its own ([`quad_cosim::Outcome::failure`]: it did not exit 0, and the session did
/// not kill it), naming it with its output. A run whose fault injector gave up waiting, say,
/// no longer passes for one that flew without it.
pub trait Finished {
    fn finished(self, timeout: std::time::Duration) -> quad_cosim::Outcome;
}

impl Finished for quad_cosim::Session {
    fn finished(self, timeout: std::time::Duration) -> quad_cosim::Outcome {
        let o = self.finish(timeout).expect("the session ends");
        if let Some(f) = o.failure() {
            panic!("{f}");
        }
        o
    }
}

/// A small deterministic generator for the tests' random cases (xorshift64*): a fixed seed
/// replays a failing case.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in `0..n`.
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }
    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The harness of the tests of controllers that are not this project's
/// (`examples/rust-lqr-controller`, `examples/python-lqr-controller`).
pub mod own {
    use controller::args::{ControllerArgs, ControllerCommand, DesignArgs};
    use plant::args::{ClockKind, PlantArgs};
    use quad_cli::l1::L1Args;
    use quad_cosim::{Binaries, CosimConfig, Injector, Outcome, unique_domain};
    use quad_engine::Vehicle;
    use quad_engine::control::{Algorithm, Design};
    use quad_engine::plant::core::LogRow;
    use quad_engine::record::answers::AnswerRow;
    use quad_engine::scenario::Scenario;
    use quad_engine::sim::runner::{RunConfig, run};
    use std::path::PathBuf;
    use std::time::Duration;

    /// The rotor-1 fault of section 5.1 at delta 0.6 from 0.5 s, 4 s (the lockstep cases of
    /// these tests and of failover.rs): what the fault injector sends and the in-process run
    /// is compared on.
    pub fn fault() -> Scenario {
        Scenario::hover_fault(1, 0.6, 0.5, 4.0).expect("a valid preset")
    }

    /// The plant's recommended realtime settings (README, "Timing"): FIFO 80 on CPU 1, memory
    /// locked.
    pub fn realtime_plant(p: &mut PlantArgs) {
        (p.fifo, p.cpu, p.mlockall) = (Some(80), Some(1), true);
    }

    /// A session of `algorithm` on its own domain under `dir` of the temporary directory.
    pub fn config(
        label: &str,
        dir: &str,
        clock: ClockKind,
        algorithm: Algorithm,
        injector: impl Into<Injector>,
    ) -> CosimConfig {
        let bins = Binaries::next_to_current_exe().expect("binaries built by cargo test");
        let mut cfg = CosimConfig::new(bins, &unique_domain(label), algorithm, injector);
        cfg.plant.clock = clock;
        cfg.stagger = Duration::from_millis(100);
        cfg.dir = std::env::temp_dir().join(dir);
        cfg
    }

    /// `controller design --json` written to a file of the run's directory named after the
    /// domain, as a user would.
    pub fn design_file(cfg: &CosimConfig) -> PathBuf {
        std::fs::create_dir_all(&cfg.dir).unwrap();
        let design = DesignArgs {
            json: true,
            l1: L1Args::default(),
        };
        let (program, args) = cfg.command(ControllerArgs {
            command: ControllerCommand::Design(design),
        });
        let out = std::process::Command::new(program)
            .args(args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let path = cfg.dir.join(format!("{}-design.json", cfg.domain));
        std::fs::write(&path, out.stdout).unwrap();
        path
    }

    /// Runs `program` with `leading` arguments, then `--design FILE --domain D`, as the only
    /// controller of a lockstep run of [`fault`] (a session on its own domain under `dir`), and
    /// checks it flew the in-process LQR run ([`assert_flew_the_in_process_lqr_run`]).
    pub fn fly_alone_in_lockstep(
        label: &str,
        dir: &str,
        program: PathBuf,
        leading: &[String],
    ) -> Outcome {
        let mut cfg = config(label, dir, ClockKind::Lockstep, Algorithm::Lqr, fault());
        let design = design_file(&cfg);
        let mut args = leading.to_vec();
        args.extend(["--design".into(), design.display().to_string()]);
        args.extend(["--domain".into(), cfg.domain.clone()]);
        cfg.own_controller = Some((program, args));
        let session = quad_cosim::Session::start(cfg).expect("the session starts");
        let o = session
            .finish(Duration::from_secs(120))
            .expect("the run ends");
        let _ = std::fs::remove_file(design);
        assert_flew_the_in_process_lqr_run(&o);
        o
    }

    /// The lockstep run of [`fault`] flew what `bench run --controller lqr` flies: every tick
    /// within 1e-9 in state and command, every command labelled the outside law's (the
    /// examples' LQR is a law of their own).
    pub fn assert_flew_the_in_process_lqr_run(o: &Outcome) {
        if let Some(f) = o.failure() {
            panic!("{f}");
        }
        let got = o.records();
        let d = Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap();
        let want = run(&d, &fault(), &RunConfig::new(Algorithm::Lqr)).unwrap();
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(&want) {
            assert_eq!(g.tick, w.tick);
            let dx = (g.x - w.x).amax();
            let du = (g.u - w.u).amax();
            assert!(
                dx <= 1e-9 && du <= 1e-9,
                "tick {}: |dx| {dx:e}, |du| {du:e}",
                g.tick
            );
            assert_eq!(g.controller, Algorithm::Own, "tick {}", g.tick);
        }
    }

    /// The takeover case: 6 s at hover, realtime, `controller run --algorithm l1 --priority
    /// 100`; the plant and it at the recommended settings (README, "Timing": FIFO 80 and 79 on
    /// CPU 1, so that the standby never starves; the example runs at normal priority), and a
    /// long command timeout: the takeover is under test, not the watchdog (this VM stalls for
    /// 10-25 ms now and then).
    pub fn takeover_config(label: &str, dir: &str) -> CosimConfig {
        let mut cfg = config(
            label,
            dir,
            ClockKind::Realtime,
            Algorithm::L1,
            Scenario::hover(6.0).expect("a valid preset"),
        );
        realtime_plant(&mut cfg.plant);
        cfg.plant.command_timeout = 100;
        let c = &mut cfg.controller;
        (c.priority, c.fifo, c.cpu) = (100, Some(79), Some(1));
        cfg
    }

    /// Runs of a takeover test at most: a run the machine spoiled (the loop itself stalled
    /// for a quarter of its deadlines, so that the example never took over) is run again.
    pub const TAKEOVER_ATTEMPTS: usize = 3;

    /// Who flew a takeover run, as [`assert_took_over_and_handed_back`] found it.
    pub struct Turn {
        /// `controller run`'s id (L1).
        pub l1: u64,
        /// The first and last tick whose applied command was the example's.
        pub first: usize,
        pub last: usize,
        /// Who was applied, as runs of ticks: `(id, failsafe, count)`.
        pub runs: Vec<(Option<u64>, bool, usize)>,
    }

    /// The takeover run of 6000 ticks: every tick logged once and in order; L1 until the
    /// example `own_id` has answered --takeover-ticks (100) ticks in a row (the ticks before
    /// any answer hold the hover voltage), the example from after 1 s for at least 0.5 s until
    /// it is killed, L1 to the end; in the example's turn only it or L1 (a tick it answers late
    /// applies L1's answer: [`explain_turn`] explains each such tick). No failsafe tick but,
    /// outside the example's turn, one that `machines` says a stall of the machine caused.
    pub fn assert_took_over_and_handed_back(
        o: &Outcome,
        own_id: u64,
        machines: &dyn Fn(&LogRow) -> bool,
    ) -> Turn {
        let mut runs: Vec<(Option<u64>, bool, usize)> = Vec::new();
        for r in &o.rows {
            match runs.last_mut() {
                Some((id, fs, n)) if *id == r.controller_id && *fs == r.failsafe => *n += 1,
                _ => runs.push((r.controller_id, r.failsafe, 1)),
            }
        }
        let l1 = o
            .rows
            .iter()
            .find(|r| r.algorithm == Some(Algorithm::L1))
            .and_then(|r| r.controller_id)
            .expect("L1 flew first");
        assert_eq!(o.rows.len(), 6000);
        assert!(o.rows.iter().enumerate().all(|(i, r)| r.tick == i as u64));
        let first = o
            .rows
            .iter()
            .position(|r| r.controller_id == Some(own_id))
            .expect("the example's commands were never applied");
        let last = o
            .rows
            .iter()
            .rposition(|r| r.controller_id == Some(own_id))
            .unwrap();
        assert!(
            first > 1000 && last > first + 500 && last < 5900,
            "{first}..{last}: {runs:?}"
        );
        let l1_or_the_machines = |r: &LogRow| {
            (r.controller_id == Some(l1) && !r.failsafe) || (r.failsafe && machines(r))
        };
        assert!(
            o.rows[..first]
                .iter()
                .skip_while(|r| r.controller_id.is_none() && !r.failsafe)
                .chain(&o.rows[last + 1..])
                .all(l1_or_the_machines),
            "{runs:?}\n{}",
            o.output("plant")
        );
        assert!(
            o.rows[first..=last]
                .iter()
                .all(|r| !r.failsafe
                    && (r.controller_id == Some(own_id) || r.controller_id == Some(l1))),
            "a failsafe tick or another controller in the example's turn: {runs:?}"
        );
        Turn {
            l1,
            first,
            last,
            runs,
        }
    }

    /// Explains from the plant's answer table every tick of `id`'s turn (ticks `first..=last`
    /// of `o`) that applied another controller, and counts the reasons; panics at a tick it
    /// cannot explain. Each run of such ticks begins where `id`, applied at the tick before
    /// and so waited for, failed: its row says absent, late or refused; or after a stall in
    /// which no answer came for the rejoin grace (the `REJOIN_GRACE_TICKS - 1` ticks before
    /// all held, a miss, so that this tick is the grace's since its last answer), so that `id`
    /// is not waited for any more and has no row. The rest of a run follows from the
    /// rules: more failures, a streak begun again (after it was reported gone), or no row of
    /// its own but for answers to other ticks (not present: dropped, and joining again).
    pub fn explain_turn(
        o: &Outcome,
        id: u64,
        first: usize,
        last: usize,
    ) -> std::collections::BTreeMap<String, usize> {
        let turn = &o.rows[first..=last];
        let row = |t: u64| {
            o.answers.iter().find(|a| {
                a.tick == t
                    && a.controller == Some(id)
                    && !["other-tick", "priority-taken"].contains(&&*a.answer)
            })
        };
        let failed = |a: &AnswerRow| {
            a.answer == "absent" || a.answer == "late" || a.answer.starts_with("refused")
        };
        let mut why = std::collections::BTreeMap::new();
        for (i, r) in turn.iter().enumerate() {
            if r.controller_id == Some(id) {
                continue;
            }
            let starts_a_run = i == 0 || turn[i - 1].controller_id == Some(id);
            let grace = quad_engine::plant::arbiter::REJOIN_GRACE_TICKS as usize;
            let k = first + i;
            let after_a_stall = k + 1 >= grace && o.rows[k + 1 - grace..k].iter().all(|r| r.miss);
            let reason = match row(r.tick) {
                Some(a) if failed(a) => a.answer.clone(),
                None if starts_a_run && after_a_stall => "gone in a stall".into(),
                Some(a)
                    if !starts_a_run && a.answer == "not-chosen" && a.why.starts_with("streak") =>
                {
                    "streak".into()
                }
                None if !starts_a_run => "not present".into(),
                _ => {
                    let at: Vec<_> = o.answers.iter().filter(|a| a.tick == r.tick).collect();
                    panic!(
                        "tick {} applied {:?}, unexplained (the first of its run: {starts_a_run}): {at:?}",
                        r.tick, r.controller_id
                    )
                }
            };
            *why.entry(reason).or_default() += 1;
        }
        why
    }

    #[cfg(test)]
    mod tests {
        use super::*;
        use quad_engine::plant::arbiter::REJOIN_GRACE_TICKS;
        use quad_engine::plant::core::LogRow;
        use quad_engine::plant::effects::Effects;

        /// The controller whose turn is explained.
        const OWN: u64 = 1;

        /// Ticks 0-9 applied to [`OWN`], each answered in time; then `stall` ticks in which
        /// neither controller answers (held, a miss; `OWN` absent); then a tick that standby 2
        /// answers alone, with no row of `OWN`'s (not waited for any more); then `OWN` again.
        fn stalled(stall: u64) -> Outcome {
            let own = OWN;
            let row = |tick, controller_id, miss| LogRow {
                tick,
                controller_id: Some(controller_id),
                miss,
                ..LogRow::example()
            };
            let answer = |tick, controller, answer: &str| AnswerRow {
                tick,
                controller: Some(controller),
                answer: answer.into(),
                ..AnswerRow::default()
            };
            let mut rows: Vec<LogRow> = (0..10).map(|t| row(t, own, false)).collect();
            let mut answers: Vec<AnswerRow> = (0..10).map(|t| answer(t, own, "applied")).collect();
            for t in 10..10 + stall {
                rows.push(row(t, own, true));
                answers.push(answer(t, own, "absent"));
            }
            let back = 10 + stall;
            rows.push(row(back, 2, false));
            answers.push(answer(back, 2, "applied"));
            rows.push(row(back + 1, own, false));
            answers.push(answer(back + 1, own, "applied"));
            Outcome {
                rows,
                answers,
                effects: Effects::OFF,
                initial: Algorithm::Lqr,
                processes: Vec::new(),
                killed: Vec::new(),
            }
        }

        /// A takeover run: L1 (id 7) to tick 1099, [`OWN`] 1100-1700, L1 to the end, with
        /// 14 failsafe ticks from tick `failsafe_at`.
        fn taken_over_with_failsafe_at(failsafe_at: u64) -> Outcome {
            let rows = (0..6000)
                .map(|tick| {
                    let (id, algorithm) = match tick {
                        1100..=1700 => (OWN, Algorithm::Lqr),
                        _ => (7, Algorithm::L1),
                    };
                    let failsafe = (failsafe_at..failsafe_at + 14).contains(&tick);
                    LogRow {
                        tick,
                        controller_id: (!failsafe).then_some(id),
                        algorithm: (!failsafe).then_some(algorithm),
                        failsafe,
                        ..LogRow::example()
                    }
                })
                .collect();
            Outcome {
                rows,
                answers: Vec::new(),
                effects: Effects::OFF,
                initial: Algorithm::L1,
                processes: Vec::new(),
                killed: Vec::new(),
            }
        }

        #[test]
        fn a_failsafe_outside_the_turn_passes_only_as_the_machines() {
            let o = taken_over_with_failsafe_at(3000);
            let t = assert_took_over_and_handed_back(&o, OWN, &|_| true);
            assert_eq!((t.l1, t.first, t.last), (7, 1100, 1700));
            let own_doing = std::panic::catch_unwind(|| {
                assert_took_over_and_handed_back(&o, OWN, &|_| false);
            });
            assert!(own_doing.is_err());
        }

        #[test]
        #[should_panic(expected = "a failsafe tick or another controller in the example's turn")]
        fn a_failsafe_in_the_turn_fails_even_as_the_machines() {
            let o = taken_over_with_failsafe_at(1400);
            assert_took_over_and_handed_back(&o, OWN, &|_| true);
        }

        #[test]
        fn a_stall_as_long_as_the_grace_explains_the_tick_after_it() {
            // Silent for the grace: not waited for at the tick after, so it has no row there.
            let o = stalled(REJOIN_GRACE_TICKS - 1);
            let why = explain_turn(&o, OWN, 0, o.rows.len() - 1);
            assert_eq!(why.get("gone in a stall"), Some(&1), "{why:?}");
        }

        #[test]
        #[should_panic(expected = "unexplained")]
        fn a_shorter_stall_leaves_a_missing_row_unexplained() {
            let o = stalled(REJOIN_GRACE_TICKS - 2);
            explain_turn(&o, OWN, 0, o.rows.len() - 1);
        }
    }
}
