//! The plant process: owns the simulated world and its clock, and talks to the controller and
//! the fault injector over iceoryx2 (services named in `quad_wire::ipc::ServiceNames`).
//!
//! Per tick k (both clocks): apply the events due at k ([`PlantCore::begin_tick`]), publish
//! the reference if it changed and the state `x_k`, take the command that answers tick k,
//! integrate, log. `lockstep` waits for that command however long it takes; `realtime` starts
//! tick k at `t0 + k * 1 ms` on the monotonic clock and holds the last command (a deadline
//! miss, counted and logged) if the answer is not in before tick k+1 starts.

use crate::core::{LogRow, PlantCore};
use crate::integrator::StepConfig;
use crate::log::{LogItem, Ring, spawn_writer};
use crate::realtime::{self, WaitStrategy, wait_until};
use quad_wire::Vehicle;
use quad_wire::ipc::{
    self, CLOCK_LOCKSTEP, CLOCK_REALTIME, CommandV1, Domain, EVENT_END_OF_SCHEDULE, PortFactory,
    STATE_FINAL, UpdateConnections, monotonic_ns, shutdown_requested,
};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::time::Duration;

/// The plant's clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Clock {
    /// Wait for each command. `rate` is the real-time factor to pace at (0: as fast as possible).
    Lockstep { rate: f64 },
    /// Absolute 1 ms deadlines.
    Realtime,
}

/// How to run the plant process.
#[derive(Clone, Debug)]
pub struct PlantConfig {
    pub domain: String,
    pub clock: Clock,
    /// Realtime waits (tick start and command wait).
    pub wait: WaitStrategy,
    /// Hybrid: spin for this long before each deadline, ns.
    pub spin_margin_ns: u64,
    /// CSV log file.
    pub log: Option<PathBuf>,
    /// Run length; default: the fault injector's schedule says.
    pub duration_ticks: Option<u64>,
    pub fifo_priority: Option<i32>,
    pub cpu: Option<usize>,
    pub mlockall: bool,
    pub step: StepConfig,
}

impl PlantConfig {
    pub fn new(domain: &str, clock: Clock) -> Self {
        Self {
            domain: domain.into(),
            clock,
            wait: WaitStrategy::Hybrid,
            spin_margin_ns: 300_000,
            log: None,
            duration_ticks: None,
            fifo_priority: None,
            cpu: None,
            mlockall: false,
            step: StepConfig::default(),
        }
    }
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct PlantSummary {
    pub ticks: u64,
    /// States published for ticks (the end-of-run state is not counted).
    pub states_published: u64,
    pub misses: u64,
    pub log_rows: u64,
    /// Times the tick loop had to wait for room in the log ring (0: it never did).
    pub log_stalls: u64,
    /// Achieved tick period (median, p99, max), ns.
    pub period_ns: Option<(f64, f64, f64)>,
    /// How late each tick started after its deadline `t0 + k * period` (median, p99, max), ns.
    pub start_lateness_ns: Option<(f64, f64, f64)>,
    /// Stopped by SIGINT / SIGTERM before the end.
    pub interrupted: bool,
}

fn e2s<E: std::fmt::Display>(what: &'static str) -> impl Fn(E) -> String {
    move |e| format!("{what}: {e}")
}

/// Runs the plant until the end of the run or SIGINT / SIGTERM.
pub fn run(cfg: &PlantConfig) -> Result<PlantSummary, String> {
    // Open the log first so a bad path fails before anything waits.
    let log_out: Option<Box<dyn Write + Send>> = match &cfg.log {
        Some(p) => Some(Box::new(BufWriter::with_capacity(
            1 << 20,
            File::create(p).map_err(|e| format!("cannot write log file {}: {e}", p.display()))?,
        ))),
        None => None,
    };
    let d = Domain::join(&cfg.domain, "plant")?;
    let dom = &d.names.domain;
    let state_svc = d.state_service()?;
    let reference_svc = d.reference_service()?;
    let command_svc = d.command_service()?;
    let events_svc = d.events_service()?;
    let state_pub = state_svc
        .publisher_builder()
        .create()
        .map_err(e2s("cannot create the state publisher"))?;
    let reference_pub = reference_svc
        .publisher_builder()
        .create()
        .map_err(e2s("cannot create the reference publisher"))?;
    let command_sub = command_svc
        .subscriber_builder()
        .create()
        .map_err(e2s("cannot create the command subscriber"))?;
    let events_sub = events_svc
        .subscriber_builder()
        .create()
        .map_err(e2s("cannot create the events subscriber"))?;
    let state_ready = ipc::notifier(&d.state_ready_service()?)?;
    let command_ready = ipc::listener(&d.command_ready_service()?)?;
    if state_svc.dynamic_config().number_of_publishers() > 1 {
        return Err(format!(
            "another plant is already running on domain {dom}; use another --domain"
        ));
    }

    let vehicle = Vehicle::DRAGANFLY_X_PRO;
    let mut core = PlantCore::new(vehicle, cfg.step, cfg.duration_ticks.unwrap_or(0));
    core.clock = match cfg.clock {
        Clock::Lockstep { .. } => CLOCK_LOCKSTEP,
        Clock::Realtime => CLOCK_REALTIME,
    };
    let clock_text = match cfg.clock {
        Clock::Lockstep { rate } if rate > 0.0 => format!("lockstep clock paced at {rate}x"),
        Clock::Lockstep { .. } => "lockstep clock".to_string(),
        Clock::Realtime => format!("realtime clock ({} wait)", cfg.wait),
    };

    // --- Wait for the peers: a schedule from a fault injector, and a controller. -------------
    let mut schedule: Option<(u64, u64, u64)> = None; // (source, len, duration)
    let mut refused = Vec::new();
    let mut said = (false, false);
    loop {
        if shutdown_requested() {
            println!(
                "plant: {} before the run started; exiting",
                ipc::shutdown_signal()
            );
            return Ok(PlantSummary {
                ticks: 0,
                states_published: 0,
                misses: 0,
                log_rows: 0,
                log_stalls: 0,
                period_ns: None,
                start_lateness_ns: None,
                interrupted: true,
            });
        }
        while let Some(s) = events_sub
            .receive()
            .map_err(e2s("receiving fault events"))?
        {
            let e = *s;
            if e.kind == EVENT_END_OF_SCHEDULE {
                if schedule.is_none() {
                    schedule = Some((e.source, e.schedule_len, e.duration_ticks));
                }
            } else if let Err(n) = core.push_event(&e) {
                refused.push(n);
            }
        }
        let controller = command_svc.dynamic_config().number_of_publishers() > 0;
        if schedule.is_some() && controller {
            break;
        }
        let missing = (schedule.is_none(), !controller);
        if missing != said {
            let mut what = Vec::new();
            if missing.0 {
                what.push("a fault injector's schedule");
            }
            if missing.1 {
                what.push("a controller");
            }
            println!(
                "plant: {clock_text}; waiting for {} on domain {dom}",
                what.join(" and ")
            );
            said = missing;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let (source, len, sched_duration) = schedule.unwrap_or_default();
    if cfg.duration_ticks.is_none() {
        core.duration_ticks = sched_duration;
    }
    let n = core.duration_ticks;
    // A run's worth of rows, up to about a minute at 1 kHz; the writer drains it continuously.
    let capacity = (n as usize).saturating_add(MAX_NOTICES).min(RING_ROWS);
    let ring: std::sync::Arc<Ring<LogItem>> = Ring::new(capacity);
    let writer = spawn_writer(ring.clone(), log_out);
    for r in refused {
        ring.push(LogItem::Notice(r));
    }

    let mut settings = Vec::new();
    if cfg.clock == Clock::Realtime {
        if cfg.mlockall {
            settings.push(realtime::lock_memory());
        }
        if let Some(c) = cfg.cpu {
            settings.push(realtime::set_affinity(c));
        }
        if let Some(p) = cfg.fifo_priority {
            settings.push(realtime::set_fifo_priority(p));
        }
    }
    let mut applied: Vec<String> = Vec::new();
    for s in settings {
        match s {
            Ok(t) => applied.push(t),
            Err(e) => println!("plant: {e}"),
        }
    }
    println!(
        "plant: running {n} ticks ({:.3} s) on domain {dom}, {clock_text}{}; schedule of {len} events from fault injector {source}{}",
        n as f64 / 1000.0,
        if applied.is_empty() {
            String::new()
        } else {
            format!(", {}", applied.join(", "))
        },
        match &cfg.log {
            Some(p) => format!("; log {}", p.display()),
            None => String::new(),
        }
    );

    // --- The tick loop. -----------------------------------------------------------------------
    // Tick start times for the period report (the first ~17 minutes; never reallocated).
    let mut starts: Vec<u64> = Vec::with_capacity((n as usize).min(1 << 20));
    let mut published = 0u64;
    let mut interrupted = false;
    let mut controller_gone_said = false;
    let mut t0 = monotonic_ns() + 1_000_000;
    let period_ns = match cfg.clock {
        Clock::Lockstep { rate } if rate > 0.0 => (1e6 / rate) as u64,
        Clock::Realtime => 1_000_000,
        Clock::Lockstep { .. } => 0,
    };
    while !core.done() {
        if shutdown_requested() {
            interrupted = true;
            break;
        }
        let k = core.tick;
        let tick_start = t0 + k * period_ns;
        if period_ns > 0 {
            let strategy = if cfg.clock == Clock::Realtime {
                cfg.wait
            } else {
                WaitStrategy::Sleep
            };
            wait_until(tick_start, strategy, cfg.spin_margin_ns);
        }
        let start_ns = monotonic_ns();
        if let Clock::Lockstep { .. } = cfg.clock
            && period_ns > 0
            && start_ns > tick_start + period_ns
        {
            // Paced lockstep is a pace, not a deadline: after a wait for a controller, go on
            // at the pace from here instead of racing to catch up.
            t0 += start_ns - tick_start;
        }
        if starts.len() < starts.capacity() {
            starts.push(start_ns);
        }

        // Events due at k, before the state is published (the runner's order).
        while let Some(s) = events_sub
            .receive()
            .map_err(e2s("receiving fault events"))?
        {
            if let Err(n) = core.push_event(&s) {
                ring.push(LogItem::Notice(n));
            }
        }
        let reference_changed = core.begin_tick(|n| ring.push(LogItem::Notice(n)));
        // A controller that joined since the last change gets the reference in force (the
        // history) now, before the state that names it. Cheap when nobody joined.
        let _ = reference_pub.update_connections();
        if reference_changed || k == 0 {
            reference_pub
                .send_copy(core.reference_message())
                .map_err(e2s("publishing the reference"))?;
        }
        let publish_ns = monotonic_ns();
        state_pub
            .send_copy(core.state_message(publish_ns, 0))
            .map_err(e2s("publishing the state"))?;
        published += 1;
        let _ = state_ready.notify();

        // The command that answers tick k.
        let deadline = if cfg.clock == Clock::Realtime {
            tick_start + 1_000_000
        } else {
            u64::MAX
        };
        let mut command: Option<CommandV1> = None;
        let mut receive_ns = 0;
        let mut last_presence_check = start_ns;
        loop {
            while let Some(s) = command_sub.receive().map_err(e2s("receiving commands"))? {
                // In time means published (CLOCK_MONOTONIC, system-wide) before tick k+1
                // starts, even if this loop was descheduled and sees it later.
                if s.tick == k && command.is_none() && s.publish_ns < deadline {
                    command = Some(*s);
                    receive_ns = monotonic_ns();
                }
            }
            if command.is_some() {
                controller_gone_said = false;
                break;
            }
            let now = monotonic_ns();
            if now >= deadline {
                break;
            }
            if shutdown_requested() {
                break;
            }
            if cfg.clock != Clock::Realtime && now > last_presence_check + 200_000_000 {
                last_presence_check = now;
                // A controller that joins while this state waits for its answer gets it from
                // the history once the publisher updates its connections.
                let _ = reference_pub.update_connections();
                let _ = state_pub.update_connections();
                if command_svc.dynamic_config().number_of_publishers() == 0 && !controller_gone_said
                {
                    println!(
                        "plant: no controller on domain {dom} at tick {k}; waiting for a controller"
                    );
                    controller_gone_said = true;
                }
            }
            match (cfg.clock, cfg.wait) {
                (Clock::Lockstep { .. }, _) => {
                    ipc::wait_for(&command_ready, Duration::from_millis(50))
                }
                (Clock::Realtime, WaitStrategy::Spin) => std::hint::spin_loop(),
                (Clock::Realtime, WaitStrategy::Sleep) => {
                    ipc::wait_for(&command_ready, Duration::from_nanos(deadline - now))
                }
                (Clock::Realtime, WaitStrategy::Hybrid) => {
                    if deadline - now > cfg.spin_margin_ns {
                        ipc::wait_for(
                            &command_ready,
                            Duration::from_nanos(deadline - now - cfg.spin_margin_ns),
                        )
                    } else {
                        std::hint::spin_loop()
                    }
                }
            }
        }
        if command.is_none() && cfg.clock != Clock::Realtime {
            // Lockstep ends only here on a signal.
            interrupted = true;
            break;
        }
        let row: LogRow = core.finish_tick(command.as_ref(), (start_ns, publish_ns, receive_ns));
        ring.push(LogItem::Row(row));
    }
    // The last state (after the last tick) tells the peers the run is over.
    let _ = state_pub.send_copy(core.state_message(monotonic_ns(), STATE_FINAL));
    let _ = state_ready.notify();
    ring.close();
    let stats = writer
        .join()
        .map_err(|_| "the log writer thread panicked".to_string())?
        .map_err(|e| format!("writing the log: {e}"))?;
    let summary = PlantSummary {
        ticks: core.tick,
        states_published: published,
        misses: core.misses,
        log_rows: stats.rows,
        log_stalls: ring.stalls.load(std::sync::atomic::Ordering::Relaxed),
        period_ns: realtime::period_stats(&starts),
        start_lateness_ns: if cfg.clock == Clock::Realtime {
            realtime::lateness_stats(&starts, t0, period_ns)
        } else {
            None
        },
        interrupted,
    };
    Ok(summary)
}

/// Notices (fault and reference events) the log ring has room for beyond one row per tick.
const MAX_NOTICES: usize = 4096;
/// Largest log ring, in items.
const RING_ROWS: usize = 1 << 16;

/// The one-line end-of-run report.
pub fn report(s: &PlantSummary) -> String {
    let period = match (s.period_ns, s.start_lateness_ns) {
        (Some((med, p99, max)), Some((lm, lp99, lmax))) => format!(
            ", period median {:.1} us p99 {:.1} us max {:.1} us, tick start late by median {:.1} us p99 {:.1} us max {:.1} us",
            med / 1e3,
            p99 / 1e3,
            max / 1e3,
            lm / 1e3,
            lp99 / 1e3,
            lmax / 1e3
        ),
        _ => String::new(),
    };
    format!(
        "plant: {} after {} ticks: {} states published (and an end-of-run state), {} deadline misses, {} log rows{}{}",
        if s.interrupted { "stopped" } else { "done" },
        s.ticks,
        s.states_published,
        s.misses,
        s.log_rows,
        if s.log_stalls > 0 {
            format!(" (log ring full {} times; no row lost)", s.log_stalls)
        } else {
            String::new()
        },
        period
    )
}
