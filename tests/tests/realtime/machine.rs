//! The machine's own stalls over a realtime run, to tell them from the loop's: a FIFO 99 canary
//! on each of the two CPUs (bench's `timing::canary`, as `bench loop` runs them), and the time
//! the VM's host took each CPU away by its own count (its steal time, `/proc/stat`).
//!
//! A stall of either canary is the machine's only where the host caused it: the canary waited
//! in this kernel's run queue less than a stall's threshold
//! ([`bench::timing::canary::Stall::is_the_hosts`]), its wake-up itself came late (the whole
//! VM stopped, or the host took that CPU away). A stall this kernel held it back for stays
//! the loop's, or the client's: RT throttling on the loop's CPU, another task's
//! non-preemptible kernel code on either (this kernel runs `preempt=none`; a client's system
//! calls on the other CPU). On this VM the host takes the loop's CPU away while the other CPU
//! runs (a client keeping CPU 0 busy, a plain spin loop too): with no loop at all, 441 stalls
//! of CPU 1 alone in 6 s, 366 ms in all, of which the host's steal time counted 290 ms; in
//! another run 80 stalls, 50 ms, and no steal counted. Steal time undercounts it, so it is
//! shown, not used.
//!
//! What this cannot tell apart: time the host spends running the virtual CPU's own exits on
//! the guest's behalf (a storm of them would read as the host's); the loop makes none per
//! tick beyond its timer and its wake-ups.

use bench::timing::baseline::Placement;
use bench::timing::canary::{Canary, CanaryConfig, Stalls};
use quad_cosim::Outcome;
use quad_engine::plant::core::LogRow;
use quad_wire::TICK_PERIOD_NS;

/// The CPU the loop runs on; the other one is `1 - LOOP_CPU`.
pub const LOOP_CPU: usize = 1;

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
    /// The host's steal of each CPU over the run by its own count, ns.
    pub steal_ns: [u64; 2],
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
        Self { stalls, steal_ns }
    }

    /// Whether the instant `t_ns` lies within `slack_ns` of a stall the machine caused (see
    /// the module doc).
    pub fn covers(&self, t_ns: u64, slack_ns: u64) -> bool {
        self.stalls
            .iter()
            .any(|s| s.covers_the_hosts(t_ns, slack_ns))
    }

    /// The deadlines of `o` missed in a stall of the machine, and whether they are more than a
    /// quarter of its ticks: the machine stalled the loop itself, and a run of a takeover or a
    /// newcomer cannot be judged by it (one CI run here: 4486 of 6000 deadlines missed, tick
    /// starts late by a median of 2.5 ms, the Python example's first read 2.5 s after its
    /// start).
    pub fn spoiled(&self, o: &Outcome) -> (usize, bool) {
        let missed = o
            .rows
            .iter()
            .filter(|r| r.miss && self.covers(r.tick_deadline_ns, TICK_PERIOD_NS))
            .count();
        (missed, missed * 4 > o.rows.len())
    }

    /// For a takeover run `o` in which the example never took over: passes, saying so for
    /// attempt `attempt`, where the machine spoiled the run ([`Self::spoiled`], to be run
    /// again); fails with `said` (the example's output) otherwise.
    pub fn assert_spoiled_takeover(&self, o: &Outcome, attempt: usize, said: &str) {
        let (missed, spoiled) = self.spoiled(o);
        assert!(
            spoiled,
            "never took over: {}\nthe example: {said}",
            o.output("plant")
        );
        eprintln!(
            "attempt {attempt}: never took over in a run with {missed} of {} deadlines missed in \
             the machine's stalls; again",
            o.rows.len()
        );
    }

    /// Whether `r` is a failsafe tick that a stall of the machine caused: the failsafe follows
    /// `timeout_ns` without an answer, so a stall anywhere in that time before it.
    pub fn caused_failsafe(&self, r: &LogRow, timeout_ns: u64) -> bool {
        r.failsafe && self.covers(r.tick_deadline_ns, timeout_ns)
    }
}

/// Each canary's stalls (count and total) and how much of them this kernel held it back for,
/// and the host's count of steal.
impl std::fmt::Display for MachineStalls {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let ms = |ns: u64| ns / 1_000_000;
        for (cpu, s) in self.stalls.iter().enumerate() {
            let total: u64 = s.windows.iter().map(|w| w.late_ns()).sum();
            let hosts: u64 = s.the_hosts().map(|w| w.late_ns()).sum();
            write!(
                f,
                "CPU {cpu}'s canary {} stalls, {} ms, {} ms of them held by this kernel; ",
                s.windows.len(),
                ms(total),
                ms(total - hosts)
            )?;
        }
        write!(
            f,
            "steal {} ms of CPU 0, {} ms of CPU 1",
            ms(self.steal_ns[0]),
            ms(self.steal_ns[1])
        )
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
fn a_stall_is_the_machines_only_where_the_host_caused_it() {
    use bench::timing::canary::Stall;
    const MS: u64 = 1_000_000;
    let stall = |from: u64, to: u64, queued_ms: u64| Stall {
        deadline_ns: from * MS,
        wake_ns: to * MS,
        queued_ns: Some(queued_ms * MS),
    };
    let stalls = |windows| Stalls {
        windows,
        stall_ns: 200_000,
        ..Stalls::default()
    };
    // The whole VM at 10-12 ms (CPU 1's canary woken, then held 2 ms: the host's on CPU 0);
    // the loop's CPU taken away at 50-80 ms; held by this kernel on the loop's CPU at 100-120
    // ms and on the other CPU at 150-160 ms.
    let m = MachineStalls::new(
        [
            stalls(vec![stall(10, 12, 0), stall(150, 160, 9)]),
            stalls(vec![
                stall(10, 12, 2),
                stall(50, 80, 0),
                stall(100, 120, 18),
            ]),
        ],
        [0, 0],
    );
    assert!(m.covers(11 * MS, 0) && m.covers(60 * MS, MS));
    assert!(!m.covers(110 * MS, MS) && !m.covers(155 * MS, MS));
    assert!(!m.covers(200 * MS, MS));
    assert!(m.to_string().starts_with(
        "CPU 0's canary 2 stalls, 12 ms, 10 ms of them held by this kernel; CPU 1's canary 3 \
         stalls, 52 ms, 22 ms of them held by this kernel"
    ));
}

#[test]
fn a_run_is_spoiled_where_more_than_a_quarter_of_its_deadlines_were_missed_in_stalls() {
    use bench::timing::canary::Stall;
    use quad_engine::control::Algorithm;
    use quad_engine::plant::effects::Effects;
    const MS: u64 = 1_000_000;
    // The host stopped CPU 1 from 10 to 40 ms; 100 ticks, those from `from` missed.
    let m = MachineStalls::new(
        [
            Stalls::default(),
            Stalls {
                windows: vec![Stall {
                    deadline_ns: 10 * MS,
                    wake_ns: 40 * MS,
                    queued_ns: Some(0),
                }],
                stall_ns: 200_000,
                ..Stalls::default()
            },
        ],
        [0, 0],
    );
    let run = |from: u64| Outcome {
        rows: (0..100)
            .map(|tick| LogRow {
                tick,
                tick_deadline_ns: (tick + 1) * MS,
                miss: tick >= from,
                ..LogRow::default()
            })
            .collect(),
        answers: Vec::new(),
        effects: Effects::OFF,
        initial: Algorithm::L1,
        processes: Vec::new(),
        killed: Vec::new(),
    };
    // Ticks 8-40 (deadlines 9-41 ms) lie within a tick of the stall: 33 of 100 missed there
    // spoil the run, 26 still do, 21 do not.
    assert_eq!(m.spoiled(&run(0)), (33, true));
    assert_eq!(m.spoiled(&run(15)), (26, true));
    assert_eq!(m.spoiled(&run(20)), (21, false));
    // Misses outside the machine's stalls do not spoil a run.
    assert_eq!(m.spoiled(&run(41)), (0, false));
}
