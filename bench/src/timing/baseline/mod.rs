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
//! The measurements are in [`timer`] (the bare timer), [`ping_pong`] (the pinger) and
//! [`echo`] (the `ipc-echo` side and its command line); [`placement`] is where each side runs.
//!
//! ```no_run
//! use bench::timing::baseline::{TimerConfig, bare_timer};
//! use bench::timing::latency::{Latency, us_row};
//! use plant::realtime::WaitStrategy;
//! let h = bare_timer(&TimerConfig::new(WaitStrategy::Hybrid, 10_000)).unwrap();
//! println!("hybrid timer lateness, us: {}", us_row(&Latency::of(&h)));
//! ```

mod echo;
mod ping_pong;
mod placement;
mod timer;

pub use echo::{EchoArgs, echo_command, find_echo, ping_state, trip_times};
pub use ping_pong::{Pacing, PingPongConfig, PingPongResult, ping_pong};
pub use placement::{Placement, PlacementReport, allowed_cpus};
pub use timer::{TimerConfig, TimerRun, bare_timer, bare_timer_run};

use quad_wire::ipc::IpcError;
use std::io;
use std::process::ExitStatus;
use std::time::Duration;

/// The loop's period, ns (the tick, 1 kHz).
pub const PERIOD_NS: u64 = quad_wire::TICK_PERIOD_NS;
/// The plant's default hybrid spin margin, ns (`plant --spin-margin-us`'s default).
pub const SPIN_MARGIN_NS: u64 = plant::args::DEFAULT_SPIN_MARGIN_US * 1000;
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
    /// No echo executable where it was looked for.
    #[error(
        "cannot find the {ECHO_EXE} executable (looked for {searched}): build it first (cargo build --release -p bench) or pass its path"
    )]
    EchoMissing { searched: String },
    /// The echo executable could not be started (or found).
    #[error(transparent)]
    Start(#[from] quad_cosim::CosimError),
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

/// The number of periods in `duration` (at least 1).
pub fn ticks_in(duration: Duration, period_ns: u64) -> u64 {
    (duration.as_nanos() / u128::from(period_ns.max(1))).clamp(1, u128::from(u64::MAX)) as u64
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

#[cfg(test)]
mod tests {
    use super::*;
    use plant::realtime::WaitStrategy;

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
}
