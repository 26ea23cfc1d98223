//! The plant's clock: when each tick starts ([`tick_loop`]), on absolute deadlines `t0 + k *
//! period` (realtime, paced lockstep) or as soon as the last tick is done (lockstep).

use super::ipc_port::IpcPort;
use super::{Clock, PlantConfig, PlantError};
use crate::realtime::{WaitStrategy, wait_until};
use quad_engine::plant::core::{PlantCore, run_tick};
use quad_wire::TICK_PERIOD_NS;
use quad_wire::ipc::{monotonic_ns, shutdown_requested};

/// The tick starts the loop saw, for the period and lateness report.
pub(super) struct TickTimes {
    pub(super) starts: Vec<u64>,
    pub(super) t0: u64,
    pub(super) period_ns: u64,
    pub(super) interrupted: bool,
}

/// Runs ticks until the end of the run, a signal, or an error.
pub(super) fn tick_loop(
    cfg: &PlantConfig,
    core: &mut PlantCore,
    port: &mut IpcPort,
) -> Result<TickTimes, PlantError> {
    // Tick start times for the period report (the first ~17 minutes; never reallocated).
    let mut t = TickTimes {
        starts: Vec::with_capacity((core.duration_ticks as usize).min(1 << 20)),
        t0: monotonic_ns() + TICK_PERIOD_NS,
        period_ns: match cfg.clock {
            Clock::Lockstep { rate } if rate > 0.0 => (TICK_PERIOD_NS as f64 / rate) as u64,
            Clock::Realtime => TICK_PERIOD_NS,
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
