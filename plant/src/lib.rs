//! `plant` is the plant process: the engine's simulated quadrotor
//! ([`quad_engine::plant`]: model, faults, RK4 step, the per-tick core and the arbiter) on a
//! 1 kHz clock, speaking to the controllers and the fault injector over iceoryx2. This crate
//! adds only what a process needs: [`args`] its command line as a type (parsed by the binary,
//! built by every launcher), [`process`] the loop over iceoryx2 (lockstep or realtime),
//! [`realtime`] the clock and scheduling settings, and [`log`] the off-tick CSV log (written by
//! a thread of its own, read back by header name).

pub mod args;
pub mod log;
pub mod process;
pub mod realtime;
