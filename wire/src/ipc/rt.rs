//! Process settings for a real-time loop, shared by the plant and the controller: SCHED_FIFO
//! priority, CPU affinity and mlockall. Each returns a one-line description of what it did, or
//! of why it could not (and what the process does instead).

fn errno_text() -> String {
    std::io::Error::last_os_error().to_string()
}

/// Switches the calling thread to SCHED_FIFO at `priority` (1-99).
pub fn set_fifo_priority(priority: i32) -> Result<String, String> {
    if !(1..=99).contains(&priority) {
        return Err(format!("SCHED_FIFO priority must be 1-99, got {priority}"));
    }
    let p = libc::sched_param {
        sched_priority: priority,
    };
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &p) } == 0 {
        Ok(format!("SCHED_FIFO priority {priority}"))
    } else {
        Err(format!(
            "SCHED_FIFO priority {priority} not permitted ({}); running at normal priority (needs CAP_SYS_NICE or an rtprio limit)",
            errno_text()
        ))
    }
}

/// Pins the calling thread to CPU `cpu`.
pub fn set_affinity(cpu: usize) -> Result<String, String> {
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if cpu >= libc::CPU_SETSIZE as usize {
            return Err(format!("CPU {cpu} out of range"));
        }
        libc::CPU_SET(cpu, &mut set);
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0 {
            Ok(format!("pinned to CPU {cpu}"))
        } else {
            Err(format!(
                "cannot pin to CPU {cpu} ({}); running unpinned",
                errno_text()
            ))
        }
    }
}

/// Locks all current and future pages in memory (no page faults on the tick).
pub fn lock_memory() -> Result<String, String> {
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0 {
        Ok("memory locked (mlockall)".into())
    } else {
        Err(format!(
            "mlockall not permitted ({}); memory not locked (needs CAP_IPC_LOCK or a memlock limit)",
            errno_text()
        ))
    }
}
