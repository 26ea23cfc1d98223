//! Where one side of a measurement runs ([`Placement`]) and what applying it got
//! ([`PlacementReport`]).

use quad_wire::ipc::{IpcError, rt};
use std::fmt;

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
