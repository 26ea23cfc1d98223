//! The plant process: owns the simulated world and its clock, and talks to the controller and
//! the fault injector over iceoryx2 (services named in `quad_wire::ipc::ServiceNames`).
//!
//! Every tick is [`run_tick`] over the plant's iceoryx2 transport ([`ipc_port`]): the same
//! per-tick rules as the in-process runner (README, "One tick"). What this module adds is the
//! clock ([`ticks`]): `lockstep` waits for each command however long it takes; `realtime`
//! starts tick k at `t0 + k * 1 ms` on the monotonic clock and holds the last command (a
//! deadline miss, counted and logged) if the answer was not published before tick k+1 starts.
//! A run is configured by a [`PlantConfig`], which `crate::args::PlantArgs` (the command line)
//! describes.
//!
//! [`run_tick`]: quad_engine::plant::core::run_tick

mod ipc_port;
mod ports;
mod ticks;

use crate::log::{LogItem, channel, spawn_writer};
use crate::realtime::{self, IdlePolling, WaitStrategy};
use ipc_port::IpcPort;
use ports::Ports;
use quad_engine::Vehicle;
use quad_engine::plant::core::{Notice, PlantCore, Watchdog};
use quad_engine::plant::effects::{EffectError, Effects};
use quad_engine::plant::integrator::StepConfig;
use quad_wire::ipc::{self, ClockMode, STATE_FINAL, monotonic_ns, shutdown_requested};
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

/// How to run the plant process (what `crate::args::PlantArgs::config` makes of the command
/// line).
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
    /// Hold the CPU latency limit at 0 us for the run: idle CPUs poll
    /// ([`quad_wire::ipc::rt::poll_idle`]).
    pub poll_idle: bool,
    pub step: StepConfig,
    /// The command watchdog: ticks without a valid answer (realtime: a dead or late
    /// controller; either clock: refused answers; lockstep waits for a missing answer).
    pub watchdog: Watchdog,
    /// Ticks in a row a returning higher-priority controller answers before it takes over.
    pub takeover_ticks: u64,
    /// Start without a fault injector's schedule (live events are still taken).
    pub no_injector: bool,
    /// The plant effects of the run (sensor noise, rotor lag, wind), set before tick 0.
    pub effects: Effects,
}

impl PlantConfig {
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
    /// Rate-limited notices dropped because the log ring was more than half full (`log::ring`).
    pub dropped_notices: u64,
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
    #[error(transparent)]
    Effects(#[from] EffectError),
}

/// Most event messages the plant takes per tick: bounded work per tick, whatever a client
/// sends (a schedule is sent before the run starts; live events come one at a time).
pub const EVENTS_PER_TICK: usize = 64;

/// Runs the plant until the end of the run or SIGINT / SIGTERM.
pub fn run(cfg: &PlantConfig) -> Result<PlantSummary, PlantError> {
    cfg.check()?;
    // Open the log first so a bad path fails before anything waits.
    let (log_out, answers_out) = open_logs(cfg)?;
    let ports = Ports::open(&cfg.domain)?;
    let mut core = PlantCore::new(
        Vehicle::DRAGANFLY_X_PRO,
        cfg.step,
        cfg.duration_ticks
            .unwrap_or(if cfg.no_injector { u64::MAX } else { 0 }),
    );
    core.watchdog = cfg.watchdog;
    core.set_effects(&cfg.effects)?;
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
    // A run's worth of rows and arbiter's records (two items a tick), up to about half a
    // minute at 1 kHz; the writer drains it continuously.
    let capacity = (core.duration_ticks as usize)
        .saturating_mul(2)
        .saturating_add(MAX_NOTICES)
        .min(RING_ROWS);
    let (mut log, log_rx) = channel(capacity);
    let writer = spawn_writer(log_rx, log_out, answers_out);
    for n in early {
        log.push(LogItem::Notice(n));
    }
    let _idle_polling = announce(cfg, &core, ports.name());
    let mut port = IpcPort::new(cfg, ports, log);
    let ticks = ticks::tick_loop(cfg, &mut core, &mut port)?;
    // The last state (after the last tick) tells the peers the run is over.
    let _ = port
        .ports
        .state
        .send_copy(core.state_message(monotonic_ns(), STATE_FINAL));
    let _ = port.ports.state_ready.notify();
    port.flush_late();
    port.flush_answers();
    let unapplied = unapplied_events(&core);
    let IpcPort {
        log,
        published,
        rejected,
        ..
    } = port;
    let (log_stalls, dropped_notices) = (log.stalls(), log.dropped_notices());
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
        dropped_notices,
        period_ns: realtime::period_stats(&ticks.starts),
        start_lateness_ns: (cfg.clock == Clock::Realtime)
            .then(|| realtime::lateness_stats(&ticks.starts, ticks.t0, ticks.period_ns))
            .flatten(),
        interrupted: ticks.interrupted,
    })
}

/// The log and its answer table for the writer thread, and the plant effects written beside
/// the log (`crate::log::write_effects`), when the run has a log.
fn open_logs(cfg: &PlantConfig) -> Result<(LogOut, LogOut), PlantError> {
    let log_out = open_log(cfg.log.as_deref())?;
    let answers_out = open_log(cfg.log.as_deref().map(crate::log::answers_path).as_deref())?;
    if let Some(log) = &cfg.log {
        crate::log::write_effects(log, &cfg.effects).map_err(|source| PlantError::LogFile {
            path: crate::log::effects_path(log),
            source,
        })?;
    }
    Ok((log_out, answers_out))
}

/// A file for the writer thread, if the run writes it.
type LogOut = Option<Box<dyn Write + Send>>;

/// The file `path` for the writer thread, if any (the log, or its answer table).
fn open_log(path: Option<&std::path::Path>) -> Result<LogOut, PlantError> {
    let Some(path) = path else {
        return Ok(None);
    };
    let file = File::create(path).map_err(|source| PlantError::LogFile {
        path: path.to_path_buf(),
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

/// Applies the realtime settings and says what the run will be; returns the hold on idle
/// polling, which lasts while the caller keeps it.
fn announce(cfg: &PlantConfig, core: &PlantCore, domain: &str) -> Option<IdlePolling> {
    let mut settings = Vec::new();
    settings.extend(cfg.cpu.map(realtime::set_affinity));
    let mut idle_polling = None;
    if cfg.poll_idle {
        settings.push(realtime::poll_idle().map(|(held, said)| {
            idle_polling = Some(held);
            said
        }));
    }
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
    let watchdog = format!(
        "; command timeout {} ms, then failsafe {}",
        cfg.watchdog.timeout_ticks,
        cfg.watchdog.action.name()
    );
    println!(
        "plant: running {length} on domain {domain}, {}{applied}; {schedule}{watchdog}; {}{log}",
        cfg.clock_text(),
        effects_text(core.effects()),
    );
    idle_polling
}

/// The plant effects in force, for the start-up line: `plant effects off (the paper's plant)`
/// or `plant effects name=value, ...` ([`Effects::to_pairs`], which `--effect` reads back).
pub fn effects_text(effects: &Effects) -> String {
    if effects.is_off() {
        "plant effects off (the paper's plant)".to_string()
    } else {
        format!("plant effects {}", effects.to_pairs().join(", "))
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
    let mut stalls = String::new();
    if s.log_stalls > 0 {
        stalls.push_str(&format!(
            " (log ring full {} times; no row lost)",
            s.log_stalls
        ));
    }
    if s.dropped_notices > 0 {
        stalls.push_str(&format!(
            ", {} notices dropped (the log ring was more than half full)",
            s.dropped_notices
        ));
    }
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
