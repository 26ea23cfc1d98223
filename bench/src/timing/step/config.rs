//! Where and how `bench step`'s measuring thread ran ([`Config`]): its CPU, scheduling policy
//! and priority, what `--cpu` / `--fifo` applied ([`place`]), and whether allocations are
//! counted.

use super::{CLOCK, SCENARIO};
use counting_alloc::allocations;
use quad_wire::ipc::IpcError;
use serde::Serialize;
use std::hint::black_box;

/// Where and how the measuring thread ran, and how the figures are to be read.
#[derive(Clone, Debug, Serialize)]
pub struct Config {
    /// Timed calls per entry.
    pub calls: u64,
    pub scenario: &'static str,
    pub clock: &'static str,
    /// The CPU the thread ran on (`sched_getcpu`) before and after the measurement.
    pub cpu_start: Option<u32>,
    pub cpu_end: Option<u32>,
    /// The thread's scheduling policy and priority (`sched_getscheduler`, `sched_getparam`).
    pub policy: String,
    pub priority: i32,
    /// What `--cpu` / `--fifo` applied, or why not.
    pub placement: Vec<Placed>,
    /// Whether allocations are counted here (the counting allocator is the global allocator);
    /// without it every `allocs_per_step` reads 0 and means nothing.
    pub allocations_counted: bool,
    pub note: &'static str,
}

/// How every figure is to be read.
pub const NOTE: &str = "figures include one clock pair each (plant_step: two, timed as two \
     intervals around the controller's answer); nothing is subtracted, see clock for its cost";

impl Config {
    /// The configuration of the calling thread now, `cpu_start` from before the measurement.
    pub fn current(calls: u64, cpu_start: Option<u32>, placement: Vec<Placed>) -> Self {
        let (policy, priority) = scheduling();
        Self {
            calls,
            scenario: SCENARIO,
            clock: CLOCK,
            cpu_start,
            cpu_end: current_cpu(),
            policy,
            priority,
            placement,
            allocations_counted: allocations_counted(),
            note: NOTE,
        }
    }

    /// The one-line header of the human table.
    pub fn header(&self) -> String {
        let cpu = |c: Option<u32>| c.map_or("?".to_string(), |c| c.to_string());
        let placement = if self.placement.is_empty() {
            "no --cpu/--fifo".to_string()
        } else {
            let lines: Vec<&str> = self.placement.iter().map(|p| p.what.as_str()).collect();
            lines.join("; ")
        };
        format!(
            "bench step: {} calls per entry; CPU {} (at the end {}); {} priority {}; clock {}; {placement}; allocations {}",
            self.calls,
            cpu(self.cpu_start),
            cpu(self.cpu_end),
            self.policy,
            self.priority,
            self.clock,
            if self.allocations_counted {
                "counted"
            } else {
                "NOT counted (no counting allocator)"
            }
        )
    }
}

/// The CPU the calling thread runs on now, if the system says.
pub fn current_cpu() -> Option<u32> {
    // SAFETY: `sched_getcpu` takes no arguments and only returns a number (-1 on error).
    let cpu = unsafe { libc::sched_getcpu() };
    u32::try_from(cpu).ok()
}

/// The calling thread's scheduling policy (by name) and priority.
pub fn scheduling() -> (String, i32) {
    // SAFETY: pid 0 is the calling thread; the call takes no pointers.
    let policy = unsafe { libc::sched_getscheduler(0) };
    let mut p = libc::sched_param { sched_priority: 0 };
    // SAFETY: `p` is a valid, initialised `sched_param` that outlives the call, which only
    // writes it; pid 0 is the calling thread.
    let priority = if unsafe { libc::sched_getparam(0, &mut p) } == 0 {
        p.sched_priority
    } else {
        -1
    };
    let name = match policy {
        libc::SCHED_OTHER => "SCHED_OTHER".to_string(),
        libc::SCHED_FIFO => "SCHED_FIFO".to_string(),
        libc::SCHED_RR => "SCHED_RR".to_string(),
        libc::SCHED_BATCH => "SCHED_BATCH".to_string(),
        libc::SCHED_IDLE => "SCHED_IDLE".to_string(),
        -1 => format!("unknown policy ({})", std::io::Error::last_os_error()),
        n => format!("policy {n}"),
    };
    (name, priority)
}

/// Whether the calling thread's allocations are counted (the counting allocator is installed).
pub fn allocations_counted() -> bool {
    let before = allocations();
    drop(black_box(Box::new(black_box(0u64))));
    allocations() > before
}

/// One placement setting of the measuring thread: what was applied, or why not.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Placed {
    pub applied: bool,
    pub what: String,
}

/// Places the calling thread: pinned to `cpu`, then at SCHED_FIFO `fifo`. Returns one line per
/// setting, what was applied or why not (where the system refuses one, the measurement goes on
/// as the thread is, and the line says so). A value out of range is an error.
pub fn place(cpu: Option<usize>, fifo: Option<i32>) -> Result<Vec<Placed>, IpcError> {
    let mut out = Vec::new();
    if let Some(c) = cpu {
        out.push(placed(
            quad_wire::ipc::rt::set_affinity(c),
            &format!("--cpu {c}"),
        )?);
    }
    if let Some(p) = fifo {
        out.push(placed(
            quad_wire::ipc::rt::set_fifo_priority(p),
            &format!("--fifo {p}"),
        )?);
    }
    Ok(out)
}

/// The outcome of one setting: an error if its value is out of range, else what was done.
fn placed(r: Result<String, IpcError>, setting: &str) -> Result<Placed, IpcError> {
    match r {
        Ok(what) => Ok(Placed {
            applied: true,
            what,
        }),
        Err(e @ (IpcError::CpuOutOfRange { .. } | IpcError::FifoPriorityRange { .. })) => Err(e),
        Err(e) => Ok(Placed {
            applied: false,
            what: format!("{setting} not applied: {e}"),
        }),
    }
}
