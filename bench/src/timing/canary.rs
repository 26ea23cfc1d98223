//! A canary for stalls of the whole machine: while the loop runs, a thread on another CPU
//! sleeps to absolute 1 ms deadlines (almost no CPU time) and records every wake-up later than
//! a threshold. A deadline miss of the loop that falls inside a canary stall happened while a
//! CPU the loop does not use was frozen too: the VM (its host), not the loop, stopped. That is
//! how `bench loop` shows which misses the machine caused.
//!
//! ```
//! let c = bench::timing::canary::Canary::start(bench::timing::canary::CanaryConfig::default()).unwrap();
//! std::thread::sleep(std::time::Duration::from_millis(100));
//! let stalls = c.stop();
//! // It woke up (how often depends on how loaded the machine is: no count is promised).
//! assert!(stalls.ticks >= 1);
//! ```

use crate::timing::baseline::Placement;
use plant::realtime::sleep_until;
use quad_wire::ipc::monotonic_ns;
use quad_wire::{TICK_PERIOD_NS, Tick};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;

/// Where the canary runs and what counts as a stall.
#[derive(Clone, Copy, Debug)]
pub struct CanaryConfig {
    pub placement: Placement,
    /// A wake-up later than this is a stall, ns.
    pub stall_ns: u64,
}

impl Default for CanaryConfig {
    fn default() -> Self {
        Self {
            placement: Placement::default(),
            stall_ns: 200_000,
        }
    }
}

/// The stalls the canary saw.
#[derive(Clone, Debug, Default)]
pub struct Stalls {
    /// `(deadline, wake)` of every late wake-up, monotonic ns, in order.
    pub windows: Vec<(u64, u64)>,
    /// Deadlines waited for.
    pub ticks: u64,
    /// What the canary's placement got.
    pub placement: String,
}

impl Stalls {
    /// Whether the instant `t_ns` lies in a stall (within `slack_ns` of one).
    pub fn covers(&self, t_ns: u64, slack_ns: u64) -> bool {
        let i = self.windows.partition_point(|w| w.1 + slack_ns < t_ns);
        self.windows.get(i).is_some_and(|w| w.0 <= t_ns + slack_ns)
    }
}

/// A running canary.
pub struct Canary {
    stop: Arc<AtomicBool>,
    thread: JoinHandle<Stalls>,
}

/// Most stalls kept (preallocated; the loop never waits for the canary).
const MAX_STALLS: usize = 1 << 16;

impl Canary {
    pub fn start(cfg: CanaryConfig) -> std::io::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let thread = std::thread::Builder::new()
            .name("vm-canary".into())
            .spawn(move || watch(cfg, &flag))?;
        Ok(Self { stop, thread })
    }

    /// Stops the canary and returns what it saw.
    pub fn stop(self) -> Stalls {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.join().unwrap_or_default()
    }
}

fn watch(cfg: CanaryConfig, stop: &AtomicBool) -> Stalls {
    let placement = cfg.placement.apply().to_string();
    let mut s = Stalls {
        windows: Vec::with_capacity(MAX_STALLS),
        ticks: 0,
        placement,
    };
    let t0 = monotonic_ns() + TICK_PERIOD_NS;
    while !stop.load(Ordering::Relaxed) {
        let deadline = t0 + Tick(s.ticks).nanos();
        sleep_until(deadline);
        let wake = monotonic_ns();
        if wake > deadline + cfg.stall_ns && s.windows.len() < MAX_STALLS {
            s.windows.push((deadline, wake));
        }
        s.ticks += 1;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_instant_is_covered_only_inside_a_stall() {
        let s = Stalls {
            windows: vec![(1_000, 2_000), (10_000, 15_000)],
            ..Default::default()
        };
        assert!(s.covers(1_500, 0) && s.covers(12_000, 0));
        assert!(!s.covers(5_000, 0) && !s.covers(20_000, 0));
        assert!(s.covers(2_500, 1_000) && !s.covers(2_500, 100));
    }
}
