//! The machine's own timing limits, measured the way the real loop measures itself: what the
//! 1 kHz plant/controller loop could achieve on this machine if its own work took no time.
//!
//! - [`bare_timer`]: cyclictest's measurement, no IPC. A fresh thread waits for the absolute
//!   `CLOCK_MONOTONIC` deadlines `t0 + k * period` with [`plant::realtime::wait_until`] (the
//!   very function the plant's tick loop uses, with its `sleep` / `hybrid` / `spin`
//!   strategies) and records how late it woke: `lateness_k = wake_k - deadline_k`.
//! - [`ping_pong`]: raw iceoryx2 round trips between two processes, with the loop's payload
//!   types, services and QoS. The pinger (a thread of the calling process, standing in for the
//!   plant) publishes a [`StateV1`] at each deadline, notifies, and waits for the
//!   [`CommandV1`] reply as the plant waits for a command; the echo (the `ipc-echo` binary, a
//!   child process standing in for the controller) waits for states as the controller does
//!   and answers each at once.
//!
//! **No coordinated omission.** Neither loop ever skips a deadline: deadline `k` is
//! `t0 + k * period` whatever happened before, so a stall of the machine (or a slow reply)
//! shows as a run of late ticks, every one of them recorded, not as a single outlier followed
//! by a silently re-based schedule. That is what makes these distributions comparable with the
//! plant's own tick lateness and deadline misses.
//!
//! Both loops run in their own thread (so the caller's thread keeps its scheduling), which
//! applies a [`Placement`] first and reports what it applied. Histograms are allocated before
//! the loop; the timer loop allocates nothing, and the pinger's loop only what iceoryx2 0.10
//! itself allocates, one small block per published sample (the `Arc` of its per-sample shared
//! state, in `Publisher::loan_uninit`), exactly as the plant's and the controller's sends do;
//! both are counted ([`TimerRun::loop_allocations`], [`PingPongResult::loop_allocations`]).
//! Values are nanoseconds in [`crate::timing::latency`] histograms.
//!
//! ```no_run
//! use bench::timing::baseline::{TimerConfig, bare_timer};
//! use bench::timing::latency::{Latency, us_row};
//! use plant::realtime::WaitStrategy;
//! let h = bare_timer(&TimerConfig::new(WaitStrategy::Hybrid, 10_000)).unwrap();
//! println!("hybrid timer lateness, us: {}", us_row(&Latency::of(&h)));
//! ```

use crate::timing::latency::{histogram, record};
use counting_alloc::allocations;
use hdrhistogram::Histogram;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use plant::realtime::{WaitStrategy, wait_until};
use quad_wire::ipc::{
    self, CLOCK_REALTIME, CommandV1, Domain, IpcError, NONE, STATE_FINAL, StateV1, check_domain,
    failed, monotonic_ns, rt,
};
use std::fmt;
use std::io::{self, BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStderr, ChildStdout, Command, ExitStatus, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The loop's period, ns (1 kHz).
pub const PERIOD_NS: u64 = 1_000_000;
/// The plant's default hybrid spin margin, ns (`plant --spin-margin-us 300`).
pub const SPIN_MARGIN_NS: u64 = 300_000;
/// The name of the echo executable.
pub const ECHO_EXE: &str = "ipc-echo";
/// The first line the echo prints once its ports exist and its placement is applied.
pub const ECHO_READY: &str = "ipc-echo: ready";

/// Why a baseline could not be measured.
#[derive(Debug, thiserror::Error)]
pub enum BaselineError {
    /// A configuration the loops cannot run (zero ticks, zero period, ...).
    #[error("invalid baseline configuration: {0}")]
    Config(&'static str),
    /// The measuring thread could not be started.
    #[error("cannot start the {name} thread: {source}")]
    Thread {
        name: &'static str,
        source: io::Error,
    },
    /// The measuring thread panicked.
    #[error("the {0} thread panicked")]
    Panicked(&'static str),
    /// `std::env::current_exe` failed (needed to find the echo).
    #[error("cannot find this executable: {0}")]
    CurrentExe(io::Error),
    /// No echo executable where it was looked for.
    #[error(
        "cannot find the {ECHO_EXE} executable (looked for {searched}): build it first (cargo build --release -p bench) or pass its path"
    )]
    EchoMissing { searched: String },
    /// The echo executable could not be started.
    #[error("cannot start {}: {source}", program.display())]
    EchoStart { program: PathBuf, source: io::Error },
    /// Waiting for the echo's exit failed.
    #[error("cannot wait for {ECHO_EXE}: {0}")]
    EchoWait(io::Error),
    /// The echo exited when it should have been running (or exited with a failure).
    #[error("{ECHO_EXE} exited {when} ({status}): {stderr}")]
    EchoExited {
        when: &'static str,
        status: ExitStatus,
        stderr: String,
    },
    /// The echo did not say it was ready in time.
    #[error("{ECHO_EXE} did not report ready within {seconds} s")]
    EchoNotReady { seconds: f64 },
    /// A state was never answered.
    #[error("no reply to round trip {tick} within {waited_ms} ms")]
    NoReply { tick: u64, waited_ms: u64 },
    /// SIGINT or SIGTERM arrived (only where the caller installed the
    /// [`quad_wire::ipc::install_signal_handlers`] flags).
    #[error("interrupted by {0}")]
    Interrupted(&'static str),
    /// The iceoryx2 plumbing failed (node, service, port, send or receive).
    #[error(transparent)]
    Ipc(#[from] IpcError),
}

/// Where one side of a measurement runs: its scheduling class, CPU and memory locking.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Placement {
    /// SCHED_FIFO priority (1-99) for the measuring thread.
    pub fifo: Option<i32>,
    /// Pin the measuring thread to this CPU.
    pub cpu: Option<usize>,
    /// `mlockall(MCL_CURRENT | MCL_FUTURE)`: process-wide, it locks the whole process.
    pub mlockall: bool,
}

/// What [`Placement::apply`] did: each setting applied, in words, and each refusal with why.
#[derive(Debug, Default)]
pub struct PlacementReport {
    pub applied: Vec<String>,
    pub refused: Vec<IpcError>,
}

impl Placement {
    /// Applies the placement to the calling thread (memory lock, then CPU, then priority, as
    /// the plant does), through [`quad_wire::ipc::rt`]. A refused setting is reported, not
    /// fatal: the thread goes on with what it got, and the report says so.
    pub fn apply(&self) -> PlacementReport {
        let mut report = PlacementReport::default();
        let results = [
            self.mlockall.then(rt::lock_memory),
            self.cpu.map(rt::set_affinity),
            self.fifo.map(rt::set_fifo_priority),
        ];
        for r in results.into_iter().flatten() {
            match r {
                Ok(text) => report.applied.push(text),
                Err(e) => report.refused.push(e),
            }
        }
        report
    }

    /// The same placement as `ipc-echo` arguments (`--fifo P --cpu C --mlockall`).
    pub fn to_args(&self) -> Vec<String> {
        let mut a = Vec::new();
        if let Some(p) = self.fifo {
            a.extend(["--fifo".to_string(), p.to_string()]);
        }
        if let Some(c) = self.cpu {
            a.extend(["--cpu".to_string(), c.to_string()]);
        }
        if self.mlockall {
            a.push("--mlockall".to_string());
        }
        a
    }
}

impl PlacementReport {
    /// Whether every requested setting was applied.
    pub fn complete(&self) -> bool {
        self.refused.is_empty()
    }
}

impl fmt::Display for PlacementReport {
    /// `SCHED_FIFO priority 80, pinned to CPU 1` (or `default scheduling`), then
    /// `; not applied: <why>` for each refusal.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.applied.is_empty() {
            f.write_str("default scheduling")?;
        } else {
            f.write_str(&self.applied.join(", "))?;
        }
        for e in &self.refused {
            write!(f, "; not applied: {e}")?;
        }
        Ok(())
    }
}

/// The CPUs the calling thread may run on, where a [`Placement::cpu`] can go: the one
/// definition, `quad_wire::ipc::rt`'s (the CPUs `--cpu` is checked against).
pub use quad_wire::ipc::rt::allowed_cpus;

/// The number of periods in `duration` (at least 1).
pub fn ticks_in(duration: Duration, period_ns: u64) -> u64 {
    (duration.as_nanos() / u128::from(period_ns.max(1))).clamp(1, u128::from(u64::MAX)) as u64
}

/// How to run [`bare_timer`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimerConfig {
    /// How to wait for each deadline (the plant's `--wait`).
    pub wait: WaitStrategy,
    /// Hybrid: sleep to this long before the deadline, then spin, ns.
    pub spin_margin_ns: u64,
    /// Deadline spacing, ns.
    pub period_ns: u64,
    /// Deadlines to wait for (one sample each).
    pub ticks: u64,
    /// Where the timer thread runs.
    pub placement: Placement,
}

impl TimerConfig {
    /// `ticks` deadlines 1 ms apart, the plant's default spin margin, default placement.
    pub fn new(wait: WaitStrategy, ticks: u64) -> Self {
        Self {
            wait,
            spin_margin_ns: SPIN_MARGIN_NS,
            period_ns: PERIOD_NS,
            ticks,
            placement: Placement::default(),
        }
    }

    fn check(&self) -> Result<(), BaselineError> {
        check_schedule(self.period_ns, self.ticks)
    }
}

fn check_schedule(period_ns: u64, ticks: u64) -> Result<(), BaselineError> {
    if period_ns == 0 {
        return Err(BaselineError::Config("the period must be > 0 ns"));
    }
    if ticks == 0 {
        return Err(BaselineError::Config("at least one tick is needed"));
    }
    if ticks.checked_mul(period_ns).is_none() {
        return Err(BaselineError::Config("ticks * period overflows"));
    }
    Ok(())
}

/// A [`bare_timer_run`]: the lateness distribution and how it was obtained.
#[derive(Debug)]
pub struct TimerRun {
    /// `wake_k - deadline_k`, ns, one sample per deadline.
    pub lateness: Histogram<u64>,
    /// Wake-ups before the deadline (`clock_nanosleep` interrupted by a signal; the plant does
    /// not re-check either), recorded as 0 (the histogram's floor, 1 ns).
    pub early_wakes: u64,
    /// What the timer thread's placement got.
    pub placement: PlacementReport,
    /// Heap allocations the loop made (counted only where
    /// [`counting_alloc::CountingAllocator`] is the global allocator, as in the bench
    /// binary; 0 otherwise).
    pub loop_allocations: u64,
}

/// The bare timer baseline (cyclictest's measurement, no IPC): the lateness of each of
/// `cfg.ticks` absolute deadlines `t0 + k * period`, ns. See [`bare_timer_run`].
pub fn bare_timer(cfg: &TimerConfig) -> Result<Histogram<u64>, BaselineError> {
    bare_timer_run(cfg).map(|r| r.lateness)
}

/// [`bare_timer`] with its placement report: in a fresh thread that applies `cfg.placement`,
/// waits for `t0 + k * period` (k = 0..ticks, `t0` one period from now) with
/// [`plant::realtime::wait_until`], reads the clock, and records `wake - deadline`. No deadline
/// is skipped, so a stall is a run of late samples (coordinated-omission free).
pub fn bare_timer_run(cfg: &TimerConfig) -> Result<TimerRun, BaselineError> {
    cfg.check()?;
    std::thread::scope(|s| {
        let thread = std::thread::Builder::new()
            .name("baseline-timer".into())
            .spawn_scoped(s, || timer_thread(cfg))
            .map_err(|source| BaselineError::Thread {
                name: "timer",
                source,
            })?;
        thread.join().map_err(|_| BaselineError::Panicked("timer"))
    })
}

fn timer_thread(cfg: &TimerConfig) -> TimerRun {
    let placement = cfg.placement.apply();
    let mut lateness = histogram();
    let mut early_wakes = 0;
    let before = allocations();
    let t0 = monotonic_ns() + cfg.period_ns;
    for k in 0..cfg.ticks {
        let deadline = t0 + k * cfg.period_ns;
        wait_until(deadline, cfg.wait, cfg.spin_margin_ns);
        let wake = monotonic_ns();
        if wake < deadline {
            early_wakes += 1;
        }
        record(&mut lateness, wake.saturating_sub(deadline));
    }
    TimerRun {
        loop_allocations: allocations() - before,
        lateness,
        early_wakes,
        placement,
    }
}

/// The `ipc-echo` command line, parsed by the echo and written by [`ping_pong`] (one
/// definition, so the two sides cannot disagree).
#[derive(Clone, Debug, PartialEq, clap::Parser)]
#[command(
    name = "ipc-echo",
    about = "The echo side of the bench's iceoryx2 ping-pong: answers every StateV1 on a domain with a CommandV1 at once."
)]
pub struct EchoArgs {
    /// Domain whose state/command services to serve (unique to the run).
    #[arg(long)]
    pub domain: String,
    /// Busy-poll for states instead of blocking on the state_ready event.
    #[arg(long)]
    pub spin: bool,
    /// SCHED_FIFO priority, where permitted.
    #[arg(long)]
    pub fifo: Option<i32>,
    /// Pin to this CPU.
    #[arg(long)]
    pub cpu: Option<usize>,
    /// Lock all memory (mlockall).
    #[arg(long)]
    pub mlockall: bool,
    /// Exit after this many seconds without a state.
    #[arg(long, default_value_t = 10.0)]
    pub idle_timeout: f64,
}

impl EchoArgs {
    /// The echo's placement.
    pub fn placement(&self) -> Placement {
        Placement {
            fifo: self.fifo,
            cpu: self.cpu,
            mlockall: self.mlockall,
        }
    }

    /// The arguments that parse back into `self`.
    pub fn to_args(&self) -> Vec<String> {
        let mut a = vec!["--domain".to_string(), self.domain.clone()];
        if self.spin {
            a.push("--spin".to_string());
        }
        a.extend(self.placement().to_args());
        a.extend(["--idle-timeout".to_string(), self.idle_timeout.to_string()]);
        a
    }
}

/// The state the pinger `plant_id` publishes for round trip `tick`: the loop's payload, zero
/// dynamics.
pub fn ping_state(plant_id: u64, tick: u64, publish_ns: u64, flags: u8) -> StateV1 {
    StateV1 {
        tick,
        sim_time_ns: tick.saturating_mul(PERIOD_NS),
        publish_ns,
        plant_id,
        x: [0.0; 12],
        u_applied: [0.0; 4],
        delta: [1.0; 4],
        applied_command_tick: NONE,
        applied_controller_id: NONE,
        misses: 0,
        events_applied: 0,
        last_event_source: NONE,
        last_event_seq: NONE,
        reference_seq: 0,
        duration_ticks: 0,
        applied_algorithm: 0,
        clock: CLOCK_REALTIME,
        flags,
        _pad: [0; 5],
    }
}

/// The answer of the echo `echo_id` to `s`: its tick and publish stamp echoed, with the echo's
/// receive and publish stamps (as the controller stamps its commands), no computation.
pub fn echo_command(echo_id: u64, s: &StateV1, receive_ns: u64, publish_ns: u64) -> CommandV1 {
    CommandV1 {
        tick: s.tick,
        u: [0.0; 4],
        controller_id: echo_id,
        state_publish_ns: s.publish_ns,
        receive_ns,
        publish_ns,
        compute_ns: 0,
        algorithm: 0,
        priority: 0,
        flags: 0,
        _pad: [0; 5],
    }
}

/// The three times of one round trip, ns: `(round trip, state delivery, command delivery)` =
/// `(reply received - state published, echo received - state published, reply received -
/// echo published)`. Stamps from two processes are one clock (`CLOCK_MONOTONIC`).
pub fn trip_times(state_publish_ns: u64, c: &CommandV1, received_ns: u64) -> (u64, u64, u64) {
    (
        received_ns.saturating_sub(state_publish_ns),
        c.receive_ns.saturating_sub(state_publish_ns),
        received_ns.saturating_sub(c.publish_ns),
    )
}

/// The `ipc-echo` executable: `explicit` if given, else next to the current executable or one
/// directory up (cargo puts tests and examples in `target/<profile>/deps` and `.../examples`,
/// the binaries in `target/<profile>`).
pub fn find_echo(explicit: Option<&Path>) -> Result<PathBuf, BaselineError> {
    let candidates = match explicit {
        Some(p) => vec![p.to_path_buf()],
        None => {
            let exe = std::env::current_exe().map_err(BaselineError::CurrentExe)?;
            let dir = exe.parent().unwrap_or(Path::new("."));
            let mut c = vec![dir.join(ECHO_EXE)];
            c.extend(dir.parent().map(|d| d.join(ECHO_EXE)));
            c
        }
    };
    if let Some(found) = candidates.iter().find(|p| p.is_file()) {
        return Ok(found.clone());
    }
    let searched = candidates
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ");
    Err(BaselineError::EchoMissing { searched })
}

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
    /// [`TimerRun::loop_allocations`] is): iceoryx2 0.10 allocates one per published sample.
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

/// The `ipc-echo` child: killed (if still running) and reaped when dropped, so no error path
/// or panic of the caller leaves it behind; a killed echo's iceoryx2 resources are removed.
struct EchoChild {
    child: Child,
    lines: Receiver<String>,
    stderr: Option<JoinHandle<String>>,
}

impl EchoChild {
    fn start(program: &Path, args: &EchoArgs) -> Result<Self, BaselineError> {
        let mut child = Command::new(program)
            .args(args.to_args())
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|source| BaselineError::EchoStart {
                program: program.to_path_buf(),
                source,
            })?;
        let (out, err) = (child.stdout.take(), child.stderr.take());
        // The guard first (a placeholder channel), so nothing below can leave the child behind.
        let mut echo = Self {
            child,
            lines: mpsc::channel().1,
            stderr: None,
        };
        // The pipes are drained by two threads, so a chatty echo can never block on them.
        echo.lines = spawn_line_reader(out);
        echo.stderr = err.map(spawn_collector);
        Ok(echo)
    }

    fn id(&self) -> u32 {
        self.child.id()
    }

    /// Waits for the echo's [`ECHO_READY`] line and returns it.
    fn wait_ready(&mut self, timeout: Duration) -> Result<String, BaselineError> {
        let give_up = Instant::now() + timeout;
        loop {
            let left = give_up.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) if line.starts_with(ECHO_READY) => return Ok(line),
                Ok(_) => {}
                Err(RecvTimeoutError::Timeout) => {
                    return Err(BaselineError::EchoNotReady {
                        seconds: timeout.as_secs_f64(),
                    });
                }
                Err(RecvTimeoutError::Disconnected) => {
                    let status = self.wait_exit(Duration::from_secs(2))?;
                    return Err(self.exited("before it was ready", status));
                }
            }
        }
    }

    /// Waits for the echo to exit after the final state; an unsuccessful exit is an error.
    fn finish(&mut self, timeout: Duration) -> Result<(), BaselineError> {
        let status = self.wait_exit(timeout)?;
        if status.success() {
            Ok(())
        } else {
            Err(self.exited("after the run", status))
        }
    }

    /// The exit status, waiting up to `timeout` (then killing it).
    fn wait_exit(&mut self, timeout: Duration) -> Result<ExitStatus, BaselineError> {
        let give_up = Instant::now() + timeout;
        loop {
            match self.child.try_wait().map_err(BaselineError::EchoWait)? {
                Some(status) => return Ok(status),
                None if Instant::now() >= give_up => {
                    let _ = self.child.kill();
                    let status = self.child.wait().map_err(BaselineError::EchoWait)?;
                    // A killed process cannot release its iceoryx2 resources; remove them now.
                    ipc::cleanup_dead_nodes();
                    return Ok(status);
                }
                None => std::thread::sleep(Duration::from_millis(2)),
            }
        }
    }

    fn exited(&mut self, when: &'static str, status: ExitStatus) -> BaselineError {
        let stderr = self
            .stderr
            .take()
            .and_then(|t| t.join().ok())
            .unwrap_or_default();
        BaselineError::EchoExited {
            when,
            status,
            stderr: stderr.trim().to_string(),
        }
    }
}

impl Drop for EchoChild {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
            // A killed process cannot release its iceoryx2 resources; remove them now.
            ipc::cleanup_dead_nodes();
        }
    }
}

/// Sends each line of `out` on the returned channel until end of file.
fn spawn_line_reader(out: Option<ChildStdout>) -> Receiver<String> {
    let (tx, rx) = mpsc::channel();
    if let Some(out) = out {
        std::thread::spawn(move || {
            for line in BufReader::new(out).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
    }
    rx
}

/// Collects all of `err` (returned when the pipe closes).
fn spawn_collector(mut err: ChildStderr) -> JoinHandle<String> {
    std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err.read_to_string(&mut s);
        s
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
    use clap::Parser;

    #[test]
    fn placements_become_echo_arguments_that_parse_back() {
        let args = EchoArgs {
            domain: "baseline-1-2".into(),
            spin: true,
            fifo: Some(80),
            cpu: Some(1),
            mlockall: true,
            idle_timeout: 2.5,
        };
        let mut argv = vec!["ipc-echo".to_string()];
        argv.extend(args.to_args());
        assert_eq!(EchoArgs::try_parse_from(&argv).unwrap(), args);
        assert_eq!(
            args.placement().to_args(),
            ["--fifo", "80", "--cpu", "1", "--mlockall"]
        );
        assert!(Placement::default().to_args().is_empty());
        let bare = EchoArgs::try_parse_from(["ipc-echo", "--domain", "d"]).unwrap();
        assert_eq!((bare.spin, bare.placement()), (false, Placement::default()));
    }

    #[test]
    fn an_empty_placement_applies_nothing_and_a_bad_one_says_why() {
        let r = Placement::default().apply();
        assert!(r.complete());
        assert_eq!(r.to_string(), "default scheduling");
        // Refused before any system call, so this test changes nothing about its thread.
        let r = Placement {
            fifo: Some(0),
            cpu: Some(libc::CPU_SETSIZE as usize),
            mlockall: false,
        }
        .apply();
        assert!(!r.complete() && r.applied.is_empty());
        assert_eq!(
            r.to_string(),
            format!(
                "default scheduling; not applied: CPU {} out of range; not applied: SCHED_FIFO priority must be 1-99, got 0",
                libc::CPU_SETSIZE
            )
        );
    }

    #[test]
    fn a_reply_echoes_its_state_and_gives_the_three_times() {
        let s = ping_state(11, 7, 1_000, 0);
        assert_eq!(
            (s.plant_id, s.tick, s.publish_ns, s.flags),
            (11, 7, 1_000, 0)
        );
        let c = echo_command(12, &s, 1_400, 1_500);
        assert_eq!(
            (c.controller_id, c.tick, c.state_publish_ns),
            (12, 7, 1_000)
        );
        assert_eq!(trip_times(s.publish_ns, &c, 2_100), (1_100, 400, 600));
        // Stamps out of order (never on one clock, but never a wrap-around either).
        assert_eq!(trip_times(3_000, &c, 2_100), (0, 0, 600));
    }

    #[test]
    fn durations_become_ticks_and_bad_schedules_are_refused() {
        assert_eq!(ticks_in(Duration::from_secs(10), PERIOD_NS), 10_000);
        assert_eq!(ticks_in(Duration::ZERO, PERIOD_NS), 1);
        assert_eq!(ticks_in(Duration::from_millis(3), 0), 3_000_000);
        assert!(check_schedule(PERIOD_NS, 1).is_ok());
        for (period, ticks) in [(0, 10), (PERIOD_NS, 0), (u64::MAX, 2)] {
            assert!(matches!(
                check_schedule(period, ticks),
                Err(BaselineError::Config(_))
            ));
        }
        let cfg = TimerConfig::new(WaitStrategy::Sleep, 0);
        assert_eq!(
            bare_timer(&cfg).unwrap_err().to_string(),
            "invalid baseline configuration: at least one tick is needed"
        );
    }

    #[test]
    fn the_allowed_cpus_include_the_one_running_now() {
        let cpus = allowed_cpus();
        // SAFETY: `sched_getcpu` takes no arguments and only returns a number.
        let now = unsafe { libc::sched_getcpu() };
        assert!(cpus.contains(&(now as usize)), "{now} not in {cpus:?}");
        assert!(cpus.windows(2).all(|w| w[0] < w[1]), "{cpus:?}");
    }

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

    #[test]
    fn a_short_bare_timer_records_every_tick() {
        let run = bare_timer_run(&TimerConfig::new(WaitStrategy::Hybrid, 20)).unwrap();
        assert_eq!(run.lateness.len(), 20);
        assert!(run.placement.complete());
    }
}
