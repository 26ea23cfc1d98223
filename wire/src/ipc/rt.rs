//! Process settings for a real-time loop, shared by the plant and the controller: SCHED_FIFO
//! priority, CPU affinity, mlockall and idle polling, and the waits to an absolute time. Each returns a one-line description of what it did, or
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
    set_thread_affinity(0, cpu)
}

/// Pins thread `tid` (of any process this one may schedule; 0: the calling thread) to CPU
/// `cpu`.
pub fn set_thread_affinity(tid: libc::pid_t, cpu: usize) -> Result<String, IpcError> {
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
    // passed is its size, so the kernel reads only that struct; a bad `tid` is an error.
    if unsafe { libc::sched_setaffinity(tid, std::mem::size_of::<libc::cpu_set_t>(), &set) } == 0 {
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

/// The kernel's PM QoS CPU latency limit: while a process holds this file open with a limit
/// written to it, no CPU enters an idle state that takes longer than the limit to leave.
pub const CPU_LATENCY_QOS: &str = "/dev/cpu_dma_latency";

/// Idle CPUs poll while this is held ([`poll_idle`]). Dropping it, or the process ending in any
/// way (the kernel closes the file), lifts the limit.
#[derive(Debug)]
pub struct IdlePolling {
    _qos: std::fs::File,
}

/// Holds the CPU latency limit ([`CPU_LATENCY_QOS`]) at 0 us while the returned guard lives, so
/// idle CPUs poll instead of halting: a thread woken on an idle CPU (the controller by the
/// state, the plant by its timer) starts without the exit from a halt, which on a VM is a trip
/// through the host. The limit holds for every CPU of the machine, each kept busy for the host
/// while idle; `cyclictest` holds the same limit by default.
pub fn poll_idle() -> Result<(IdlePolling, String), IpcError> {
    use std::io::{Read, Write};
    let failed = |source| IpcError::PollIdle {
        path: CPU_LATENCY_QOS,
        source,
    };
    let mut qos = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(CPU_LATENCY_QOS)
        .map_err(failed)?;
    qos.write_all(&0i32.to_ne_bytes()).map_err(failed)?;
    // The file reads back the limit in force (the least any holder asks for).
    let mut held = [0u8; 4];
    qos.read_exact(&mut held).map_err(failed)?;
    let limit_us = i32::from_ne_bytes(held);
    Ok((
        IdlePolling { _qos: qos },
        format!("idle CPUs polling ({CPU_LATENCY_QOS}: {limit_us} us)"),
    ))
}

/// The kernel's real-time throttling: SCHED_FIFO threads of a CPU may run `runtime_us` of
/// each `period_us` (`/proc/sys/kernel/sched_rt_{runtime,period}_us`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RtThrottling {
    pub runtime_us: i64,
    pub period_us: i64,
}

impl RtThrottling {
    /// The throttling in force, `None` if it is off (`-1`) or cannot be read.
    pub fn current() -> Option<Self> {
        let read = |name: &str| -> Option<i64> {
            std::fs::read_to_string(format!("/proc/sys/kernel/{name}"))
                .ok()?
                .trim()
                .parse()
                .ok()
        };
        Self::from_values(read("sched_rt_runtime_us")?, read("sched_rt_period_us")?)
    }

    /// The throttling that `runtime_us` and `period_us` mean (`None`: off).
    pub fn from_values(runtime_us: i64, period_us: i64) -> Option<Self> {
        (runtime_us >= 0 && runtime_us < period_us).then_some(Self {
            runtime_us,
            period_us,
        })
    }

    /// Refuses a thread that would busy-poll at SCHED_FIFO under this throttling: it would be
    /// stopped for `period - runtime` of every period (50 ms each second by default).
    pub fn check_busy_poll(throttling: Option<Self>, who: &str) -> Result<(), IpcError> {
        match throttling {
            None => Ok(()),
            Some(t) => Err(IpcError::BusyPollThrottled {
                who: who.into(),
                runtime_us: t.runtime_us,
                period_us: t.period_us,
                stop_ms: (t.period_us - t.runtime_us) / 1000,
                period_ms: t.period_us / 1000,
            }),
        }
    }
}

/// The CPUs this process may run on (its affinity mask), in order.
pub fn allowed_cpus() -> Vec<usize> {
    // SAFETY: all-zero bytes are the valid empty `cpu_set_t` (a plain bit array).
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: `set` is a valid `cpu_set_t` that outlives the call and the size passed is its
    // size, so the kernel writes only inside it; pid 0 is the calling thread.
    if unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) } != 0
    {
        let n = std::thread::available_parallelism().map_or(1, |n| n.get());
        return (0..n).collect();
    }
    (0..libc::CPU_SETSIZE as usize)
        // SAFETY: `CPU_ISSET` only reads the bit array, and `i < CPU_SETSIZE` keeps it inside.
        .filter(|&i| unsafe { libc::CPU_ISSET(i, &set) })
        .collect()
}

/// Checks `--cpu` before a run starts: the CPU must be one this process may run on.
pub fn check_cpu(cpu: usize) -> Result<(), IpcError> {
    let allowed = allowed_cpus();
    if allowed.contains(&cpu) {
        return Ok(());
    }
    let list = allowed
        .iter()
        .map(|c| c.to_string())
        .collect::<Vec<_>>()
        .join(",");
    Err(IpcError::CpuNotAllowed { cpu, allowed: list })
}

/// Checks a process's real-time settings before a run starts: the priority, the CPU, and (if
/// `busy_polls` names the thread that would spin) no busy-polling at SCHED_FIFO under RT
/// throttling.
pub fn check_settings(
    fifo: Option<i32>,
    cpu: Option<usize>,
    busy_polls: Option<&str>,
) -> Result<(), IpcError> {
    if let Some(p) = fifo {
        check_fifo_priority(p)?;
    }
    if let Some(c) = cpu {
        check_cpu(c)?;
    }
    if let (Some(who), Some(p)) = (busy_polls, fifo) {
        let who = format!("{who} at --fifo {p}");
        RtThrottling::check_busy_poll(RtThrottling::current(), &who)?;
    }
    Ok(())
}

/// Checks a SCHED_FIFO priority before a run starts.
pub fn check_fifo_priority(priority: i32) -> Result<(), IpcError> {
    if (1..=99).contains(&priority) {
        Ok(())
    } else {
        Err(IpcError::FifoPriorityRange { priority })
    }
}

/// Sleeps until the absolute monotonic time `deadline_ns` (returns early on a signal).
pub fn sleep_until(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    // SAFETY: `ts` is a valid, initialised timespec that outlives the call; with
    // TIMER_ABSTIME the remaining-time pointer is unused, so null is allowed. The result (early
    // return on a signal) is deliberately ignored: callers re-check the clock.
    unsafe {
        libc::clock_nanosleep(
            libc::CLOCK_MONOTONIC,
            libc::TIMER_ABSTIME,
            &ts,
            std::ptr::null_mut(),
        );
    }
}

/// Spins until `deadline_ns`.
pub fn spin_until(deadline_ns: u64) {
    while super::monotonic_ns() < deadline_ns {
        std::hint::spin_loop();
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
        assert!(check_fifo_priority(100).is_err() && check_fifo_priority(80).is_ok());
        let first = allowed_cpus()[0];
        assert!(check_cpu(first).is_ok());
        let e = check_cpu(4095).unwrap_err().to_string();
        assert!(
            e.starts_with("--cpu 4095: this process may run only on CPUs"),
            "{e}"
        );
        let cpu = libc::CPU_SETSIZE as usize;
        assert_eq!(
            set_affinity(cpu).unwrap_err().to_string(),
            format!("CPU {cpu} out of range")
        );
    }

    #[test]
    fn idle_polling_holds_the_cpu_latency_limit_at_zero_while_its_guard_lives() {
        let read = || {
            let mut v = [0u8; 4];
            std::io::Read::read_exact(&mut std::fs::File::open(CPU_LATENCY_QOS).unwrap(), &mut v)
                .unwrap();
            i32::from_ne_bytes(v)
        };
        let (guard, said) = poll_idle().expect("root may hold the CPU latency limit");
        assert_eq!(read(), 0);
        assert_eq!(said, "idle CPUs polling (/dev/cpu_dma_latency: 0 us)");
        drop(guard);
    }

    #[test]
    fn busy_polling_at_fifo_is_refused_only_while_throttling_is_on() {
        assert_eq!(RtThrottling::from_values(-1, 1_000_000), None);
        assert!(RtThrottling::check_busy_poll(None, "plant").is_ok());
        let on = RtThrottling::from_values(950_000, 1_000_000);
        let e = RtThrottling::check_busy_poll(on, "plant (--wait spin, --fifo 80)")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("plant (--wait spin, --fifo 80) would busy-poll"),
            "{e}"
        );
        assert!(
            e.contains("stops such a thread for 50 ms every 1000 ms"),
            "{e}"
        );
    }
}
