//! The runs that measure the realtime loop beside other clients, and so must have the machine
//! to themselves: isolation from misbehaving clients, a newcomer slower than the plant's
//! decision, controllers of one's own (the Rust and
//! the Python example) taking over and handing back, and the soak test. One binary (one link);
//! every run holds [`one_at_a_time`] for its whole length.

mod isolation;
mod machine;
mod newcomer;
mod own_controller;
mod python_controller;
mod soak;

/// The realtime runs share CPU 1 and measure deadlines: one at a time, across every module (a
/// lockstep run beside one would be its load on a 2-CPU machine).
pub fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());
    ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}
