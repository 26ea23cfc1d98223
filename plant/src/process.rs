//! The plant process: owns the simulated world and its clock, and talks to the controller and
//! the fault injector over iceoryx2 (services named in `quad_wire::ipc::ServiceNames`).
//!
//! Every tick is [`run_tick`] over an [`IpcPort`]: the same per-tick rules as the in-process
//! runner (README, "One tick"). What this module adds is the clock: `lockstep` waits for each
//! command however long it takes; `realtime` starts tick k at `t0 + k * 1 ms` on the monotonic
//! clock and holds the last command (a deadline miss, counted and logged) if the answer was not
//! published before tick k+1 starts.

use crate::log::{LogItem, LogSender, channel, spawn_writer};
use crate::realtime::{self, WaitStrategy, wait_until};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use quad_engine::Vehicle;
use quad_engine::plant::arbiter::{Arbiter, Offer};
use quad_engine::plant::core::{
    LogRow, Notice, PlantCore, PlantPort, Reply, Watchdog, check_command, run_tick,
};
use quad_engine::plant::integrator::StepConfig;
use quad_wire::ipc::{
    self, ClockMode, CommandV1, Domain, EventV1, Ipc, NONE, PortFactory, PubSub, ReferenceV1,
    STATE_FINAL, StateV1, UpdateConnections, failed, monotonic_ns, shutdown_requested,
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
    /// How to wait: realtime, for the tick start and the command; lockstep, `spin` busy-polls
    /// for the command (the others block on the controller's wake-up event).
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
    /// The command watchdog (realtime: a dead or late controller; lockstep waits instead).
    pub watchdog: Watchdog,
    /// Ticks in a row a returning higher-priority controller answers before it takes over.
    pub takeover_ticks: u64,
    /// Start without a fault injector's schedule (live events are still taken).
    pub no_injector: bool,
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
            watchdog: Watchdog::default(),
            takeover_ticks: quad_engine::plant::arbiter::DEFAULT_TAKEOVER_TICKS,
            no_injector: false,
        }
    }

    /// Checks the real-time settings before anything starts: `--fifo` in 1-99, `--cpu` one
    /// this process may use, and no busy-polling SCHED_FIFO loop while the kernel throttles
    /// real-time threads (it would stop the clock for 50 ms each second).
    pub fn check(&self) -> Result<(), PlantError> {
        let spins = self.clock == Clock::Realtime && self.wait == WaitStrategy::Spin;
        let who = spins.then_some("plant (--wait spin)");
        Ok(ipc::rt::check_settings(self.fifo_priority, self.cpu, who)?)
    }

    fn clock_text(&self) -> String {
        match self.clock {
            Clock::Lockstep { rate } if rate > 0.0 => format!("lockstep clock paced at {rate}x"),
            Clock::Lockstep { .. } if self.wait == WaitStrategy::Spin => {
                "lockstep clock (spinning: busy-polls for each command)".to_string()
            }
            Clock::Lockstep { .. } => "lockstep clock".to_string(),
            Clock::Realtime => format!("realtime clock ({} wait)", self.wait),
        }
    }
}

/// What a run did.
#[derive(Clone, Debug, Default)]
pub struct PlantSummary {
    pub ticks: u64,
    /// States published for ticks (the end-of-run state is not counted).
    pub states_published: u64,
    pub misses: u64,
    /// Commands refused (NaN, infinite, unknown algorithm, another's priority).
    pub rejected_commands: u64,
    /// Times the command watchdog fired.
    pub failsafes: u64,
    /// Events still waiting when the run ended (due after its last tick).
    pub unapplied_events: u64,
    pub log_rows: u64,
    /// Times the tick loop had to wait for room in the log ring (0: it never did).
    pub log_stalls: u64,
    /// Achieved tick period, ns.
    pub period_ns: Option<quad_engine::stats::Summary>,
    /// How late each tick started after its deadline `t0 + k * period`, ns.
    pub start_lateness_ns: Option<quad_engine::stats::Summary>,
    /// Stopped by SIGINT / SIGTERM before the end.
    pub interrupted: bool,
}

/// Why the plant process could not run.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    #[error("cannot write log file {path}: {source}")]
    LogFile {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Ipc(#[from] quad_wire::ipc::IpcError),
    #[error("another plant is already running on domain {0}; use another --domain")]
    AnotherPlant(String),
    #[error("writing the log: {0}")]
    Writer(std::io::Error),
    #[error("the log writer thread panicked")]
    WriterPanicked,
}

/// The plant's iceoryx2 ports on one domain.
struct Ports {
    domain: Domain,
    command_service: PubSub<CommandV1>,
    state: Publisher<Ipc, StateV1, ()>,
    reference: Publisher<Ipc, ReferenceV1, ()>,
    command: Subscriber<Ipc, CommandV1, ()>,
    events: Subscriber<Ipc, EventV1, ()>,
    state_ready: Notifier<Ipc>,
    command_ready: Listener<Ipc>,
}

impl Ports {
    fn open(domain: &str) -> Result<Self, PlantError> {
        let d = Domain::join(domain, "plant")?;
        // What a plant killed with -9 left (its publisher, still registered) must not make this
        // one look like a second plant: iceoryx2's dead-node cleanup removes it first.
        let _ = d.node.try_cleanup_dead_nodes();
        let state_service = d.state_service()?;
        let command_service = d.command_service()?;
        let ports = Self {
            state: ipc::publisher(&state_service, "cannot create the state publisher")?,
            reference: ipc::publisher(
                &d.reference_service()?,
                "cannot create the reference publisher",
            )?,
            command: ipc::subscriber(&command_service, "cannot create the command subscriber")?,
            events: ipc::subscriber(&d.events_service()?, "cannot create the events subscriber")?,
            state_ready: ipc::notifier(&d.state_ready_service()?)?,
            command_ready: ipc::listener(&d.command_ready_service()?)?,
            command_service,
            domain: d,
        };
        if state_service.dynamic_config().number_of_publishers() > 1 {
            return Err(PlantError::AnotherPlant(ports.name().to_string()));
        }
        Ok(ports)
    }

    fn name(&self) -> &str {
        &self.domain.names.domain
    }

    fn controller_present(&self) -> bool {
        self.command_service.dynamic_config().number_of_publishers() > 0
    }

    /// Queues the event messages that have arrived, at most [`EVENTS_PER_TICK`] (the rest
    /// wait in the service for the next call); refusals go to `notice`.
    fn receive_events(
        &self,
        core: &mut PlantCore,
        mut notice: impl FnMut(Notice),
    ) -> Result<(), PlantError> {
        for _ in 0..EVENTS_PER_TICK {
            let Some(s) = self
                .events
                .receive()
                .map_err(failed("receiving fault events"))?
            else {
                break;
            };
            if let Err(n) = core.receive_event(&s) {
                notice(n);
            }
        }
        Ok(())
    }
}

/// Most event messages the plant takes per tick: bounded work per tick, whatever a client
/// sends (a schedule is sent before the run starts; live events come one at a time).
pub const EVENTS_PER_TICK: usize = 64;

/// Runs the plant until the end of the run or SIGINT / SIGTERM.
pub fn run(cfg: &PlantConfig) -> Result<PlantSummary, PlantError> {
    cfg.check()?;
    // Open the log first so a bad path fails before anything waits.
    let log_out = open_log(cfg)?;
    let ports = Ports::open(&cfg.domain)?;
    let mut core = PlantCore::new(
        Vehicle::DRAGANFLY_X_PRO,
        cfg.step,
        cfg.duration_ticks
            .unwrap_or(if cfg.no_injector { u64::MAX } else { 0 }),
    );
    core.watchdog = cfg.watchdog;
    core.clock = match cfg.clock {
        Clock::Lockstep { .. } => ClockMode::Lockstep,
        Clock::Realtime => ClockMode::Realtime,
    };
    let mut early = Vec::new();
    if !wait_for_peers(cfg, &ports, &mut core, &mut early)? {
        println!(
            "plant: {} before the run started; exiting",
            ipc::shutdown_signal()
        );
        return Ok(PlantSummary {
            interrupted: true,
            ..Default::default()
        });
    }
    // A run's worth of rows, up to about a minute at 1 kHz; the writer drains it continuously.
    let capacity = (core.duration_ticks as usize)
        .saturating_add(MAX_NOTICES)
        .min(RING_ROWS);
    let (mut log, log_rx) = channel(capacity);
    let writer = spawn_writer(log_rx, log_out);
    for n in early {
        log.push(LogItem::Notice(n));
    }
    announce(cfg, &core, ports.name());
    let mut port = IpcPort::new(cfg, ports, log);
    let ticks = tick_loop(cfg, &mut core, &mut port)?;
    // The last state (after the last tick) tells the peers the run is over.
    let _ = port
        .ports
        .state
        .send_copy(core.state_message(monotonic_ns(), STATE_FINAL));
    let _ = port.ports.state_ready.notify();
    port.flush_late();
    let unapplied = unapplied_events(&core);
    let IpcPort {
        log,
        published,
        rejected,
        ..
    } = port;
    let log_stalls = log.stalls();
    log.close();
    let stats = writer
        .join()
        .map_err(|_| PlantError::WriterPanicked)?
        .map_err(PlantError::Writer)?;
    Ok(PlantSummary {
        ticks: core.tick,
        states_published: published,
        misses: core.misses,
        rejected_commands: rejected + core.rejected_commands,
        failsafes: core.failsafes,
        unapplied_events: unapplied,
        log_rows: stats.rows,
        log_stalls,
        period_ns: realtime::period_stats(&ticks.starts),
        start_lateness_ns: (cfg.clock == Clock::Realtime)
            .then(|| realtime::lateness_stats(&ticks.starts, ticks.t0, ticks.period_ns))
            .flatten(),
        interrupted: ticks.interrupted,
    })
}

fn open_log(cfg: &PlantConfig) -> Result<Option<Box<dyn Write + Send>>, PlantError> {
    let Some(path) = &cfg.log else {
        return Ok(None);
    };
    let file = File::create(path).map_err(|source| PlantError::LogFile {
        path: path.clone(),
        source,
    })?;
    Ok(Some(Box::new(BufWriter::with_capacity(1 << 20, file))))
}

/// Events still waiting at the end of the run, which never took effect (said on the output).
fn unapplied_events(core: &PlantCore) -> u64 {
    let n = core.pending().len() as u64;
    if n > 0 {
        println!(
            "plant: {n} events were never applied: due after the run's last tick {}",
            core.tick.saturating_sub(1)
        );
    }
    n
}

/// Waits for a fault injector's schedule (unless `--no-injector`) and a controller. Events that arrive are queued (and
/// refusals kept in `early` for the log). Returns false on SIGINT / SIGTERM.
fn wait_for_peers(
    cfg: &PlantConfig,
    ports: &Ports,
    core: &mut PlantCore,
    early: &mut Vec<Notice>,
) -> Result<bool, PlantError> {
    let mut said = (false, false);
    loop {
        if shutdown_requested() {
            return Ok(false);
        }
        ports.receive_events(core, |n| early.push(n))?;
        let missing = (
            core.schedule().is_none() && !cfg.no_injector,
            !ports.controller_present(),
        );
        if missing == (false, false) {
            return Ok(true);
        }
        if missing != said {
            let what = match missing {
                (true, true) => "a fault injector's schedule and a controller",
                (true, false) => "a fault injector's schedule",
                _ => "a controller",
            };
            println!(
                "plant: {}; waiting for {what} on domain {}",
                cfg.clock_text(),
                ports.name()
            );
            said = missing;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Applies the realtime settings and says what the run will be.
fn announce(cfg: &PlantConfig, core: &PlantCore, domain: &str) {
    let mut settings = Vec::new();
    settings.extend(cfg.cpu.map(realtime::set_affinity));
    if cfg.clock == Clock::Realtime {
        if cfg.mlockall {
            settings.push(realtime::lock_memory());
        }
        settings.extend(cfg.fifo_priority.map(realtime::set_fifo_priority));
    }
    let mut applied = String::new();
    for s in settings {
        match s {
            Ok(t) => applied.push_str(&format!(", {t}")),
            Err(e) => println!("plant: {e}"),
        }
    }
    let schedule = match core.schedule() {
        Some(s) => format!(
            "schedule of {} events from fault injector {}",
            s.len, s.source
        ),
        None => "no fault injector (live events accepted)".to_string(),
    };
    let log = match &cfg.log {
        Some(p) => format!("; log {}", p.display()),
        None => String::new(),
    };
    let n = core.duration_ticks;
    let length = if n == u64::MAX {
        "until stopped".to_string()
    } else {
        format!("{n} ticks ({:.3} s)", quad_wire::Tick(n).seconds())
    };
    let watchdog = match cfg.clock {
        Clock::Realtime => format!(
            "; command timeout {} ms, then failsafe {}",
            cfg.watchdog.timeout_ticks,
            cfg.watchdog.action.name()
        ),
        Clock::Lockstep { .. } => String::new(),
    };
    println!(
        "plant: running {length} on domain {domain}, {}{applied}; {schedule}{watchdog}{log}",
        cfg.clock_text(),
    );
}

/// The tick starts the loop saw, for the period and lateness report.
struct TickTimes {
    starts: Vec<u64>,
    t0: u64,
    period_ns: u64,
    interrupted: bool,
}

/// Runs ticks until the end of the run, a signal, or an error.
fn tick_loop(
    cfg: &PlantConfig,
    core: &mut PlantCore,
    port: &mut IpcPort,
) -> Result<TickTimes, PlantError> {
    // Tick start times for the period report (the first ~17 minutes; never reallocated).
    let mut t = TickTimes {
        starts: Vec::with_capacity((core.duration_ticks as usize).min(1 << 20)),
        t0: monotonic_ns() + 1_000_000,
        period_ns: match cfg.clock {
            Clock::Lockstep { rate } if rate > 0.0 => (1e6 / rate) as u64,
            Clock::Realtime => 1_000_000,
            Clock::Lockstep { .. } => 0,
        },
        interrupted: false,
    };
    while !core.done() {
        if shutdown_requested() {
            t.interrupted = true;
            break;
        }
        let (start_ns, deadline_ns) = wait_for_tick(cfg, &mut t, core.tick);
        if t.starts.len() < t.starts.capacity() {
            t.starts.push(start_ns);
        }
        port.deadline_ns = match cfg.clock {
            Clock::Realtime => t.t0 + (core.tick + 1) * t.period_ns,
            Clock::Lockstep { .. } => u64::MAX,
        };
        match run_tick(core, port, start_ns)? {
            Some(mut row) => {
                row.tick_deadline_ns = deadline_ns;
                port.log_row(row)
            }
            None => {
                t.interrupted = true;
                break;
            }
        }
    }
    Ok(t)
}

/// Waits for the start of tick `k` (if the clock has a period) and returns the start time
/// and the deadline it waited for (0 without a period).
fn wait_for_tick(cfg: &PlantConfig, t: &mut TickTimes, k: u64) -> (u64, u64) {
    if t.period_ns == 0 {
        return (monotonic_ns(), 0);
    }
    let deadline = t.t0 + k * t.period_ns;
    let strategy = match cfg.clock {
        Clock::Realtime => cfg.wait,
        Clock::Lockstep { .. } => WaitStrategy::Sleep,
    };
    wait_until(deadline, strategy, cfg.spin_margin_ns);
    let start = monotonic_ns();
    if matches!(cfg.clock, Clock::Lockstep { .. }) && start > deadline + t.period_ns {
        // Paced lockstep is a pace, not a deadline: after a wait for a controller, go on at
        // the pace from here instead of racing to catch up.
        t.t0 += start - deadline;
    }
    (start, deadline)
}

/// The plant's side of the iceoryx2 transport, as [`run_tick`] sees it.
struct IpcPort {
    ports: Ports,
    log: LogSender,
    clock: Clock,
    wait: WaitStrategy,
    spin_margin_ns: u64,
    /// The command for the current tick must be published before this (monotonic ns).
    deadline_ns: u64,
    published: u64,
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
    rejected: u64,
    /// Controller whose priority clash was reported last (reported once).
    clash_said: u64,
}

/// Spinning lockstep: how long the plant busy-polls for a command before it blocks.
const SPIN_BUDGET_NS: u64 = 2_000_000;

/// How often a lockstep plant that waits for a command checks for a controller.
const PRESENCE_CHECK_NS: u64 = 200_000_000;

/// How often a lockstep plant waiting for a controller's answer asks iceoryx2 whether that
/// controller is still alive (dead-node detection), and how long it waits for a live one that
/// does not answer while the others have.
const LIVENESS_CHECK_NS: u64 = 5_000_000;
const STANDBY_PATIENCE_NS: u64 = 1_000_000_000;

impl IpcPort {
    fn new(cfg: &PlantConfig, ports: Ports, log: LogSender) -> Self {
        Self {
            ports,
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
        }
    }

    /// Logs the row of a tick; the row of a miss waits one tick for its late answer. Rows
    /// stay in tick order.
    fn log_row(&mut self, row: LogRow) {
        self.flush_late();
        if row.miss {
            self.late = Some(row);
        } else {
            self.log.push(LogItem::Row(row));
        }
    }

    /// Logs the held row of a miss, if any.
    fn flush_late(&mut self) {
        if let Some(held) = self.late.take() {
            self.log.push(LogItem::Row(held));
        }
    }

    /// Offers every command received to the arbiter. In time means published
    /// (CLOCK_MONOTONIC, system-wide) before tick k+1 starts, even if this loop was descheduled
    /// and sees it later. Invalid commands are refused here (so a standby's valid answer can be
    /// applied instead); a late answer to a held missed row gives that row its stamps.
    fn take_answers(&mut self, tick: u64) -> Result<(), PlantError> {
        while let Some(s) = self
            .ports
            .command
            .receive()
            .map_err(failed("receiving commands"))?
        {
            let now = monotonic_ns();
            if s.tick == tick
                && let Err(why) = check_command(&s)
            {
                self.rejected += 1;
                self.log.push(LogItem::Notice(Notice::RejectedCommand {
                    tick,
                    controller: s.controller_id,
                    why,
                }));
                continue;
            }
            let offer = self.arbiter.offer(&s, s.publish_ns < self.deadline_ns, now);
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
        }
        Ok(())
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

    /// Lockstep: drops the controllers the plant waits for that iceoryx2 finds dead, and live
    /// ones that let the others wait longer than [`STANDBY_PATIENCE_NS`].
    fn check_liveness(&mut self, tick: u64, waited_ns: u64) {
        let alive = ipc::alive_node_pids();
        let _ = self.ports.domain.node.try_cleanup_dead_nodes();
        let others_answered = self.arbiter.choice().is_some();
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
        let before = self.arbiter.applied();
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
    /// answer is taken (lockstep waits for one however long it takes).
    fn command(&mut self, tick: u64) -> Result<Reply, PlantError> {
        self.arbiter.begin(tick);
        let started = monotonic_ns();
        let mut checks = (0, 0);
        loop {
            self.take_answers(tick)?;
            let answered = self.arbiter.choice().is_some();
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
            self.wait_for_command(now);
        }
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

/// Notices (fault and reference events) the log ring has room for beyond one row per tick.
const MAX_NOTICES: usize = 4096;
/// Largest log ring, in items.
const RING_ROWS: usize = 1 << 16;

/// The one-line end-of-run report.
pub fn report(s: &PlantSummary) -> String {
    let us = |v: f64| v / 1e3;
    let period = match (&s.period_ns, &s.start_lateness_ns) {
        (Some(p), Some(l)) => format!(
            ", period median {:.1} us p99 {:.1} us max {:.1} us, tick start late by median {:.1} us p99 {:.1} us max {:.1} us",
            us(p.median),
            us(p.p99),
            us(p.max),
            us(l.median),
            us(l.p99),
            us(l.max)
        ),
        _ => String::new(),
    };
    let stalls = if s.log_stalls > 0 {
        format!(" (log ring full {} times; no row lost)", s.log_stalls)
    } else {
        String::new()
    };
    let mut faults = String::new();
    if s.failsafes > 0 {
        faults.push_str(&format!(", command watchdog fired {} times", s.failsafes));
    }
    if s.rejected_commands > 0 {
        faults.push_str(&format!(", {} commands refused", s.rejected_commands));
    }
    format!(
        "plant: {} after {} ticks: {} states published (and an end-of-run state), {} deadline misses{faults}, {} log rows{stalls}{period}",
        if s.interrupted { "stopped" } else { "done" },
        s.ticks,
        s.states_published,
        s.misses,
        s.log_rows,
    )
}
