//! Real-time support for the plant's clock: absolute monotonic deadlines, the wait strategies,
//! and the optional process settings (SCHED_FIFO priority, CPU affinity, mlockall), each of
//! which reports in one line whether it was applied.

use quad_wire::ipc::monotonic_ns;
use std::str::FromStr;

/// How the plant waits for an absolute deadline (`plant --wait`, and every launcher's).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum WaitStrategy {
    /// `clock_nanosleep(TIMER_ABSTIME)` to the deadline: no CPU, but wakes late by the
    /// scheduler's latency (100-250 us median on a busy VM).
    Sleep,
    /// Sleep to `margin` before the deadline, then spin: precise, spins only the margin.
    Hybrid,
    /// Spin on the clock: most precise, one core busy.
    Spin,
}

impl FromStr for WaitStrategy {
    type Err = String;
    /// The names `--wait` takes (clap's, [`clap::ValueEnum`]).
    fn from_str(s: &str) -> Result<Self, String> {
        <Self as clap::ValueEnum>::from_str(s, false)
            .map_err(|_| format!("unknown wait strategy '{s}' (expected sleep, hybrid or spin)"))
    }
}

impl std::fmt::Display for WaitStrategy {
    /// The name `--wait` takes.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        crate::args::write_value(self, f)
    }
}

/// Waits until `deadline_ns` with `strategy`; `margin_ns` is the hybrid spin margin.
pub fn wait_until(deadline_ns: u64, strategy: WaitStrategy, margin_ns: u64) {
    match strategy {
        WaitStrategy::Sleep => sleep_until(deadline_ns),
        WaitStrategy::Hybrid => {
            let now = monotonic_ns();
            if deadline_ns > now + margin_ns {
                sleep_until(deadline_ns - margin_ns);
            }
            spin_until(deadline_ns);
        }
        WaitStrategy::Spin => spin_until(deadline_ns),
    }
}

pub use quad_wire::ipc::rt::{
    IdlePolling, lock_memory, poll_idle, set_affinity, set_fifo_priority, sleep_until, spin_until,
};

use quad_engine::stats::Summary;

/// Period statistics of a sequence of tick start times (the differences), ns.
pub fn period_stats(starts_ns: &[u64]) -> Option<Summary> {
    let d: Vec<f64> = starts_ns
        .windows(2)
        .map(|w| w[1] as f64 - w[0] as f64)
        .collect();
    Summary::of(&d)
}

/// Lateness of each tick start after its deadline `t0 + k * period`, ns.
pub fn lateness_stats(starts_ns: &[u64], t0: u64, period: u64) -> Option<Summary> {
    let late: Vec<f64> = starts_ns
        .iter()
        .enumerate()
        .map(|(k, &s)| s as f64 - (t0 + k as u64 * period) as f64)
        .collect();
    Summary::of(&late)
}
