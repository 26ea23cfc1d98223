//! The plant's side of the iceoryx2 transport ([`IpcPort`]), as [`run_tick`](quad_engine::plant::core::run_tick) sees it: the
//! state and reference out, every controller's answer in (the arbiter picks one), the waits
//! for them, and the log.

use super::ports::Ports;
use super::{Clock, PlantConfig, PlantError};
use crate::log::{LogItem, LogSender};
use crate::realtime::WaitStrategy;
use iceoryx2::port::ReceiveError;
use iceoryx2::prelude::PortFactory;
use iceoryx2::sample::Sample;
use quad_engine::plant::arbiter::{Arbiter, Decision, Offer};
use quad_engine::plant::core::{LogRow, Notice, PlantCore, PlantPort, Reply, check_command};
use quad_wire::TICK_PERIOD_NS;
use quad_wire::ipc::{
    self, CommandV1, Ipc, NONE, ReferenceV1, StateV1, UpdateConnections, failed, monotonic_ns,
    shutdown_requested,
};
use std::time::Duration;

/// The plant's side of the iceoryx2 transport, as
/// [`run_tick`](quad_engine::plant::core::run_tick) sees it.
pub(super) struct IpcPort {
    pub(super) ports: Ports,
    pub(super) log: LogSender,
    clock: Clock,
    wait: WaitStrategy,
    spin_margin_ns: u64,
    /// The command for the current tick must be published before this (monotonic ns).
    pub(super) deadline_ns: u64,
    pub(super) published: u64,
    controller_gone_said: bool,
    /// When the state of the current tick was published (monotonic ns).
    published_ns: u64,
    /// The row of a missed tick, held back one tick so that it can carry the stamps of the
    /// late answer (which says which stage was late) if that arrives during the next tick.
    late: Option<LogRow>,
    /// The controllers on the domain and the answers to the current tick (warm standby).
    arbiter: Arbiter,
    /// The command-ready wait, with its budget against a client that floods the event.
    wake_ups: ipc::WakeUps,
    /// Commands refused before the arbiter saw them (NaN, infinite, unknown algorithm).
    pub(super) rejected: u64,
    /// Controller whose priority clash was reported last (reported once).
    clash_said: u64,
    /// The tick of the last row logged, and whether the failsafe was applied over it (for the
    /// arbiter's record of that tick, finished one tick later).
    last_failsafe: (u64, bool),
    /// The command samples of one pass of `take_answers`, held to its end. iceoryx2 lends a
    /// subscriber at most `subscriber_max_borrowed_samples` samples of one publisher at a time
    /// and passes that publisher by while they are out, so a pass reads at most that many of
    /// each publisher's queue and reaches every controller's answer, whatever the others
    /// publish and whatever the order of their queues. Read to its end, the queue of a client
    /// that publishes as fast as it can refills as fast as the plant reads it, and the plant
    /// (FIFO 80) keeps its CPU from the controller beside it (docs/protocol.md, "Limits and
    /// surprises"). Its capacity (every publisher's limit) is set before the run.
    held: Vec<Sample<Ipc, CommandV1, ()>>,
}

/// Samples one pass of `take_answers` can hold: every publisher's borrow limit, as the
/// service (whoever created it) states both, and the connections of publishers that left.
fn held_capacity(ports: &Ports) -> usize {
    let c = ports.command_service.static_config();
    (c.max_publishers() + 1) * c.subscriber_max_borrowed_samples()
}

/// Spinning lockstep: how long the plant busy-polls for a command before it blocks.
const SPIN_BUDGET_NS: u64 = 2_000_000;

/// How often a lockstep plant that waits for a command checks for a controller.
const PRESENCE_CHECK_NS: u64 = 200_000_000;

/// How often a lockstep plant waiting for a controller's answer asks iceoryx2 whether that
/// controller is still alive (dead-node detection) and drops the ones behind
/// (`Arbiter::drop_behind`), and how long it waits for a live one that does not answer while
/// the others have.
const LIVENESS_CHECK_NS: u64 = 5_000_000;
const STANDBY_PATIENCE_NS: u64 = 1_000_000_000;

impl IpcPort {
    pub(super) fn new(cfg: &PlantConfig, ports: Ports, log: LogSender) -> Self {
        Self {
            log,
            clock: cfg.clock,
            wait: cfg.wait,
            spin_margin_ns: cfg.spin_margin_ns,
            deadline_ns: u64::MAX,
            published: 0,
            controller_gone_said: false,
            published_ns: 0,
            late: None,
            arbiter: Arbiter::new(cfg.takeover_ticks).with_catch_up(cfg.clock != Clock::Realtime),
            wake_ups: ipc::WakeUps::default(),
            rejected: 0,
            clash_said: NONE,
            last_failsafe: (NONE, false),
            held: Vec::with_capacity(held_capacity(&ports)),
            ports,
        }
    }

    /// Logs the row of a tick; the row of a miss waits one tick for its late answer. Rows
    /// stay in tick order.
    pub(super) fn log_row(&mut self, row: LogRow) {
        if let Some(d) = self.arbiter.finished() {
            self.log_answers(d);
        }
        self.last_failsafe = (row.tick, row.failsafe);
        self.flush_late();
        if row.miss {
            self.late = Some(row);
        } else {
            self.log.push(LogItem::Row(row));
        }
    }

    /// Logs the arbiter's record of a tick (the answer table's rows), with whether the
    /// failsafe was applied over it.
    fn log_answers(&mut self, mut d: Decision) {
        d.failsafe = self.last_failsafe == (d.tick, true);
        self.log.push(LogItem::Answers(d));
    }

    /// At the end of the run: logs the arbiter's records not logged yet (the last tick's, and
    /// the one before if the run stopped before its row).
    pub(super) fn flush_answers(&mut self) {
        if let Some(d) = self.arbiter.finished() {
            self.log_answers(d);
        }
        if let Some(d) = self.arbiter.decided().copied() {
            self.log_answers(d);
        }
    }

    /// Logs the held row of a miss, if any.
    pub(super) fn flush_late(&mut self) {
        if let Some(held) = self.late.take() {
            self.log.push(LogItem::Row(held));
        }
    }

    /// Offers every command received in this pass to the arbiter, at most
    /// `subscriber_max_borrowed_samples` of each publisher (see `IpcPort::held`). In time means
    /// published (CLOCK_MONOTONIC, system-wide) before tick k+1 starts, even if this loop was
    /// descheduled and sees it later. Invalid answers to this tick are refused here, counted
    /// and reported, and offered as refused: their controller has answered (it is not waited
    /// for again), a standby's valid answer is applied instead (`Arbiter::refuse`). A late
    /// answer to a held missed row gives that row its stamps. Returns whether samples wait
    /// beyond the pass (a publisher with more than its limit).
    fn take_answers(&mut self, tick: u64) -> Result<bool, PlantError> {
        let mut more = true;
        while self.held.len() < self.held.capacity() {
            let s = match self.ports.command.receive() {
                Ok(Some(s)) => s,
                Ok(None) => {
                    more = false;
                    break;
                }
                // Each publisher with more is at its borrow limit: the rest is the next pass's.
                Err(ReceiveError::ExceedsMaxBorrows) => break,
                Err(e) => return Err(failed("receiving commands")(e).into()),
            };
            let now = monotonic_ns();
            // In time: published before its tick's deadline; an answer to the tick just left
            // had that tick's, one period before this one's (realtime; lockstep has none).
            let deadline = if s.tick + 1 == tick {
                self.deadline_ns.saturating_sub(TICK_PERIOD_NS)
            } else {
                self.deadline_ns
            };
            let in_time = s.publish_ns < deadline;
            let offer = match (s.tick == tick).then(|| check_command(&s)) {
                Some(Err(why)) => {
                    self.rejected += 1;
                    self.log.push(LogItem::Notice(Notice::RejectedCommand {
                        tick,
                        controller: s.controller_id,
                        why,
                    }));
                    self.arbiter.refuse(&s, why, in_time, now)
                }
                _ => self.arbiter.offer(&s, in_time, now),
            };
            if matches!(offer, Offer::Kept | Offer::Joined { .. }) {
                self.wake_ups.progress();
            }
            self.report_offer(tick, offer);
            if s.tick != tick
                && let Some(row) = self.late.as_mut()
                && s.tick == row.tick
                && row.command_receive_ns == 0
            {
                row.answer_stamps(&s, now);
            }
            self.held.push(s);
        }
        self.held.clear();
        Ok(more)
    }

    /// Logs a controller joining, or a priority clash (once per controller).
    fn report_offer(&mut self, tick: u64, offer: Offer) {
        let n = match offer {
            Offer::Joined { id, priority } => Notice::ControllerJoined {
                tick,
                controller: id,
                priority,
            },
            Offer::PriorityTaken {
                id,
                priority,
                holder,
            } if id != self.clash_said => {
                self.clash_said = id;
                Notice::PriorityTaken {
                    tick,
                    controller: id,
                    priority,
                    holder,
                }
            }
            _ => return,
        };
        self.log.push(LogItem::Notice(n));
    }

    /// In lockstep, says once when no controller is there, and lets a controller that joins
    /// get the reference and state history.
    fn check_presence(&mut self, tick: u64) {
        let _ = self.ports.reference.update_connections();
        let _ = self.ports.state.update_connections();
        if !self.ports.controller_present() && !self.controller_gone_said {
            println!(
                "plant: no controller on domain {} at tick {tick}; waiting for a controller",
                self.ports.name()
            );
            self.controller_gone_said = true;
        }
    }

    /// Lockstep: drops the controllers the plant waits for that are behind
    /// ([`CATCH_UP_PATIENCE_NS`](quad_engine::plant::arbiter::CATCH_UP_PATIENCE_NS) after they
    /// caught up), that iceoryx2 finds dead, and live
    /// ones that let the others wait longer than [`STANDBY_PATIENCE_NS`].
    fn check_liveness(&mut self, tick: u64, waited_ns: u64) {
        let log = &mut self.log;
        self.arbiter.drop_behind(monotonic_ns(), |controller| {
            log.push(LogItem::Notice(Notice::ControllerBehind {
                tick,
                controller,
            }))
        });
        let alive = ipc::alive_node_pids();
        let _ = self.ports.domain.node.try_cleanup_dead_nodes();
        let others_answered = self.arbiter.any_answer();
        let mut left = [None; quad_engine::plant::arbiter::MAX_CONTROLLERS];
        for (slot, p) in left.iter_mut().zip(self.arbiter.missing()) {
            let dead = alive.binary_search(&p.id).is_err();
            if dead || (others_answered && waited_ns > STANDBY_PATIENCE_NS) {
                *slot = Some((p.id, dead));
            }
        }
        for (id, dead) in left.into_iter().flatten() {
            self.arbiter.gone(id);
            self.log.push(LogItem::Notice(Notice::ControllerLeft {
                tick,
                controller: id,
                dead,
            }));
        }
    }

    /// Ends the arbiter's tick with its choice, logging a change of source and the
    /// controllers that stopped answering.
    fn decide(&mut self, tick: u64) -> Option<(CommandV1, u64)> {
        let choice = self.arbiter.choice();
        let before = self.arbiter.source();
        let applied = choice.map(|(c, _)| c.controller_id);
        let log = &mut self.log;
        self.arbiter.end(applied, |id| {
            log.push(LogItem::Notice(Notice::ControllerLeft {
                tick,
                controller: id,
                dead: false,
            }))
        });
        if let Some(to) = applied
            && applied != before
        {
            self.log.push(LogItem::Notice(Notice::SourceChanged {
                tick,
                from: before,
                to,
            }));
        }
        choice
    }

    /// Waits a little for the next command, as the clock and wait strategy say.
    fn wait_for_command(&self, now: u64) {
        let left = self.deadline_ns.saturating_sub(now);
        let l = &self.ports.command_ready;
        match (self.clock, self.wait) {
            // Spinning lockstep: both ends busy-poll, so a tick costs the IPC, not a wake-up;
            // past the spin budget the controller is not running (descheduled, gone), and the
            // plant blocks instead, leaving the CPU to it.
            (Clock::Lockstep { .. }, WaitStrategy::Spin)
                if now.saturating_sub(self.published_ns) < SPIN_BUDGET_NS =>
            {
                std::hint::spin_loop()
            }
            (Clock::Lockstep { .. }, WaitStrategy::Spin) => {
                self.wake_ups.wait(l, Duration::from_millis(1))
            }
            (Clock::Lockstep { .. }, _) => self.wake_ups.wait(l, Duration::from_millis(5)),
            (Clock::Realtime, WaitStrategy::Spin) => std::hint::spin_loop(),
            (Clock::Realtime, WaitStrategy::Sleep) => {
                self.wake_ups.wait(l, Duration::from_nanos(left))
            }
            (Clock::Realtime, WaitStrategy::Hybrid) if left > self.spin_margin_ns => self
                .wake_ups
                .wait(l, Duration::from_nanos(left - self.spin_margin_ns)),
            (Clock::Realtime, WaitStrategy::Hybrid) => std::hint::spin_loop(),
        }
    }

    /// A pass left samples for the next (a publisher sent more than its borrow limit since the
    /// last): a step of [`ipc::FLOODED_STEP`] at most, to the deadline, before the next pass.
    /// A pause, not a spin, so that the controllers below the plant's priority on its CPU run
    /// (a client that floods the service keeps the plant in these steps: a few samples per
    /// step); not the wake-up wait, whose notifications an earlier wait may have taken.
    fn pause_for_more(&self, now: u64) {
        let left = Duration::from_nanos(self.deadline_ns.saturating_sub(now));
        std::thread::sleep(left.min(ipc::FLOODED_STEP));
    }

    /// Lockstep bookkeeping while waiting: presence messages, and dead controllers.
    fn lockstep_checks(&mut self, tick: u64, waited: u64, checks: &mut (u64, u64)) {
        if waited > checks.0 + PRESENCE_CHECK_NS {
            checks.0 = waited;
            self.check_presence(tick);
        }
        if self.arbiter.waiting() && waited > checks.1 + LIVENESS_CHECK_NS {
            checks.1 = waited;
            self.check_liveness(tick, waited);
        }
    }
}

impl PlantPort for IpcPort {
    type Error = PlantError;

    fn receive_events(&mut self, core: &mut PlantCore) -> Result<(), PlantError> {
        let log = &mut self.log;
        self.ports
            .receive_events(core, |n| log.push(LogItem::Notice(n)))
    }

    fn publish_reference(&mut self, r: &ReferenceV1) -> Result<(), PlantError> {
        self.ports
            .reference
            .send_copy(*r)
            .map_err(failed("publishing the reference"))?;
        Ok(())
    }

    fn now_ns(&self) -> u64 {
        monotonic_ns()
    }

    fn publish_state(&mut self, s: &StateV1) -> Result<(), PlantError> {
        // A controller that joined since the last change gets the reference in force (the
        // history) before the state that names it. Cheap when nobody joined.
        let _ = self.ports.reference.update_connections();
        self.ports
            .state
            .send_copy(*s)
            .map_err(failed("publishing the state"))?;
        self.published += 1;
        self.published_ns = s.publish_ns;
        let _ = self.ports.state_ready.notify();
        Ok(())
    }

    /// Waits until every present controller has answered `tick` (realtime: or the deadline
    /// has come), then applies the arbiter's choice. With no controller present, the first
    /// answer is taken (lockstep waits for one however long it takes). With refused answers
    /// only, the tick is one without a valid answer: [`Reply::Missed`] (the held command,
    /// then the watchdog's failsafe).
    fn command(&mut self, tick: u64) -> Result<Reply, PlantError> {
        self.arbiter.begin(tick);
        let started = monotonic_ns();
        let mut checks = (0, 0);
        loop {
            let more = self.take_answers(tick)?;
            let answered = self.arbiter.any_answer();
            if !self.arbiter.waiting() && answered {
                break;
            }
            let now = monotonic_ns();
            if now >= self.deadline_ns {
                break;
            }
            if shutdown_requested() {
                return Ok(Reply::Stopped);
            }
            if self.clock != Clock::Realtime {
                self.lockstep_checks(tick, now - started, &mut checks);
            }
            if more {
                // Their notifications may all have been taken: a short pause, not the wait.
                self.pause_for_more(now);
            } else {
                self.wait_for_command(now);
            }
        }
        self.arbiter.set_times(self.deadline_ns, monotonic_ns());
        Ok(match self.decide(tick) {
            Some((c, at)) => {
                self.controller_gone_said = false;
                Reply::Command(c, at)
            }
            None => Reply::Missed,
        })
    }

    fn notice(&mut self, n: Notice) {
        self.log.push(LogItem::Notice(n));
    }
}
