//! The raw iceoryx2 ping-pong: the pinger (this process, the plant's stand-in) against the
//! `ipc-echo` child (the controller's).

use super::echo::{EchoArgs, EchoChild, find_echo, ping_state, trip_times};
use super::placement::{Placement, PlacementReport};
use super::{BaselineError, PERIOD_NS, SPIN_MARGIN_NS, check_schedule};
use crate::timing::latency::{histogram, record};
use counting_alloc::allocations;
use hdrhistogram::Histogram;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use plant::realtime::{WaitStrategy, wait_until};
use quad_wire::ipc::{
    self, CommandV1, Domain, NONE, STATE_FINAL, StateV1, check_domain, failed, monotonic_ns,
};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// How the pinger paces its round trips.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Pacing {
    /// One round trip per deadline `t0 + k * period`, none skipped (the realtime loop).
    #[default]
    Deadlines,
    /// No deadlines: each state goes out as soon as the last reply is taken (the lockstep
    /// loop's pattern); [`PingPongResult::publish_lateness`] is then the pinger's turnaround
    /// (publish minus the previous reply's receipt), and no reply counts as late.
    BackToBack,
    /// One state per deadline, not waited for: the pinger goes straight back to its timer
    /// and takes the replies (without waiting) at its next wake-up. Only
    /// [`PingPongResult::publish_lateness`] is recorded: the timer's lateness with the echo,
    /// the controller's stand-in, woken and answering once per tick as in the loop.
    TimerOnly,
}

/// How to run [`ping_pong`].
#[derive(Clone, Debug, PartialEq)]
pub struct PingPongConfig {
    /// How the pinger waits for each deadline and for the reply (the plant's `--wait`).
    pub wait: WaitStrategy,
    /// Deadlines (the default), back to back, or the timer with the echo answering.
    pub pacing: Pacing,
    /// Hybrid: the spin margin, ns.
    pub spin_margin_ns: u64,
    /// Deadline spacing, ns.
    pub period_ns: u64,
    /// Measured round trips (one per deadline).
    pub round_trips: u64,
    /// Unmeasured round trips first (connections, page faults, caches).
    pub warmup: u64,
    /// Where the pinger thread runs (the plant's settings).
    pub pinger: Placement,
    /// Where the echo runs (the controller's settings).
    pub echo: Placement,
    /// The echo busy-polls (`controller run --spin`) instead of blocking on the event.
    pub echo_spin: bool,
    /// The echo executable; default: [`find_echo`]`(None)`.
    pub echo_exe: Option<PathBuf>,
    /// The domain; default: `quad_cosim::unique_domain("baseline")`.
    pub domain: Option<String>,
    /// Give up on a reply after this long.
    pub reply_timeout: Duration,
    /// Give up on the echo's start after this long.
    pub start_timeout: Duration,
}

impl PingPongConfig {
    /// `round_trips` deadlines 1 ms apart, 100 warm-up trips, blocking echo, default placements.
    pub fn new(wait: WaitStrategy, round_trips: u64) -> Self {
        Self {
            wait,
            pacing: Pacing::Deadlines,
            spin_margin_ns: SPIN_MARGIN_NS,
            period_ns: PERIOD_NS,
            round_trips,
            warmup: 100,
            pinger: Placement::default(),
            echo: Placement::default(),
            echo_spin: false,
            echo_exe: None,
            domain: None,
            reply_timeout: Duration::from_secs(1),
            start_timeout: Duration::from_secs(10),
        }
    }

    fn echo_args(&self, domain: &str) -> EchoArgs {
        EchoArgs {
            domain: domain.to_string(),
            spin: self.echo_spin,
            fifo: self.echo.fifo,
            cpu: self.echo.cpu,
            mlockall: self.echo.mlockall,
            idle_timeout: (self.start_timeout + self.reply_timeout)
                .as_secs_f64()
                .max(1.0),
        }
    }
}

/// What [`ping_pong`] measured, ns, one sample per round trip in each histogram
/// ([`Pacing::TimerOnly`]: only [`PingPongResult::publish_lateness`], the others are empty).
#[derive(Debug)]
pub struct PingPongResult {
    /// How the round trips were paced.
    pub pacing: Pacing,
    /// Reply received - state published (the plant's `receive_ns - publish_ns`).
    pub round_trip: Histogram<u64>,
    /// State published -> echo received it (one way, includes the echo's wake-up).
    pub state_delivery: Histogram<u64>,
    /// Echo published -> pinger received it (one way, includes the pinger's wake-up).
    pub command_delivery: Histogram<u64>,
    /// State published - its deadline: the pinger's own timer lateness (the bare timer's
    /// quantity, under IPC load); [`Pacing::BackToBack`]: the pinger's turnaround.
    pub publish_lateness: Histogram<u64>,
    /// Replies published at or after the next deadline: what the plant would count as
    /// deadline misses (0 back to back: there are no deadlines).
    pub late_replies: u64,
    /// Replies the pinger took (every state is answered: as many as round trips).
    pub replies: u64,
    /// What the pinger thread's placement got.
    pub pinger_placement: PlacementReport,
    /// The echo's ready line: its wait mode and its placement as it applied it.
    pub echo_report: String,
    /// The echo's process id (gone, reaped, when this returns).
    pub echo_pid: u32,
    /// The domain the services were named in.
    pub domain: String,
    /// Heap allocations of the pinger's measured loop (counted as
    /// [`super::TimerRun::loop_allocations`] is): iceoryx2 0.10 allocates one per published sample.
    pub loop_allocations: u64,
}

/// Raw iceoryx2 ping-pong with the loop's payload types: starts the `ipc-echo` child (killed
/// and reaped however this returns, panics included), then, in a pinger thread with
/// `cfg.pinger`'s placement, publishes a [`StateV1`] at each deadline `t0 + k * period`
/// (waited for with `cfg.wait`, as the plant waits for a tick), notifies, and waits for the
/// [`CommandV1`] reply as the plant waits for a command. Deadlines are never skipped: a slow
/// reply delays the next publish, which [`PingPongResult::publish_lateness`] records.
pub fn ping_pong(cfg: &PingPongConfig) -> Result<PingPongResult, BaselineError> {
    check_schedule(cfg.period_ns, cfg.round_trips)?;
    let program = find_echo(cfg.echo_exe.as_deref())?;
    let domain = match &cfg.domain {
        Some(d) => check_domain(d)?,
        None => quad_cosim::unique_domain("baseline"),
    };
    let mut echo = EchoChild::start(&program, &cfg.echo_args(&domain))?;
    let echo_report = echo.wait_ready(cfg.start_timeout)?;
    let run = std::thread::scope(|s| {
        let thread = std::thread::Builder::new()
            .name("baseline-pinger".into())
            .spawn_scoped(s, || pinger_thread(cfg, &domain))
            .map_err(|source| BaselineError::Thread {
                name: "pinger",
                source,
            })?;
        thread.join().map_err(|_| BaselineError::Panicked("pinger"))
    })??;
    echo.finish(cfg.start_timeout)?;
    Ok(PingPongResult {
        pacing: cfg.pacing,
        round_trip: run.round_trip,
        state_delivery: run.state_delivery,
        command_delivery: run.command_delivery,
        publish_lateness: run.publish_lateness,
        late_replies: run.late_replies,
        replies: run.replies,
        pinger_placement: run.placement,
        echo_report,
        echo_pid: echo.id(),
        domain,
        loop_allocations: run.loop_allocations,
    })
}

/// The pinger's side: the plant's four ports on the domain.
struct Pinger<'a> {
    cfg: &'a PingPongConfig,
    /// This process's id, the states' `plant_id`.
    id: u64,
    state: Publisher<ipc::Ipc, StateV1, ()>,
    command: Subscriber<ipc::Ipc, CommandV1, ()>,
    state_ready: Notifier<ipc::Ipc>,
    command_ready: Listener<ipc::Ipc>,
    /// Declared last: the ports are dropped before their node.
    _domain: Domain,
}

/// The measured loop's results, returned by the pinger thread.
struct PingRun {
    round_trip: Histogram<u64>,
    state_delivery: Histogram<u64>,
    command_delivery: Histogram<u64>,
    publish_lateness: Histogram<u64>,
    late_replies: u64,
    replies: u64,
    placement: PlacementReport,
    loop_allocations: u64,
}

fn pinger_thread(cfg: &PingPongConfig, domain: &str) -> Result<PingRun, BaselineError> {
    let placement = cfg.pinger.apply();
    let mut p = Pinger::open(cfg, domain)?;
    let mut run = PingRun {
        round_trip: histogram(),
        state_delivery: histogram(),
        command_delivery: histogram(),
        publish_lateness: histogram(),
        late_replies: 0,
        replies: 0,
        placement,
        loop_allocations: 0,
    };
    let result = p.warm_up().and_then(|()| {
        let before = allocations();
        let measured = p.measure(&mut run);
        run.loop_allocations = allocations() - before;
        measured
    });
    // The final state ends the echo, whether or not the loop completed.
    let final_state = ping_state(p.id, NONE, monotonic_ns(), STATE_FINAL);
    let _ = p.state.send_copy(final_state);
    let _ = p.state_ready.notify();
    result.map(|()| run)
}

impl<'a> Pinger<'a> {
    fn open(cfg: &'a PingPongConfig, domain: &str) -> Result<Self, BaselineError> {
        // The caller's process keeps its own reaction to signals.
        let d = Domain::join_quietly(domain, "baseline-pinger")?;
        Ok(Self {
            cfg,
            id: u64::from(std::process::id()),
            state: d
                .state_service()?
                .publisher_builder()
                .create()
                .map_err(failed("cannot create the state publisher"))?,
            command: d
                .command_service()?
                .subscriber_builder()
                .create()
                .map_err(failed("cannot create the command subscriber"))?,
            state_ready: ipc::notifier(&d.state_ready_service()?)?,
            command_ready: ipc::listener(&d.command_ready_service()?)?,
            _domain: d,
        })
    }

    /// Publishes the state of round trip `tick` stamped now, and notifies; returns the stamp.
    fn publish(&self, tick: u64) -> Result<u64, BaselineError> {
        let publish_ns = monotonic_ns();
        self.state
            .send_copy(ping_state(self.id, tick, publish_ns, 0))
            .map_err(failed("publishing the state"))?;
        let _ = self.state_ready.notify();
        Ok(publish_ns)
    }

    /// Drains the received commands; returns the reply to `(tick, publish_ns)` with the time
    /// it was taken, as the plant's `take_answer` does.
    fn take_reply(
        &self,
        tick: u64,
        publish_ns: u64,
    ) -> Result<Option<(CommandV1, u64)>, BaselineError> {
        let mut found = None;
        while let Some(c) = self
            .command
            .receive()
            .map_err(failed("receiving commands"))?
        {
            if c.tick == tick && c.state_publish_ns == publish_ns && found.is_none() {
                found = Some((*c, monotonic_ns()));
            }
        }
        Ok(found)
    }

    /// Unmeasured round trips: the first ones also wait for the echo's connections (a state
    /// sent before they exist is sent again).
    fn warm_up(&mut self) -> Result<(), BaselineError> {
        let give_up = Instant::now() + self.cfg.start_timeout;
        for k in 0..self.cfg.warmup.max(1) {
            let tick = NONE - 1 - k;
            'resend: loop {
                let publish_ns = self.publish(tick)?;
                let resend = monotonic_ns() + 10_000_000;
                while monotonic_ns() < resend {
                    if self.take_reply(tick, publish_ns)?.is_some() {
                        break 'resend;
                    }
                    ipc::wait_for(&self.command_ready, Duration::from_millis(1));
                }
                if Instant::now() >= give_up {
                    return Err(BaselineError::NoReply {
                        tick,
                        waited_ms: self.cfg.start_timeout.as_millis() as u64,
                    });
                }
            }
        }
        Ok(())
    }

    /// The measured loop: one round trip per deadline, none skipped (or back to back, or
    /// the timer alone with the echo answering, as [`Pacing`] says).
    fn measure(&mut self, run: &mut PingRun) -> Result<(), BaselineError> {
        if self.cfg.pacing == Pacing::TimerOnly {
            return self.measure_timer(run);
        }
        let back_to_back = self.cfg.pacing == Pacing::BackToBack;
        let period = self.cfg.period_ns;
        let t0 = monotonic_ns() + period;
        let mut ready = monotonic_ns();
        for k in 0..self.cfg.round_trips {
            let deadline = if back_to_back { ready } else { t0 + k * period };
            if !back_to_back {
                wait_until(deadline, self.cfg.wait, self.cfg.spin_margin_ns);
            }
            let publish_ns = self.publish(k)?;
            // Back to back, there is no next deadline to wait for: the reply is waited for
            // as the lockstep plant waits (blocking, or spinning), up to the reply timeout.
            let next_deadline = if back_to_back {
                publish_ns
            } else {
                deadline + period
            };
            let (c, received_ns) = self.await_reply(k, publish_ns, next_deadline)?;
            let (rt, out, back) = trip_times(publish_ns, &c, received_ns);
            record(&mut run.round_trip, rt);
            record(&mut run.state_delivery, out);
            record(&mut run.command_delivery, back);
            record(
                &mut run.publish_lateness,
                publish_ns.saturating_sub(deadline),
            );
            run.replies += 1;
            if !back_to_back && c.publish_ns >= deadline + period {
                run.late_replies += 1;
            }
            ready = received_ns;
        }
        Ok(())
    }

    /// [`Pacing::TimerOnly`]: at each deadline, records the wake-up's lateness, takes the
    /// replies that came (without waiting) and publishes the next state; at the end waits
    /// for the last reply, so that every state is known to have been answered.
    fn measure_timer(&mut self, run: &mut PingRun) -> Result<(), BaselineError> {
        let period = self.cfg.period_ns;
        let t0 = monotonic_ns() + period;
        for k in 0..self.cfg.round_trips {
            let deadline = t0 + k * period;
            wait_until(deadline, self.cfg.wait, self.cfg.spin_margin_ns);
            let wake = monotonic_ns();
            record(&mut run.publish_lateness, wake.saturating_sub(deadline));
            run.replies += self.drain_replies()?;
            self.publish(k)?;
        }
        let timeout_ns = self.cfg.reply_timeout.as_nanos() as u64;
        let give_up = monotonic_ns() + timeout_ns;
        run.replies += self.drain_replies()?;
        while run.replies < self.cfg.round_trips {
            if monotonic_ns() >= give_up {
                return Err(BaselineError::NoReply {
                    tick: run.replies,
                    waited_ms: timeout_ns / 1_000_000,
                });
            }
            ipc::wait_for(&self.command_ready, Duration::from_millis(1));
            run.replies += self.drain_replies()?;
        }
        Ok(())
    }

    /// Takes every command received, without waiting; returns how many.
    fn drain_replies(&self) -> Result<u64, BaselineError> {
        let mut n = 0;
        while self
            .command
            .receive()
            .map_err(failed("receiving commands"))?
            .is_some()
        {
            n += 1;
        }
        Ok(n)
    }

    /// Waits for the reply to `tick` as the plant waits for a command: `spin` busy-polls,
    /// `sleep` blocks on the event until `next_deadline`, `hybrid` blocks until the spin margin
    /// before it, then spins. Past `next_deadline` (where the plant would count a miss) it goes
    /// on waiting, up to the reply timeout, so the round trip is measured in full.
    fn await_reply(
        &self,
        tick: u64,
        publish_ns: u64,
        next_deadline: u64,
    ) -> Result<(CommandV1, u64), BaselineError> {
        let timeout_ns = self.cfg.reply_timeout.as_nanos() as u64;
        let give_up = publish_ns + timeout_ns;
        loop {
            if let Some(found) = self.take_reply(tick, publish_ns)? {
                return Ok(found);
            }
            let now = monotonic_ns();
            if now >= give_up {
                return Err(BaselineError::NoReply {
                    tick,
                    waited_ms: timeout_ns / 1_000_000,
                });
            }
            if ipc::shutdown_requested() {
                return Err(BaselineError::Interrupted(ipc::shutdown_signal()));
            }
            let until = if now < next_deadline {
                next_deadline
            } else {
                give_up
            };
            self.wait_for_reply(until - now);
        }
    }

    /// One wait of [`Self::await_reply`], `left` ns before its limit (the plant's
    /// `IpcPort::wait_for_command` in realtime).
    fn wait_for_reply(&self, left: u64) {
        let l = &self.command_ready;
        match self.cfg.wait {
            WaitStrategy::Spin => std::hint::spin_loop(),
            WaitStrategy::Sleep => {
                ipc::wait_for(l, Duration::from_nanos(left));
            }
            WaitStrategy::Hybrid if left > self.cfg.spin_margin_ns => {
                ipc::wait_for(l, Duration::from_nanos(left - self.cfg.spin_margin_ns));
            }
            WaitStrategy::Hybrid => std::hint::spin_loop(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn a_missing_echo_is_a_clear_error() {
        let e = find_echo(Some(Path::new("/nonexistent/ipc-echo"))).unwrap_err();
        assert_eq!(
            e.to_string(),
            "cannot find the ipc-echo executable (looked for /nonexistent/ipc-echo): build it first (cargo build --release -p bench) or pass its path"
        );
        let mut cfg = PingPongConfig::new(WaitStrategy::Sleep, 10);
        cfg.echo_exe = Some("/nonexistent/ipc-echo".into());
        assert!(matches!(
            ping_pong(&cfg),
            Err(BaselineError::EchoMissing { .. })
        ));
    }
}
