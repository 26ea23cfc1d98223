//! The monotonic clock every process stamps its messages with.

/// `CLOCK_MONOTONIC` in nanoseconds (system-wide on Linux, so comparable across processes).
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec that outlives the call, and CLOCK_MONOTONIC is
    // always supported on Linux, so `clock_gettime` only writes that struct (it cannot fail
    // with EFAULT or EINVAL here).
    unsafe {
        libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts);
    }
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clock_is_monotonic_and_in_nanoseconds() {
        let a = monotonic_ns();
        std::thread::sleep(std::time::Duration::from_millis(5));
        let b = monotonic_ns();
        assert!(a > 0 && b >= a + 5_000_000, "{a} {b}");
    }
}
