//! The machine's own stalls over a realtime run, to tell them from the loop's: a FIFO 99 canary
//! on each of the two CPUs (bench's `timing::canary`, as `bench loop` runs them) and the time
//! the VM's host took each CPU away (its steal time, `/proc/stat`).
//!
//! A stall of the canary on the other CPU than the loop's is the whole VM stopping. A stall of
//! the canary on the loop's CPU alone is the machine's only where the host's steal of that CPU
//! over the run accounts for it: on this VM the host takes the loop's CPU away for up to 20 ms
//! while the other CPU runs (seen with a client keeping CPU 0 busy: 290 ms of steal of CPU 1 in
//! 4.5 s, none of CPU 0). A stall of the loop's CPU that the host did not take (RT throttling,
//! the kernel) stays the loop's.

use bench::timing::baseline::Placement;
use bench::timing::canary::{Canary, CanaryConfig, Stalls};

/// The CPU the loop runs on; the other one is `1 - LOOP_CPU`.
pub const LOOP_CPU: usize = 1;

/// How much the steal read from `/proc/stat` (whole clock ticks, read twice) may fall short
/// of the stalls it accounts for, ns.
const STEAL_READ_SLACK_NS: u64 = 20_000_000;

/// Canaries running on both CPUs, and the steal counters at their start.
pub struct Watch {
    canaries: [Canary; 2],
    steal_ns: [u64; 2],
}

/// What the machine did over a run.
#[derive(Debug)]
pub struct MachineStalls {
    /// By CPU.
    stalls: [Stalls; 2],
    /// The host's steal of each CPU over the run, ns.
    pub steal_ns: [u64; 2],
    /// Whether that steal accounts for the stalls of the loop's CPU alone (module doc).
    pub loop_cpu_stalls_are_steal: bool,
}

impl Watch {
    pub fn start() -> Self {
        let canary = |cpu| {
            Canary::start(CanaryConfig {
                placement: Placement {
                    fifo: Some(99),
                    cpu: Some(cpu),
                    mlockall: false,
                },
                ..CanaryConfig::default()
            })
            .expect("a canary thread")
        };
        Self {
            canaries: [canary(0), canary(1)],
            steal_ns: steal_ns(),
        }
    }

    pub fn stop(self) -> MachineStalls {
        let after = steal_ns();
        let [a, b] = self.canaries;
        let steal_ns = [0, 1].map(|cpu| after[cpu].saturating_sub(self.steal_ns[cpu]));
        MachineStalls::new([a.stop(), b.stop()], steal_ns)
    }
}

impl MachineStalls {
    fn new(stalls: [Stalls; 2], steal_ns: [u64; 2]) -> Self {
        let mut m = Self {
            stalls,
            steal_ns,
            loop_cpu_stalls_are_steal: false,
        };
        m.loop_cpu_stalls_are_steal =
            m.loop_cpu_alone_stalled_ns() <= steal_ns[LOOP_CPU] + STEAL_READ_SLACK_NS;
        m
    }

    /// How long the canary on the loop's CPU was stalled while the other one was not (the
    /// loop's CPU alone stopped), ns.
    pub fn loop_cpu_alone_stalled_ns(&self) -> u64 {
        let other = &self.stalls[1 - LOOP_CPU];
        self.stalls[LOOP_CPU]
            .windows
            .iter()
            .filter(|&&(from, to)| !other.covers(from / 2 + to / 2, (to - from) / 2))
            .map(|w| w.1 - w.0)
            .sum()
    }

    /// Whether the instant `t_ns` lies within `slack_ns` of a stall the machine caused (see
    /// the module doc).
    pub fn covers(&self, t_ns: u64, slack_ns: u64) -> bool {
        self.stalls[1 - LOOP_CPU].covers(t_ns, slack_ns)
            || (self.loop_cpu_stalls_are_steal && self.stalls[LOOP_CPU].covers(t_ns, slack_ns))
    }
}

/// Each CPU's steal time so far (`/proc/stat`, whole clock ticks), ns.
fn steal_ns() -> [u64; 2] {
    let stat = std::fs::read_to_string("/proc/stat").expect("reading /proc/stat");
    // SAFETY: sysconf only reads a system setting.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) }.max(1) as u64;
    [0, 1].map(|cpu| {
        let name = format!("cpu{cpu}");
        let line = stat
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name.as_str()))
            .unwrap_or_else(|| panic!("/proc/stat has no line for {name}"));
        // cpuN user nice system idle iowait irq softirq steal ...
        let ticks: u64 = line
            .split_whitespace()
            .nth(8)
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("/proc/stat: no steal time in `{line}`"));
        ticks * 1_000_000_000 / hz
    })
}

#[test]
fn a_stall_of_the_loops_cpu_alone_is_the_machines_only_where_steal_accounts_for_it() {
    const MS: u64 = 1_000_000;
    let stalls = |windows| Stalls {
        windows,
        ..Stalls::default()
    };
    let with_steal = |steal_ms: u64| {
        let (mut by_cpu, mut steal_ns) = ([stalls(vec![]), stalls(vec![])], [0, 0]);
        // The whole VM's stall at 10-12 ms; then the loop's CPU alone, 30 ms.
        by_cpu[1 - LOOP_CPU] = stalls(vec![(10 * MS, 12 * MS)]);
        by_cpu[LOOP_CPU] = stalls(vec![(10 * MS, 12 * MS), (50 * MS, 80 * MS)]);
        steal_ns[LOOP_CPU] = steal_ms * MS;
        MachineStalls::new(by_cpu, steal_ns)
    };
    let (short, enough) = (with_steal(5), with_steal(10));
    assert_eq!(short.loop_cpu_alone_stalled_ns(), 30 * MS);
    assert!(!short.loop_cpu_stalls_are_steal && enough.loop_cpu_stalls_are_steal);
    // The whole VM's stall is the machine's either way.
    assert!(short.covers(11 * MS, 0) && enough.covers(11 * MS, 0));
    // 30 ms of the loop's CPU alone: steal of 5 ms (and 20 of slack) does not account for it,
    // 10 ms does.
    assert!(!short.covers(60 * MS, MS) && enough.covers(60 * MS, MS));
    assert!(!enough.covers(100 * MS, MS));
}
