//! Process settings for a real-time loop, shared by the plant and the controller: SCHED_FIFO
//! priority, CPU affinity and mlockall. Each returns a one-line description of what it did, or
//! an [`IpcError`] whose message says why it could not (and what the process does instead).

use super::error::IpcError;
use std::io;

/// Switches the calling thread to SCHED_FIFO at `priority` (1-99).
pub fn set_fifo_priority(priority: i32) -> Result<String, IpcError> {
    if !(1..=99).contains(&priority) {
        return Err(IpcError::FifoPriorityRange { priority });
    }
    let p = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `sched_setscheduler` only reads the `sched_param` it is given, a valid,
    // initialised local that outlives the call; pid 0 is the calling thread.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &p) } == 0 {
        Ok(format!("SCHED_FIFO priority {priority}"))
    } else {
        Err(IpcError::FifoPriority {
            priority,
            source: io::Error::last_os_error(),
        })
    }
}

/// Pins the calling thread to CPU `cpu`.
pub fn set_affinity(cpu: usize) -> Result<String, IpcError> {
    if cpu >= libc::CPU_SETSIZE as usize {
        return Err(IpcError::CpuOutOfRange { cpu });
    }
    // SAFETY: `cpu_set_t` is a plain bit array, for which all-zero bytes are the valid empty
    // set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: `CPU_SET` only indexes the bit array, and `cpu < CPU_SETSIZE` (checked above)
    // keeps the index inside it (it would panic, not overrun, otherwise).
    unsafe { libc::CPU_SET(cpu, &mut set) };
    // SAFETY: `set` is a valid, initialised `cpu_set_t` that outlives the call, and the size
    // passed is its size, so the kernel reads only that struct; pid 0 is the calling thread.
    if unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) } == 0 {
        Ok(format!("pinned to CPU {cpu}"))
    } else {
        Err(IpcError::Affinity {
            cpu,
            source: io::Error::last_os_error(),
        })
    }
}

/// Locks all current and future pages in memory (no page faults on the tick).
pub fn lock_memory() -> Result<String, IpcError> {
    // SAFETY: `mlockall` takes no pointers and only changes how the kernel pages this process's
    // memory; it cannot invalidate any Rust reference.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0 {
        Ok("memory locked (mlockall)".into())
    } else {
        Err(IpcError::LockMemory {
            source: io::Error::last_os_error(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_range_settings_are_refused_before_any_system_call() {
        assert!(matches!(
            set_fifo_priority(0),
            Err(IpcError::FifoPriorityRange { priority: 0 })
        ));
        assert_eq!(
            set_fifo_priority(100).unwrap_err().to_string(),
            "SCHED_FIFO priority must be 1-99, got 100"
        );
        let cpu = libc::CPU_SETSIZE as usize;
        assert_eq!(
            set_affinity(cpu).unwrap_err().to_string(),
            format!("CPU {cpu} out of range")
        );
    }
}
