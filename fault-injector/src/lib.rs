//! `fault-injector` is the fault-injector process: it sends the engine's scenarios
//! ([`quad_engine::scenario`]: the paper's presets, scenario files, their event schedule) to
//! the plant over iceoryx2, and live faults and reference changes while a run goes on.
//! [`process`] is the process itself; [`args`] its command line as a type (parsed by the
//! binary, built by every launcher).

pub mod args;
pub mod process;
