//! A canary for stalls of the whole machine: while the loop runs, a thread on another CPU
//! sleeps to absolute 1 ms deadlines (almost no CPU time) and records every wake-up later than
//! a threshold. A deadline miss of the loop that falls inside a canary stall happened while a
//! CPU the loop does not use was frozen too: the VM (its host), not the loop, stopped. That is
//! how `bench loop` shows which misses the machine caused.
//!
//! Each stall also says how much of it the canary spent runnable but waiting in this kernel's
//! run queue (the growth of its `run_delay`, `/proc/thread-self/schedstat`, since its previous
//! wake-up, read at every wake-up). Held there, it was this machine's own doing: RT throttling,
//! another task in non-preemptible kernel code (this kernel runs `preempt=none`), interrupts.
//! The rest of the lateness came before the kernel woke it: its timer interrupt came late, the
//! host was not running the virtual CPU. A stall that waited in the run queue less than the
//! stall threshold is the host's ([`Stall::is_the_hosts`]).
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

/// One late wake-up of the canary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stall {
    /// The deadline it slept to, monotonic ns.
    pub deadline_ns: u64,
    /// When it woke, monotonic ns.
    pub wake_ns: u64,
    /// How long, of the time since its previous wake-up, it was runnable but waiting in this
    /// kernel's run queue, ns (module doc); `None` where its schedstat could not be read.
    pub queued_ns: Option<u64>,
}

impl Stall {
    /// How late it woke, ns.
    pub fn late_ns(&self) -> u64 {
        self.wake_ns - self.deadline_ns
    }

    /// Whether the host, not this kernel, made it late: it waited in the run queue less than
    /// `stall_ns` (a wait that would not be a stall by itself). Unknown waits are not the
    /// host's.
    pub fn is_the_hosts(&self, stall_ns: u64) -> bool {
        self.queued_ns.is_some_and(|q| q < stall_ns)
    }
}

/// The stalls the canary saw.
#[derive(Clone, Debug, Default)]
pub struct Stalls {
    /// Every late wake-up, in order.
    pub windows: Vec<Stall>,
    /// A wake-up later than this was a stall, ns ([`CanaryConfig::stall_ns`]).
    pub stall_ns: u64,
    /// Wake-ups (a stall's overrun deadlines are skipped, not waited for).
    pub ticks: u64,
    /// What the canary's placement got.
    pub placement: String,
}

impl Stalls {
    /// Whether the instant `t_ns` lies in (within `slack_ns` of) a stall the host caused
    /// ([`Stall::is_the_hosts`]).
    pub fn covers_the_hosts(&self, t_ns: u64, slack_ns: u64) -> bool {
        self.covering(t_ns, slack_ns)
            .any(|w| w.is_the_hosts(self.stall_ns))
    }

    /// The stalls within `slack_ns` of the instant `t_ns`.
    fn covering(&self, t_ns: u64, slack_ns: u64) -> impl Iterator<Item = &Stall> {
        let i = self
            .windows
            .partition_point(|w| w.wake_ns + slack_ns < t_ns);
        self.windows[i..]
            .iter()
            .take_while(move |w| w.deadline_ns <= t_ns + slack_ns)
    }

    /// The stalls the host caused.
    pub fn the_hosts(&self) -> impl Iterator<Item = &Stall> {
        self.windows
            .iter()
            .filter(|w| w.is_the_hosts(self.stall_ns))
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
        stall_ns: cfg.stall_ns,
        ticks: 0,
        placement,
    };
    let queue = RunQueueWait::open();
    let mut queued_before = queue.as_ref().and_then(RunQueueWait::read);
    let t0 = monotonic_ns() + TICK_PERIOD_NS;
    let mut deadline = t0;
    while !stop.load(Ordering::Relaxed) {
        sleep_until(deadline);
        let wake = monotonic_ns();
        let queued = queue.as_ref().and_then(RunQueueWait::read);
        if wake > deadline + cfg.stall_ns && s.windows.len() < MAX_STALLS {
            s.windows.push(Stall {
                deadline_ns: deadline,
                wake_ns: wake,
                queued_ns: queued
                    .zip(queued_before)
                    .map(|(now, then)| now.saturating_sub(then)),
            });
        }
        queued_before = queued;
        s.ticks += 1;
        // The next deadline still ahead: the ones a stall overran are part of that stall, not
        // stalls of their own (woken at once, they would not have waited anywhere).
        deadline = t0 + Tick(wake.saturating_sub(t0) / TICK_PERIOD_NS + 1).nanos();
    }
    s
}

/// The calling thread's time runnable but waiting in the run queue so far (`run_delay`, the
/// second field of `/proc/thread-self/schedstat`), read with one `pread` into a stack buffer.
struct RunQueueWait(std::fs::File);

impl RunQueueWait {
    /// Opened by the thread it measures (the file is that thread's); `None` without schedstat.
    fn open() -> Option<Self> {
        std::fs::File::open("/proc/thread-self/schedstat")
            .ok()
            .map(Self)
    }

    /// The run-queue wait so far, ns.
    fn read(&self) -> Option<u64> {
        use std::os::unix::fs::FileExt;
        let mut buf = [0u8; 96];
        let n = self.0.read_at(&mut buf, 0).ok()?;
        parse_run_delay(&buf[..n])
    }
}

/// The second field of a schedstat line (`cpu_time run_delay timeslices`).
fn parse_run_delay(line: &[u8]) -> Option<u64> {
    std::str::from_utf8(line)
        .ok()?
        .split_ascii_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stall(deadline_ns: u64, wake_ns: u64, queued_ns: Option<u64>) -> Stall {
        Stall {
            deadline_ns,
            wake_ns,
            queued_ns,
        }
    }

    #[test]
    fn an_instant_is_covered_only_inside_a_stall() {
        let s = Stalls {
            windows: vec![stall(1_000, 2_000, None), stall(10_000, 15_000, None)],
            ..Default::default()
        };
        let covers = |t, slack| s.covering(t, slack).next().is_some();
        assert!(covers(1_500, 0) && covers(12_000, 0));
        assert!(!covers(5_000, 0) && !covers(20_000, 0));
        assert!(covers(2_500, 1_000) && !covers(2_500, 100));
    }

    #[test]
    fn a_stall_is_the_hosts_only_where_it_waited_in_the_run_queue_less_than_a_stall() {
        let s = Stalls {
            // Held by this kernel 4 of 5 ms; woken late with 50 us of queueing; unknown.
            windows: vec![
                stall(1_000_000, 6_000_000, Some(4_000_000)),
                stall(10_000_000, 12_000_000, Some(50_000)),
                stall(20_000_000, 21_000_000, None),
            ],
            stall_ns: 200_000,
            ..Default::default()
        };
        let covers = |t| s.covering(t, 0).next().is_some();
        assert!(covers(3_000_000) && !s.covers_the_hosts(3_000_000, 0));
        assert!(s.covers_the_hosts(11_000_000, 0));
        assert!(covers(20_500_000) && !s.covers_the_hosts(20_500_000, 0));
        // Within the slack of both the kernel's stall and the host's: the host's.
        assert!(s.covers_the_hosts(8_000_000, 2_000_000));
        assert_eq!(s.the_hosts().count(), 1);
    }

    #[test]
    fn a_schedstat_line_gives_its_run_delay() {
        assert_eq!(parse_run_delay(b"891653 4512 2\n"), Some(4512));
        assert_eq!(parse_run_delay(b"891653\n"), None);
        assert_eq!(parse_run_delay(b"a b c"), None);
    }

    #[test]
    fn the_canary_reads_its_own_run_queue_wait() {
        let q = RunQueueWait::open().expect("/proc/thread-self/schedstat");
        assert!(q.read().is_some());
    }
}
