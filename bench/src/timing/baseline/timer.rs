//! The bare timer baseline: cyclictest's measurement, no IPC.

use super::placement::{Placement, PlacementReport};
use super::{BaselineError, PERIOD_NS, SPIN_MARGIN_NS, check_schedule};
use crate::timing::latency::{histogram, record};
use counting_alloc::allocations;
use hdrhistogram::Histogram;
use plant::realtime::{WaitStrategy, wait_until};
use quad_wire::ipc::monotonic_ns;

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_short_bare_timer_records_every_tick() {
        let run = bare_timer_run(&TimerConfig::new(WaitStrategy::Hybrid, 20)).unwrap();
        assert_eq!(run.lateness.len(), 20);
        assert!(run.placement.complete());
    }
}
