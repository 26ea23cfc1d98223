//! `controller` is the controller process: the engine's control laws
//! ([`quad_engine::control`]: LQR, LQR+I and L1, their design, the bank that keeps the standby
//! laws tracking, and the per-tick core) answering every state of the plant over iceoryx2.
//! [`args`] is its command line as a type (parsed by the binary, built by every launcher);
//! [`process`] is the answer loop and the service `controller select` talks to; [`select`] is
//! that client, which asks a running controller to switch algorithm.

pub mod args;
pub mod process;
pub mod select;
